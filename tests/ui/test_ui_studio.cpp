// The studio end to end on the offscreen platform: rate-control modes in the settings panel
// (target PSNR within 0.3 dB, target size within 3% under, the chosen rates on the disabled
// sliders, progress and cancel), the rank map of the tile view, bad input (a broken image, a
// truncated bundle, an image missing before and during an import) reported in a dialog naming
// the file while the session keeps working, and the sweeps reusing the PCA.
#include "export/exporter.h"
#include "main_window.h"
#include "models/plane_model.h"
#include "models/stats_model.h"
#include "models/tile_model.h"
#include "panels/plots/plots_panel.h"
#include "panels/preview/preview_panel.h"
#include "panels/settings/settings_panel.h"
#include "panels/tiles/tile_panel.h"
#include "session/studio_session.h"
#include "session/sweep_planner.h"
#include "support/test_support.h"
#include "util/format.h"
#include "widgets/image_view.h"
#include "widgets/labeled_slider.h"
#include "widgets/plot_widget.h"

#include "relume/encoder.h"
#include "relume/light_file.h"
#include "relume/sample_scene.h"

#include <QComboBox>
#include <QDir>
#include <QDoubleSpinBox>
#include <QFile>
#include <QLabel>
#include <QMessageBox>
#include <QMouseEvent>
#include <QSignalSpy>
#include <QStatusBar>
#include <QTemporaryDir>
#include <QtTest>

#include <algorithm>
#include <atomic>
#include <cmath>

using namespace relume::ui;

namespace {

// The visible warning dialogs of a window (showError opens them non-modally).
QList<QMessageBox*> visibleBoxes(QWidget& w) {
    QList<QMessageBox*> out;
    for (auto* b : w.findChildren<QMessageBox*>())
        if (b->isVisible())
            out << b;
    return out;
}

void closeBoxes(QWidget& w) {
    for (auto* b : visibleBoxes(w))
        b->close(); // WA_DeleteOnClose
    QCoreApplication::sendPostedEvents(nullptr, QEvent::DeferredDelete);
}

// The image file names of a .lp, in its order.
QStringList imagesOf(const QString& folder) {
    QFile f(QDir(folder).filePath(QStringLiteral("lights.lp")));
    if (!f.open(QIODevice::ReadOnly))
        return {};
    QStringList names;
    const QStringList lines = QString::fromUtf8(f.readAll()).split(QLatin1Char('\n'));
    for (int i = 1; i < lines.size(); ++i) {
        const QString name = lines[i].section(QLatin1Char(' '), 0, 0).trimmed();
        if (!name.isEmpty())
            names << name;
    }
    return names;
}

} // namespace

class StudioTest : public QObject {
    Q_OBJECT
    QTemporaryDir scratch_;
    QString good_; // a sample data set on disk (12 images, 32 x 32)

    QString writeSample(const QString& name, int size = 32, int thetas = 3, int phis = 4) {
        const QString dir = scratch_.filePath(name);
        relume::SampleSceneOptions o;
        o.width = size;
        o.height = size;
        o.thetaCount = thetas;
        o.phiCount = phis;
        const auto st = relume::writeSampleDataSet(dir.toStdString(), o);
        return st ? dir : QString();
    }

    std::unique_ptr<MainWindow> window(bool quiet, int k = 3) {
        auto w = std::make_unique<MainWindow>();
        w->setQuiet(quiet);
        w->session()->setSweepsEnabled(false);
        w->session()->setRequestedSettings(test::quickSettings(k));
        w->session()->setRequestedGoal(RateGoal{});
        w->settingsPanel()->setRateGoal(RateGoal{});
        w->resize(1280, 800);
        w->show();
        return w;
    }

    // After a failed open: the old data set is still open, shown, and re-encodes on a change.
    void checkStillWorking(MainWindow& w, const QString& title, const SnapshotPtr& before) {
        QVERIFY(!w.session()->loading());
        QVERIFY(w.session()->isOpen());
        QCOMPARE(w.session()->info().title, title);
        QVERIFY(w.session()->current() == before);
        QCOMPARE(w.settingsPanel()->sizeLabel()->text(), formatBytes(before->stats().bundleBytes));
        QVERIFY(w.tileModel()->tileCount() > 0);
        QVERIFY(w.settingsPanel()->kSlider()->isEnabled());
        // A settings change re-encodes the data set that stayed open.
        const int k = before->settings.k == 2 ? 3 : 2;
        w.settingsPanel()->kSlider()->slider()->setValue(k - 1); // the slider counts from 1
        QCOMPARE(w.settingsPanel()->settings().k, k);
        QTRY_VERIFY_WITH_TIMEOUT(w.ready() && w.session()->current() != before, 30000);
        QCOMPARE(w.session()->current()->settings.k, k);
        QCOMPARE(w.session()->current()->model->count, before->model->count);
    }

    // Opens a good path after an error: it works.
    void checkGoodPathOpens(MainWindow& w) {
        w.openPath(good_);
        QTRY_VERIFY_WITH_TIMEOUT(
            w.session()->isOpen() && w.session()->info().source == good_ && w.ready(), 30000);
        QCOMPARE(w.session()->info().count, 12);
        QVERIFY(w.session()->current()->psnr() > 15);
    }

private slots:
    void initTestCase() {
        test::setTestApplicationNames();
        QCOMPARE(QGuiApplication::platformName(), QStringLiteral("offscreen"));
        QVERIFY(scratch_.isValid());
        good_ = writeSample(QStringLiteral("good"));
        QVERIFY(!good_.isEmpty());
        QCOMPARE(imagesOf(good_).size(), 12);
    }

