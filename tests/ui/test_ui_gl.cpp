// The OpenGL preview, read back: a lit pixel where a light shines, the GL result equal to the
// CPU engine's within a small tolerance (float read-back and the 8-bit frame), moving a light
// changes the image, the side-by-side view shows the original. Run under xvfb-run (Mesa);
// skipped with a message when no OpenGL context can be made.
#include "main_window.h"
#include "panels/preview/gl_preview.h"
#include "panels/preview/preview_panel.h"
#include "render/gl_probe.h"
#include "render/preview_compose.h"
#include "session/studio_session.h"
#include "support/test_support.h"

#include "relume/color.h"
#include "relume/metrics.h"
#include "relume/relight.h"

#include <QApplication>
#include <QtTest>

#include <cmath>

using namespace relume::ui;

class GlTest : public QObject {
    Q_OBJECT
    std::shared_ptr<const relume::DataSet> data_;
    SnapshotPtr snap_;

    static relume::Light lightFrom(double x, double y, double z, double intensity = 1.0) {
        relume::Light l;
        l.dir = Eigen::Vector3d(x, y, z).normalized();
        l.intensity = intensity;
        return l;
    }

    // The same snapshot with its model's values taken as `domain` values (e.g. Stored: they
    // then mean sRGB-encoded values), so that lights are evaluated one by one.
    SnapshotPtr asDomain(relume::CodedDomain domain) const {
        auto model = std::make_shared<relume::Model>(*snap_->model);
        model->domain = domain;
        auto snap = std::make_shared<EncodeSnapshot>(*snap_);
        snap->model = model;
        snap->engine = std::make_shared<const relume::RelightEngine>(snap->model);
        return snap;
    }

    // A preview exactly the model's size, so that screen pixels are image pixels.
    std::unique_ptr<GlPreview> makePreview(const std::vector<relume::Light>& lights,
                                           PreviewMode mode = PreviewMode::Relit,
                                           QImage original = {}, SnapshotPtr snapshot = {}) {
        if (!snapshot)
            snapshot = snap_;
        auto gl = std::make_unique<GlPreview>();
        const QSize size(snap_->model->layout.width * (mode == PreviewMode::SideBySide ? 2 : 1) +
                             (mode == PreviewMode::SideBySide ? kSideBySideGap : 0),
                         snap_->model->layout.height);
        gl->setFixedSize(size);
        PreviewState s;
        s.snapshot = snapshot;
        s.lights = lights;
        s.mode = mode;
        s.original = original;
        gl->setState(s);
        gl->show();
        if (!QTest::qWaitForWindowExposed(gl.get()))
            return nullptr;
        return gl;
    }

private slots:
    void initTestCase() {
        test::setTestApplicationNames();
        const GlProbe& probe = probeOpenGL();
        if (!probe.ok)
            QSKIP(qPrintable(QStringLiteral("No OpenGL context can be made here (%1); run under "
                                            "xvfb-run with Mesa to test the GL preview")
                                 .arg(probe.reason)));
        qInfo("OpenGL: %s", qPrintable(probe.renderer));
        data_ = test::tinyData(64, 48, 5, 8);
        snap_ = test::encodeSnapshot(*data_, test::quickSettings(6));
        QVERIFY(snap_);
    }

    void aLightLightsPixels() {
        auto gl = makePreview({lightFrom(0.2, 0.3, 0.93)});
        QVERIFY(gl);
        QTRY_VERIFY_WITH_TIMEOUT(gl->upToDate(), 10000);
        QVERIFY2(!gl->failed(), "the GL preview reported a failure");
        const QImage lit = gl->grabFramebuffer();
        QCOMPARE(lit.size(), QSize(64, 48) * gl->devicePixelRatio());
        // The CPU engine's brightest pixel is bright on screen too.
        const auto cpu = snap_->engine->relight(std::vector{lightFrom(0.2, 0.3, 0.93)}, 1);
        int bx = 0, by = 0;
        float best = -1;
        for (int y = 0; y < cpu.height; ++y)
            for (int x = 0; x < cpu.width; ++x) {
                const float v = cpu.at(x, y, 0) + cpu.at(x, y, 1) + cpu.at(x, y, 2);
                if (v > best) {
                    best = v;
                    bx = x;
                    by = y;
                }
            }
        QVERIFY(qGray(lit.pixel(bx, by)) > 100);
        // No light at all: black.
        PreviewState dark;
        dark.snapshot = snap_;
        dark.lights = {lightFrom(0.2, 0.3, 0.93, 0.0)};
        gl->setState(dark);
        QTRY_VERIFY_WITH_TIMEOUT(gl->upToDate(), 10000);
        QCOMPARE(qGray(gl->grabFramebuffer().pixel(bx, by)), 0);
    }

