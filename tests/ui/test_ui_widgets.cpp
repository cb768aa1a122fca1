// The studio's widgets under the offscreen platform (no OpenGL: the CPU preview): dragging a
// bit-rate slider re-encodes and updates the PSNR shown; the preview falls back with a notice;
// plots, image views, the light dome and the tile inspector react to the mouse; exports write
// files that read back; a bundle opens read-only; a bad path reports an error.
#include "automation/automation.h"
#include "export/exporter.h"
#include "main_window.h"
#include "models/history_model.h"
#include "models/lights_model.h"
#include "models/stats_model.h"
#include "models/tile_model.h"
#include "panels/preview/cpu_preview.h"
#include "panels/preview/preview_panel.h"
#include "panels/settings/settings_panel.h"
#include "panels/stats/stats_panel.h"
#include "panels/tiles/tile_panel.h"
#include "render/gl_probe.h"
#include "render/preview_compose.h"
#include "session/studio_session.h"
#include "support/test_support.h"
#include "util/format.h"
#include "widgets/coefficient_map.h"
#include "widgets/image_view.h"
#include "widgets/labeled_slider.h"
#include "widgets/light_dome.h"
#include "widgets/plot_widget.h"

#include "relume/bundle.h"

#include <QComboBox>
#include <QDoubleSpinBox>
#include <QJsonDocument>
#include <QJsonObject>
#include <QLabel>
#include <QMimeData>
#include <QSignalSpy>
#include <QSlider>
#include <QTableView>
#include <QTemporaryDir>
#include <QtTest>