    void cleanupTestCase() {
        // Leave the stored settings at their defaults for the other suites.
        MainWindow w;
        w.settingsPanel()->setRateGoal(RateGoal{});
        emit w.settingsPanel()->settingsChanged(relume::EncodeSettings{});
    }

    // ---- 1. Rate-control modes -------------------------------------------------------------

    // Profile paper: rate control shifts R_B, R_A and the mean rate.
    void targetPsnrModeLandsWithinTolerance() {
        auto w = window(true, 4);
        w->session()->setRequestedSettings(test::paperSettings(4));
        w->session()->openDataSet(test::tinyData(64, 64, 5, 6), QStringLiteral("small"));
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 30000);
        const auto manual = w->session()->current();
        QVERIFY(!manual->rateControl.used);
        auto* panel = w->settingsPanel();
        QVERIFY(panel->rateEigenSlider()->isEnabled());
        QVERIFY(panel->rateControlLabel()->isHidden());
        // 2 dB under what the sliders give: rate control must lower the rates.
        const double target = std::round((manual->psnr() - 2.0) * 100.0) / 100.0;
        QSignalSpy progress(w->session(), &StudioSession::progressed);
        // As the user does: the target first (no encode in manual mode), then the mode.
        panel->targetPsnrBox()->setValue(target);
        QVERIFY(!w->session()->encodePending());
        panel->modeBox()->setCurrentIndex(panel->modeBox()->findData(int(RateMode::TargetPsnr)));
        QVERIFY(w->session()->encodePending());
        QCOMPARE(w->session()->requestedGoal().mode, RateMode::TargetPsnr);
        QVERIFY(!panel->rateEigenSlider()->isEnabled()); // rate control sets the rates
        QVERIFY(!panel->rateCoeffSlider()->isEnabled());
        QVERIFY(!panel->rateMeanSlider()->isEnabled());
        QVERIFY(panel->kSlider()->isEnabled()); // k stays the user's
        QVERIFY(panel->targetPsnrBox()->isVisibleTo(panel));
        QVERIFY(!panel->targetSizeBox()->isVisibleTo(panel));
        QTRY_VERIFY_WITH_TIMEOUT(w->ready() && w->session()->current()->rateControl.used, 60000);
        const auto snap = w->session()->current();
        const auto& rc = snap->rateControl;
        qInfo("target %.2f dB: got %.3f dB in %d trials (R_B %.2f, R_A %.2f, mean %.2f)", target,
              snap->psnr(), rc.trials, snap->settings.rates.eigen, snap->settings.rates.coeff,
              snap->settings.rates.mean);
        QVERIFY(rc.reached);
        QVERIFY2(std::abs(snap->psnr() - target) <= 0.3,
                 qPrintable(QString::number(snap->psnr() - target)));
        QVERIFY(rc.trials >= 1 && rc.trials <= 11);
        QCOMPARE(rc.target, target);
        QVERIFY(snap->settings.rates.eigen <
                manual->settings.rates.eigen); // lower quality: fewer bits
        QCOMPARE(snap->settings.k, 4);
        // The figures: the reached PSNR, the trial count, the chosen rates on the sliders.
        QCOMPARE(panel->psnrLabel()->text(), formatDb(snap->psnr()));
        QVERIFY(!panel->rateControlLabel()->isHidden());
        const QString text = panel->rateControlLabel()->text();
        QVERIFY2(
            text.contains(formatDb(target)) && text.contains(formatDb(snap->psnr())) &&
                text.contains(QString::number(rc.trials)) && text.contains("trial") &&
                text.contains(QStringLiteral("R_B %1").arg(snap->settings.rates.eigen, 0, 'f', 2)),
            qPrintable(text));
        QCOMPARE(panel->rateEigenSlider()->value(), snap->settings.rates.eigen);
        QCOMPARE(panel->rateCoeffSlider()->value(), snap->settings.rates.coeff);
        QCOMPARE(panel->rateMeanSlider()->value(), snap->settings.rates.mean);
        bool sawRateControl = false;
        for (const auto& args : progress)
            sawRateControl |= args.at(0).toString() == QStringLiteral("rate control");
        QVERIFY(sawRateControl);
        // The stats say so too.
        bool statsRow = false;
        for (int r = 0; r < w->statsModel()->rowCount(); ++r)
            statsRow |= w->statsModel()->data(w->statsModel()->index(r, 0)).toString() ==
                        QStringLiteral("Rate control");
        QVERIFY(statsRow);

        // Target size: 70% of the manual bundle, entered in KB.
        const double bytes = std::round(double(manual->stats().bundleBytes) * 0.7 / 100.0) * 100.0;
        panel->sizeUnitBox()->setCurrentIndex(0); // KB
        panel->modeBox()->setCurrentIndex(panel->modeBox()->findData(int(RateMode::TargetSize)));
        panel->targetSizeBox()->setValue(bytes / 1000.0);
        QCOMPARE(panel->rateGoal().bytes, bytes);
        QTRY_VERIFY_WITH_TIMEOUT(
            w->ready() && w->session()->current()->rateControl.mode == RateMode::TargetSize &&
                w->session()->current()->rateControl.target == bytes,
            60000);
        const auto sized = w->session()->current();
        const double got = double(sized->stats().bundleBytes);
        qInfo("target %.0f bytes: got %.0f in %d trials", bytes, got, sized->rateControl.trials);
        QVERIFY(sized->rateControl.reached);
        QVERIFY2(got <= bytes && got >= bytes * (1.0 - 0.03),
                 qPrintable(QStringLiteral("%1 of %2").arg(got).arg(bytes)));
        QVERIFY(sized->evaluated()); // the chosen encode is measured
        QVERIFY(panel->rateControlLabel()->text().contains(formatBytes(uint64_t(got))));
        QCOMPARE(panel->rateEigenSlider()->value(), sized->settings.rates.eigen);
        // The unit converts without re-encoding.
        panel->sizeUnitBox()->setCurrentIndex(1);
        QVERIFY2(std::abs(panel->targetSizeBox()->value() * 1e6 - bytes) <= 500,
                 qPrintable(QString::number(panel->targetSizeBox()->value())));
        QCOMPARE(panel->rateGoal().bytes, bytes);
        QVERIFY(!w->session()->encodePending());

