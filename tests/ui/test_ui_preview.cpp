// The preview as an artist uses it, on the CPU preview (offscreen platform): zoom and pan in the
// shared geometry, a left drag on the image moves the selected light (centre overhead, edge the
// horizon), Space + drag and the middle button pan instead, split and side by side name the
// captured image and its angle, the difference view picks its gain and shows a scale bar, a
// light outside the captured directions is flagged, and the frame stays during a re-encode.
#include "main_window.h"
#include "models/lights_model.h"
#include "panels/preview/cpu_preview.h"
#include "panels/preview/preview_overlay.h"
#include "panels/preview/preview_panel.h"
#include "render/light_coverage.h"
#include "render/preview_compose.h"
#include "session/studio_session.h"
#include "support/test_support.h"

#include <QtTest>

#include <cmath>

using namespace relume::ui;

class PreviewTest : public QObject {
    Q_OBJECT
    std::shared_ptr<const relume::DataSet> data_;

    std::unique_ptr<MainWindow> openTiny() {
        auto w = std::make_unique<MainWindow>();
        w->setQuiet(true);
        w->session()->setSweepsEnabled(false);
        w->session()->setRequestedSettings(test::quickSettings(3));
        w->resize(1280, 800);
        w->show();
        w->session()->openDataSet(data_, QStringLiteral("tiny"));
        return w;
    }

private slots:
    void initTestCase() {
        test::setTestApplicationNames();
        data_ = test::tinyData(64, 48, 5, 8);
    }

    void zoomKeepsThePointUnderThePointer() {
        const QSize widget(400, 300), image(64, 48);
        const PreviewView fit;
        const auto r0 = previewRects(widget, image, PreviewMode::Relit, false, fit);
        QCOMPARE(r0.size(), size_t(1));
        // Fit: the whole image inside, centred, whole multiples from 2 up (6 here).
        QCOMPARE(r0[0].width(), 64.0 * 6);
        const QPointF at(r0[0].left() + 100, r0[0].top() + 50);
        const QPointF imagePoint((at.x() - r0[0].left()) / 6, (at.y() - r0[0].top()) / 6);
        const PreviewView z = zoomView(fit, widget, image, PreviewMode::Relit, false, at, 2.0);
        QCOMPARE(z.zoom, 12.0);
        const auto r1 = previewRects(widget, image, PreviewMode::Relit, false, z);
        QVERIFY(std::abs(r1[0].left() + imagePoint.x() * 12 - at.x()) <= 1.0);
        QVERIFY(std::abs(r1[0].top() + imagePoint.y() * 12 - at.y()) <= 1.0);
        // 1:1 and a pan that follows the pointer.
        const PreviewView one = zoomViewTo(fit, widget, image, PreviewMode::Relit, false, 1.0);
        QCOMPARE(previewScale(widget, image, PreviewMode::Relit, false, one), 1.0);
        const PreviewView moved =
            panView(z, widget, image, PreviewMode::Relit, false, QPointF(30, -20));
        const auto r2 = previewRects(widget, image, PreviewMode::Relit, false, moved);
        QVERIFY(std::abs(r2[0].left() - r1[0].left() - 30) <= 1.0);
        QVERIFY(std::abs(r2[0].top() - r1[0].top() + 20) <= 1.0);
        // Zoom is bounded.
        const PreviewView far = zoomView(z, widget, image, PreviewMode::Relit, false, at, 1e6);
        QCOMPARE(far.zoom, kMaxZoom);
    }

