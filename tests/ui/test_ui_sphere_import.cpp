// The sphere-light import dialog on the built-in sample rendered with its glossy black sphere
// (relume-cli sample --sphere), plus one black image: the sphere is found where the scene put
// it, every light above 15 degrees of elevation comes back within 2 degrees and is listed, the
// black image is listed without a highlight and left out (not guessed); a click on a crop sets
// a light by hand, an image can be left out, the circle can be dragged, and the .lp written
// holds what the table shows, and the studio opens it. A folder of images without a light file
// starts the import.
#include "import/sphere_import_dialog.h"
#include "import/sphere_view.h"
#include "main_window.h"
#include "session/studio_session.h"
#include "support/test_support.h"

#include "relume/image_io.h"
#include "relume/light_file.h"
#include "relume/sample_scene.h"

#include <QApplication>
#include <QDir>
#include <QFile>
#include <QFileInfo>
#include <QLabel>
#include <QPushButton>
#include <QSignalSpy>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QtTest>

#include <cmath>
#include <map>

using namespace relume::ui;

namespace {
constexpr double kDeg = 180.0 / 3.14159265358979323846;
double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * kDeg;
}
} // namespace

class SphereImportTest : public QObject {
    Q_OBJECT
    QTemporaryDir dir_;
    QStringList images_;                       // sorted, the black one last
    std::map<QString, Eigen::Vector3d> truth_; // by file name
    relume::SampleSphereCircle sphere_;
    static constexpr int kSize = 128;

    // A dialog on the images (wait for scanned()).
    std::unique_ptr<SphereImportDialog> shownDialog() {
        auto d = std::make_unique<SphereImportDialog>(images_);
        d->resize(1000, 700);
        d->show();
        return d;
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
        QVERIFY(dir_.isValid());
        relume::SampleSceneOptions o;
        o.width = o.height = kSize;
        o.thetaCount = 6; // elevations 7.5 .. 82.5 degrees
        o.phiCount = 8;
        o.sphere = true;
        const std::string folder = dir_.path().toStdString();
        QVERIFY(relume::writeSampleDataSet(folder, o).isOk());
        auto lights = relume::parseLightFile(folder + "/lights.lp");
        QVERIFY(lights.isOk());
        for (const auto& e : *lights) {
            truth_[QFileInfo(QString::fromStdString(e.path)).fileName()] = e.dir;
            images_ << QString::fromStdString(e.path);
        }
        QVERIFY(QFile::remove(dir_.filePath(QStringLiteral("lights.lp"))));
        // An image with nothing on the sphere (a failed flash).
        relume::RawImage black;
        black.info.width = black.info.height = kSize;
        black.info.channels = 3;
        black.info.format = relume::SampleFormat::UInt8;
        black.u8.assign(size_t(kSize) * kSize * 3, 0);
        const QString blackPath = dir_.filePath(QStringLiteral("zz_black.png"));
        QVERIFY(relume::writeImage(blackPath.toStdString(), black).isOk());
        images_.sort();
        images_ << blackPath;
        sphere_ = relume::sampleSphereCircle(kSize, kSize);
    }

