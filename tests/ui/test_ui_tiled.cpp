// A tiled bundle in the studio (issue 12): opened from its file it shows the relit overview at
// once, and no tile is read while the overview is sharp enough; zoomed in, exactly the tiles
// covering the visible part are decoded (through the snapshot's TileStreamer) and the pixels on
// screen are those of the full-resolution tiles relit, not the overview's, at the tile seams too
// (filtered across them as the whole image relit is, not tile by tile). Both renderers: the
// OpenGL preview (run under xvfb-run; skipped without a GL context) and the CPU fallback.
#include "export/exporter.h"
#include "export/web_export_dialog.h"
#include "main_window.h"
#include "panels/preview/cpu_preview.h"
#include "panels/preview/gl_preview.h"
#include "panels/preview/preview_panel.h"
#include "render/gl_probe.h"
#include "render/preview_compose.h"
#include "session/studio_session.h"
#include "session/tile_streamer.h"
#include "session/tiled_snapshot.h"
#include "support/test_support.h"

#include "relume/sample_scene.h"
#include "relume/tiled_bundle.h"

#include <QApplication>
#include <QDir>
#include <QFile>
#include <QLabel>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QtTest>

#include <algorithm>
#include <cmath>
#include <functional>
#include <set>
#include <span>

using namespace relume::ui;

namespace {
constexpr int kImage = 512, kTile = 64, kOverview = 128; // 8 x 8 tiles, overview factor 4
constexpr int kWidget = 120; // at fit one overview pixel is under one screen pixel

relume::Light testLight() {
    relume::Light l;
    l.dir = Eigen::Vector3d(0.3, 0.2, 0.93).normalized();
    return l;
}

// kWidget square at (x, y) of the image, each tile relit alone (its seams unfiltered).
relume::ImageF relightTilesAlone(relume::TiledViewer& viewer, const relume::Light& light, int x,
                                 int y) {
    relume::ImageF out(kWidget, kWidget, 3);
    const relume::TiledIndex& ix = viewer.index();
    for (const auto& [tx, ty] : viewer.reader().tilesIn(x, y, kWidget, kWidget)) {
        auto t = viewer.tile(tx, ty);
        if (!t)
            continue;
        const relume::ImageF lit =
            relume::RelightEngine(*t).relight(std::span<const relume::Light>(&light, 1));
        const relume::TileEntry& e = ix.tile(tx, ty);
        for (int yy = std::max(y, e.y); yy < std::min(y + kWidget, e.y + e.height); ++yy)
            for (int xx = std::max(x, e.x); xx < std::min(x + kWidget, e.x + e.width); ++xx)
                for (int c = 0; c < 3; ++c)
                    out.at(xx - x, yy - y, c) = lit.at(xx - e.x, yy - e.y, c);
    }
    return out;
}
} // namespace

class TiledTest : public QObject {
    Q_OBJECT
    QTemporaryDir dir_;
    QString bundle_;

