// Inputs checked and numbers named (offscreen): light colours say their scale or are refused
// with a message; the Statistics name tiles as relume-cli does and show the rates asked next to
// the rates coded; the Compression dock shows the ratio against the raw pixels and against the
// input files; a failed open clears its progress bar; the help is reachable from the start
// page and every panel has What's-this text.
#include "main_window.h"
#include "models/lights_model.h"
#include "models/stats_model.h"
#include "panels/settings/settings_panel.h"
#include "panels/start/start_page.h"
#include "session/studio_session.h"
#include "support/test_support.h"
#include "util/app_settings.h"
#include "util/format.h"
#include "util/help.h"
#include "util/light_text.h"

#include <QDockWidget>
#include <QFile>
#include <QLabel>
#include <QProgressBar>
#include <QPushButton>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QtTest>

using namespace relume::ui;

class InputsTest : public QObject {
    Q_OBJECT
    QTemporaryDir scratch_;

private slots:
    void initTestCase() {
        test::setTestApplicationNames();
        QVERIFY(AppSettings::scratchScope()); // the suites never touch the user's settings
    }

    void coloursSayTheirScale() {
        Eigen::Vector3d c;
        QString error;
        QVERIFY(parseLightColour(QStringLiteral("1,0.5,0"), c, error));
        QVERIFY((c - Eigen::Vector3d(1, 0.5, 0)).norm() < 1e-12);
        QVERIFY(parseLightColour(QStringLiteral("255,128,0/255"), c, error));
        QVERIFY(std::abs(c.y() - 128.0 / 255) < 1e-12);
        QVERIFY(parseLightColour(QStringLiteral("#ff8000"), c, error));
        QVERIFY(std::abs(c.x() - 1.0) < 1e-12 && std::abs(c.y() - 128.0 / 255) < 1e-12);
        QVERIFY(!parseLightColour(QStringLiteral("255,0,0"), c, error));
        QVERIFY2(error.contains(QStringLiteral("outside 0–1")) &&
                     error.contains(QStringLiteral("255,0,0/255")),
                 qPrintable(error));
        QVERIFY(!parseLightColour(QStringLiteral("300,0,0/255"), c, error));
        QVERIFY(!parseLightColour(QStringLiteral("-1,0,0"), c, error));
        QVERIFY(!parseLightColour(QStringLiteral("1,0"), c, error));

        relume::Light l;
        QVERIFY(parseStudioLight(QStringLiteral("0,0,2,1.5,#00ff00"), l, error));
        QVERIFY((l.dir - Eigen::Vector3d(0, 0, 1)).norm() < 1e-12);
        QCOMPARE(l.intensity, 1.5);
        QVERIFY((l.color - Eigen::Vector3d(0, 1, 0)).norm() < 1e-12);
        QVERIFY(parseStudioLight(QStringLiteral("0,0,1,1,0,0,255/255"), l, error));
        QVERIFY((l.color - Eigen::Vector3d(0, 0, 1)).norm() < 1e-12);
        QVERIFY(!parseStudioLight(QStringLiteral("0,0,1,1,255,0,0"), l, error));
        QVERIFY2(error.contains(QStringLiteral("0,0,1,1,255,0,0")), qPrintable(error));

        // The Lights table's colour cell as text: refused with the message, the light unchanged.
        LightsModel model;
        relume::Light one;
        one.dir = Eigen::Vector3d(0, 0, 1);
        model.setLights({one});
        QSignalSpy rejected(&model, &LightsModel::inputRejected);
        QVERIFY(!model.setData(model.index(0, LightsModel::Colour), QStringLiteral("255,0,0")));
        QCOMPARE(rejected.count(), 1);
        QVERIFY(model.lastError().contains(QStringLiteral("outside 0–1")));
        QVERIFY((model.lights()[0].color - Eigen::Vector3d(1, 1, 1)).norm() < 1e-12);
        QVERIFY(model.setData(model.index(0, LightsModel::Colour), QStringLiteral("255,0,0/255")));
        QVERIFY((model.lights()[0].color - Eigen::Vector3d(1, 0, 0)).norm() < 1e-12);
    }