    void findsTheSphereAndTheLightsAndListsThem() {
        auto d = shownDialog();
        QTRY_VERIFY_WITH_TIMEOUT(d->scanned(), 60000);
        QVERIFY2(d->scanError().isEmpty(), qPrintable(d->scanError()));
        QVERIFY2(d->detected(), qPrintable(d->detectionText()));
        QCOMPARE(d->frameSize(), QSize(kSize, kSize));
        const auto& c = d->circle();
        QVERIFY2(std::hypot(c.cx - sphere_.cx, c.cy - sphere_.cy) < 0.5 &&
                     std::abs(c.radius - sphere_.radius) < 0.5,
                 qPrintable(QStringLiteral("circle %1,%2 r %3, truth %4,%5 r %6")
                                .arg(c.cx)
                                .arg(c.cy)
                                .arg(c.radius)
                                .arg(sphere_.cx)
                                .arg(sphere_.cy)
                                .arg(sphere_.radius)));
        QVERIFY(d->findChild<QLabel*>(QStringLiteral("sphereDetection"))
                    ->text()
                    .contains(QStringLiteral("Sphere found at")));
        saveShot(d.get(), "sphere_step1.png");
        QCOMPARE(d->page(), 0);
        QSignalSpy ready(d.get(), &SphereImportDialog::highlightsReady);
        d->findHighlights(); // the circle as found: its highlights are there already
        QCOMPARE(ready.count(), 1);
        QCOMPARE(d->page(), 1);
        QTableWidget* t = d->table();
        QCOMPARE(t->rowCount(), int(images_.size()));
        int checked = 0, high = 0;
        double worst = 0;
        for (int i = 0; i < t->rowCount(); ++i) {
            const QString name = t->item(i, SphereImportDialog::ColImage)->text();
            QCOMPARE(name, QFileInfo(images_[i]).fileName());
            const QString status = t->item(i, SphereImportDialog::ColStatus)->text();
            if (name == QLatin1String("zz_black.png")) {
                QVERIFY2(status.startsWith(QStringLiteral("no highlight: ")), qPrintable(status));
                QVERIFY(!d->usable(i));
                QCOMPARE(t->item(i, SphereImportDialog::ColImage)->checkState(), Qt::Unchecked);
                QCOMPARE(t->item(i, SphereImportDialog::ColElevation)->text(), QStringLiteral("–"));
                continue;
            }
            const Eigen::Vector3d& truth = truth_.at(name);
            const double elev = relume::elevationDeg(truth);
            const auto& e = d->entries()[size_t(i)];
            if (elev > 15.0) {
                ++high;
                QVERIFY2(e.detected.found, qPrintable(name + QStringLiteral(": ") +
                                                      QString::fromStdString(e.detected.reason)));
                const double err = angleDeg(d->direction(i), truth);
                worst = std::max(worst, err);
                QVERIFY2(err < 2.0, qPrintable(QStringLiteral("%1: %2 degrees off at %3 elevation")
                                                   .arg(name)
                                                   .arg(err)
                                                   .arg(elev)));
                // The table lists it: its elevation and confidence as found.
                QCOMPARE(t->item(i, SphereImportDialog::ColElevation)->text(),
                         QStringLiteral("%1°").arg(relume::elevationDeg(e.detected.direction), 0,
                                                   'f', 1));
                QCOMPARE(t->item(i, SphereImportDialog::ColConfidence)->text(),
                         QString::number(e.detected.confidence, 'f', 2));
                QVERIFY(status.startsWith(QStringLiteral("found")));
            }
            if (e.detected.found) {
                QVERIFY(d->usable(i));
                QCOMPARE(t->item(i, SphereImportDialog::ColImage)->checkState(), Qt::Checked);
                ++checked;
            } else {
                QVERIFY2(status.startsWith(QStringLiteral("no highlight: ")), qPrintable(status));
            }
        }
        QCOMPARE(high, 5 * 8);
        QCOMPARE(d->usableCount(), checked);
        QVERIFY(d->summaryText().contains(QStringLiteral("zz_black.png")));
        qInfo("%d of %d lights above 15 degrees, worst %.3f degrees off; %d images usable", high,
              high, worst, checked);
        d->selectRow(10);
        saveShot(d.get(), "sphere_step2.png");
        d->selectRow(int(images_.size()) - 1); // the black image
        QVERIFY(d->cropView()->isVisible());
        saveShot(d.get(), "sphere_no_highlight.png");
    }