    void glEqualsTheCpuEngine() {
        const std::vector<relume::Light> lights{lightFrom(0.4, -0.2, 0.9),
                                                lightFrom(-0.5, 0.1, 0.86, 0.7)};
        auto gl = makePreview(lights);
        QVERIFY(gl);
        QTRY_VERIFY_WITH_TIMEOUT(gl->upToDate(), 10000);
        const relume::ImageF g = gl->renderLinear();
        const relume::ImageF c = snap_->engine->relight(lights, 1);
        QCOMPARE(g.width, c.width);
        QCOMPARE(g.height, c.height);
        double worst = 0;
        for (size_t i = 0; i < c.data.size(); ++i)
            worst = std::max(worst, double(std::abs(g.data[i] - c.data[i])));
        qInfo("max |GL - CPU| = %g (linear radiance)", worst);
        QVERIFY2(worst < 1e-4, qPrintable(QStringLiteral("max |GL - CPU| = %1").arg(worst)));
        // The 8-bit frame on screen matches the CPU composition within one level.
        ComposeParams p;
        p.transfer = snap_->model->transfer;
        const QImage cpu8 = composePreview(c, p);
        const QImage gl8 = gl->grabFramebuffer();
        int worst8 = 0;
        for (int y = 0; y < cpu8.height(); ++y)
            for (int x = 0; x < cpu8.width(); ++x) {
                const QRgb a = cpu8.pixel(x, y), b = gl8.pixel(x, y);
                worst8 = std::max({worst8, std::abs(qRed(a) - qRed(b)),
                                   std::abs(qGreen(a) - qGreen(b)), std::abs(qBlue(a) - qBlue(b))});
            }
        qInfo("max 8-bit difference of the frames = %d", worst8);
        QVERIFY2(worst8 <= 1, qPrintable(QStringLiteral("max 8-bit difference %1").arg(worst8)));
    }

    // A model coded in another domain than linear radiance: each light rebuilt, clamped, taken
    // to linear and weighted on its own, on the GPU as on the CPU. (Linear: the lights summed
    // in coefficient space, on both.)
    void glEqualsTheCpuEngineLightByLight() {
        for (relume::CodedDomain domain :
             {relume::CodedDomain::Linear, relume::CodedDomain::Stored, relume::CodedDomain::Log}) {
            const SnapshotPtr snap = asDomain(domain);
            std::vector<relume::Light> lights{lightFrom(0.4, -0.2, 0.9),
                                              lightFrom(-0.5, 0.1, 0.86, 0.7)};
            lights[1].color = Eigen::Vector3d(1.0, 0.6, 0.3);
            auto gl = makePreview(lights, PreviewMode::Relit, {}, snap);
            QVERIFY(gl);
            QTRY_VERIFY_WITH_TIMEOUT(gl->upToDate(), 10000);
            QVERIFY2(!gl->failed(), "the GL preview reported a failure");
            const relume::ImageF g = gl->renderLinear();
            // The GL shader combines float eigenimages: the reference is the CPU engine's float
            // path (its default 16-bit eigenimages differ by up to 1/65534 of a block's largest).
            const bool compact = relume::setRelightCompact(false);
            const relume::ImageF c = snap->engine->relight(lights, 1);
            relume::setRelightCompact(compact);
            QCOMPARE(g.data.size(), c.data.size());
            // Against the coefficient-space sum (what the linear path would draw).
            const relume::ImageF summed =
                asDomain(relume::CodedDomain::Linear)->engine->relight(lights, 1);
            double worst = 0, worstSummed = 0;
            for (size_t i = 0; i < c.data.size(); ++i) {
                const double scale = std::max(1.0, double(std::abs(c.data[i])));
                worst = std::max(worst, std::abs(double(g.data[i]) - c.data[i]) / scale);
                worstSummed = std::max(worstSummed, std::abs(double(summed.data[i]) - c.data[i]));
            }
            qInfo("%s: max |GL - CPU| = %g (linear radiance; coefficient-space sum differs by %g)",
                  relume::codedDomainName(domain), worst, worstSummed);
            QVERIFY2(worst < 1e-4, qPrintable(QStringLiteral("max |GL - CPU| = %1").arg(worst)));
            if (domain != relume::CodedDomain::Linear)
                QVERIFY(worstSummed > 0.01);
            ComposeParams p;
            p.transfer = snap->model->transfer;
            const QImage cpu8 = composePreview(c, p);
            const QImage gl8 = gl->grabFramebuffer();
            int worst8 = 0;
            for (int y = 0; y < cpu8.height(); ++y)
                for (int x = 0; x < cpu8.width(); ++x) {
                    const QRgb a = cpu8.pixel(x, y), b = gl8.pixel(x, y);
                    worst8 =
                        std::max({worst8, std::abs(qRed(a) - qRed(b)),
                                  std::abs(qGreen(a) - qGreen(b)), std::abs(qBlue(a) - qBlue(b))});
                }
            QVERIFY2(worst8 <= 1,
                     qPrintable(QStringLiteral("max 8-bit difference %1").arg(worst8)));
            // Sixteen lights (the limit) still draw; no light is black.
            std::vector<relume::Light> many;
            for (int i = 0; i < GlPreview::kMaxLights; ++i)
                many.push_back(lightFrom(std::cos(0.4 * i), std::sin(0.4 * i), 1.5, 0.1));
            PreviewState s;
            s.snapshot = snap;
            s.lights = many;
            gl->setState(s);
            QTRY_VERIFY_WITH_TIMEOUT(gl->upToDate(), 10000);
            const relume::ImageF gm = gl->renderLinear(), cm = snap->engine->relight(many, 1);
            double worstMany = 0;
            for (size_t i = 0; i < cm.data.size(); ++i)
                worstMany = std::max(worstMany, std::abs(double(gm.data[i]) - cm.data[i]) /
                                                    std::max(1.0, double(std::abs(cm.data[i]))));
            QVERIFY2(worstMany < 1e-4,
                     qPrintable(QStringLiteral("16 lights: max |GL - CPU| = %1").arg(worstMany)));
            s.lights = {lightFrom(0.2, 0.3, 0.93, 0.0)};
            gl->setState(s);
            QTRY_VERIFY_WITH_TIMEOUT(gl->upToDate(), 10000);
            for (float v : gl->renderLinear().data)
                QCOMPARE(v, 0.0f);
            QVERIFY(!gl->failed());
        }
    }