        // Back to manual: the sliders are the user's again and encode as set.
        panel->modeBox()->setCurrentIndex(panel->modeBox()->findData(int(RateMode::Manual)));
        QVERIFY(panel->rateEigenSlider()->isEnabled());
        QTRY_VERIFY_WITH_TIMEOUT(w->ready() && !w->session()->current()->rateControl.used, 30000);
        QVERIFY(panel->rateControlLabel()->isHidden());
    }

    // Profile rd: rate control searches the quality (and may raise k); the rates stay hidden.
    void targetModesUnderRdSearchTheQuality() {
        auto w = window(true, 4);
        w->session()->openDataSet(test::tinyData(64, 64, 5, 6), QStringLiteral("small"));
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 30000);
        const auto manual = w->session()->current();
        QCOMPARE(manual->settings.profile, relume::Profile::Rd);
        auto* panel = w->settingsPanel();
        QVERIFY(panel->qualitySlider()->isEnabled());
        QVERIFY(!panel->rateEigenSlider()->isVisibleTo(panel));
        const double target = std::round((manual->psnr() - 2.0) * 100.0) / 100.0;
        panel->targetPsnrBox()->setValue(target);
        panel->modeBox()->setCurrentIndex(panel->modeBox()->findData(int(RateMode::TargetPsnr)));
        QVERIFY(w->session()->encodePending());
        QVERIFY(!panel->qualitySlider()->isEnabled()); // rate control sets the quality
        QVERIFY(panel->kSlider()->isEnabled());
        QTRY_VERIFY_WITH_TIMEOUT(w->ready() && w->session()->current()->rateControl.used, 60000);
        const auto snap = w->session()->current();
        const auto& rc = snap->rateControl;
        qInfo("rd target %.2f dB: got %.3f dB in %d trials (quality %.2f, k %d)", target,
              snap->psnr(), rc.trials, snap->settings.quality, snap->settings.k);
        QCOMPARE(snap->settings.profile, relume::Profile::Rd);
        QVERIFY(rc.reached);
        QVERIFY2(std::abs(snap->psnr() - target) <= 0.3,
                 qPrintable(QString::number(snap->psnr() - target)));
        QVERIFY(snap->settings.quality < manual->settings.quality); // lower target, lower quality
        const QString text = panel->rateControlLabel()->text();
        QVERIFY2(text.contains(formatDb(target)) &&
                     text.contains(
                         QStringLiteral("quality %1 dB").arg(snap->settings.quality, 0, 'f', 2)) &&
                     !text.contains(QStringLiteral("R_B")),
                 qPrintable(text));
        QCOMPARE(panel->qualitySlider()->value(), snap->settings.quality); // what it chose
        // Target size: 70% of the manual bundle.
        const double bytes = std::round(double(manual->stats().bundleBytes) * 0.7 / 100.0) * 100.0;
        panel->sizeUnitBox()->setCurrentIndex(0);
        panel->modeBox()->setCurrentIndex(panel->modeBox()->findData(int(RateMode::TargetSize)));
        panel->targetSizeBox()->setValue(bytes / 1000.0);
        QTRY_VERIFY_WITH_TIMEOUT(
            w->ready() && w->session()->current()->rateControl.mode == RateMode::TargetSize &&
                w->session()->current()->rateControl.target == bytes,
            60000);
        const auto sized = w->session()->current();
        const double got = double(sized->stats().bundleBytes);
        qInfo("rd target %.0f bytes: got %.0f in %d trials (quality %.2f)", bytes, got,
              sized->rateControl.trials, sized->settings.quality);
        QVERIFY(sized->rateControl.reached);
        QVERIFY2(got <= bytes && got >= bytes * (1.0 - 0.03),
                 qPrintable(QStringLiteral("%1 of %2").arg(got).arg(bytes)));
        panel->modeBox()->setCurrentIndex(panel->modeBox()->findData(int(RateMode::Manual)));
        QVERIFY(panel->qualitySlider()->isEnabled());
        QTRY_VERIFY_WITH_TIMEOUT(w->ready() && !w->session()->current()->rateControl.used, 30000);
    }

    void rateControlCanBeCancelled() {
        auto w = window(true, 8);
        auto s = test::quickSettings(8);
        s.threads = 1; // slow enough to cancel mid-search
        w->session()->setRequestedSettings(s);
        RateGoal g;
        g.mode = RateMode::TargetPsnr;
        g.psnr = 38.0;
        w->session()->setRequestedGoal(g);
        w->settingsPanel()->setRateGoal(g);
        QSignalSpy progress(w->session(), &StudioSession::progressed);
        QSignalSpy encoded(w->session(), &StudioSession::encoded);
        QSignalSpy errors(w.get(), &MainWindow::errorOccurred);
        w->session()->openDataSet(test::tinyData(128, 128, 8, 10), QStringLiteral("sample"));
        auto sawRateControl = [&] {
            for (const auto& args : progress)
                if (args.at(0).toString() == QStringLiteral("rate control"))
                    return true;
            return false;
        };
        QTRY_VERIFY_WITH_TIMEOUT(sawRateControl(), 30000);
        w->session()->cancel();
        QVERIFY(!w->session()->encodePending());
        QTRY_COMPARE_WITH_TIMEOUT(w->session()->runner().pending(), 0, 10000);
        QTest::qWait(100);
        QCOMPARE(encoded.count(), 0);
        QCOMPARE(errors.count(), 0);
        // The next change runs normally.
        g.mode = RateMode::Manual;
        w->settingsPanel()->setRateGoal(g);
        s.threads = 2;
        s.k = 2;
        w->session()->requestEncode(s, g);
        QVERIFY(encoded.wait(30000));
        QCOMPARE(w->session()->current()->settings.k, 2);
    }

    void rankAndRateModePersist() {
        {
            MainWindow w;
            relume::EncodeSettings s = test::quickSettings(5);
            s.rank = relume::RankMode::Fixed;
            w.settingsPanel()->setSettings(s);
            RateGoal g;
            g.mode = RateMode::TargetSize;
            g.bytes = 2.5e6;
            g.psnr = 41.5;
            w.settingsPanel()->setRateGoal(g);
            QCOMPARE(w.settingsPanel()->rankBox()->currentData().toInt(),
                     int(relume::RankMode::Fixed));
            QCOMPARE(w.settingsPanel()->sizeUnitBox()->currentIndex(), 1); // MB
            QCOMPARE(w.settingsPanel()->targetSizeBox()->value(), 2.5);
            emit w.settingsPanel()->settingsChanged(w.settingsPanel()->settings());
        }
        MainWindow again;
        QCOMPARE(again.settingsPanel()->settings().rank, relume::RankMode::Fixed);
        QCOMPARE(again.settingsPanel()->settings().split, relume::RateSplit::Manual);
        QCOMPARE(again.session()->requestedSettings().rank, relume::RankMode::Fixed);
        const RateGoal g = again.settingsPanel()->rateGoal();
        QCOMPARE(g.mode, RateMode::TargetSize);
        QCOMPARE(g.bytes, 2.5e6);
        QCOMPARE(g.psnr, 41.5);
        QCOMPARE(again.session()->requestedGoal().mode, RateMode::TargetSize);
        QVERIFY(!again.settingsPanel()->rateEigenSlider()->isEnabled());
        // The rank control reaches the encoder.
        again.settingsPanel()->rankBox()->setCurrentIndex(
            again.settingsPanel()->rankBox()->findData(int(relume::RankMode::Adaptive)));
        QCOMPARE(again.session()->requestedSettings().rank, relume::RankMode::Adaptive);
        again.settingsPanel()->setRateGoal(RateGoal{});
        emit again.settingsPanel()->settingsChanged(relume::EncodeSettings{});
    }

    // Profile paper: the rank mode brings its split.
    void rankModeControlChangesTheEncode() {
        auto w = window(true, 6);
        w->session()->setRequestedSettings(test::paperSettings(6));
        w->session()->openDataSet(test::tinyData(64, 64, 5, 6), QStringLiteral("small"));
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 30000);
        QCOMPARE(w->session()->current()->settings.rank, relume::RankMode::Adaptive);
        QComboBox* rank = w->settingsPanel()->rankBox();
        rank->setCurrentIndex(rank->findData(int(relume::RankMode::Fixed)));
        QTRY_VERIFY_WITH_TIMEOUT(
            w->ready() && w->session()->current()->settings.rank == relume::RankMode::Fixed, 30000);
        const auto snap = w->session()->current();
        for (int t = 0; t < snap->model->layout.count(); ++t)
            QCOMPARE(snap->model->rankOf(0, t), 6); // k everywhere
        QCOMPARE(w->tileModel()->tileRank(0), 6);
        // Fixed rank brings the manual split (the method as published): the rates as set.
        QComboBox* split = w->settingsPanel()->splitBox();
        QCOMPARE(split->currentData().toInt(), int(relume::RateSplit::Manual));
        QCOMPARE(snap->stats().split, relume::RateSplit::Manual);
        QCOMPARE(snap->stats().rates.coeff, snap->settings.rates.coeff);
        // Balanced on request: the encoder moves bits between the streams.
        split->setCurrentIndex(split->findData(int(relume::RateSplit::Balanced)));
        QTRY_VERIFY_WITH_TIMEOUT(w->ready() && w->session()->current()->stats().split ==
                                                   relume::RateSplit::Balanced,
                                 30000);
        const auto balanced = w->session()->current();
        QCOMPARE(balanced->settings.rank, relume::RankMode::Fixed);
        QVERIFY(balanced->stats().rates.coeff != balanced->settings.rates.coeff ||
                balanced->stats().rates.eigen != balanced->settings.rates.eigen);
        // Back to adaptive: balanced, its usual split.
        rank->setCurrentIndex(rank->findData(int(relume::RankMode::Adaptive)));
        QCOMPARE(split->currentData().toInt(), int(relume::RateSplit::Balanced));
    }

    // ---- 2. The rank map -------------------------------------------------------------------

    void rankMapShowsTheModelsRanks() {
        auto w = window(true, 8);
        w->session()->setRequestedSettings(test::paperSettings(8)); // the rates coded, below
        // The sample scene at 128 x 128 (flat backdrop at the edges), 6 x 8 lights.
        w->session()->openDataSet(test::tinyData(128, 128, 6, 8), QStringLiteral("sample"));
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 60000);
        const auto snap = w->session()->current();
        const relume::Model& m = *snap->model;
        QCOMPARE(snap->settings.rank, relume::RankMode::Adaptive);
        QVERIFY(!m.rank.empty());
        TilePanel* tiles = w->tilePanel();
        w->showView(QStringLiteral("tiles"));
        tiles->setOverlay(TilePanel::Overlay::Rank);
        QCOMPARE(tiles->overlay(), TilePanel::Overlay::Rank);
        const std::vector<int> map = tiles->rankMapValues();
        QCOMPARE(int(map.size()), m.layout.count());
        QCOMPARE(int(map.size()), 64);
        const QImage img = tiles->heatMapImage(TilePanel::Overlay::Rank);
        QCOMPARE(img.size(), QSize(m.layout.blocksX, m.layout.blocksY));
        for (int t = 0; t < m.layout.count(); ++t) {
            QCOMPARE(map[size_t(t)], m.rankOf(0, t));
            QCOMPARE(w->tileModel()->data(w->tileModel()->index(t, TileModel::Rank)).toInt(),
                     m.rankOf(0, t));
            QCOMPARE(img.pixel(t % m.layout.blocksX, t / m.layout.blocksX),
                     tiles->rankColor(m.rankOf(0, t)));
            QVERIFY(map[size_t(t)] >= 0 && map[size_t(t)] <= 8);
        }
        const auto [lo, hi] = std::minmax_element(map.begin(), map.end());
        qInfo("ranks %d..%d, mean %.2f", *lo, *hi, snap->stats().meanRank);
        QVERIFY2(*lo < *hi, "the flat backdrop should keep fewer components than the objects");
        // Different ranks, different colours; the legend names the scale and the mean.
        QVERIFY(tiles->rankColor(*lo) != tiles->rankColor(*hi));
        QVERIFY(!tiles->legendImage().isNull());
        QVERIFY2(tiles->legendText().contains(
                     QStringLiteral("mean rank %1").arg(snap->stats().meanRank, 0, 'f', 2)),
                 qPrintable(tiles->legendText()));
        // The value under the mouse: move over the lowest-rank tile.
        const int low = int(std::min_element(map.begin(), map.end()) - map.begin());
        const QPoint px((low % m.layout.blocksX) * m.layout.block + m.layout.block / 2,
                        (low / m.layout.blocksX) * m.layout.block + m.layout.block / 2);
        auto* view = tiles->findChild<ImageView*>();
        QVERIFY(view);
        QTRY_VERIFY_WITH_TIMEOUT(view->isVisible() && view->width() > 50, 5000);
        // The move goes straight to the view (not through the window system's cursor), again
        // until it lands: under load the view can still be laid out anew after it shows.
        auto hover = [&] {
            const QPointF at = view->imageToWidget(QPointF(px) + QPointF(0.5, 0.5));
            QMouseEvent move(QEvent::MouseMove, at, view->mapToGlobal(at), Qt::NoButton,
                             Qt::NoButton, Qt::NoModifier);
            QCoreApplication::sendEvent(view, &move);
            return view->rect().contains(at.toPoint()) && !tiles->hoverText().isEmpty();
        };
        QTRY_VERIFY_WITH_TIMEOUT(hover(), 3000);
        // Named as relume-cli names tiles: (column, row).
        const QString expect = QStringLiteral("Tile (%1, %2) at pixel")
                                   .arg(low % m.layout.blocksX)
                                   .arg(low / m.layout.blocksX);
        QVERIFY2(tiles->hoverText().startsWith(expect), qPrintable(tiles->hoverText()));
        QVERIFY2(tiles->hoverText().contains(QStringLiteral("rank %1 of 8").arg(*lo)),
                 qPrintable(tiles->hoverText()));
        QCOMPARE(view->toolTip(), tiles->hoverText());
        // The mean rank in the stats.
        QString statsRank;
        for (int r = 0; r < w->statsModel()->rowCount(); ++r)
            if (w->statsModel()->data(w->statsModel()->index(r, 0)).toString() ==
                QStringLiteral("Mean rank"))
                statsRank = w->statsModel()->data(w->statsModel()->index(r, 1)).toString();
        QVERIFY2(statsRank.startsWith(QString::number(snap->stats().meanRank, 'f', 2)),
                 qPrintable(statsRank));
        // The rates the encoder coded, and how they were split.
        QString coded;
        for (int r = 0; r < w->statsModel()->rowCount(); ++r)
            if (w->statsModel()->data(w->statsModel()->index(r, 0)).toString() ==
                QStringLiteral("Rates coded"))
                coded = w->statsModel()->data(w->statsModel()->index(r, 1)).toString();
        const QString split = snap->stats().split == relume::RateSplit::Balanced
                                  ? QStringLiteral("(balanced split)")
                                  : QStringLiteral("(manual split)");
        QVERIFY2(
            coded.startsWith(QStringLiteral("R_B %1").arg(snap->stats().rates.eigen, 0, 'f', 2)) &&
                coded.endsWith(split),
            qPrintable(coded));
    }

    void rankMapSumsTheChannelsWhenSeparated() {
        auto w = window(true, 4);
        auto s = test::paperSettings(4); // separated colour is paper's only
        s.color = relume::ColorMode::Separated;
        w->session()->setRequestedSettings(s);
        w->session()->openDataSet(test::tinyData(64, 64, 5, 6), QStringLiteral("small"));
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 30000);
        const relume::Model& m = *w->session()->current()->model;
        QCOMPARE(m.groups(), 3);
        TilePanel* tiles = w->tilePanel();
        tiles->setOverlay(TilePanel::Overlay::Rank);
        const auto map = tiles->rankMapValues();
        for (int t = 0; t < m.layout.count(); ++t)
            QCOMPARE(map[size_t(t)], m.rankOf(0, t) + m.rankOf(1, t) + m.rankOf(2, t));
        tiles->hoverPixel(QPoint(1, 1));
        QVERIFY2(tiles->hoverText().contains(QStringLiteral("of 12 (Y %1, Cr %2, Cb %3)")
                                                 .arg(m.rankOf(0, 0))
                                                 .arg(m.rankOf(1, 0))
                                                 .arg(m.rankOf(2, 0))),
                 qPrintable(tiles->hoverText()));
    }

    // ---- 3. Bad input ----------------------------------------------------------------------

    void aBrokenImageGivesADialogAndTheSessionKeepsWorking() {
        const QString bad = writeSample(QStringLiteral("broken"));
        QVERIFY(!bad.isEmpty());
        const QString victim = imagesOf(bad).value(5);
        QVERIFY(!victim.isEmpty());
        {
            QFile f(QDir(bad).filePath(victim));
            QVERIFY(f.open(QIODevice::WriteOnly | QIODevice::Truncate));
            f.write("not a png");
        }
        auto w = window(false);
        w->session()->openDataSet(test::tinyData(), QStringLiteral("tiny"));
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 30000);
        const auto before = w->session()->current();
        QSignalSpy errors(w.get(), &MainWindow::errorOccurred);
        w->openPath(bad);
        QVERIFY(errors.wait(20000));
        QTRY_VERIFY_WITH_TIMEOUT(!visibleBoxes(*w).isEmpty(), 5000);
        const auto boxes = visibleBoxes(*w);
        QCOMPARE(boxes.size(), 1);
        const QString text = boxes.first()->text();
        qInfo("dialog: %s", qPrintable(text));
        QVERIFY2(text.contains(victim), qPrintable(text));
        QVERIFY2(text.contains(QStringLiteral("lights.lp")), qPrintable(text)); // where it is
        QVERIFY(boxes.first()->icon() == QMessageBox::Warning);
        QVERIFY(w->lastError().contains(victim));
        closeBoxes(*w);
        checkStillWorking(*w, QStringLiteral("tiny"), before);
        checkGoodPathOpens(*w);
        QVERIFY(visibleBoxes(*w).isEmpty());

        // Quiet: no dialog, the same message in lastError().
        auto q = window(true);
        QSignalSpy quietErrors(q.get(), &MainWindow::errorOccurred);
        q->openPath(bad);
        QVERIFY(quietErrors.wait(20000));
        QVERIFY(q->lastError().contains(victim));
        QVERIFY(q->lastError().startsWith(QStringLiteral("Opening: ")));
        QVERIFY(visibleBoxes(*q).isEmpty());
        QVERIFY(!q->session()->isOpen()); // nothing was open before
        checkGoodPathOpens(*q);
    }

    // An opened bundle: the preview's first frame comes before the other panels are filled
    // (their models' updates take tens of ms on the GUI thread), and they are filled after it.
    void anOpenedBundleShowsItsFrameBeforeThePanels() {
        auto w = window(true);
        w->openPath(good_);
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 30000);
        const QString path = scratch_.filePath(QStringLiteral("first-frame.relume"));
        QVERIFY(saveBundle(*w->session()->current(), path).isEmpty());
        auto q = window(true);
        std::vector<QString> events;
        connect(q->previewPanel(), &PreviewPanel::frameReady, q.get(), [&] {
            const auto cur = q->session()->current();
            if (cur && cur->fromBundle && !q->session()->loading() &&
                q->previewPanel()->upToDate()) {
                const bool first = std::find(events.begin(), events.end(),
                                             QStringLiteral("frame")) == events.end();
                events.push_back(QStringLiteral("frame"));
                // The timing frame and the plane summaries wait for the panels.
                if (first && cur->lazyDetails && cur->lazyDetails->ready())
                    events.push_back(QStringLiteral("details before the frame"));
                // So do the recent files and the "Opened" message.
                if (first && q->statusBar()->currentMessage().startsWith(
                                 QStringLiteral("Opened first-frame")))
                    events.push_back(QStringLiteral("message before the frame"));
            }
        });
        connect(q.get(), &MainWindow::panelsShown, q.get(), [&] {
            events.push_back(QStringLiteral("panels"));
            // The tile model holds the bundle's snapshot from here on.
            QVERIFY(q->tileModel()->snapshot() == q->session()->current());
        });
        q->openPath(path);
        QTRY_VERIFY_WITH_TIMEOUT(
            q->ready() && q->session()->current() && q->session()->current()->fromBundle, 30000);
        const auto first = std::find(events.begin(), events.end(), QStringLiteral("frame"));
        const auto panels = std::find(events.begin(), events.end(), QStringLiteral("panels"));
        QVERIFY2(first != events.end(), "no frame of the bundle");
        QVERIFY2(panels != events.end(), "the panels were never filled");
        QVERIFY2(first < panels, "the panels were filled before the first frame");
        const auto snap = q->session()->current();
        QVERIFY(q->tileModel()->snapshot() == snap);
        QVERIFY(q->tileModel()->tileCount() > 0);
        QCOMPARE(q->settingsPanel()->sizeLabel()->text(), formatBytes(snap->stats().bundleBytes));
        QVERIFY2(std::find(events.begin(), events.end(),
                           QStringLiteral("details before the frame")) == events.end(),
                 "the plane summaries were made before the first frame");
        QVERIFY2(std::find(events.begin(), events.end(),
                           QStringLiteral("message before the frame")) == events.end(),
                 "the status message came before the first frame");
        QVERIFY2(q->statusBar()->currentMessage().startsWith(QStringLiteral("Opened first-frame")),
                 qPrintable(q->statusBar()->currentMessage()));
        // Then made for the panels: every plane listed, the frame timed.
        QVERIFY(snap->lazyDetails && snap->lazyDetails->ready());
        QVERIFY(!snap->planes().empty());
        QCOMPARE(q->planeModel()->rowCount(), int(snap->planes().size()));
        QVERIFY(snap->planes().front().mean && snap->planes().front().energy > 0);
        QVERIFY(snap->relightSeconds() > 0);
    }

    void aTruncatedBundleGivesADialogAndTheSessionKeepsWorking() {
        auto w = window(false);
        w->openPath(good_);
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 30000);
        const QString full = scratch_.filePath(QStringLiteral("full.relume"));
        QVERIFY(saveBundle(*w->session()->current(), full).isEmpty());
        QFile in(full);
        QVERIFY(in.open(QIODevice::ReadOnly));
        const QByteArray bytes = in.readAll();
        QVERIFY(bytes.size() > 200);
        const QString cut = scratch_.filePath(QStringLiteral("truncated.relume"));
        {
            QFile out(cut);
            QVERIFY(out.open(QIODevice::WriteOnly));
            out.write(bytes.left(bytes.size() / 2));
        }
        const auto before = w->session()->current();
        const QString title = w->session()->info().title;
        QSignalSpy errors(w.get(), &MainWindow::errorOccurred);
        w->openPath(cut);
        QVERIFY(errors.wait(20000));
        QTRY_VERIFY_WITH_TIMEOUT(!visibleBoxes(*w).isEmpty(), 5000);
        const QString text = visibleBoxes(*w).first()->text();
        qInfo("dialog: %s", qPrintable(text));
        QVERIFY2(text.contains(QStringLiteral("truncated.relume")), qPrintable(text));
        QVERIFY2(text.contains(QStringLiteral("truncated"), Qt::CaseInsensitive) ||
                     text.contains(QStringLiteral("end of"), Qt::CaseInsensitive) ||
                     text.contains(QStringLiteral("short"), Qt::CaseInsensitive),
                 qPrintable(text));
        closeBoxes(*w);
        checkStillWorking(*w, title, before);
        // The whole bundle opens.
        w->openPath(full);
        QTRY_VERIFY_WITH_TIMEOUT(w->ready() && w->session()->current()->fromBundle, 30000);

        // Quiet, with a bundle open before: it stays open (read-only, no re-encode).
        auto q = window(true);
        q->openPath(full);
        QTRY_VERIFY_WITH_TIMEOUT(q->ready(), 30000);
        const auto bundleSnap = q->session()->current();
        QSignalSpy quietErrors(q.get(), &MainWindow::errorOccurred);
        q->openPath(cut);
        QVERIFY(quietErrors.wait(20000));
        QVERIFY(q->lastError().contains(QStringLiteral("truncated.relume")));
        QVERIFY(q->session()->isOpen());
        // Cut inside the header: the message names the file too.
        const QString head = scratch_.filePath(QStringLiteral("header-only.relume"));
        {
            QFile out(head);
            QVERIFY(out.open(QIODevice::WriteOnly));
            out.write(bytes.left(12));
        }
        quietErrors.clear();
        q->openPath(head);
        QVERIFY(quietErrors.wait(20000));
        qInfo("error: %s", qPrintable(q->lastError()));
        QVERIFY2(q->lastError().contains(QStringLiteral("header-only.relume")),
                 qPrintable(q->lastError()));
        QVERIFY(q->session()->isOpen());
        QVERIFY(q->session()->current() == bundleSnap);
        QVERIFY(q->ready());
        checkGoodPathOpens(*q);
    }

    void anImageDeletedBeforeImportGivesADialog() {
        const QString dir = writeSample(QStringLiteral("missing"));
        const QString victim = imagesOf(dir).value(7);
        QVERIFY(QFile::remove(QDir(dir).filePath(victim)));
        auto w = window(false);
        w->openPath(good_);
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 30000);
        const auto before = w->session()->current();
        const QString title = w->session()->info().title;
        QSignalSpy errors(w.get(), &MainWindow::errorOccurred);
        w->openPath(dir);
        QVERIFY(errors.wait(20000));
        QTRY_VERIFY_WITH_TIMEOUT(!visibleBoxes(*w).isEmpty(), 5000);
        const QString text = visibleBoxes(*w).first()->text();
        qInfo("dialog: %s", qPrintable(text));
        QVERIFY2(text.contains(victim), qPrintable(text));
        closeBoxes(*w);
        checkStillWorking(*w, title, before);
        QCOMPARE(w->session()->info().source, good_);
        checkGoodPathOpens(*w);
    }

    void anImageDeletedDuringImportGivesADialog() {
        const QString dir = writeSample(QStringLiteral("vanishing"), 32, 4, 6);
        const QStringList names = imagesOf(dir);
        QCOMPARE(names.size(), 24);
        auto w = window(false);
        w->session()->openDataSet(test::tinyData(), QStringLiteral("tiny"));
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 30000);
        const auto before = w->session()->current();
        // On the worker, when the import reports that it starts reading (the .lp is parsed, no
        // image read yet): delete the second half of the images.
        std::atomic<bool> deleted{false};
        QObject guard;
        connect(
            &w->session()->runner(), &TaskRunner::progressed, &guard,
            [&](const QString& tag, const QString& stage, double) {
                if (tag != QStringLiteral("open") || stage != QStringLiteral("read") ||
                    deleted.exchange(true))
                    return;
                for (int i = 12; i < names.size(); ++i)
                    QFile::remove(QDir(dir).filePath(names[i]));
            },
            Qt::DirectConnection);
        QSignalSpy errors(w.get(), &MainWindow::errorOccurred);
        w->openPath(dir);
        QVERIFY(errors.wait(20000));
        QVERIFY(deleted.load());
        QTRY_VERIFY_WITH_TIMEOUT(!visibleBoxes(*w).isEmpty(), 5000);
        const QString text = visibleBoxes(*w).first()->text();
        qInfo("dialog: %s", qPrintable(text));
        bool named = false;
        for (int i = 12; i < names.size(); ++i)
            named |= text.contains(names[i]);
        QVERIFY2(named, qPrintable(text));
        closeBoxes(*w);
        disconnect(&w->session()->runner(), nullptr, &guard, nullptr);
        checkStillWorking(*w, QStringLiteral("tiny"), before);
        checkGoodPathOpens(*w);
    }

    // ---- Sweeps reuse the PCA --------------------------------------------------------------

    // Profile paper: k, R_B and R_A.
    void sweepsReuseThePca() {
        auto w = window(true, 3);
        w->session()->setRequestedSettings(test::paperSettings(3));
        QSignalSpy points(w->session(), &StudioSession::sweepPointReady);
        w->session()->setSweepsEnabled(true);
        const auto data = test::tinyData(32, 32, 3, 4);
        w->session()->openDataSet(data, QStringLiteral("tiny"));
        QTRY_VERIFY_WITH_TIMEOUT(w->ready() && w->session()->sweepsComplete(), 120000);
        int rateAxis = 0, reused = 0;
        const SweepPoint* check = nullptr;
        std::vector<SweepPoint> all;
        for (const auto& args : points)
            all.push_back(args.at(0).value<SweepPoint>());
        for (const auto& p : all) {
            if (p.axis == SweepAxis::K)
                continue;
            ++rateAxis;
            reused += p.pcaReused ? 1 : 0;
            if (!check && p.axis == SweepAxis::RateEigen)
                check = &p;
        }
        qInfo("%d rate-axis sweep points, %d reused the PCA", rateAxis, reused);
        QVERIFY(rateAxis >= 10);
        QCOMPARE(reused, rateAxis); // R_B and R_A points share the current PCA
        // Reusing the PCA changes nothing: the same figures as an encode from scratch.
        QVERIFY(check);
        auto fresh = relume::encodeDataSet(*data, check->settings);
        QVERIFY(fresh.isOk());
        QCOMPARE(fresh->stats.bundleBytes, check->bytes);
        QCOMPARE(fresh->stats.metrics.psnr, check->psnr);
    }

    // Profile rd: k and the quality; no rate axis (rd has no rates).
    void sweepsUnderRdSweepTheQuality() {
        auto w = window(true, 3);
        QSignalSpy points(w->session(), &StudioSession::sweepPointReady);
        w->session()->setSweepsEnabled(true);
        const auto data = test::tinyData(32, 32, 3, 4);
        w->session()->openDataSet(data, QStringLiteral("tiny"));
        QTRY_VERIFY_WITH_TIMEOUT(w->ready() && w->session()->sweepsComplete(), 120000);
        std::vector<SweepPoint> all;
        for (const auto& args : points)
            all.push_back(args.at(0).value<SweepPoint>());
        int quality = 0, rates = 0, reused = 0;
        std::vector<std::pair<double, uint64_t>> curve; // quality, bytes
        for (const auto& p : all) {
            QCOMPARE(p.settings.profile, relume::Profile::Rd);
            if (p.axis == SweepAxis::RateEigen || p.axis == SweepAxis::RateCoeff)
                ++rates;
            if (p.axis != SweepAxis::Quality)
                continue;
            ++quality;
            reused += p.pcaReused ? 1 : 0;
            curve.push_back({p.value, p.bytes});
        }
        qInfo("%d quality sweep points, %d reused the PCA", quality, reused);
        QCOMPARE(rates, 0);
        QVERIFY(quality >= int(sweepValues(SweepAxis::Quality, 12).size()) - 1);
        QCOMPARE(reused, quality); // the quality points share the current PCA
        // Higher quality, larger bundle.
        std::sort(curve.begin(), curve.end());
        QVERIFY(curve.front().second < curve.back().second);
        // The quality plot shows them; the rate plots are not shown.
        PlotsPanel* plots = w->plotsPanel();
        QTRY_VERIFY_WITH_TIMEOUT(!plots->plotQuality()->series().empty(), 5000);
        QVERIFY(int(plots->plotQuality()->series()[0].points.size()) >= quality);
        QStringList stems;
        for (const auto& [stem, plot] : plots->plots())
            stems << stem;
        QCOMPARE(stems, (QStringList{"psnr_vs_k", "psnr_vs_quality", "psnr_vs_time"}));
    }
};

QTEST_MAIN(StudioTest)
#include "test_ui_studio.moc"