    // The surface on its own, exactly kWidget square, showing the bundle at fit.
    void runZoom(PreviewSurface* surface, const std::function<QImage()>& grab) {
        DataInfo info;
        auto snap = buildTiledSnapshot(bundle_, 0, info);
        QVERIFY2(snap, snap ? "" : snap.status().message().c_str());
        const auto streamer = (*snap)->tiled;
        QVERIFY(streamer);
        QCOMPARE(info.width, kImage);
        QCOMPARE((*snap)->model->layout.width, kOverview);
        QWidget* w = surface->widget();
        w->setFixedSize(kWidget, kWidget);
        PreviewState s;
        s.snapshot = *snap;
        s.lights = {testLight()};
        surface->setState(s);
        w->show();
        QVERIFY(QTest::qWaitForWindowExposed(w));
        QTRY_VERIFY_WITH_TIMEOUT(surface->upToDate(), 20000);
        QCOMPARE(surface->imageSize(), QSize(kImage, kImage));
        // Fit: the overview, lit, and nothing read beyond it.
        const QImage fit = grab();
        QVERIFY(qGray(fit.pixel(kWidget / 2, kWidget / 2)) > 20);
        QCOMPARE(surface->tileStatus().wanted, 0);
        QTest::qWait(100);
        QVERIFY(streamer->decodedTiles().empty());

        // 1:1 about a point left of and below the centre.
        PreviewView view;
        view.zoom = 1.0;
        view.centre = QPointF(0.3, 0.6);
        surface->setView(view);
        QTRY_VERIFY_WITH_TIMEOUT(surface->tileStatus().wanted > 0 &&
                                     surface->tileStatus().complete() && surface->upToDate(),
                                 20000);
        QTest::qWait(50); // the frame with the last tile on screen
        // The visible image rectangle, worked out here: the point (0.3, 0.6) at the centre.
        const int x0 = int(std::lround(kWidget / 2.0 - 0.3 * kImage));
        const int y0 = int(std::lround(kWidget / 2.0 - 0.6 * kImage));
        auto reader = relume::TiledBundleReader::open(bundle_.toStdString());
        QVERIFY(reader);
        std::set<int> expected; // and those within the filter's reach of the view
        for (const auto& [tx, ty] :
             (*reader)->tilesIn(-x0 - relume::kSeamReach, -y0 - relume::kSeamReach,
                                kWidget + 2 * relume::kSeamReach, kWidget + 2 * relume::kSeamReach))
            expected.insert(ty * (*reader)->index().tilesX + tx);
        const std::vector<int> decoded = streamer->decodedTiles();
        const std::set<int> got(decoded.begin(), decoded.end());
        QCOMPARE(decoded.size(), got.size()); // each once
        QCOMPARE(got, expected);
        QVERIFY(int(expected.size()) < streamer->tileCount());

        // Pixels: those of the full-resolution tiles relit, not of the overview stretched.
        const QImage shown = grab();
        const relume::Light light = testLight();
        auto viewer = relume::TiledViewer::open(bundle_.toStdString());
        QVERIFY(viewer);
        auto full = (*viewer)->relightRegion(std::span<const relume::Light>(&light, 1), -x0, -y0,
                                             kWidget, kWidget);
        QVERIFY(full);
        const QImage ref = linearToImage(*full, relume::Transfer::SRGB, 0.0);
        relume::RelightEngine ovEngine((*viewer)->overview());
        const QImage ov = linearToImage(ovEngine.relight(std::span<const relume::Light>(&light, 1)),
                                        relume::Transfer::SRGB, 0.0);
        const int f = kImage / kOverview;
        double toFull = 0, toOverview = 0, lit = 0;
        int n = 0;
        for (int y = 4; y < kWidget - 4; ++y)
            for (int x = 4; x < kWidget - 4; ++x) {
                const int ix = x - x0, iy = y - y0;
                // Away from tile seams (compared on their own below).
                if (ix % kTile < 3 || ix % kTile > kTile - 4 || iy % kTile < 3 ||
                    iy % kTile > kTile - 4)
                    continue;
                const int a = qGray(shown.pixel(x, y));
                toFull += std::abs(a - qGray(ref.pixel(x, y)));
                toOverview += std::abs(a - qGray(ov.pixel(ix / f, iy / f)));
                lit += a;
                ++n;
            }
        QVERIFY(n > 1000);
        toFull /= n;
        toOverview /= n;
        qInfo("%s: mean |shown - full-resolution| %.2f levels, |shown - overview| %.2f levels, "
              "mean level %.1f, %d tiles decoded of %d",
              qPrintable(surface->rendererName()), toFull, toOverview, lit / n, int(got.size()),
              streamer->tileCount());
        QVERIFY(lit / n > 20);
        QVERIFY(toFull < 1.5);
        QVERIFY(toOverview > 2.0 * toFull + 1.0);

        // At the tile seams: the pixels of the whole image relit (the deblocking filter across
        // each seam with the neighbour's pixels), not those of each tile relit alone. Compared
        // where the two references differ by a level or more, so a preview that relit its
        // tiles alone would fail here.
        auto checkSeams = [&](const QImage& screen, int sx0, int sy0, const relume::Light& l,
                              const char* what) {
            auto whole = (*viewer)->relightRegion(std::span<const relume::Light>(&l, 1), -sx0, -sy0,
                                                  kWidget, kWidget);
            QVERIFY(whole);
            const QImage wholeImg = linearToImage(*whole, relume::Transfer::SRGB, 0.0);
            const QImage alone = linearToImage(relightTilesAlone(**viewer, l, -sx0, -sy0),
                                               relume::Transfer::SRGB, 0.0);
            auto level = [](QRgb a, QRgb b) {
                return std::max({std::abs(qRed(a) - qRed(b)), std::abs(qGreen(a) - qGreen(b)),
                                 std::abs(qBlue(a) - qBlue(b))});
            };
            int seamPixels = 0, telling = 0, shownMax = 0, aloneMax = 0;
            double shownTelling = 0, aloneTelling = 0;
            for (int y = 4; y < kWidget - 4; ++y)
                for (int x = 4; x < kWidget - 4; ++x) {
                    const int ix = x - sx0, iy = y - sy0;
                    if (!(ix % kTile == 0 || ix % kTile == kTile - 1 || iy % kTile == 0 ||
                          iy % kTile == kTile - 1))
                        continue;
                    ++seamPixels;
                    const int ds = level(screen.pixel(x, y), wholeImg.pixel(x, y));
                    const int da = level(alone.pixel(x, y), wholeImg.pixel(x, y));
                    shownMax = std::max(shownMax, ds);
                    aloneMax = std::max(aloneMax, da);
                    if (da >= 1) {
                        ++telling;
                        shownTelling += ds;
                        aloneTelling += da;
                    }
                }
            qInfo("%s, %s, at the seams (%d pixels): max |shown - whole relit| %d levels, tiles "
                  "alone %d; where alone is 1+ off (%d pixels): shown %.2f, alone %.2f levels on "
                  "average",
                  qPrintable(surface->rendererName()), what, seamPixels, shownMax, aloneMax,
                  telling, telling ? shownTelling / telling : 0.0,
                  telling ? aloneTelling / telling : 0.0);
            QVERIFY2(telling >= 10, "the seams' filter moves too little here to tell");
            QVERIFY(shownTelling / telling < 0.5);
            QVERIFY(shownMax <= 1);
            if (const QByteArray shots = qgetenv("RELUME_SHOT_DIR"); !shots.isEmpty()) {
                const QString tag = surface->rendererName().contains(QStringLiteral("CPU"))
                                        ? QStringLiteral("cpu")
                                        : QStringLiteral("gl");
                const QDir d(QString::fromLocal8Bit(shots));
                const QString stem = QStringLiteral("tiled_seam_%1_").arg(QLatin1String(what));
                screen.save(d.filePath(stem + tag + QStringLiteral(".png")));
                wholeImg.save(d.filePath(stem + QStringLiteral("whole.png")));
                alone.save(d.filePath(stem + QStringLiteral("alone.png")));
            }
        };
        checkSeams(shown, x0, y0, light, "zoom");
        if (QTest::currentTestFailed())
            return;

        // A light change relights the visible tiles only: still no other tile read.
        s.lights[0].dir = Eigen::Vector3d(-0.4, 0.1, 0.9).normalized();
        s.view = view;
        surface->setState(s);
        QTRY_VERIFY_WITH_TIMEOUT(surface->tileStatus().complete() && surface->upToDate(), 20000);
        QCOMPARE(streamer->decodedTiles().size(), decoded.size());
        QImage after = grab();
        bool changed = false;
        for (int y = 0; y < after.height() && !changed; ++y)
            for (int x = 0; x < after.width() && !changed; ++x)
                changed = after.pixel(x, y) != shown.pixel(x, y);
        QVERIFY2(changed, "the zoomed view did not change with the light");

        // A pan of a tile and a half to the right: a new column of tiles joins the held ones,
        // which come again with the newcomers' pixels in their margins.
        view.centre.rx() += 96.0 / kImage;
        surface->setView(view);
        QTRY_VERIFY_WITH_TIMEOUT(surface->tileStatus().wanted > 0 &&
                                     surface->tileStatus().complete() && surface->upToDate(),
                                 20000);
        QTest::qWait(50);
        checkSeams(grab(), x0 - 96, y0, s.lights[0], "pan");
    }

private slots:
    void initTestCase() {
        test::setTestApplicationNames();
        QVERIFY(dir_.isValid());
        relume::SampleSceneOptions o;
        o.width = o.height = kImage;
        o.thetaCount = 2;
        o.phiCount = 5;
        const relume::DataSet data = relume::makeSampleDataSet(o);
        relume::TiledOptions t;
        t.tileSize = kTile;
        t.overviewMax = kOverview;
        bundle_ = dir_.filePath(QStringLiteral("tiled.relume"));
        relume::EncodeSettings es = test::quickSettings(4);
        es.quality = 30; // coarse: seams the deblocking filter moves by a level or more
        auto r = relume::encodeTiled(data, es, t, bundle_.toStdString());
        QVERIFY2(r, r ? "" : r.status().message().c_str());
        QCOMPARE(r->overviewFactor, kImage / kOverview);
        QVERIFY(isTiledBundlePath(bundle_));
    }

