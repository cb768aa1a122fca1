#include "preview_bench.h"

#include "main_window.h"
#include "panels/preview/gl_preview.h"
#include "panels/preview/preview_panel.h"
#include "render/gl_probe.h"
#include "session/snapshot_builder.h"
#include "session/studio_session.h"

#include "relume/bench_sweeps.h"
#include "relume/file_util.h"
#include "relume/relight.h"

#include <QCoreApplication>
#include <QElapsedTimer>
#include <QEventLoop>
#include <QFileInfo>
#include <QTimer>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>

namespace relume::studio {

namespace {

// Frame f of a drag: n lights on a ring at 45 degrees elevation, turning with f.
std::vector<relume::Light> lightsForFrame(int n, int f) {
    std::vector<relume::Light> lights(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) {
        const double phi = 2.0 * std::numbers::pi * (double(i) / n + 0.013 * f);
        const double theta = std::numbers::pi / 4;
        lights[size_t(i)].dir = {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                                 std::cos(theta)};
        lights[size_t(i)].intensity = 1.0 / n;
    }
    return lights;
}

bool waitFor(const std::function<bool()>& done, int ms) {
    QElapsedTimer t;
    t.start();
    while (!done()) {
        if (t.elapsed() > ms)
            return false;
        QCoreApplication::processEvents(QEventLoop::AllEvents, 20);
    }
    return true;
}

} // namespace

int runPreviewBenchmark(const QString& bundle, const QList<int>& lightCounts, int frames) {
    // "synthetic:SIZE": the random k = 9 model relume-cli bench times its CPU engine on.
    ui::SnapshotPtr snapshot;
    if (bundle.startsWith(QLatin1String("synthetic:"))) {
        const int size = bundle.mid(10).toInt();
        if (size < 16 || size > 8192) {
            std::fprintf(stderr, "relume: --bench-preview synthetic:SIZE wants 16..8192\n");
            return 1;
        }
        auto result = std::make_shared<relume::EncodeResult>();
        result->model = relume::syntheticModel(size, size, 9, 6, 8, 42);
        auto snap = std::make_shared<ui::EncodeSnapshot>();
        snap->result = result;
        snap->model = std::shared_ptr<const relume::Model>(result, &result->model);
        snap->engine = std::make_shared<const relume::RelightEngine>(snap->model);
        snapshot = snap;
    } else {
        auto bytes = relume::readFile(bundle.toStdString());
        if (!bytes) {
            std::fprintf(stderr, "relume: %s\n", bytes.status().message().c_str());
            return 1;
        }
        ui::DataInfo info;
        auto snap = ui::buildBundleSnapshot(bundle, std::move(*bytes), 0, info);
        if (!snap) {
            std::fprintf(stderr, "relume: %s\n", snap.status().message().c_str());
            return 1;
        }
        snapshot = *snap;
    }
    const ui::GlProbe& probe = ui::probeOpenGL();
    if (!probe.ok) {
        std::printf("preview unavailable: %s\n", qPrintable(probe.reason));
        return 3;
    }
    ui::GlPreview preview;
    QString failure;
    QObject::connect(&preview, &ui::GlPreview::glFailed,
                     [&failure](const QString& reason) { failure = reason; });
    preview.resize(256, 256);
    preview.show();
    ui::PreviewState state;
    state.snapshot = snapshot;
    state.lights = lightsForFrame(1, 0);
    preview.setState(state);
    const bool ready = waitFor(
        [&] { return !failure.isEmpty() || preview.failed() || preview.upToDate(); }, 60000);
    if (!ready || !failure.isEmpty() || preview.failed() || !preview.isValid()) {
        std::printf("preview unavailable: %s\n",
                    qPrintable(failure.isEmpty() ? QStringLiteral("no OpenGL context") : failure));
        return 3;
    }
    const auto& m = *snapshot->model;
    for (int n : lightCounts) {
        std::vector<std::vector<relume::Light>> sets;
        for (int f = 0; f < frames; ++f)
            sets.push_back(lightsForFrame(n, f));
        const double s = preview.benchmarkFrames(sets);
        if (s <= 0) {
            std::printf("preview unavailable: the benchmark could not draw\n");
            return 3;
        }
        std::printf("preview gl renderer=\"%s\" size=%dx%d components=%d lights=%d frames=%d "
                    "seconds=%.6f fps=%.1f\n",
                    qPrintable(preview.rendererName()), m.layout.width, m.layout.height,
                    m.components(), n, frames, s, 1.0 / s);
        std::fflush(stdout);
    }
    return 0;
}

int runOpenBenchmark(const QString& bundle, int runs) {
    ui::MainWindow window;
    window.setQuiet(true);
    window.resize(1366, 768);
    window.show();
    waitFor([&] { return window.isVisible(); }, 10000);
    QCoreApplication::processEvents(QEventLoop::AllEvents, 200);
    // frame: openPath to the preview's first frame of the bundle on screen; settled: to every
    // panel updated as well (MainWindow::ready()).
    double first = 0, best = 1e300, decode = 0, settled = 1e300;
    for (int run = 0; run < std::max(1, runs); ++run) {
        QEventLoop loop;
        QTimer timeout;
        timeout.setSingleShot(true);
        QElapsedTimer t;
        double frameAt = -1;
        auto c0 =
            QObject::connect(window.previewPanel(), &ui::PreviewPanel::frameReady, &loop, [&] {
                if (frameAt < 0 && !window.session()->loading() && window.session()->current() &&
                    window.previewPanel()->upToDate())
                    frameAt = double(t.nsecsElapsed()) * 1e-9;
            });
        // Checked on every frame the preview puts on screen and on every failure.
        auto check = [&] {
            if (window.ready() || !window.lastError().isEmpty())
                loop.quit();
        };
        auto c1 = QObject::connect(window.previewPanel(), &ui::PreviewPanel::frameReady, &loop,
                                   check, Qt::QueuedConnection);
        auto c2 = QObject::connect(window.session(), &ui::StudioSession::failed, &loop,
                                   [&] { loop.quit(); });
        auto c3 = QObject::connect(&window, &ui::MainWindow::panelsShown, &loop, check,
                                   Qt::QueuedConnection);
        QObject::connect(&timeout, &QTimer::timeout, &loop, [&] { loop.quit(); });
        timeout.start(60000);
        t.start();
        window.openPath(bundle);
        loop.exec();
        const double all = double(t.nsecsElapsed()) * 1e-9;
        const double s = frameAt >= 0 ? frameAt : all;
        QObject::disconnect(c0);
        QObject::disconnect(c1);
        QObject::disconnect(c2);
        QObject::disconnect(c3);
        if (!window.ready()) {
            std::fprintf(stderr, "relume: --bench-open %s: %s\n", qPrintable(bundle),
                         window.lastError().isEmpty() ? "no frame within 60 s"
                                                      : qPrintable(window.lastError()));
            return 1;
        }
        if (run == 0)
            first = s;
        best = std::min(best, s);
        settled = std::min(settled, all);
        decode = window.session()->current()->encodeSeconds;
    }
    const auto snap = window.session()->current();
    const auto& m = *snap->model;
    const ui::DataInfo& info = window.session()->info();
    std::printf("open bundle=\"%s\" renderer=\"%s\" image=%dx%d shown=%dx%d tiled=%d "
                "first_ms=%.1f best_ms=%.1f decode_ms=%.1f settled_ms=%.1f runs=%d\n",
                qPrintable(QFileInfo(bundle).fileName()),
                qPrintable(window.previewPanel()->surface()->rendererName()), info.width,
                info.height, m.layout.width, m.layout.height, snap->tiled ? 1 : 0, first * 1e3,
                best * 1e3, decode * 1e3, settled * 1e3, std::max(1, runs));
    std::fflush(stdout);
    return 0;
}

} // namespace relume::studio