    void aClickSetsALightAndAnImageCanBeLeftOut() {
        auto d = shownDialog();
        QTRY_VERIFY_WITH_TIMEOUT(d->scanned(), 60000);
        d->findHighlights();
        QCOMPARE(d->page(), 1);
        // Row 12: its light set by a click where its true highlight is; row 3 left out.
        const int fix = 12, drop = 3;
        const QString fixName = QFileInfo(images_[fix]).fileName();
        const QString dropName = QFileInfo(images_[drop]).fileName();
        double hx = 0, hy = 0;
        QVERIFY(relume::highlightPoint(d->circle(), truth_.at(fixName), hx, hy));
        d->selectRow(fix);
        SphereView* crop = d->cropView();
        QVERIFY(crop->isVisible());
        const QPointF at = crop->toWidget({hx, hy});
        QTest::mouseClick(crop, Qt::LeftButton, {}, at.toPoint());
        const auto& e = d->entries()[size_t(fix)];
        QVERIFY(e.manual);
        // A click is good to the widget pixel it lands on.
        const double tol = 1.0 / crop->pixelsPerImagePixel();
        QVERIFY2(
            std::hypot(e.manualX - hx, e.manualY - hy) <= tol,
            qPrintable(
                QStringLiteral("%1,%2 for %3,%4").arg(e.manualX).arg(e.manualY).arg(hx).arg(hy)));
        QVERIFY(angleDeg(d->direction(fix), truth_.at(fixName)) < 3.0);
        QCOMPARE(d->table()->item(fix, SphereImportDialog::ColStatus)->text(),
                 QStringLiteral("set by hand"));
        QCOMPARE(d->table()->item(fix, SphereImportDialog::ColConfidence)->text(),
                 QStringLiteral("by hand"));
        // Unticking the image in the table leaves it out.
        d->table()->item(drop, SphereImportDialog::ColImage)->setCheckState(Qt::Unchecked);
        QVERIFY(!d->usable(drop));
        QCOMPARE(d->table()->item(drop, SphereImportDialog::ColStatus)->text(),
                 QStringLiteral("left out"));
        saveShot(d.get(), "sphere_corrected.png");

        const QString lp = dir_.filePath(QStringLiteral("out/sphere.lp"));
        QDir().mkpath(QFileInfo(lp).absolutePath());
        d->setLightFilePath(lp);
        QSignalSpy written(d.get(), &SphereImportDialog::lightFileWritten);
        d->accept(); // the Write and Open button
        QVERIFY(!d->isVisible());
        QCOMPARE(written.count(), 1);
        QCOMPARE(written.at(0).at(0).toString(), lp);
        auto back = relume::parseLightFile(lp.toStdString());
        QVERIFY2(back.isOk(), back.status().message().c_str());
        QCOMPARE(int(back->size()), d->usableCount());
        bool sawFix = false;
        for (const auto& entry : *back) {
            const QString name = QFileInfo(QString::fromStdString(entry.path)).fileName();
            QVERIFY(name != dropName);
            QVERIFY(name != QLatin1String("zz_black.png"));
            QVERIFY2(QString::fromStdString(entry.file).startsWith(QStringLiteral("../")),
                     entry.file.c_str()); // relative to the .lp
            const int row = int(images_.indexOf(QString::fromStdString(entry.path)));
            QVERIFY2(row >= 0, entry.path.c_str());
            QVERIFY(angleDeg(entry.dir, d->direction(row)) < 1e-3);
            sawFix = sawFix || name == fixName;
        }
        QVERIFY(sawFix);
    }

    void theCircleCanBeDraggedAndItsHighlightsFoundAgain() {
        auto d = shownDialog();
        QTRY_VERIFY_WITH_TIMEOUT(d->scanned(), 60000);
        SphereView* v = d->circleView();
        const relume::SphereCircle before = d->circle();
        // Drag from the circle's centre 10 widget pixels right and 6 down: a move.
        const QPointF from = v->toWidget({before.cx, before.cy});
        const QPointF to = from + QPointF(10, 6);
        QTest::mousePress(v, Qt::LeftButton, {}, from.toPoint());
        QTest::mouseMove(v, to.toPoint());
        QTest::mouseRelease(v, Qt::LeftButton, {}, to.toPoint());
        const double f = v->pixelsPerImagePixel();
        QVERIFY(std::abs(d->circle().cx - (before.cx + 10 / f)) < 1.01 / f);
        QVERIFY(std::abs(d->circle().cy - (before.cy + 6 / f)) < 1.01 / f);
        QCOMPARE(d->circle().radius, before.radius);
        QVERIFY(!d->detected());
        // Typed back to the scene's own circle: the highlights are found again (a job).
        d->setCircle({sphere_.cx, sphere_.cy, sphere_.radius});
        QSignalSpy ready(d.get(), &SphereImportDialog::highlightsReady);
        d->findHighlights();
        QVERIFY(ready.wait(60000) || ready.count() == 1);
        QCOMPARE(d->page(), 1);
        double worst = 0;
        for (int i = 0; i < int(images_.size()) - 1; ++i) {
            const QString name = QFileInfo(images_[i]).fileName();
            if (relume::elevationDeg(truth_.at(name)) <= 15.0)
                continue;
            QVERIFY(d->usable(i));
            worst = std::max(worst, angleDeg(d->direction(i), truth_.at(name)));
        }
        qInfo("with the true circle: worst %.3f degrees above 15 degrees of elevation", worst);
        QVERIFY(worst < 1.0);
    }

