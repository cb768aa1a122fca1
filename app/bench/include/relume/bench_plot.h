// A small raster plotter for the benchmark figures (Qt-free): axes with ticks and labels in a
// built-in 6x13 bitmap font, lines and markers per series, a legend, linear or log axes.
// Written as an 8-bit RGB image, to PNG through image_io.
#pragma once

#include "relume/image_io.h"
#include "relume/status.h"

#include <cstdint>
#include <string>
#include <vector>

namespace relume {

struct PlotSeries {
    std::string name;
    std::vector<double> x, y; // same length; non-finite points are skipped
    uint32_t color = 0;       // 0xRRGGBB; 0 picks the palette entry of the series index
    bool line = true;
    bool markers = true;
    int marker = -1; // shape 0..4 (disc, square, triangle, diamond, cross); -1: by series index
    std::vector<std::string> labels; // optional, one per point: drawn beside its marker
};

// The palette entry i (cycled), for callers that colour series by a group.
uint32_t plotColor(int i);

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

// Round tick values covering [lo, hi] (steps of 1, 2 or 5 times a power of ten), about
// `target` of them. lo == hi gives one tick; non-finite input gives none.
std::vector<double> niceTicks(double lo, double hi, int target = 6);
// Ticks of a log axis: decades, with 2 and 5 between them when the range spans few decades.
std::vector<double> logTicks(double lo, double hi);
// A tick label: no more digits than the step between ticks needs.
std::string formatTick(double value, double step);

// Renders the plot (always succeeds: an empty plot shows axes and "no data").
RawImage renderPlot(const PlotSpec& spec);
Status writePlotPng(const std::string& path, const PlotSpec& spec);

// Pixel width of a text line in the built-in font (6 px per character).
int textWidth(const std::string& text);
// Draws text into an RGB8 image at (x, y) = top-left; vertical: rotated 90 degrees
// counter-clockwise (reads bottom to top), (x, y) then the bottom-left corner.
void drawText(RawImage& img, int x, int y, const std::string& text, uint32_t color,
              bool vertical = false);

} // namespace relume
