// The bench's figures through the shared plot renderer (Qt6::Gui): PlotSpec to plot::Plot.
#pragma once

#include "plot/plot_render.h"
#include "relume/bench_plot.h"

#include <QImage>

namespace relume {

// The bench's look: white, legend right of the plot, text in the system font at 13 px.
plot::Plot toPlot(const PlotSpec& spec);
// Needs a QGuiApplication (see ensurePlotApplication).
QImage renderPlot(const PlotSpec& spec);
// Starts a QGuiApplication (offscreen platform unless QT_QPA_PLATFORM is set) if none runs.
void ensurePlotApplication();

} // namespace relume