    void anImageOfAnotherSizeIsNamed() {
        QTemporaryDir tmp;
        relume::RawImage small;
        small.info.width = small.info.height = 64;
        small.info.channels = 3;
        small.info.format = relume::SampleFormat::UInt8;
        small.u8.assign(size_t(64) * 64 * 3, 30);
        const QString odd = tmp.filePath(QStringLiteral("odd.png"));
        QVERIFY(relume::writeImage(odd.toStdString(), small).isOk());
        SphereImportDialog d({images_[0], images_[1], odd});
        QTRY_VERIFY_WITH_TIMEOUT(d.scanned(), 60000);
        QVERIFY2(d.scanError().contains(odd) && d.scanError().contains(QStringLiteral("64x64")),
                 qPrintable(d.scanError()));
        QVERIFY(!d.busy());
        d.findHighlights(); // nothing to find on: stays
        QCOMPARE(d.page(), 0);
        QString error;
        QVERIFY(!d.writeLightFile(&error));
        QVERIFY(!error.isEmpty());
    }

    void acceptingOpensTheDataSetInTheStudio() {
        MainWindow w;
        w.setQuiet(true);
        w.session()->setSweepsEnabled(false);
        w.session()->setRequestedSettings(test::quickSettings(3));
        w.show();
        SphereImportDialog* d =
            startSphereImport(&w, images_, {}, [&w](const QString& lp) { w.openPath(lp); });
        QTRY_VERIFY_WITH_TIMEOUT(d->scanned(), 60000);
        d->findHighlights();
        d->setExcluded(0, true);
        const int usable = d->usableCount();
        const QString lp = dir_.filePath(QStringLiteral("studio.lp"));
        d->setLightFilePath(lp);
        d->accept();
        QTRY_VERIFY_WITH_TIMEOUT(w.ready(), 60000);
        QVERIFY2(w.lastError().isEmpty(), qPrintable(w.lastError()));
        QCOMPARE(w.session()->info().source, lp);
        QCOMPARE(w.session()->info().count, usable);
        QCOMPARE(int(w.session()->info().directions.size()), usable);
        QFile::remove(lp); // the folder stays without a light file for the next test
    }

    void aFolderWithoutLightFileStartsTheImport() {
        QWidget parent;
        QString opened;
        QVERIFY(offerSphereImport(&parent, dir_.path(), [&](const QString& lp) { opened = lp; }));
        auto* d = parent.findChild<SphereImportDialog*>();
        QVERIFY(d);
        QCOMPARE(int(d->entries().size()), int(images_.size()));
        QVERIFY(d->findChild<QLabel*>(QStringLiteral("sphereNote"))
                    ->text()
                    .contains(QStringLiteral("no light file")));
        d->reject();
        QVERIFY(opened.isEmpty());
        // A folder with a light file opens as usual.
        QTemporaryDir withLp;
        QFile f(withLp.filePath(QStringLiteral("lights.lp")));
        QVERIFY(f.open(QIODevice::WriteOnly));
        f.write("1\na.png 0 0 1\n");
        f.close();
        QVERIFY(!offerSphereImport(&parent, withLp.path(), {}));
        QVERIFY(!offerSphereImport(&parent, images_[0], {})); // a file: not a folder
    }
};

QTEST_MAIN(SphereImportTest)
#include "test_ui_sphere_import.moc"