    // File > Open, drag and drop and the command line all go through openPath.
    void opensInTheStudio() {
        MainWindow w;
        w.setQuiet(true);
        w.resize(1100, 750);
        w.show();
        QVERIFY(QTest::qWaitForWindowExposed(&w));
        w.openPath(bundle_);
        QTRY_VERIFY_WITH_TIMEOUT(w.ready() || !w.lastError().isEmpty(), 30000);
        QVERIFY2(w.lastError().isEmpty(), qPrintable(w.lastError()));
        const auto snap = w.session()->current();
        QVERIFY(snap && snap->tiled);
        QCOMPARE(w.session()->info().width, kImage);
        QCOMPARE(w.previewPanel()->surface()->imageSize(), QSize(kImage, kImage));
        QWidget* view = w.previewPanel()->surface()->widget();
        const QImage shot = view->grab().toImage();
        QVERIFY(!shot.isNull());
        const QPoint c(shot.width() / 2, shot.height() / 2);
        QVERIFY2(qGray(shot.pixel(c)) > 20, "the overview is not lit at the preview's centre");
        shot.save(
            QStringLiteral("tiled_open_%1.png")
                .arg(w.previewPanel()->usingGl() ? QStringLiteral("gl") : QStringLiteral("cpu")));
        // Zoomed in, the studio's own preview streams tiles too; the window as the user sees it.
        w.previewPanel()->setView(PreviewView{2.0, QPointF(0.4, 0.55)});
        QTRY_VERIFY_WITH_TIMEOUT(w.previewPanel()->surface()->tileStatus().wanted > 0 &&
                                     w.previewPanel()->surface()->tileStatus().complete(),
                                 30000);
        QTest::qWait(100);
        w.grab().save(
            QStringLiteral("tiled_zoom_%1.png")
                .arg(w.previewPanel()->usingGl() ? QStringLiteral("gl") : QStringLiteral("cpu")));
        // Only part of the image is in view at 2x: fewer tiles than the bundle holds.
        QVERIFY(w.previewPanel()->surface()->tileStatus().wanted < snap->tiled->tileCount());
    }

