// The input's colour profile and warnings in the studio. The fixture tests/data/inputs/lp/
// non_unit.lp (one light vector 20% off unit length) with images carrying an "Adobe RGB (1998)"
// ICC profile: after the import the banner over the panels shows both warnings, and the
// statistics show "Adobe RGB (1998) (not converted)" and the warning count; a data set without
// warnings hides the banner.
#include "main_window.h"
#include "models/stats_model.h"
#include "session/studio_session.h"
#include "support/test_support.h"
#include "widgets/input_warnings_bar.h"

#include "relume/image_io.h"

#include <QDir>
#include <QFile>
#include <QListWidget>
#include <QPushButton>
#include <QTemporaryDir>
#include <QToolBar>
#include <QtTest>

using namespace relume::ui;

namespace {

void put32(std::vector<uint8_t>& b, size_t at, uint32_t v) {
    for (int k = 0; k < 4; ++k)
        b[at + size_t(k)] = uint8_t(v >> (24 - 8 * k));
}

// A minimal RGB display ICC profile whose only tag is its description ('desc', ICC v2).
std::vector<uint8_t> iccProfile(const std::string& description) {
    std::vector<uint8_t> tag(12, 0);
    put32(tag, 0, 0x64657363); // 'desc'
    put32(tag, 8, uint32_t(description.size() + 1));
    tag.insert(tag.end(), description.begin(), description.end());
    tag.push_back(0);
    tag.resize(tag.size() + 4 + 2 + 1 + 67, 0);
    while (tag.size() % 4)
        tag.push_back(0);
    std::vector<uint8_t> b(144, 0);
    put32(b, 8, 0x02100000);
    put32(b, 12, 0x6D6E7472); // 'mntr'
    put32(b, 16, 0x52474220); // 'RGB '
    put32(b, 20, 0x58595A20); // 'XYZ '
    put32(b, 36, 0x61637370); // 'acsp'
    put32(b, 68, 0x0000F6D6); // D50 illuminant
    put32(b, 72, 0x00010000);
    put32(b, 76, 0x0000D32D);
    put32(b, 128, 1);
    put32(b, 132, 0x64657363);
    put32(b, 136, 144);
    put32(b, 140, uint32_t(tag.size()));
    b.insert(b.end(), tag.begin(), tag.end());
    put32(b, 0, uint32_t(b.size()));
    return b;
}

} // namespace

class InputWarningsTest : public QObject {
    Q_OBJECT

    static InputWarningsBar* bar(MainWindow& w) { return w.findChild<InputWarningsBar*>(); }
    static QToolBar* barHolder(MainWindow& w) {
        return w.findChild<QToolBar*>(QStringLiteral("inputWarningsToolBar"));
    }

private slots:
    void initTestCase() { test::setTestApplicationNames(); }

