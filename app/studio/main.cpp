// relume: the desktop studio. Everything but argument parsing lives in relume_ui.
#include "automation/automation.h"
#include "main_window.h"
#include "preview_bench.h"
#include "render/gl_probe.h"
#include "util/app_icon.h"
#include "util/app_settings.h"
#include "util/light_text.h"

#include <QApplication>
#include <QCommandLineParser>
#include <QScreen>

#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <QTimer>

#include <cstdio>

int main(int argc, char** argv) {
#ifdef __GLIBC__
    // As relume-cli: the encoder's per-block work arrays stay in the heap between blocks rather
    // than being mapped and unmapped (and their pages faulted in) one by one.
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
    mallopt(M_TRIM_THRESHOLD, 64 << 20);
#endif
#if defined(Q_OS_LINUX)
    // No display at all (a terminal, CI): run on the offscreen platform (CPU preview) rather
    // than abort, so that --help, --screenshot and --quit still work.
    if (qEnvironmentVariableIsEmpty("DISPLAY") && qEnvironmentVariableIsEmpty("WAYLAND_DISPLAY") &&
        qEnvironmentVariableIsEmpty("QT_QPA_PLATFORM"))
        qputenv("QT_QPA_PLATFORM", "offscreen");
#endif
    // Before the application exists: the GL format and context sharing of QOpenGLWidget.
    relume::ui::setDefaultGlFormat();
    QApplication::setAttribute(Qt::AA_ShareOpenGLContexts);
    QApplication app(argc, argv);
    QApplication::setOrganizationName(QStringLiteral("Relume"));
    QApplication::setApplicationName(QStringLiteral("Relume Studio"));
    QApplication::setApplicationVersion(QStringLiteral(RELUME_VERSION));
    QApplication::setWindowIcon(relume::ui::appIcon());

    QCommandLineParser cli;
    cli.setApplicationDescription(
        QStringLiteral("Relume Studio: tune the compression of image-based relighting data."));
    cli.addHelpOption();
    cli.addVersionOption();
    const QCommandLineOption open(QStringLiteral("open"),
                                  QStringLiteral("Open a .lp file, a folder, a .relume bundle, or "
                                                 "'sample' (the built-in scene, 128x128, 10x12 "
                                                 "lights) or sample:WxH:PxQ."),
                                  QStringLiteral("PATH"));
    const QCommandLineOption shot(QStringLiteral("screenshot"),
                                  QStringLiteral("When encoding and preview are done, save a "
                                                 "screenshot of the whole window."),
                                  QStringLiteral("OUT.png"));
    const QCommandLineOption busy(QStringLiteral("busy-screenshot"),
                                  QStringLiteral("Also save a screenshot while the first encode "
                                                 "runs."),
                                  QStringLiteral("OUT.png"));
    const QCommandLineOption quit(
        QStringLiteral("quit"), QStringLiteral("Quit when done (exit 1 on error, 2 on timeout)."));
    const QCommandLineOption view(QStringLiteral("view"),
                                  QStringLiteral("Panel to raise first: preview, settings, lights, "
                                                 "eigen, tiles, plots, stats, start."),
                                  QStringLiteral("NAME"));
    const QCommandLineOption mode(QStringLiteral("preview-mode"),
                                  QStringLiteral("Preview view: relit, side, split, diff, "
                                                 "normals, specular, raking."),
                                  QStringLiteral("MODE"));
    const QCommandLineOption compare(QStringLiteral("compare"),
                                     QStringLiteral("Eigenimage view: after, before, side, diff."),
                                     QStringLiteral("MODE"));
    const QCommandLineOption overlay(QStringLiteral("overlay"),
                                     QStringLiteral("Tile overlay: none, error, bytes, rank."),
                                     QStringLiteral("MAP"));
    const QCommandLineOption plane(QStringLiteral("plane"),
                                   QStringLiteral("Eigenimage panel row to select."),
                                   QStringLiteral("ROW"));
    const QCommandLineOption tile(QStringLiteral("tile"), QStringLiteral("Tile to select."),
                                  QStringLiteral("INDEX"));
    const QCommandLineOption lights(QStringLiteral("lights"),
                                    QStringLiteral("Preview lights: X,Y,Z[,I[,COLOUR]] separated "
                                                   "by ';'; COLOUR is R,G,B in 0-1, R,G,B/255 "
                                                   "or #rrggbb."),
                                    QStringLiteral("LIST"));
    const QCommandLineOption settings(
        QStringLiteral("settings"),
        QStringLiteral("Encode settings: profile=rd|paper (paper brings k=9,rank=fixed), "
                       "quality=DB (rd), domain=auto|stored|linear|log (rd), k=K (the cap under "
                       "rd), rb=3,ra=4,mean=3 (paper), block=16, color=mixed|separated (paper), "
                       "rank=adaptive|fixed, split=balanced|manual (paper)."),
        QStringLiteral("LIST"));
    const QCommandLineOption target(
        QStringLiteral("target"),
        QStringLiteral("Rate mode: psnr=DB (target PSNR), size=BYTES[K|M] (target size, "
                       "K = 1000 bytes) or manual."),
        QStringLiteral("GOAL"));
    const QCommandLineOption sweeps(QStringLiteral("wait-sweeps"),
                                    QStringLiteral("Also wait for the background plot sweeps."));
    const QCommandLineOption size(QStringLiteral("size"),
                                  QStringLiteral("Window size, e.g. 1366x768 (default layout)."),
                                  QStringLiteral("WxH"));
    const QCommandLineOption timeout(QStringLiteral("timeout"),
                                     QStringLiteral("Seconds to wait before giving up (600)."),
                                     QStringLiteral("S"));
    const QCommandLineOption scratch(
        QStringLiteral("scratch-settings"),
        QStringLiteral("Keep this run's settings apart: the user's settings and Recent list are "
                       "neither read nor written (implied by --screenshot, --busy-screenshot and "
                       "--quit, and by RELUME_SCRATCH_SETTINGS=1)."));
    cli.addOptions({open, shot, busy, quit, view, mode, compare, overlay, plane, tile, lights,
                    settings, target, sweeps, size, timeout, scratch});
    cli.addPositionalArgument(QStringLiteral("file"),
                              QStringLiteral("A .relume bundle, .lp file or folder to open (as "
                                             "--open; the desktop entry passes the file this "
                                             "way)."),
                              QStringLiteral("[file]"));
    // The OpenGL preview's frame rate (relume-cli bench runs this); no window is shown.
    const QCommandLineOption benchPreview(
        QStringLiteral("bench-preview"),
        QStringLiteral("Print the OpenGL preview's frame time for BUNDLE at its full size, "
                       "then exit (used by relume-cli bench)."),
        QStringLiteral("BUNDLE"));
    const QCommandLineOption benchLights(
        QStringLiteral("bench-lights"),
        QStringLiteral("Light counts for --bench-preview, e.g. 1,8 (default)."),
        QStringLiteral("LIST"));
    const QCommandLineOption benchFrames(
        QStringLiteral("bench-frames"),
        QStringLiteral("Frames per light count for --bench-preview (default 30)."),
        QStringLiteral("N"));
    const QCommandLineOption benchOpen(
        QStringLiteral("bench-open"),
        QStringLiteral("Print the time from opening BUNDLE to its first relit frame in the "
                       "studio window (best of --bench-frames runs, default 5), then exit."),
        QStringLiteral("BUNDLE"));
    cli.addOption(benchPreview);
    cli.addOption(benchOpen);
    cli.addOption(benchLights);
    cli.addOption(benchFrames);
    cli.process(app);
    QString openPath = cli.value(open);
    const QStringList files = cli.positionalArguments();
    if (openPath.isEmpty() && !files.isEmpty())
        openPath = files.first();
    if (files.size() > (cli.isSet(open) ? 0 : 1))
        std::fprintf(stderr, "relume: the studio opens one file at a time; opening %s\n",
                     qPrintable(openPath));

    if (cli.isSet(benchOpen)) {
        relume::ui::AppSettings::useScratchScope();
        const int runs = cli.isSet(benchFrames) ? std::max(1, cli.value(benchFrames).toInt()) : 5;
        return relume::studio::runOpenBenchmark(cli.value(benchOpen), runs);
    }
    if (cli.isSet(benchPreview)) {
        QList<int> counts;
        for (const QString& n : cli.value(benchLights).split(QLatin1Char(','), Qt::SkipEmptyParts))
            if (n.toInt() > 0)
                counts.push_back(n.toInt());
        if (counts.isEmpty())
            counts = {1, 8};
        const int frames =
            cli.isSet(benchFrames) ? std::max(2, cli.value(benchFrames).toInt()) : 30;
        return relume::studio::runPreviewBenchmark(cli.value(benchPreview), counts, frames);
    }
    // Lights are checked before anything opens: a colour must say its scale (0–1, /255 or #hex).
    for (const QString& text : cli.value(lights).split(QLatin1Char(';'), Qt::SkipEmptyParts)) {
        relume::Light l;
        QString error;
        if (!relume::ui::parseStudioLight(text, l, error)) {
            std::fprintf(stderr, "relume: --lights: %s\n", qPrintable(error));
            return 2;
        }
    }
    // Automation and tests never touch the user's settings or Recent list.
    if (cli.isSet(scratch) || cli.isSet(shot) || cli.isSet(busy) || cli.isSet(quit) ||
        qEnvironmentVariable("RELUME_SCRATCH_SETTINGS") == QLatin1String("1"))
        relume::ui::AppSettings::useScratchScope();
    relume::ui::MainWindow window;
    if (cli.isSet(size)) {
        const QStringList wh = cli.value(size).split(QLatin1Char('x'));
        const int w = wh.value(0).toInt(), h = wh.value(1).toInt();
        if (w < 320 || h < 240) {
            std::fprintf(stderr, "relume: --size wants WxH, e.g. 1366x768\n");
            return 64;
        }
        window.resize(w, h);
        window.show();
        // Default dock sizes for this window size, once it is laid out. The docks shrink and
        // scroll down to a small window; one smaller than the window's minimum is said.
        QTimer::singleShot(0, &window, [&window, w, h] {
            window.resetLayout();
            if (window.size() != QSize(w, h))
                std::fprintf(stderr,
                             "relume: --size %dx%d: the window needs at least %dx%d; using %dx%d\n",
                             w, h, window.minimumSizeHint().width(),
                             window.minimumSizeHint().height(), window.width(), window.height());
        });
    }
    window.show();

    const bool automated = !openPath.isEmpty() || cli.isSet(shot) || cli.isSet(quit);
    if (!automated)
        return app.exec();

    relume::ui::AutomationOptions o;
    o.open = openPath;
    o.screenshot = cli.value(shot);
    o.busyShot = cli.value(busy);
    o.quit = cli.isSet(quit);
    o.view = cli.value(view);
    o.previewMode = cli.value(mode);
    o.compare = cli.value(compare);
    o.overlay = cli.value(overlay);
    o.plane = cli.isSet(plane) ? cli.value(plane).toInt() : -1;
    o.tile = cli.isSet(tile) ? cli.value(tile).toInt() : -1;
    o.waitSweeps = cli.isSet(sweeps);
    o.lights = cli.value(lights);
    o.settings = cli.value(settings);
    o.target = cli.value(target);
    if (cli.isSet(timeout))
        o.timeoutSeconds = std::max(1, cli.value(timeout).toInt());
    relume::ui::AutomationRunner runner(&window, o);
    QObject::connect(&runner, &relume::ui::AutomationRunner::finished, &app, [&app](int code) {
        QTimer::singleShot(0, &app, [&app, code] { app.exit(code); });
    });
    QTimer::singleShot(0, &runner, &relume::ui::AutomationRunner::start);
    return app.exec();
}
