#include "bench_plot_render.h"

#include "relume/file_util.h"

#include <QBuffer>
#include <QByteArray>
#include <QGuiApplication>

#include <algorithm>
#include <cstdlib>

namespace relume {

namespace {
constexpr int kMarkerShapes = 5;
} // namespace

plot::Plot toPlot(const PlotSpec& spec) {
    plot::Plot p;
    p.title = QString::fromStdString(spec.title);
    p.xLabel = QString::fromStdString(spec.xLabel);
    p.yLabel = QString::fromStdString(spec.yLabel);
    p.logX = spec.logX;
    p.logY = spec.logY;
    p.legend = plot::Legend::Right;
    for (size_t si = 0; si < spec.series.size(); ++si) {
        const PlotSeries& s = spec.series[si];
        plot::Series o;
        o.name = QString::fromStdString(s.name);
        o.color = s.color ? QColor::fromRgb(QRgb(s.color))
                          : plot::paletteColor(s.paletteIndex >= 0 ? s.paletteIndex : int(si));
        o.lines = s.line;
        o.markers = s.markers;
        const int shape = s.marker >= 0 ? s.marker : int(si);
        o.shape = plot::Shape(shape % kMarkerShapes);
        const size_t n = std::min(s.x.size(), s.y.size());
        for (size_t i = 0; i < n; ++i) {
            plot::Point pt;
            pt.x = s.x[i];
            pt.y = s.y[i];
            if (i < s.labels.size())
                pt.label = QString::fromStdString(s.labels[i]);
            o.points.push_back(pt);
        }
        p.series.push_back(std::move(o));
    }
    for (const PlotGuide& g : spec.guides) {
        plot::Guide o;
        o.vertical = g.vertical;
        o.value = g.value;
        o.label = QString::fromStdString(g.label);
        o.color = QColor(96, 96, 96);
        p.guides.push_back(o);
    }
    return p;
}

void ensurePlotApplication() {
    if (QCoreApplication::instance())
        return;
    if (qEnvironmentVariableIsEmpty("QT_QPA_PLATFORM"))
        qputenv("QT_QPA_PLATFORM", "offscreen");
    // Lives until the process exits (destroying it from a static destructor is unsafe).
    static int argc = 1;
    static char name[] = "relume-cli";
    static char* argv[] = {name, nullptr};
    // Qt's notice that XDG_RUNTIME_DIR is unset (usual in batch jobs) is noise in the bench's log.
    static QtMessageHandler previous = nullptr;
    previous = qInstallMessageHandler(
        [](QtMsgType type, const QMessageLogContext& ctx, const QString& msg) {
            if (!msg.contains(QLatin1String("XDG_RUNTIME_DIR")) && previous)
                previous(type, ctx, msg);
        });
    new QGuiApplication(argc, argv);
    qInstallMessageHandler(previous);
}

QImage renderPlot(const PlotSpec& spec) {
    QFont font = QGuiApplication::font();
    font.setPixelSize(13);
    const QSize size(std::clamp(spec.width, 200, 4096), std::clamp(spec.height, 150, 4096));
    return plot::render(toPlot(spec), size, plot::Style{}, font)
        .convertToFormat(QImage::Format_RGB888);
}

Status writePlotPng(const std::string& path, const PlotSpec& spec) {
    ensurePlotApplication();
    const QImage img = renderPlot(spec);
    QByteArray png;
    QBuffer buf(&png);
    buf.open(QIODevice::WriteOnly);
    if (!img.save(&buf, "PNG"))
        return Status::error(ErrorCode::IoError, path + ": the plot could not be encoded as PNG");
    return writeFileAtomic(
        path, std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(png.constData()),
                                       size_t(png.size())));
}

} // namespace relume
