// The studio's widgets under the offscreen platform (no OpenGL: the CPU preview): dragging a
// bit-rate slider re-encodes and updates the PSNR shown; the preview falls back with a notice;
// plots, image views, the light dome and the tile inspector react to the mouse; exports write
// files that read back; a bundle opens read-only; a bad path reports an error.
#include "export/exporter.h"
#include "main_window.h"
#include "models/history_model.h"
#include "models/lights_model.h"
#include "models/tile_model.h"
#include "panels/preview/cpu_preview.h"
#include "panels/preview/preview_panel.h"
#include "panels/settings/settings_panel.h"
#include "panels/tiles/tile_panel.h"
#include "render/preview_compose.h"
#include "session/studio_session.h"
#include "support/test_support.h"
#include "util/format.h"
#include "widgets/image_view.h"
#include "widgets/labeled_slider.h"
#include "widgets/light_dome.h"
#include "widgets/plot_widget.h"

#include "relume/bundle.h"

#include <QJsonDocument>
#include <QJsonObject>
#include <QLabel>
#include <QMimeData>
#include <QSignalSpy>
#include <QSlider>
#include <QTemporaryDir>
#include <QtTest>

using namespace relume::ui;

class WidgetsTest : public QObject {
    Q_OBJECT
    std::shared_ptr<const relume::DataSet> data_;

    // A window with the tiny data set open, encoded and previewed.
    std::unique_ptr<MainWindow> openWindow(int k = 3) {
        auto w = std::make_unique<MainWindow>();
        w->setQuiet(true);
        w->session()->setSweepsEnabled(false);
        w->session()->setRequestedSettings(test::quickSettings(k));
        w->resize(1280, 800);
        w->show();
        w->session()->openDataSet(data_, QStringLiteral("tiny"));
        return w;
    }

private slots:
    void initTestCase() {
        test::setTestApplicationNames();
        QCOMPARE(QGuiApplication::platformName(), QStringLiteral("offscreen"));
        data_ = test::tinyData();
    }

