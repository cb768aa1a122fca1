// The studio's Export for Web Viewers dialog on a tiny encode: an OpenLIME export writes an
// info.json that parses (the type, size, planes and lights of the report) and its planes, and
// shows the fitted model's and the files' PSNR against the bundle's relighting as the core
// measured them; a PTM export writes a PTM 1.2 file; Stop leaves nothing behind; options the CLI
// refuses are refused here too; the studio's File menu opens the dialog.
#include "export/web_export_dialog.h"
#include "main_window.h"
#include "session/studio_session.h"
#include "support/test_support.h"
#include "util/format.h"

#include <QAction>
#include <QDir>
#include <QFile>
#include <QFileInfo>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QLabel>
#include <QMenuBar>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QtTest>

using namespace relume::ui;

class WebExportTest : public QObject {
    Q_OBJECT
    SnapshotPtr snap_;

    static QStringList scratchLeft(const QString& dir) {
        return QDir(dir).entryList({QStringLiteral(".relume-export-*")},
                                   QDir::AllEntries | QDir::Hidden | QDir::NoDotAndDotDot);
    }
    void saveShot(QWidget* w, const char* name) {
        const QByteArray dir = qgetenv("RELUME_SHOT_DIR");
        if (dir.isEmpty())
            return;
        QTest::qWait(100); // the layout after the last change
        w->grab().save(QDir(QString::fromLocal8Bit(dir)).filePath(QLatin1String(name)));
    }

private slots:
    void initTestCase() {
        test::setTestApplicationNames();
        auto data = test::tinyData(48, 32, 4, 6);
        snap_ = test::encodeSnapshot(*data, test::quickSettings(4));
        QVERIFY(snap_ && snap_->model);
    }

    void openLimeExportWritesAnInfoJsonThatParses() {
        QTemporaryDir tmp;
        WebExportDialog d(snap_->model, QStringLiteral("tiny"), tmp.path());
        d.show();
        QCOMPARE(d.output(), QDir(tmp.path()).filePath(QStringLiteral("tiny_openlime")));
        const QString out = tmp.filePath(QStringLiteral("web"));
        d.setOutput(out);
        QSignalSpy finished(&d, &WebExportDialog::finished);
        d.start();
        QVERIFY(d.running());
        QVERIFY(finished.wait(120000));
        QVERIFY2(d.succeeded(), qPrintable(d.errorText()));
        const auto& r = *d.openLimeReport();
        QFile f(QDir(out).filePath(QStringLiteral("info.json")));
        QVERIFY(f.open(QIODevice::ReadOnly));
        QJsonParseError err;
        const QJsonDocument doc = QJsonDocument::fromJson(f.readAll(), &err);
        QVERIFY2(err.error == QJsonParseError::NoError, qPrintable(err.errorString()));
        const QJsonObject info = doc.object();
        QCOMPARE(info.value(QStringLiteral("type")).toString(), QStringLiteral("bilinear"));
        QCOMPARE(info.value(QStringLiteral("colorspace")).toString(), QStringLiteral("mrgb"));
        QCOMPARE(info.value(QStringLiteral("width")).toInt(), 48);
        QCOMPARE(info.value(QStringLiteral("height")).toInt(), 32);
        QCOMPARE(info.value(QStringLiteral("nplanes")).toInt(), r.planes);
        QCOMPARE(info.value(QStringLiteral("lights")).toArray().size(), 3 * 24);
        for (int j = 0; j * 3 < r.planes; ++j)
            QVERIFY(QFileInfo::exists(QDir(out).filePath(QStringLiteral("plane_%1.jpg").arg(j))));
        for (const std::string& file : r.files)
            QVERIFY2(QFileInfo::exists(QDir(out).filePath(QString::fromStdString(file))),
                     file.c_str());
        QVERIFY(scratchLeft(out).isEmpty());
        // The PSNRs the core measured, shown.
        QVERIFY2(r.modelPsnr > 25.0 && r.exportPsnr > 25.0,
                 qPrintable(QStringLiteral("%1 / %2").arg(r.modelPsnr).arg(r.exportPsnr)));
        const QString text = d.resultText();
        QVERIFY2(
            text.contains(QStringLiteral("fitted model %1").arg(formatDb(r.modelPsnr))) &&
                text.contains(QStringLiteral("files as written %1").arg(formatDb(r.exportPsnr))),
            qPrintable(text));
        QVERIFY(d.findChild<QLabel*>(QStringLiteral("webExportResult"))
                    ->text()
                    .contains(formatDb(r.modelPsnr)));
        qInfo("OpenLIME %s, %d planes, q %d: fitted model %.2f dB, files %.2f dB", r.type.c_str(),
              r.planes, r.quality, r.modelPsnr, r.exportPsnr);
        saveShot(&d, "web_export_done.png");
    }