#include <functional>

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

    void aSoftwareRendererGetsTheCpuPreviewUnlessAskedFor() {
        QVERIFY(isSoftwareRenderer(QStringLiteral("llvmpipe (LLVM 15.0.6, 256 bits)")));
        QVERIFY(isSoftwareRenderer(QStringLiteral("softpipe")));
        QVERIFY(isSoftwareRenderer(QStringLiteral("Google SwiftShader")));
        QVERIFY(!isSoftwareRenderer(QStringLiteral("NVIDIA GeForce RTX 3080/PCIe/SSE2")));
        QVERIFY(!isSoftwareRenderer(QStringLiteral("AMD Radeon RX 6800 (radeonsi, navi21)")));
        GlProbe hw;
        hw.ok = true;
        hw.renderer = QStringLiteral("Mesa Intel(R) UHD Graphics 620, OpenGL 4.6");
        GlProbe sw = hw;
        sw.renderer = QStringLiteral("llvmpipe (LLVM 15.0.6, 256 bits), OpenGL 4.5");
        sw.software = true;
        GlProbe none;
        none.reason = QStringLiteral("no OpenGL context could be created");
        QString why;
        QVERIFY(previewUsesGl(hw, PreviewChoice::Auto, &why));
        QVERIFY(why.isEmpty());
        QVERIFY(!previewUsesGl(sw, PreviewChoice::Auto, &why));
        QVERIFY2(why.contains(QStringLiteral("llvmpipe")) &&
                     why.contains(QStringLiteral("RELUME_PREVIEW=gl")),
                 qPrintable(why));
        QVERIFY(previewUsesGl(sw, PreviewChoice::Gl, &why));
        QVERIFY(!previewUsesGl(hw, PreviewChoice::Cpu, &why));
        QVERIFY(!previewUsesGl(none, PreviewChoice::Gl, &why));
        QVERIFY(why.contains(QStringLiteral("no OpenGL context")));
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
        // Tile 4 of a 3 x 2 grid, named as relume-cli names it.
        QVERIFY2(t->detailText().contains(QStringLiteral("Tile</b> (1, 1) at pixel")) ||
                     t->detailText().contains(QStringLiteral("Tile (1, 1) at pixel")),
                 qPrintable(t->detailText()));
        QVERIFY(!t->spectrumPlot()->series().empty());
        QCOMPARE(t->componentBox()->count(), 3); // k = 3 components
        QCOMPARE(int(t->coefficientMap()->values().size()), data_->count());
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
        relume::EncodeSettings s = test::paperSettings(5);
        s.rates.eigen = 2.5;
        s.rates.coeff = 6.0;
        s.block = 8;
        {
            MainWindow w;
            w.settingsPanel()->setSettings(s);
            // What a user change does: store and re-encode (nothing open: no encode).
            emit w.settingsPanel()->settingsChanged(s);
        }
        {
            MainWindow again;
            const auto got = again.settingsPanel()->settings();
            QCOMPARE(got.profile, relume::Profile::Paper);
            QCOMPARE(got.k, 5);
            QCOMPARE(got.rates.eigen, 2.5);
            QCOMPARE(got.rates.coeff, 6.0);
            QCOMPARE(got.block, 8);
            QCOMPARE(again.session()->requestedSettings().block, 8);
            QCOMPARE(again.session()->requestedSettings().profile, relume::Profile::Paper);
            QCOMPARE(again.settingsPanel()->profileBox()->currentData().toInt(),
                     int(relume::Profile::Paper));
        }
        // The profile and the quality, chosen on the controls as a user does.
        {
            MainWindow w;
            auto* panel = w.settingsPanel();
            panel->profileBox()->setCurrentIndex(
                panel->profileBox()->findData(int(relume::Profile::Rd)));
            panel->qualitySlider()->spinBox()->setValue(42.5);
            panel->domainBox()->setCurrentIndex(
                panel->domainBox()->findData(int(relume::CodedDomain::Linear)));
        }
        {
            MainWindow again;
            const auto got = again.settingsPanel()->settings();
            QCOMPARE(got.profile, relume::Profile::Rd);
            QCOMPARE(got.quality, 42.5);
            QVERIFY(got.domain && *got.domain == relume::CodedDomain::Linear);
            QCOMPARE(again.session()->requestedSettings().quality, 42.5);
            QCOMPARE(again.settingsPanel()->qualitySlider()->value(), 42.5);
            QVERIFY(again.settingsPanel()->qualitySlider()->isVisibleTo(again.settingsPanel()));
            // Restore the defaults for the other cases.
            emit again.settingsPanel()->settingsChanged(relume::EncodeSettings{});
        }
        MainWindow fresh;
        QCOMPARE(fresh.settingsPanel()->settings().profile, relume::Profile::Rd);
        QCOMPARE(fresh.settingsPanel()->settings().quality, 38.0);
        QVERIFY(!fresh.settingsPanel()->settings().domain);
    }

    void automationSettingsTakeProfileAndQuality() {
        relume::EncodeSettings s;
        QVERIFY(parseSettingsOption(QStringLiteral("quality=40"), s).isEmpty());
        QCOMPARE(s.profile, relume::Profile::Rd);
        QCOMPARE(s.quality, 40.0);
        // profile=paper brings k 9 and a fixed rank, as relume-cli's --profile paper does.
        s = relume::EncodeSettings{};
        QVERIFY(parseSettingsOption(QStringLiteral("rb=2.5,profile=paper"), s).isEmpty());
        QCOMPARE(s.profile, relume::Profile::Paper);
        QCOMPARE(s.k, 9);
        QCOMPARE(s.rank, relume::RankMode::Fixed);
        QCOMPARE(s.rates.eigen, 2.5);
        // ... unless the list says otherwise.
        s = relume::EncodeSettings{};
        QVERIFY(
            parseSettingsOption(QStringLiteral("profile=paper,k=5,rank=adaptive"), s).isEmpty());
        QCOMPARE(s.k, 5);
        QCOMPARE(s.rank, relume::RankMode::Adaptive);
        // Back to rd: its cap and adaptive rank.
        QVERIFY(parseSettingsOption(QStringLiteral("profile=rd,domain=log"), s).isEmpty());
        QCOMPARE(s.profile, relume::Profile::Rd);
        QCOMPARE(s.k, relume::EncodeSettings{}.k);
        QVERIFY(s.domain && *s.domain == relume::CodedDomain::Log);
        QVERIFY(parseSettingsOption(QStringLiteral("domain=auto"), s).isEmpty());
        QVERIFY(!s.domain);
        // Junk, and what rd cannot do, are refused with a message.
        QVERIFY(parseSettingsOption(QStringLiteral("profile=fast"), s).contains("profile=fast"));
        QVERIFY(parseSettingsOption(QStringLiteral("quality=high"), s).contains("quality=high"));
        QVERIFY(parseSettingsOption(QStringLiteral("domain=gamma"), s).contains("domain=gamma"));
        s = relume::EncodeSettings{};
        QVERIFY(parseSettingsOption(QStringLiteral("color=separated"), s).contains("mixed"));
    }

    // Rd (the default): the quality slider and k as a cap; the rates and the split hidden.
    // Paper: the rates, k 9 and a fixed rank; the bundles say which method coded them.
    void profileControlSwitchesTheKnobsAndTheMethod() {
        auto w = openWindow(3);
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 30000);
        auto* panel = w->settingsPanel();
        auto methodOf = [](const SnapshotPtr& snap) {
            const auto info = relume::readBundleInfo(snap->result->bundle);
            return info.isOk() ? int(info->settings.method) : -1;
        };
        auto qualityOf = [](const SnapshotPtr& snap) {
            const auto info = relume::readBundleInfo(snap->result->bundle);
            return info.isOk() ? info->settings.quality : -1.0;
        };
        auto waitFor = [&](const std::function<bool(const EncodeSnapshot&)>& done) {
            QTRY_VERIFY_WITH_TIMEOUT(!w->session()->encodePending() && w->ready() &&
                                         done(*w->session()->current()),
                                     30000);
        };
        auto statsValue = [&](const QString& name) {
            for (int r = 0; r < w->statsModel()->rowCount(); ++r)
                if (w->statsModel()->data(w->statsModel()->index(r, 0)).toString() == name)
                    return w->statsModel()->data(w->statsModel()->index(r, 1)).toString();
            return QString();
        };
        QCOMPARE(panel->profileBox()->currentData().toInt(), int(relume::Profile::Rd));
        QCOMPARE(panel->profileBox()->currentText(), QStringLiteral("Rd (default)"));
        QVERIFY(panel->qualitySlider()->isVisibleTo(panel));
        QVERIFY(panel->qualitySlider()->isEnabled());
        QCOMPARE(panel->qualitySlider()->value(), 38.0);
        QCOMPARE(panel->kSlider()->label()->text(), QStringLiteral("k (cap)"));
        for (auto* r :
             {panel->rateEigenSlider(), panel->rateCoeffSlider(), panel->rateMeanSlider()})
            QVERIFY(!r->isVisibleTo(panel));
        QVERIFY(!panel->splitBox()->isVisibleTo(panel));
        QVERIFY(panel->domainBox()->isVisibleTo(panel));
        QVERIFY(!panel->colorBox()->isVisibleTo(panel)); // rd: mixed only
        const auto first = w->session()->current();
        QCOMPARE(first->settings.profile, relume::Profile::Rd);
        // Rd streams with the eigenimages as plane sets of plane coder 3 (7; 8 with MODE, 9 with
        // LBAS; 10-11: 7-8 with the coefficients' coder 2).
        QVERIFY2(methodOf(first) >= 7 && methodOf(first) <= 11,
                 qPrintable(QString::number(methodOf(first))));
        QCOMPARE(qualityOf(first), 38.0);
        QVERIFY2(statsValue("Codec").startsWith("Profile rd, quality 38.0 dB"),
                 qPrintable(statsValue("Codec")));
        // The history shows the quality column; no row has rates yet.
        auto* history = w->findChild<StatsPanel*>()->historyView();
        QVERIFY(!history->isColumnHidden(ColQuality));
        QVERIFY(history->isColumnHidden(ColRateEigen));
        QVERIFY(history->isColumnHidden(ColRateMean));

        // The quality slider changes the bundle: higher is larger, lower smaller.
        panel->qualitySlider()->spinBox()->setValue(46.0);
        QCOMPARE(panel->settings().quality, 46.0);
        waitFor([](const EncodeSnapshot& s) { return s.settings.quality == 46.0; });
        const auto high = w->session()->current();
        QCOMPARE(qualityOf(high), 46.0);
        qInfo("quality 38: %llu bytes, %.2f dB; 46: %llu bytes, %.2f dB",
              (unsigned long long)first->stats().bundleBytes, first->psnr(),
              (unsigned long long)high->stats().bundleBytes, high->psnr());
        QVERIFY(high->stats().bundleBytes > first->stats().bundleBytes);
        QVERIFY(high->psnr() > first->psnr());
        QSlider* q = panel->qualitySlider()->slider();
        q->setValue(q->value() - 2 * 16); // 16 dB lower, as a drag does
        QCOMPARE(panel->settings().quality, 30.0);
        waitFor([](const EncodeSnapshot& s) { return s.settings.quality == 30.0; });
        QVERIFY(w->session()->current()->stats().bundleBytes < first->stats().bundleBytes);
        QCOMPARE(panel->sizeLabel()->text(),
                 formatBytes(w->session()->current()->stats().bundleBytes));

        // Paper: k 9 with a fixed rank (and its manual split), the rates on the sliders.
        panel->profileBox()->setCurrentIndex(
            panel->profileBox()->findData(int(relume::Profile::Paper)));
        QCOMPARE(panel->settings().profile, relume::Profile::Paper);
        QCOMPARE(panel->settings().k, 9);
        QCOMPARE(panel->settings().rank, relume::RankMode::Fixed);
        QCOMPARE(panel->splitBox()->currentData().toInt(), int(relume::RateSplit::Manual));
        for (auto* r :
             {panel->rateEigenSlider(), panel->rateCoeffSlider(), panel->rateMeanSlider()}) {
            QVERIFY(r->isVisibleTo(panel));
            QVERIFY(r->isEnabled());
        }
        QVERIFY(panel->splitBox()->isVisibleTo(panel));
        QVERIFY(!panel->qualitySlider()->isVisibleTo(panel));
        QVERIFY(!panel->domainBox()->isVisibleTo(panel));
        QVERIFY(panel->colorBox()->isVisibleTo(panel));
        QVERIFY(panel->colorBox()->isEnabled());
        QCOMPARE(panel->kSlider()->label()->text(), QStringLiteral("k"));
        waitFor(
            [](const EncodeSnapshot& s) { return s.settings.profile == relume::Profile::Paper; });
        const auto paper = w->session()->current();
        QCOMPARE(methodOf(paper), 0);
        QCOMPARE(paper->settings.k, 9);
        QCOMPARE(paper->model->k, 9);
        for (int t = 0; t < paper->model->layout.count(); ++t)
            QCOMPARE(paper->model->rankOf(0, t), 9);
        QCOMPARE(paper->stats().rates.eigen, 3.0); // manual split: exactly the rates set
        QVERIFY2(statsValue("Codec").startsWith("Profile paper"), qPrintable(statsValue("Codec")));
        QVERIFY(statsValue("Rates coded").startsWith("R_B 3.00, R_A 4.00, mean 3.00"));
        // The R_B slider is live under paper.
        panel->rateEigenSlider()->spinBox()->setValue(5.0);
        waitFor([](const EncodeSnapshot& s) { return s.settings.rates.eigen == 5.0; });
        QVERIFY(w->session()->current()->stats().bundleBytes > paper->stats().bundleBytes);
        QCOMPARE(methodOf(w->session()->current()), 0);
        // History: the paper rows with rates, the rd rows with their quality.
        QVERIFY(w->historyModel()->rowCount() >= 4);
        QVERIFY(!history->isColumnHidden(ColQuality));
        QVERIFY(!history->isColumnHidden(ColRateEigen));

        // Back to rd: the cap (as many components as the lights allow) and an adaptive rank.
        panel->profileBox()->setCurrentIndex(
            panel->profileBox()->findData(int(relume::Profile::Rd)));
        QCOMPARE(panel->settings().rank, relume::RankMode::Adaptive);
        QCOMPARE(panel->settings().k, std::min(32, w->session()->maxK()));
        QCOMPARE(panel->settings().color, relume::ColorMode::Mixed);
        waitFor([](const EncodeSnapshot& s) { return s.settings.profile == relume::Profile::Rd; });
        QVERIFY(methodOf(w->session()->current()) >= 7);           // rd again
        QCOMPARE(w->session()->current()->settings.quality, 30.0); // the quality stayed

        // A bundle from disk shows the method and quality it was coded with, read-only.
        QTemporaryDir dir;
        const QString rdPath = dir.filePath(QStringLiteral("rd.relume"));
        const QString paperPath = dir.filePath(QStringLiteral("paper.relume"));
        QVERIFY(saveBundle(*w->session()->current(), rdPath).isEmpty());
        QVERIFY(saveBundle(*paper, paperPath).isEmpty());
        auto b = std::make_unique<MainWindow>();
        b->setQuiet(true);
        b->show();
        b->openPath(rdPath);
        QTRY_VERIFY_WITH_TIMEOUT(b->ready() && b->session()->current()->fromBundle, 30000);
        auto* bp = b->settingsPanel();
        QCOMPARE(b->session()->current()->settings.profile, relume::Profile::Rd);
        QCOMPARE(b->session()->current()->settings.quality, 30.0);
        QCOMPARE(bp->profileBox()->currentData().toInt(), int(relume::Profile::Rd));
        QCOMPARE(bp->qualitySlider()->value(), 30.0);
        QVERIFY(bp->qualitySlider()->isVisibleTo(bp));
        QVERIFY(!bp->qualitySlider()->isEnabled());
        QVERIFY(!bp->profileBox()->isEnabled());
        b->openPath(paperPath);
        QTRY_VERIFY_WITH_TIMEOUT(b->ready() && b->session()->current()->fromBundle &&
                                     b->session()->current()->settings.profile ==
                                         relume::Profile::Paper,
                                 30000);
        const auto opened = b->session()->current();
        QCOMPARE(opened->settings.rates.eigen, 3.0);
        QCOMPARE(opened->settings.rates.coeff, 4.0);
        QCOMPARE(opened->settings.rank, relume::RankMode::Fixed);
        QCOMPARE(bp->profileBox()->currentData().toInt(), int(relume::Profile::Paper));
        QVERIFY(bp->rateEigenSlider()->isVisibleTo(bp));
        QCOMPARE(bp->rateEigenSlider()->value(), 3.0);
        QVERIFY(!bp->qualitySlider()->isVisibleTo(bp));
        QVERIFY(describeSettings(opened->settings).contains(QStringLiteral("profile paper")));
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