    void movingALightChangesTheImage() {
        auto gl = makePreview({lightFrom(0.6, 0.0, 0.8)});
        QVERIFY(gl);
        QTRY_VERIFY_WITH_TIMEOUT(gl->upToDate(), 10000);
        const QImage before = gl->grabFramebuffer();
        PreviewState s;
        s.snapshot = snap_;
        s.lights = {lightFrom(-0.6, 0.0, 0.8)};
        gl->setState(s);
        QTRY_VERIFY_WITH_TIMEOUT(gl->upToDate(), 10000);
        const QImage after = gl->grabFramebuffer();
        double diff = 0;
        for (int y = 0; y < before.height(); ++y)
            for (int x = 0; x < before.width(); ++x)
                diff += std::abs(qGray(before.pixel(x, y)) - qGray(after.pixel(x, y)));
        diff /= before.width() * before.height();
        QVERIFY2(diff > 2.0, qPrintable(QStringLiteral("mean change %1").arg(diff)));
    }

    void benchmarkFramesTimesAndRestoresTheShownLights() {
        auto gl = makePreview({lightFrom(0.6, 0.0, 0.8)});
        QVERIFY(gl);
        QTRY_VERIFY_WITH_TIMEOUT(gl->upToDate(), 10000);
        const relume::ImageF before = gl->renderLinear();
        const std::vector<std::vector<relume::Light>> frames = {
            {lightFrom(-0.6, 0.0, 0.8)}, {lightFrom(0.0, 0.6, 0.8), lightFrom(0.0, -0.6, 0.8)}};
        const double s = gl->benchmarkFrames(frames);
        QVERIFY2(s > 0.0 && s < 10.0, qPrintable(QStringLiteral("seconds per frame %1").arg(s)));
        // The widget shows its own lights again, not the benchmark's last frame.
        const relume::ImageF after = gl->renderLinear();
        QCOMPARE(after.data.size(), before.data.size());
        QVERIFY(after.data == before.data);
    }

    void sideBySideShowsTheOriginal() {
        QImage original(64, 48, QImage::Format_RGB888);
        original.fill(QColor(200, 40, 90));
        auto gl = makePreview({lightFrom(0, 0, 1)}, PreviewMode::SideBySide, original);
        QVERIFY(gl);
        QTRY_VERIFY_WITH_TIMEOUT(gl->upToDate(), 10000);
        const QImage img = gl->grabFramebuffer();
        const QRgb right = img.pixel(64 + kSideBySideGap + 10, 20);
        QVERIFY2(
            std::abs(qRed(right) - 200) <= 1 && std::abs(qGreen(right) - 40) <= 1 &&
                std::abs(qBlue(right) - 90) <= 1,
            qPrintable(
                QStringLiteral("%1 %2 %3").arg(qRed(right)).arg(qGreen(right)).arg(qBlue(right))));
    }