    void draggingASliderReencodesAndUpdatesThePsnr() {
        auto w = openWindow(2);
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 30000);
        auto* panel = w->settingsPanel();
        const double psnrBefore = w->session()->current()->psnr();
        QCOMPARE(panel->psnrLabel()->text(), formatDb(psnrBefore));
        QCOMPARE(w->session()->current()->settings.k, 2);
        // Drag the k slider through several values, as a mouse drag does.
        QSlider* slider = panel->kSlider()->slider();
        slider->setSliderDown(true);
        const int from = slider->value();
        for (int v = from + 1; v <= from + 6; ++v)
            slider->setValue(v);
        slider->setValue(8 - 1); // k = 8 (the slider counts from k = 1)
        slider->setSliderDown(false);
        QCOMPARE(panel->settings().k, 8);
        QTRY_VERIFY_WITH_TIMEOUT(!w->session()->encodePending(), 30000);
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 30000);
        const auto snap = w->session()->current();
        QCOMPARE(snap->settings.k, 8);
        QVERIFY(snap->psnr() > psnrBefore); // more components, less error
        QCOMPARE(panel->psnrLabel()->text(), formatDb(snap->psnr()));
        QCOMPARE(panel->sizeLabel()->text(), formatBytes(snap->stats().bundleBytes));
        QVERIFY(w->historyModel()->rowCount() >= 2);
        QVERIFY(w->historyModel()->rowCount() <= 8);
        QVERIFY(w->findChild<QLabel*>(QStringLiteral("summaryLabel"))
                    ->text()
                    .contains(formatDb(snap->psnr())));
    }

    void theWindowKeepsRespondingDuringAnEncode() {
        auto w = std::make_unique<MainWindow>();
        w->setQuiet(true);
        w->session()->setSweepsEnabled(false);
        auto s = test::quickSettings(12);
        s.threads = 1; // a slow encode: about a second on the sample
        w->session()->setRequestedSettings(s);
        w->show();
        const auto data = test::tinyData(128, 128, 10, 12);
        QTest::qWait(50);
        qint64 last = 0, worst = 0;
        QElapsedTimer clock;
        clock.start();
        QTimer tick;
        tick.setInterval(10);
        connect(&tick, &QTimer::timeout, [&] {
            const qint64 now = clock.elapsed();
            if (last > 0)
                worst = std::max(worst, now - last);
            last = now;
        });
        tick.start();
        w->session()->openDataSet(data, QStringLiteral("sample"));
        QTRY_VERIFY_WITH_TIMEOUT(w->session()->encodePending(), 20000);
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 60000);
        tick.stop();
        qInfo("encode %.2f s; longest gap between 10 ms GUI timer ticks: %lld ms",
              w->session()->current()->encodeSeconds, worst);
        QVERIFY2(worst < 250, qPrintable(QStringLiteral("the GUI stalled for %1 ms").arg(worst)));
    }

    void previewFallsBackToTheCpuEngineWithANotice() {
        auto w = openWindow();
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 30000);
        PreviewPanel* p = w->previewPanel();
        QVERIFY(!p->usingGl());
        QVERIFY(p->notice().contains(QStringLiteral("OpenGL")));
        auto* cpu = dynamic_cast<CpuPreview*>(p->surface());
        QVERIFY(cpu);
        QTRY_VERIFY_WITH_TIMEOUT(!cpu->frame().isNull(), 10000);
        QCOMPARE(cpu->frame().size(), QSize(48, 32));
        // Light from the zenith: the frame is not black; intensity 0: it is.
        auto brightness = [](const QImage& img) {
            double s = 0;
            for (int y = 0; y < img.height(); ++y)
                for (int x = 0; x < img.width(); ++x)
                    s += qGray(img.pixel(x, y));
            return s / (img.width() * img.height());
        };
        QVERIFY(brightness(cpu->frame()) > 20);
        w->lightsModel()->setIntensity(0, 0.0);
        QTRY_VERIFY_WITH_TIMEOUT(p->upToDate(), 10000);
        QVERIFY(brightness(cpu->frame()) < 2);
        // Side by side needs the nearest original: the frame doubles in width.
        w->lightsModel()->setIntensity(0, 1.0);
        p->setMode(PreviewMode::SideBySide);
        QTRY_VERIFY_WITH_TIMEOUT(cpu->frame().width() == 2 * 48 + kSideBySideGap, 10000);
    }

    void plotShowsTheHoveredPointsSettings() {
        PlotWidget plot;
        plot.resize(400, 300);
        plot.setAxisLabels("k", "PSNR (dB)");
        plot.setSeries({{QStringLiteral("PSNR"),
                         Qt::blue,
                         {{1, 20, "k = 1"}, {4, 30, "k = 4"}, {9, 38, "k = 9"}}}});
        plot.show();
        QVERIFY(QTest::qWaitForWindowExposed(&plot));
        const QPointF p = plot.toWidget(4, 30);
        QVERIFY(plot.rect().contains(p.toPoint()));
        QCOMPARE(plot.tipAt(p.toPoint()), QStringLiteral("k = 4"));
        QCOMPARE(plot.tipAt(p.toPoint() + QPoint(3, 2)), QStringLiteral("k = 4"));
        QVERIFY(plot.tipAt(QPoint(2, 2)).isEmpty());
        // Larger x is further right, larger y higher up.
        QVERIFY(plot.toWidget(9, 38).x() > p.x());
        QVERIFY(plot.toWidget(9, 38).y() < p.y());
        const QImage img = plot.renderImage(QSize(600, 400));
        QCOMPARE(img.size(), QSize(600, 400));
        QVERIFY(!niceTicks(0.5, 9.5, 5, false).empty());
        QCOMPARE(niceTicks(20, 40, 3, false), (std::vector<double>{20, 30, 40}));
    }

    void imageViewMapsClicksToPixels() {
        ImageView v;
        v.resize(208, 108); // fit: zoom 2 for a 100 x 50 image
        QImage img(100, 50, QImage::Format_RGB32);
        img.fill(Qt::gray);
        v.setImage(img);
        v.show();
        QVERIFY(QTest::qWaitForWindowExposed(&v));
        QCOMPARE(v.zoom(), 2.0);
        QSignalSpy clicked(&v, &ImageView::clicked);
        const QPoint at = v.imageToWidget(QPointF(30.5, 10.5)).toPoint();
        QTest::mouseClick(&v, Qt::LeftButton, {}, at);
        QCOMPARE(clicked.count(), 1);
        QCOMPARE(clicked.first().at(0).toPoint(), QPoint(30, 10));
        v.zoomBy(2.0);
        QCOMPARE(v.zoom(), 4.0);
        v.fitToWindow();
        QCOMPARE(v.zoom(), 2.0);
    }

    void lightDomeDragMovesTheLight() {
        LightsModel lights;
        relume::Light l;
        l.dir = Eigen::Vector3d(0, 0, 1);
        lights.setLights({l});
        LightDome dome(&lights);
        dome.resize(220, 220);
        dome.show();
        QVERIFY(QTest::qWaitForWindowExposed(&dome));
        QCOMPARE(dome.current(), 0);
        const QPoint start = dome.pointOf(l.dir).toPoint();
        const QPoint end = dome.pointOf(Eigen::Vector3d(0.6, 0, 0.8)).toPoint();
        QTest::mousePress(&dome, Qt::LeftButton, {}, start);
        QMouseEvent move(QEvent::MouseMove, QPointF(end), dome.mapToGlobal(QPointF(end)),
                         Qt::NoButton, Qt::LeftButton, Qt::NoModifier);
        QApplication::sendEvent(&dome, &move);
        QTest::mouseRelease(&dome, Qt::LeftButton, {}, end);
        const auto d = lights.lights()[0].dir;
        QVERIFY2(d.x() > 0.5 && std::abs(d.y()) < 0.05, qPrintable(QString::number(d.x())));
        QVERIFY(std::abs(d.norm() - 1.0) < 1e-9);
        // Double-click on empty dome adds a light there.
        QTest::mouseDClick(&dome, Qt::LeftButton, {},
                           dome.pointOf(Eigen::Vector3d(0, -0.7, 0.71)).toPoint());
        QCOMPARE(lights.rowCount(), 2);
        QCOMPARE(dome.current(), 1);
        QVERIFY(lights.lights()[1].dir.y() < -0.5);
    }

    void clickingATileShowsItsDetails() {
        auto w = openWindow();
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 30000);
        TilePanel* t = w->tilePanel();
        t->selectTile(4);
        QCOMPARE(t->selectedTile(), 4);
        QVERIFY(t->detailText().contains(QStringLiteral("Tile 4")));
        QVERIFY(!t->spectrumPlot()->series().empty());
        QCOMPARE(int(t->curvesPlot()->series().size()), 3); // k = 3 components
        QCOMPARE(int(t->curvesPlot()->series()[0].points.size()), data_->count());
        const QImage heat = t->heatMapImage(TilePanel::Overlay::Error);
        QCOMPARE(heat.size(), QSize(3, 2));
        QVERIFY(t->heatMapImage(TilePanel::Overlay::None).isNull());
    }

    void exportsWriteFilesThatReadBack() {
        auto w = openWindow();
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 30000);
        QTemporaryDir dir;
        const auto snap = w->session()->current();
        const QString bundle = dir.filePath(QStringLiteral("out.relume"));
        QVERIFY(saveBundle(*snap, bundle).isEmpty());
        const auto model = relume::loadBundle(bundle.toStdString());
        QVERIFY(model.isOk());
        QCOMPARE(model->k, snap->model->k);
        QCOMPARE(model->layout.width, 48);
        const QString report = dir.filePath(QStringLiteral("report.json"));
        QVERIFY(
            saveReport(buildReport(w->session()->info(), snap, w->historyModel(), nullptr), report)
                .isEmpty());
        QFile f(report);
        QVERIFY(f.open(QIODevice::ReadOnly));
        const QJsonObject o = QJsonDocument::fromJson(f.readAll()).object();
        QCOMPARE(o["settings"].toObject()["k"].toInt(), 3);
        QCOMPARE(o["stats"].toObject()["psnr"].toDouble(), snap->psnr());
        QCOMPARE(o["history"].toArray().size(), 1);
        QVERIFY(saveImageAtomic(QImage(), dir.filePath("x.png")).contains("x.png"));
        QVERIFY(!saveBundle(*snap, QStringLiteral("/nonexistent-dir/x.relume")).isEmpty());
        // Only the finished files are left (no temporary files).
        QCOMPARE(QDir(dir.path()).entryList(QDir::Files).size(), 2);

        // The bundle opens read-only: no PSNR, no re-encoding, but a preview.
        auto b = std::make_unique<MainWindow>();
        b->setQuiet(true);
        b->show();
        b->openPath(bundle);
        QTRY_VERIFY_WITH_TIMEOUT(b->ready(), 30000);
        QVERIFY(b->session()->current()->fromBundle);
        QCOMPARE(b->settingsPanel()->psnrLabel()->text(), QStringLiteral("n/a"));
        QVERIFY(!b->settingsPanel()->kSlider()->isEnabled());
        QCOMPARE(b->settingsPanel()->sizeLabel()->text(), formatBytes(QFileInfo(bundle).size()));
    }

    void snapMovesTheLightOntoTheNearestCapturedDirection() {
        auto w = openWindow(2);
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 30000);
        const auto& dirs = w->session()->current()->model->directions;
        QVERIFY(dirs.size() >= 2);
        // A little off the first captured direction: snapping lands exactly on it.
        const Eigen::Vector3d target = dirs[0].normalized();
        w->lightsModel()->setDirection(0, target + Eigen::Vector3d(0.004, -0.003, 0.0));
        QVERIFY((w->lightsModel()->lights()[0].dir - target).norm() > 1e-3);
        w->previewPanel()->snapLightToSample();
        QVERIFY((w->lightsModel()->lights()[0].dir - target).norm() < 1e-9);
    }

    void aBadPathReportsAnError() {
        MainWindow w;
        w.setQuiet(true);
        QSignalSpy errors(&w, &MainWindow::errorOccurred);
        w.openPath(QStringLiteral("/nonexistent/relume/lights.lp"));
        QVERIFY(errors.wait(10000));
        QVERIFY(w.lastError().contains(QStringLiteral("lights.lp")));
        QVERIFY(!w.ready());
    }

    void droppingAFileOpensIt() {
        MainWindow w;
        w.setQuiet(true);
        QSignalSpy opening(w.session(), &StudioSession::opening);
        QSignalSpy errors(&w, &MainWindow::errorOccurred);
        QMimeData mime;
        mime.setUrls({QUrl::fromLocalFile(QStringLiteral("/nonexistent/dropped/lights.lp"))});
        QDragEnterEvent enter(QPoint(10, 10), Qt::CopyAction, &mime, Qt::LeftButton, {});
        QApplication::sendEvent(&w, &enter);
        QVERIFY(enter.isAccepted());
        QDropEvent drop(QPointF(10, 10), Qt::CopyAction, &mime, Qt::LeftButton, {});
        QApplication::sendEvent(&w, &drop);
        QCOMPARE(opening.count(), 1);
        QCOMPARE(opening.first().at(0).toString(),
                 QStringLiteral("/nonexistent/dropped/lights.lp"));
        QVERIFY(errors.wait(10000));
        QVERIFY(w.lastError().contains(QStringLiteral("lights.lp")));
    }

    void settingsPersistAcrossWindows() {
        relume::EncodeSettings s = test::quickSettings(5);
        s.rateEigen = 2.5;
        s.rateCoeff = 6.0;
        s.block = 8;
        {
            MainWindow w;
            w.settingsPanel()->setSettings(s);
            // What a user change does: store and re-encode (nothing open: no encode).
            emit w.settingsPanel()->settingsChanged(s);
        }
        MainWindow again;
        const auto got = again.settingsPanel()->settings();
        QCOMPARE(got.k, 5);
        QCOMPARE(got.rateEigen, 2.5);
        QCOMPARE(got.rateCoeff, 6.0);
        QCOMPARE(got.block, 8);
        QCOMPARE(again.session()->requestedSettings().block, 8);
        // Restore the defaults for the other cases.
        emit again.settingsPanel()->settingsChanged(relume::EncodeSettings{});
    }

    void composeMatchesTheEngineFrame() {
        const auto snap = test::encodeSnapshot(*data_, test::quickSettings(3));
        relume::Light l;
        const std::vector<relume::Light> lights{l};
        const auto lit = snap->engine->relight(lights, 1);
        ComposeParams p;
        p.transfer = snap->model->transfer;
        const QImage a = composePreview(lit, p);
        const auto display = relume::toDisplay8(lit, snap->model->transfer);
        int worst = 0;
        for (int y = 0; y < a.height(); ++y)
            for (int x = 0; x < a.width(); ++x) {
                const QRgb c = a.pixel(x, y);
                const uint8_t* d = display.data() + (size_t(y) * a.width() + x) * 3;
                worst = std::max({worst, std::abs(qRed(c) - d[0]), std::abs(qGreen(c) - d[1]),
                                  std::abs(qBlue(c) - d[2])});
            }
        QVERIFY2(worst <= 1, qPrintable(QString::number(worst)));
        p.exposureEv = 1.0; // twice the light: brighter
        QVERIFY(qGray(composePreview(lit, p).pixel(24, 16)) >= qGray(a.pixel(24, 16)));
    }
};

QTEST_MAIN(WidgetsTest)
#include "test_ui_widgets.moc"