    void warningsAndProfileShowAfterImport() {
        QTemporaryDir dir;
        QVERIFY(dir.isValid());
        QVERIFY(QFile::copy(QStringLiteral(RELUME_TEST_DATA_DIR "/inputs/lp/non_unit.lp"),
                            dir.filePath(QStringLiteral("lights.lp"))));
        relume::WriteOptions o;
        o.iccProfile = iccProfile("Adobe RGB (1998)");
        for (int i = 0; i < 4; ++i) {
            relume::RawImage img;
            img.info.width = 24;
            img.info.height = 16;
            img.info.channels = 3;
            img.info.format = relume::SampleFormat::UInt8;
            img.u8.resize(size_t(24) * 16 * 3);
            for (size_t k = 0; k < img.u8.size(); ++k)
                img.u8[k] = uint8_t((k * 7 + size_t(i) * 40) % 200 + 20);
            QVERIFY(relume::writeImage(
                        dir.filePath(QStringLiteral("img%1.png").arg(i)).toStdString(), img, o)
                        .isOk());
        }
        MainWindow w;
        w.setQuiet(true);
        w.session()->setSweepsEnabled(false);
        w.session()->setRequestedSettings(test::quickSettings(2));
        w.resize(1280, 800);
        w.show();
        QVERIFY(bar(w));
        QVERIFY(!barHolder(w)->isVisible()); // nothing open
        w.openPath(dir.path());
        QTRY_VERIFY_WITH_TIMEOUT(w.ready(), 60000);
        QVERIFY2(w.lastError().isEmpty(), qPrintable(w.lastError()));

        InputWarningsBar* b = bar(w);
        QVERIFY(barHolder(w)->isVisible());
        QVERIFY(b->isVisible());
        QCOMPARE(b->warnings().size(), 2);
        QVERIFY(b->summaryText().startsWith(QStringLiteral("2 warnings reading")));
        QVERIFY2(b->summaryText().contains(QStringLiteral("not unit length")),
                 qPrintable(b->summaryText()));
        const QString all = b->warnings().join(QLatin1Char('\n'));
        QVERIFY(all.contains(QStringLiteral("up to 20% off, first on line 4")));
        QVERIFY(all.contains(QStringLiteral("'Adobe RGB (1998)'")));
        QVERIFY(all.contains(QStringLiteral("not converted")));
        // "Show All" lists every warning.
        QVERIFY(!b->list()->isVisible());
        auto* show = b->findChild<QPushButton*>();
        QVERIFY(show && show->isVisible());
        show->click();
        QVERIFY(b->list()->isVisible());
        QCOMPARE(b->list()->count(), 2);
        const QByteArray shots = qgetenv("RELUME_SHOT_DIR");
        if (!shots.isEmpty()) {
            QTest::qWait(100);
            w.grab().save(QDir(QString::fromLocal8Bit(shots)).filePath("input_warnings.png"));
        }

        // The statistics (filled once the encode is done).
        QCOMPARE(w.statsModel()->value(QStringLiteral("Colour profile")),
                 QStringLiteral("Adobe RGB (1998) (not converted)"));
        QCOMPARE(w.statsModel()->value(QStringLiteral("Input warnings")), QStringLiteral("2"));
        if (!shots.isEmpty()) {
            show->click(); // collapsed again
            w.showView(QStringLiteral("stats"));
            QTest::qWait(100);
            w.grab().save(QDir(QString::fromLocal8Bit(shots)).filePath("input_stats.png"));
        }

        // A data set without warnings: the banner goes, the profile is "none".
        w.session()->openDataSet(test::tinyData(), QStringLiteral("tiny"));
        QTRY_VERIFY_WITH_TIMEOUT(w.ready() && w.windowTitle().startsWith(QStringLiteral("tiny")),
                                 60000);
        QVERIFY(!barHolder(w)->isVisible());
        QCOMPARE(w.statsModel()->value(QStringLiteral("Colour profile")), QStringLiteral("none"));
        QCOMPARE(w.statsModel()->value(QStringLiteral("Input warnings")), QString());
    }

    void profileDescriptions() {
        QCOMPARE(describeColorProfile(QString()), QStringLiteral("none"));
        QCOMPARE(describeColorProfile(QStringLiteral("sRGB IEC61966-2.1")),
                 QStringLiteral("sRGB IEC61966-2.1"));
        QCOMPARE(describeColorProfile(QStringLiteral("Display P3")),
                 QStringLiteral("Display P3 (not converted)"));
    }

    void dismissHidesTheBanner() {
        InputWarningsBar b;
        b.setWarnings(QStringLiteral("/x/lights.lp"), {QStringLiteral("one thing")});
        b.show();
        QCOMPARE(b.summaryText(), QStringLiteral("Reading lights.lp: one thing"));
        QPushButton* dismiss = nullptr;
        for (auto* p : b.findChildren<QPushButton*>())
            if (p->text() == QLatin1String("Dismiss"))
                dismiss = p;
        QVERIFY(dismiss);
        dismiss->click();
        QVERIFY(!b.isVisible());
    }
};

QTEST_MAIN(InputWarningsTest)
#include "test_ui_input_warnings.moc"
