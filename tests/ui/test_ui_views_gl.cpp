// The OpenGL preview's display step and RTI views against the CPU composition: exposure and
// white balance on the 8-bit frame, the normal map shown as stored, the specular highlight in
// the read-back linear image. Run under xvfb-run (Mesa); skipped with a message when no
// OpenGL context can be made.
#include "panels/preview/gl_preview.h"
#include "render/gl_probe.h"
#include "render/preview_compose.h"
#include "support/test_support.h"

#include "relume/normals.h"

#include <QtTest>

#include <cmath>

using namespace relume::ui;

class ViewsGlTest : public QObject {
    Q_OBJECT
    SnapshotPtr snap_;
    std::shared_ptr<const relume::NormalMap> normals_;

    static relume::Light lightFrom(double x, double y, double z) {
        relume::Light l;
        l.dir = Eigen::Vector3d(x, y, z).normalized();
        return l;
    }

    std::unique_ptr<GlPreview> makePreview(const PreviewState& s) {
        auto gl = std::make_unique<GlPreview>();
        gl->setFixedSize(snap_->model->layout.width, snap_->model->layout.height);
        gl->setState(s);
        gl->show();
        if (!QTest::qWaitForWindowExposed(gl.get()))
            return nullptr;
        return gl;
    }

    static int worstDifference(const QImage& a, const QImage& b) {
        int worst = 0;
        for (int y = 0; y < a.height(); ++y)
            for (int x = 0; x < a.width(); ++x) {
                const QRgb p = a.pixel(x, y), q = b.pixel(x, y);
                worst = std::max({worst, std::abs(qRed(p) - qRed(q)),
                                  std::abs(qGreen(p) - qGreen(q)), std::abs(qBlue(p) - qBlue(q))});
            }
        return worst;
    }

private slots:
    void initTestCase() {
        test::setTestApplicationNames();
        const GlProbe& probe = probeOpenGL();
        if (!probe.ok)
            QSKIP(qPrintable(QStringLiteral("No OpenGL context can be made here (%1); run under "
                                            "xvfb-run with Mesa to test the GL preview")
                                 .arg(probe.reason)));
        const auto data = test::tinyData(64, 48, 5, 8);
        snap_ = test::encodeSnapshot(*data, test::quickSettings(6));
        QVERIFY(snap_);
        auto n = relume::estimateNormals(*snap_->model);
        QVERIFY(n);
        normals_ = std::make_shared<const relume::NormalMap>(std::move(*n));
    }

    void exposureAndWhiteBalanceMatchTheCpu() {
        PreviewState s;
        s.snapshot = snap_;
        s.lights = {lightFrom(0.3, 0.2, 0.9)};
        s.exposureEv = 1.0;
        s.whiteBalance = whiteBalanceGains(0.7, -0.3);
        auto gl = makePreview(s);
        QVERIFY(gl);
        QTRY_VERIFY_WITH_TIMEOUT(gl->upToDate(), 10000);
        QVERIFY(!gl->failed());
        ComposeParams p;
        p.exposureEv = s.exposureEv;
        p.whiteBalance = s.whiteBalance;
        const QImage cpu = composePreview(snap_->engine->relight(s.lights, 1), p);
        const int worst = worstDifference(cpu, gl->grabFramebuffer());
        qInfo("exposure +1, white balance: max 8-bit difference GL vs CPU = %d", worst);
        QVERIFY(worst <= 1);
    }

    void normalsAndSpecularMatchTheCpu() {
        PreviewState s;
        s.snapshot = snap_;
        s.lights = {lightFrom(0.3, 0.2, 0.9), lightFrom(-0.4, 0.1, 0.8)};
        s.mode = PreviewMode::Normals;
        s.normals = normals_;
        auto gl = makePreview(s);
        QVERIFY(gl);
        QTRY_VERIFY_WITH_TIMEOUT(gl->upToDate(), 10000);
        ComposeParams p;
        p.mode = PreviewMode::Normals;
        p.normals = normals_;
        const relume::ImageF lit = snap_->engine->relight(s.lights, 1);
        const int worstNormals = worstDifference(composePreview(lit, p), gl->grabFramebuffer());
        qInfo("normals: max 8-bit difference GL vs CPU = %d", worstNormals);
        QVERIFY(worstNormals <= 1);

        s.mode = PreviewMode::Specular;
        s.specular.exponent = 30;
        s.specular.strength = 0.8;
        gl->setState(s);
        QTRY_VERIFY_WITH_TIMEOUT(gl->upToDate(), 10000);
        const relume::ImageF g = gl->renderLinear();
        relume::ImageF c = lit;
        relume::addSpecular(c, *normals_, s.lights, s.specular);
        QCOMPARE(g.data.size(), c.data.size());
        double worst = 0, added = 0;
        for (size_t i = 0; i < c.data.size(); ++i) {
            worst = std::max(worst, double(std::abs(g.data[i] - c.data[i])));
            added = std::max(added, double(c.data[i] - lit.data[i]));
        }
        qInfo("specular: max |GL - CPU| = %g (linear), highlight up to %g", worst, added);
        QVERIFY(added > 0.05);
        QVERIFY(worst < 1e-3);
    }
};

QTEST_MAIN(ViewsGlTest)
#include "test_ui_views_gl.moc"