    void imagePointsMapToTheHemisphere() {
        const QRectF r(100, 50, 200, 100);
        const QSize w(400, 300);
        const Eigen::Vector3d centre = directionAtPoint(r, w, r.center());
        QVERIFY((centre - Eigen::Vector3d(0, 0, 1)).norm() < 1e-9);
        const Eigen::Vector3d right = directionAtPoint(r, w, QPointF(r.right(), r.center().y()));
        QVERIFY((right - Eigen::Vector3d(1, 0, 0)).norm() < 1e-9);
        const Eigen::Vector3d top = directionAtPoint(r, w, QPointF(r.center().x(), r.top()));
        QVERIFY((top - Eigen::Vector3d(0, 1, 0)).norm() < 1e-9);
        // Past the edge: on the horizon; half way: 30 degrees from overhead.
        const Eigen::Vector3d past = directionAtPoint(r, w, QPointF(r.left() - 500, r.top()));
        QVERIFY(std::abs(past.z()) < 1e-9 && past.x() < 0 && past.y() > 0);
        const Eigen::Vector3d half =
            directionAtPoint(r, w, QPointF(r.center().x() + 50, r.center().y()));
        QVERIFY(std::abs(half.x() - 0.5) < 1e-9);
    }

    void differenceGainShowsThe99thPercentileAsWhite() {
        std::vector<uint64_t> h(256, 0);
        h[0] = 900;
        h[3] = 95;
        h[40] = 5; // the top 1% is not what sets the gain
        QCOMPARE(autoDifferenceGain(h), 85.0f > kMaxDifferenceGain ? kMaxDifferenceGain : 85.0f);
        std::vector<uint64_t> big(256, 0);
        big[100] = 10;
        QCOMPARE(autoDifferenceGain(big), 2.55f);
        QCOMPARE(autoDifferenceGain(std::vector<uint64_t>(256, 0)), kMaxDifferenceGain);
    }

    void splitComposesBothHalves() {
        relume::ImageF lit(40, 10, 3);
        std::fill(lit.data.begin(), lit.data.end(), 0.0f);
        ComposeParams p;
        p.mode = PreviewMode::Split;
        p.split = 0.25;
        p.original = QImage(40, 10, QImage::Format_RGB888);
        p.original.fill(QColor(200, 200, 200));
        const QImage img = composePreview(lit, p);
        QCOMPARE(img.size(), QSize(40, 10));
        QCOMPARE(qRed(img.pixel(9, 5)), 0);
        QVERIFY(qRed(img.pixel(10, 5)) >= 199);
        QVERIFY(qRed(img.pixel(39, 5)) >= 199);
    }