    void numbersAreNamedOnce() {
        const auto data = test::tinyData(64, 48, 4, 6);
        auto s = test::paperSettings(3);
        const auto snap = test::encodeSnapshot(*data, s);
        QVERIFY(snap);
        DataInfo info;
        info.count = data->count();
        info.width = 64;
        info.height = 48;
        info.hasImages = true;
        info.inputBytes = uint64_t(info.count) * 64 * 48 * 3;
        info.fileBytes = snap->stats().bundleBytes / 2; // the files are smaller than the bundle
        StatsModel stats;
        stats.setData(info, snap);
        const auto& L = snap->model->layout;
        const int worst = snap->stats().metrics.worstTile;
        QVERIFY2(stats.value(QStringLiteral("Worst tile"))
                     .startsWith(QStringLiteral("(%1, %2) at pixel (%3, %4)")
                                     .arg(worst % L.blocksX)
                                     .arg(worst / L.blocksX)
                                     .arg(worst % L.blocksX * L.block)
                                     .arg(worst / L.blocksX * L.block)),
                 qPrintable(stats.value(QStringLiteral("Worst tile"))));
        QCOMPARE(stats.value(QStringLiteral("Rates asked")),
                 QStringLiteral("R_B %1, R_A %2, mean %3")
                     .arg(s.rates.eigen, 0, 'f', 2)
                     .arg(s.rates.coeff, 0, 'f', 2)
                     .arg(s.rates.mean, 0, 'f', 2));
        QVERIFY(!stats.value(QStringLiteral("Rates coded")).isEmpty());
        QVERIFY(
            stats.value(QStringLiteral("Ratio to files")).contains(QStringLiteral("not smaller")));

        SettingsPanel panel;
        panel.setInputFileBytes(info.fileBytes);
        panel.showSnapshot(snap);
        QCOMPARE(panel.ratioLabel()->text(), formatRatio(snap->stats().ratio));
        QVERIFY2(panel.fileRatioLabel()->text().contains(QStringLiteral("larger")),
                 qPrintable(panel.fileRatioLabel()->text()));
        panel.setInputFileBytes(snap->stats().bundleBytes * 4);
        panel.showSnapshot(snap);
        QCOMPARE(panel.fileRatioLabel()->text(), formatRatio(4.0));

        // A target that is not reached says so first, and what would reach it.
        EncodeSnapshot missed = *snap;
        missed.rateControl.used = true;
        missed.rateControl.mode = RateMode::TargetPsnr;
        missed.rateControl.target = 80.0;
        missed.rateControl.trials = 5;
        missed.rateControl.reached = false;
        const QString text = describeRateControl(missed);
        QVERIFY2(text.startsWith(QStringLiteral("Target 80.00 dB NOT reached")), qPrintable(text));
        QVERIFY2(text.contains(QStringLiteral("To reach it")), qPrintable(text));
    }

    void aFailedOpenClearsItsProgress() {
        QVERIFY(scratch_.isValid());
        const auto data = test::tinyData(48, 32, 4, 6);
        const auto snap = test::encodeSnapshot(*data, test::quickSettings(3));
        QVERIFY(snap);
        const QString cut = scratch_.filePath(QStringLiteral("cut.relume"));
        {
            QFile f(cut);
            QVERIFY(f.open(QIODevice::WriteOnly));
            const auto& b = snap->result->bundle;
            f.write(reinterpret_cast<const char*>(b.data()), qint64(b.size() / 2));
        }
        MainWindow w;
        w.setQuiet(true);
        w.session()->setSweepsEnabled(false);
        w.resize(1200, 800);
        w.show();
        QSignalSpy errors(&w, &MainWindow::errorOccurred);
        w.openPath(cut);
        QVERIFY(errors.wait(20000));
        QVERIFY(w.lastError().contains(QStringLiteral("cut.relume")));
        auto* bar = w.findChild<QProgressBar*>();
        QVERIFY(bar);
        QTRY_VERIFY_WITH_TIMEOUT(!bar->isVisible(), 5000);
        for (auto* b : w.findChildren<QPushButton*>())
            if (b->text() == QStringLiteral("Cancel"))
                QVERIFY(!b->isVisible());
        QCOMPARE(bar->value(), 0);
    }

    void helpIsReachableFromTheStartPage() {
        MainWindow w;
        w.setQuiet(true);
        w.resize(1200, 800);
        w.show();
        auto* start = w.findChild<StartPage*>();
        QVERIFY(start && start->isVisible());
        auto* button = start->findChild<QPushButton*>(QStringLiteral("gettingStartedButton"));
        QVERIFY(button && button->isVisible());
        button->click();
        auto* dialog = w.findChild<HelpDialog*>();
        QVERIFY(dialog);
        QTRY_VERIFY(dialog->isVisible());
        QVERIFY(dialog->html().contains(QStringLiteral("Getting started")));
        QVERIFY(dialog->html().contains(QStringLiteral("Steer the light")));
        // What's this, for every panel.
        const auto docks = w.findChildren<QDockWidget*>();
        QVERIFY(docks.size() >= 6);
        for (auto* d : docks) {
            QVERIFY2(!d->widget()->whatsThis().isEmpty(), qPrintable(d->objectName()));
            QVERIFY(d->widget()->whatsThis().contains(QStringLiteral("<b>")));
        }
    }
};

QTEST_MAIN(InputsTest)
#include "test_ui_inputs.moc"
