// The benchmark's figures, described without Qt: series, guides, log axes. They are drawn by
// the studio's plot renderer (ui/plot/plot_render.h) in relume_bench_plot (app/bench/plot),
// which is built only with Qt (RELUME_BUILD_UI=ON); relume-cli then defines RELUME_BENCH_PLOTS.
#pragma once

#include "relume/status.h"

#include <cstdint>
#include <string>
#include <vector>

namespace relume {

struct PlotSeries {
    std::string name;
    std::vector<double> x, y; // same length; non-finite points are skipped
    uint32_t color = 0;       // 0xRRGGBB; 0 picks the palette entry paletteIndex
    int paletteIndex = -1;    // -1: the series index (callers colouring series by a group set it)
    bool line = true;
    bool markers = true;
    int marker = -1; // shape 0..4 (disc, square, triangle, diamond, cross); -1: by series index
    std::vector<std::string> labels; // optional, one per point: drawn beside its marker
};

// A horizontal or vertical reference line (e.g. the PSNR the peers are matched at).
struct PlotGuide {
    bool vertical = false;
    double value = 0;
    std::string label;
};

struct PlotSpec {
    std::string title, xLabel, yLabel;
    bool logX = false, logY = false; // log axes skip values <= 0
    std::vector<PlotSeries> series;
    std::vector<PlotGuide> guides;
    int width = 900, height = 560;
};

// Renders the plot (an empty plot shows axes and "no data") and writes it as a PNG, through a
// temporary file renamed over path. The first call starts a QGuiApplication when there is none,
// on the offscreen platform unless QT_QPA_PLATFORM says otherwise (no display needed).
// Defined in relume_bench_plot (Qt); absent from builds without Qt.
Status writePlotPng(const std::string& path, const PlotSpec& spec);

} // namespace relume