    void coverageFlagsLightsOutsideTheCapture() {
        std::vector<Eigen::Vector3d> dirs;
        for (int i = 0; i < 6; ++i) { // azimuths 0 to 150 degrees only
            const double a = i * 2 * M_PI / 12;
            for (double el : {30.0, 50.0, 70.0}) {
                const double e = el * M_PI / 180;
                dirs.emplace_back(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a),
                                  std::sin(e));
            }
        }
        const LightCoverage c(dirs);
        QVERIFY(std::abs(c.minElevationDegrees() - 30.0) < 1e-6);
        QVERIFY(!c.check(dirs[4]).outside);
        QCOMPARE(c.check(dirs[4]).nearest, 4);
        const LightCheck low = c.check(Eigen::Vector3d(1, 0, 0.1));
        QVERIFY(low.outside);
        QVERIFY2(QString::fromStdString(low.reason).contains(QStringLiteral("lowest captured")),
                 low.reason.c_str());
        // 20 degrees above the top ring, the lights about 10-20 degrees apart: inside.
        QVERIFY(!c.check(Eigen::Vector3d(0, 0, 1)).outside);
        // The side that was never lit.
        const LightCheck away = c.check(Eigen::Vector3d(0, -1, 1));
        QVERIFY(away.outside);
        QVERIFY2(QString::fromStdString(away.reason).contains(QStringLiteral("nearest")),
                 away.reason.c_str());
    }

    void dragZoomPanAndCompareOnTheCpuPreview() {
        auto w = openTiny();
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 30000);
        PreviewPanel* p = w->previewPanel();
        QVERIFY(!p->usingGl());
        auto* cpu = dynamic_cast<CpuPreview*>(p->surface());
        QVERIFY(cpu);
        PreviewOverlay* o = p->overlay();
        QVERIFY(o);
        QCOMPARE(o->size(), cpu->size());
        QVERIFY(o->zoomText().startsWith(QStringLiteral("Fit")));
        const auto fitRects = o->imageRects();
        QCOMPARE(fitRects.size(), size_t(1));

        // A left drag to the right edge of the image: the light goes to the horizon on +x.
        const QRectF r = fitRects[0];
        QTest::mousePress(o, Qt::LeftButton, {}, r.center().toPoint());
        QVERIFY(std::abs(w->lightsModel()->lights()[0].dir.z() - 1.0) < 0.02);
        QMouseEvent move(QEvent::MouseMove, QPointF(r.right() - 1, r.center().y()),
                         o->mapToGlobal(QPointF(r.right() - 1, r.center().y())), Qt::NoButton,
                         Qt::LeftButton, Qt::NoModifier);
        QCoreApplication::sendEvent(o, &move);
        QTest::mouseRelease(o, Qt::LeftButton, {}, QPoint(int(r.right() - 1), int(r.center().y())));
        const Eigen::Vector3d d = w->lightsModel()->lights()[0].dir;
        QVERIFY2(d.x() > 0.95 && std::abs(d.y()) < 0.05,
                 qPrintable(QStringLiteral("%1 %2 %3").arg(d.x()).arg(d.y()).arg(d.z())));
        // Outside the captured elevations: flagged on the preview.
        QTRY_VERIFY(!p->lightWarning().isEmpty());
        QVERIFY(p->lightWarning().contains(QStringLiteral("light 1")));
        p->snapLightToSample();
        QTRY_VERIFY(p->lightWarning().isEmpty());

        // Wheel zoom about the centre, drawn by the CPU preview at that scale.
        QTRY_VERIFY_WITH_TIMEOUT(p->upToDate(), 10000);
        const Eigen::Vector3d before = w->lightsModel()->lights()[0].dir;
        QWheelEvent wheel(QPointF(o->width() / 2.0, o->height() / 2.0),
                          o->mapToGlobal(QPointF(o->width() / 2.0, o->height() / 2.0)), QPoint(),
                          QPoint(0, 240), Qt::NoButton, Qt::NoModifier, Qt::NoScrollPhase, false);
        QCoreApplication::sendEvent(o, &wheel);
        QVERIFY(!p->view().fit());
        const auto zoomed = o->imageRects();
        QVERIFY(std::abs(zoomed[0].width() / fitRects[0].width() - 1.5625) < 0.02);
        // Middle-button pan moves the image with the pointer and leaves the light alone.
        const QPoint c(o->width() / 2, o->height() / 2);
        QTest::mousePress(o, Qt::MiddleButton, {}, c);
        QMouseEvent pan(QEvent::MouseMove, QPointF(c + QPoint(40, 10)),
                        o->mapToGlobal(QPointF(c + QPoint(40, 10))), Qt::NoButton, Qt::MiddleButton,
                        Qt::NoModifier);
        QCoreApplication::sendEvent(o, &pan);
        QTest::mouseRelease(o, Qt::MiddleButton, {}, c + QPoint(40, 10));
        QVERIFY(std::abs(o->imageRects()[0].left() - zoomed[0].left() - 40) <= 1.0);
        // Space + left drag pans too.
        const double left = o->imageRects()[0].left();
        QTest::keyPress(o, Qt::Key_Space);
        QTest::mousePress(o, Qt::LeftButton, {}, c);
        QMouseEvent pan2(QEvent::MouseMove, QPointF(c + QPoint(-25, 0)),
                         o->mapToGlobal(QPointF(c + QPoint(-25, 0))), Qt::NoButton, Qt::LeftButton,
                         Qt::NoModifier);
        QCoreApplication::sendEvent(o, &pan2);
        QTest::mouseRelease(o, Qt::LeftButton, {}, c + QPoint(-25, 0));
        QTest::keyRelease(o, Qt::Key_Space);
        QVERIFY(std::abs(o->imageRects()[0].left() - left + 25) <= 1.0);
        QVERIFY((w->lightsModel()->lights()[0].dir - before).norm() < 1e-12);
        // The CPU preview draws the frame where the overlay says: the pixel at the image's
        // centre is the frame's centre pixel.
        QTRY_VERIFY_WITH_TIMEOUT(p->upToDate(), 10000);
        {
            const QImage shot = cpu->grab().toImage();
            const QRectF ir = o->imageRects()[0];
            const QPoint at((ir.center()).toPoint());
            if (QRectF(cpu->rect()).contains(at)) {
                const QRgb want = cpu->frame().pixel(32, 24);
                const QRgb got = shot.pixel(at);
                QVERIFY(std::abs(qGreen(want) - qGreen(got)) <= 2);
            }
        }
        // 1:1 and Fit.
        o->zoomTo(1.0);
        QCOMPARE(o->imageRects()[0].width(), 64.0);
        QCOMPARE(o->zoomText(), QStringLiteral("100%"));
        p->setView(PreviewView{});
        QVERIFY(o->zoomText().startsWith(QStringLiteral("Fit")));

        // Side by side names the captured image and its angle; the geometry has two images.
        p->setMode(PreviewMode::SideBySide);
        QTRY_VERIFY_WITH_TIMEOUT(o->content().originalShown, 10000);
        QTRY_VERIFY_WITH_TIMEOUT(p->upToDate(), 10000);
        QCOMPARE(o->imageRects().size(), size_t(2));
        const QString label = p->capturedLabel();
        QVERIFY2(label.contains(QStringLiteral("Captured #%1").arg(p->nearestSample())),
                 qPrintable(label));
        QVERIFY2(label.contains(QStringLiteral("0.0° from the light")), qPrintable(label));
        QCOMPARE(o->content().relitLabel, QStringLiteral("Relit from the bundle"));
        // Split: the captured image right of the divider.
        p->setMode(PreviewMode::Split);
        p->setSplit(0.5);
        QTRY_VERIFY_WITH_TIMEOUT(p->upToDate(), 10000);
        QCOMPARE(cpu->frame().size(), QSize(64, 48));
        // Difference: a gain chosen from the frame, at least 1.
        p->setMode(PreviewMode::Difference);
        QTRY_VERIFY_WITH_TIMEOUT(p->upToDate() && cpu->differenceGain() > 0, 10000);
        QVERIFY(cpu->differenceGain() >= 1.0 && cpu->differenceGain() <= kMaxDifferenceGain);
        // The scale bar is drawn (its right end is white-ish).
        const QImage over = o->grab().toImage();
        const QRgb white = over.pixel(o->width() - 32, o->height() - 39);
        QVERIFY2(qGray(white) > 200, qPrintable(QString::number(qGray(white))));
    }

    void theFrameStaysDuringAReEncode() {
        auto w = openTiny();
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 30000);
        PreviewPanel* p = w->previewPanel();
        auto* cpu = dynamic_cast<CpuPreview*>(p->surface());
        QTRY_VERIFY_WITH_TIMEOUT(!cpu->frame().isNull(), 10000);
        relume::EncodeSettings s = test::quickSettings(4);
        w->session()->requestEncode(s);
        QVERIFY(w->session()->encodePending());
        QVERIFY(!cpu->frame().isNull());
        QVERIFY(p->overlay()->content().status.contains(QStringLiteral("previous encode")));
        QTRY_VERIFY_WITH_TIMEOUT(!w->session()->encodePending(), 30000);
        QTRY_VERIFY(p->overlay()->content().status.isEmpty());
        QVERIFY(!cpu->frame().isNull());
    }
};

QTEST_MAIN(PreviewTest)
#include "test_ui_preview.moc"