    void zoomGl() {
        if (!probeOpenGL().ok)
            QSKIP("no OpenGL context here (run under xvfb-run)");
        GlPreview gl;
        runZoom(&gl, [&] { return gl.grabFramebuffer(); });
        QVERIFY(!gl.failed());
    }

    void zoomCpu() {
        StudioSession session;
        CpuPreview cpu(&session);
        runZoom(&cpu, [&] { return cpu.grab().toImage(); });
    }

    // File > Save Bundle of a tiled bundle: a copy of its file (not the overview re-coded).
    void saveCopiesTheTiledFile() {
        DataInfo info;
        auto snap = buildTiledSnapshot(bundle_, 0, info);
        QVERIFY2(snap, snap ? "" : snap.status().message().c_str());
        QTemporaryDir out;
        const QString path = out.filePath(QStringLiteral("saved.relume"));
        QCOMPARE(saveBundle(**snap, path), QString());
        QFile a(bundle_), b(path);
        QVERIFY(a.open(QIODevice::ReadOnly) && b.open(QIODevice::ReadOnly));
        QVERIFY(a.readAll() == b.readAll());
        QCOMPARE(QDir(out.path()).entryList(QDir::Files | QDir::Hidden),
                 QStringList{QStringLiteral("saved.relume")}); // no temporary file left
        QVERIFY(
            !saveBundle(**snap, out.filePath(QStringLiteral("no/such/folder/x.relume"))).isEmpty());
    }

    // Export for Web Viewers of a tiled bundle: a PTM of the whole image at full resolution,
    // written tile by tile from the file (not the overview); OpenLIME refused with the reason.
    void webExportIsAFullResolutionPtm() {
        DataInfo info;
        auto snap = buildTiledSnapshot(bundle_, 0, info);
        QVERIFY2(snap, snap ? "" : snap.status().message().c_str());
        QTemporaryDir out;
        WebExportDialog d((*snap)->model, QStringLiteral("tiled"), out.path(), nullptr, bundle_);
        QCOMPARE(d.format(), WebExportDialog::Format::Ptm);
        QVERIFY(d.findChild<QLabel*>(QStringLiteral("TiledNote")));
        d.setFormat(WebExportDialog::Format::OpenLime);
        QVERIFY(d.validate().contains(QStringLiteral("tiled bundle exports as PTM")));
        d.setFormat(WebExportDialog::Format::Ptm);
        QCOMPARE(d.validate(), QString());
        QSignalSpy finished(&d, &WebExportDialog::finished);
        d.start();
        QVERIFY(finished.wait(120000));
        QVERIFY2(d.succeeded(), qPrintable(d.errorText()));
        QCOMPARE(d.ptmReport()->width, kImage);
        QCOMPARE(d.ptmReport()->height, kImage);
        QFile f(d.output());
        QVERIFY(f.open(QIODevice::ReadOnly));
        QVERIFY(f.readLine().startsWith("PTM_1.2"));
        QCOMPARE(qint64(d.ptmReport()->bytes), f.size());
        QVERIFY(f.size() > qint64(kImage) * kImage * 9);
        QVERIFY(d.ptmReport()->exportPsnr > 15.0);
        QCOMPARE(QDir(out.path()).entryList(QDir::Files | QDir::Hidden),
                 QStringList{QStringLiteral("tiled.ptm")}); // no scratch file left
        if (const QByteArray shots = qgetenv("RELUME_SHOT_DIR"); !shots.isEmpty()) {
            d.show();
            QTest::qWait(100);
            d.grab().save(QDir(QString::fromLocal8Bit(shots))
                              .filePath(QStringLiteral("tiled_web_export.png")));
        }
    }
};

QTEST_MAIN(TiledTest)
#include "test_ui_tiled.moc"