    void hshWithDeepZoom() {
        QTemporaryDir tmp;
        WebExportDialog d(snap_->model, QStringLiteral("tiny"), tmp.path());
        const QString out = tmp.filePath(QStringLiteral("hsh"));
        d.setOutput(out);
        d.setWebModel(relume::WebModel::Hsh);
        d.setQuality(95);
        d.setDeepZoom(true, 16);
        QSignalSpy finished(&d, &WebExportDialog::finished);
        d.start();
        QVERIFY(finished.wait(120000));
        QVERIFY2(d.succeeded(), qPrintable(d.errorText()));
        QFile f(QDir(out).filePath(QStringLiteral("info.json")));
        QVERIFY(f.open(QIODevice::ReadOnly));
        const QJsonObject info = QJsonDocument::fromJson(f.readAll()).object();
        QCOMPARE(info.value(QStringLiteral("type")).toString(), QStringLiteral("hsh"));
        QCOMPARE(info.value(QStringLiteral("nplanes")).toInt(), 27);
        QCOMPARE(d.openLimeReport()->quality, 95);
        QVERIFY(QFileInfo::exists(QDir(out).filePath(QStringLiteral("plane_0.dzi"))));
        QVERIFY(QFileInfo(QDir(out).filePath(QStringLiteral("plane_0_files"))).isDir());
    }

    void ptmExportWritesAPtmFile() {
        QTemporaryDir tmp;
        WebExportDialog d(snap_->model, QStringLiteral("tiny"), tmp.path());
        d.setFormat(WebExportDialog::Format::Ptm);
        QCOMPARE(d.output(), QDir(tmp.path()).filePath(QStringLiteral("tiny.ptm")));
        QSignalSpy finished(&d, &WebExportDialog::finished);
        d.start();
        QVERIFY(finished.wait(120000));
        QVERIFY2(d.succeeded(), qPrintable(d.errorText()));
        QFile f(d.output());
        QVERIFY(f.open(QIODevice::ReadOnly));
        QVERIFY(f.readLine().startsWith("PTM_1.2"));
        QVERIFY(f.readLine().startsWith("PTM_FORMAT_LRGB"));
        const auto& r = *d.ptmReport();
        QCOMPARE(r.width, 48);
        QVERIFY(d.resultText().contains(
            QStringLiteral("file as written %1").arg(formatDb(r.exportPsnr))));
        QCOMPARE(QDir(tmp.path()).entryList(QDir::Files | QDir::Hidden),
                 QStringList{QStringLiteral("tiny.ptm")}); // no scratch file left
    }

    void stopLeavesNothing() {
        QTemporaryDir tmp;
        WebExportDialog d(snap_->model, QStringLiteral("tiny"), tmp.path());
        const QString out = tmp.filePath(QStringLiteral("stopped"));
        d.setOutput(out);
        QSignalSpy finished(&d, &WebExportDialog::finished);
        d.start();
        d.stop();
        QVERIFY(finished.wait(120000));
        QVERIFY(!d.succeeded());
        QVERIFY(d.errorText().contains(QStringLiteral("nothing was written")));
        QVERIFY(!QFileInfo::exists(out));
        QVERIFY(!d.running());
    }

    void optionsTheCliRefusesAreRefused() {
        QTemporaryDir tmp;
        WebExportDialog d(snap_->model, QStringLiteral("tiny"), tmp.path());
        d.setPlanes(18);
        d.setRefine(21);
        QVERIFY(d.validate().contains(QStringLiteral("multiples of 3")));
        d.setRefine(3);
        QVERIFY(d.validate().isEmpty());
        d.setOutput({});
        QVERIFY(!d.validate().isEmpty());
        QSignalSpy finished(&d, &WebExportDialog::finished);
        d.start(); // refused at once
        QCOMPARE(finished.count(), 1);
        QVERIFY(!d.running());
        d.setFormat(WebExportDialog::Format::Ptm);
        d.setOutput(tmp.path()); // a folder
        QVERIFY(d.validate().contains(QStringLiteral("folder")));
    }

    void theFileMenuOpensIt() {
        MainWindow w;
        w.setQuiet(true);
        w.session()->setSweepsEnabled(false);
        w.session()->setRequestedSettings(test::quickSettings(3));
        w.show();
        QAction* action = nullptr;
        for (QAction* a : w.menuBar()->actions().first()->menu()->actions())
            if (a->text().contains(QStringLiteral("Web Viewers")))
                action = a;
        QVERIFY(action);
        action->trigger(); // nothing encoded: an error, no dialog
        QVERIFY(!w.findChild<WebExportDialog*>());
        QVERIFY(w.lastError().contains(QStringLiteral("Nothing has been encoded")));
        w.session()->openDataSet(test::tinyData(), QStringLiteral("tiny"));
        QTRY_VERIFY_WITH_TIMEOUT(w.session()->current() != nullptr, 60000);
        action->trigger();
        auto* d = w.findChild<WebExportDialog*>();
        QVERIFY(d);
        QVERIFY(d->isVisible());
        d->reject();
    }
};

QTEST_MAIN(WebExportTest)
#include "test_ui_web_export.moc"