    void zoomSplitAndDifferenceOnTheGlPreview() {
        auto gl = makePreview({lightFrom(0.3, 0.2, 0.9)});
        QVERIFY(gl);
        QTRY_VERIFY_WITH_TIMEOUT(gl->upToDate(), 10000);
        const QImage fit = gl->grabFramebuffer();
        // Zoom 2 about the centre: widget pixel X shows image pixel (X + 32) / 2.
        PreviewView z;
        z.zoom = 2.0;
        gl->setView(z);
        QTRY_VERIFY_WITH_TIMEOUT(gl->upToDate(), 10000);
        const QImage zoomed = gl->grabFramebuffer();
        for (QPoint w : {QPoint(10, 10), QPoint(40, 30), QPoint(63, 47)}) {
            const QPoint i((w.x() + 32) / 2, (w.y() + 24) / 2);
            const QRgb a = zoomed.pixel(w), b = fit.pixel(i);
            QVERIFY2(std::abs(qRed(a) - qRed(b)) <= 1 && std::abs(qGreen(a) - qGreen(b)) <= 1,
                     qPrintable(QStringLiteral("widget (%1, %2) %3 against image (%4, %5) %6")
                                    .arg(w.x())
                                    .arg(w.y())
                                    .arg(qGreen(a))
                                    .arg(i.x())
                                    .arg(i.y())
                                    .arg(qGreen(b))));
        }
        // Split at a quarter: the captured image right of column 16, the relit one left of it.
        QImage original(64, 48, QImage::Format_RGB888);
        original.fill(QColor(200, 40, 90));
        PreviewState s;
        s.snapshot = snap_;
        s.lights = {lightFrom(0.3, 0.2, 0.9)};
        s.mode = PreviewMode::Split;
        s.original = original;
        s.split = 0.25;
        gl->setState(s);
        QTRY_VERIFY_WITH_TIMEOUT(gl->upToDate(), 10000);
        const QImage split = gl->grabFramebuffer();
        QCOMPARE(split.pixel(10, 20), fit.pixel(10, 20));
        const QRgb right = split.pixel(17, 20);
        QVERIFY(std::abs(qRed(right) - 200) <= 1 && std::abs(qGreen(right) - 40) <= 1);
        QCOMPARE(split.pixel(60, 40), right);
        // Difference: the gain comes from the frame (the 99th percentile shown as white).
        s.mode = PreviewMode::Difference;
        gl->setState(s);
        QTRY_VERIFY_WITH_TIMEOUT(gl->upToDate(), 10000);
        QVERIFY2(gl->differenceGain() >= kMinDifferenceGain &&
                     gl->differenceGain() <= kMaxDifferenceGain,
                 qPrintable(QString::number(gl->differenceGain())));
        // The same gain as the CPU composition of the same frame (within a level of rounding).
        ComposeParams p;
        p.mode = PreviewMode::Difference;
        p.original = original;
        const QImage cpu =
            composePreview(snap_->engine->render(snap_->engine->combine(s.lights), 0), p);
        const double cpuGain = cpu.text(QString::fromLatin1(kDifferenceGainKey)).toDouble();
        QVERIFY2(
            std::abs(cpuGain - gl->differenceGain()) <= 0.05 * cpuGain,
            qPrintable(QStringLiteral("GL %1, CPU %2").arg(gl->differenceGain()).arg(cpuGain)));
    }

    void theStudioUsesOpenGl() {
        MainWindow w;
        w.setQuiet(true);
        w.session()->setSweepsEnabled(false);
        w.session()->setRequestedSettings(test::quickSettings(3));
        w.resize(1200, 800);
        w.show();
        w.session()->openDataSet(data_, QStringLiteral("tiny"));
        QTRY_VERIFY_WITH_TIMEOUT(w.ready(), 30000);
        QVERIFY(w.previewPanel()->usingGl());
        QVERIFY(w.previewPanel()->notice().isEmpty());
        QVERIFY(!w.grab().isNull());
    }
};

int main(int argc, char** argv) {
    setDefaultGlFormat();
    QApplication::setAttribute(Qt::AA_ShareOpenGLContexts);
    QApplication app(argc, argv);
    GlTest t;
    return QTest::qExec(&t, argc, argv);
}
#include "test_ui_gl.moc"
