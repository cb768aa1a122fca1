// The preview's colour controls and RTI views on a bundle, under the offscreen platform (the
// CPU preview): +1 EV doubles a mid-grey pixel's linear value in the displayed frame, white
// balance moves red against blue by the stops asked for, neither touches the bundle; the panel
// says what the data came in as; the normal map, specular and raking views show what the core
// computes.
#include "main_window.h"
#include "models/lights_model.h"
#include "panels/preview/cpu_preview.h"
#include "panels/preview/preview_panel.h"
#include "render/preview_compose.h"
#include "session/studio_session.h"
#include "support/test_support.h"

#include "relume/color.h"
#include "relume/normals.h"

#include <QFile>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QtTest>

#include <cmath>

using namespace relume::ui;

namespace {

QByteArray fileBytes(const QString& path) {
    QFile f(path);
    return f.open(QIODevice::ReadOnly) ? f.readAll() : QByteArray();
}

float linearOf(int v8) {
    return relume::srgbToLinear(float(v8) / 255.0f);
}

double brightness(const QImage& img) {
    double s = 0;
    for (int y = 0; y < img.height(); ++y)
        for (int x = 0; x < img.width(); ++x)
            s += qGray(img.pixel(x, y));
    return s / (img.width() * img.height());
}

} // namespace

class ViewsTest : public QObject {
    Q_OBJECT
    QTemporaryDir scratch_;
    QString bundle_;

    std::unique_ptr<MainWindow> openBundle() {
        auto w = std::make_unique<MainWindow>();
        w->setQuiet(true);
        w->session()->setSweepsEnabled(false);
        w->resize(1280, 800);
        w->show();
        w->openPath(bundle_);
        return w;
    }

    static CpuPreview* cpuOf(PreviewPanel* p) { return dynamic_cast<CpuPreview*>(p->surface()); }

private slots:
    void initTestCase() {
        test::setTestApplicationNames();
        QCOMPARE(QGuiApplication::platformName(), QStringLiteral("offscreen"));
        QVERIFY(scratch_.isValid());
        const auto data = test::tinyData(64, 48, 5, 8);
        const auto snap = test::encodeSnapshot(*data, test::quickSettings(6));
        QVERIFY(snap);
        bundle_ = scratch_.filePath(QStringLiteral("views.relume"));
        QFile f(bundle_);
        QVERIFY(f.open(QIODevice::WriteOnly));
        const auto& bytes = snap->result->bundle;
        QCOMPARE(f.write(reinterpret_cast<const char*>(bytes.data()), qint64(bytes.size())),
                 qint64(bytes.size()));
    }

    void exposureDoublesMidGreyAndTheBundleIsUntouched() {
        const QByteArray before = fileBytes(bundle_);
        QVERIFY(!before.isEmpty());
        auto w = openBundle();
        QTRY_VERIFY_WITH_TIMEOUT(w->ready() && w->session()->current(), 30000);
        PreviewPanel* p = w->previewPanel();
        CpuPreview* cpu = cpuOf(p);
        QVERIFY(cpu);
        const auto snap = w->session()->current();
        QVERIFY(snap->fromBundle);
        // What the data came in as, and how it is shown.
        const QString info = p->colorInfo();
        qInfo("colour info: %s", qPrintable(info));
        QVERIFY2(info.contains(QStringLiteral("8-bit")) && info.contains(QStringLiteral("sRGB")),
                 qPrintable(info));
        QVERIFY2(info.contains(QStringLiteral("stored values")), qPrintable(info));
        QVERIFY2(info.contains(QStringLiteral("profile rd")), qPrintable(info));
        QVERIFY2(info.contains(QStringLiteral("display: sRGB")), qPrintable(info));

        QTRY_VERIFY_WITH_TIMEOUT(p->upToDate() && !cpu->frame().isNull(), 10000);
        const QImage base = cpu->frame();
        QCOMPARE(base.size(), QSize(64, 48));
        // Mid-grey values: linear 0.1 .. 0.4, so that twice them is not clipped.
        std::vector<std::pair<QPoint, int>> mids;
        for (int y = 0; y < base.height(); ++y)
            for (int x = 0; x < base.width(); ++x) {
                const QRgb c = base.pixel(x, y);
                const int g = qGreen(c);
                if (linearOf(g) > 0.1f && linearOf(g) < 0.4f)
                    mids.push_back({QPoint(x, y), g});
            }
        QVERIFY2(mids.size() > 20, qPrintable(QString::number(mids.size())));
        p->setExposure(1.0);
        QTRY_VERIFY_WITH_TIMEOUT(p->upToDate() && cpu->frame().cacheKey() != base.cacheKey(),
                                 10000);
        const QImage up = cpu->frame();
        double worst = 0, sum = 0;
        for (const auto& [pt, g] : mids) {
            const double ratio = linearOf(qGreen(up.pixel(pt))) / linearOf(g);
            worst = std::max(worst, std::abs(ratio - 2.0));
            sum += ratio;
        }
        qInfo("+1 EV: linear ratio %.4f on average over %zu mid-grey pixels, worst off by %.4f",
              sum / double(mids.size()), mids.size(), worst);
        // 8-bit rounding of both frames: at linear 0.1 one level is ~1.5%.
        QVERIFY2(worst < 0.05, qPrintable(QString::number(worst)));

        // White balance +1 stop of temperature: red against blue doubles.
        p->setExposure(0.0);
        p->setWhiteBalance(1.0, 0.0);
        const Eigen::Vector3f gains = p->whiteBalanceGains();
        QVERIFY(std::abs(gains[0] / gains[2] - 2.0f) < 1e-5f);
        QVERIFY(std::abs(0.2126f * gains[0] + 0.7152f * gains[1] + 0.0722f * gains[2] - 1.0f) <
                1e-5f);
        QTRY_VERIFY_WITH_TIMEOUT(p->upToDate() && cpu->frame().cacheKey() != up.cacheKey(), 10000);
        const QImage warm = cpu->frame();
        int checked = 0;
        for (int y = 0; y < base.height(); ++y)
            for (int x = 0; x < base.width(); ++x) {
                const QRgb a = base.pixel(x, y), b = warm.pixel(x, y);
                const float r0 = linearOf(qRed(a)), b0 = linearOf(qBlue(a));
                const float r1 = linearOf(qRed(b)), b1 = linearOf(qBlue(b));
                if (r0 < 0.1f || b0 < 0.1f || r1 > 0.9f || b1 > 0.9f)
                    continue;
                QVERIFY2(std::abs((r1 / b1) / (r0 / b0) - 2.0f) < 0.1f,
                         qPrintable(QStringLiteral("pixel %1,%2").arg(x).arg(y)));
                ++checked;
            }
        QVERIFY(checked > 5);
        p->setWhiteBalance(0.0, 0.0);

        // Nothing reached the bundle: the same snapshot, the same file.
        QCOMPARE(w->session()->current(), snap);
        QVERIFY(!w->session()->encodePending());
        w.reset();
        QCOMPARE(fileBytes(bundle_), before);
    }

    void normalsSpecularAndRakingViews() {
        auto w = openBundle();
        QTRY_VERIFY_WITH_TIMEOUT(w->ready() && w->session()->current(), 30000);
        PreviewPanel* p = w->previewPanel();
        CpuPreview* cpu = cpuOf(p);
        QVERIFY(cpu);
        QTRY_VERIFY_WITH_TIMEOUT(p->upToDate() && !cpu->frame().isNull(), 10000);
        const QImage relit = cpu->frame();

        QSignalSpy ready(p, &PreviewPanel::normalsReady);
        p->setMode(PreviewMode::Normals);
        QVERIFY(ready.wait(20000) || p->normals());
        const auto normals = p->normals();
        QVERIFY(normals);
        QTRY_VERIFY_WITH_TIMEOUT(p->upToDate() && cpu->frame().cacheKey() != relit.cacheKey(),
                                 10000);
        const QImage shown = cpu->frame();
        const auto want = relume::normalMapRgb8(*normals);
        int worst = 0;
        for (int y = 0; y < shown.height(); ++y)
            for (int x = 0; x < shown.width(); ++x) {
                const QRgb c = shown.pixel(x, y);
                const uint8_t* d = want.data() + (size_t(y) * shown.width() + x) * 3;
                worst = std::max({worst, std::abs(qRed(c) - d[0]), std::abs(qGreen(c) - d[1]),
                                  std::abs(qBlue(c) - d[2])});
            }
        QCOMPARE(worst, 0);

        // Specular: the highlight only adds light.
        p->setMode(PreviewMode::Specular);
        p->setSpecular(20.0, 1.5);
        QTRY_VERIFY_WITH_TIMEOUT(p->upToDate() && cpu->frame().cacheKey() != shown.cacheKey(),
                                 10000);
        const QImage spec = cpu->frame();
        QVERIFY(brightness(spec) > brightness(relit) + 1.0);
        for (int y = 0; y < spec.height(); ++y)
            for (int x = 0; x < spec.width(); ++x)
                QVERIFY(qGray(spec.pixel(x, y)) + 1 >= qGray(relit.pixel(x, y)));

        // Raking: lower is darker.
        p->setMode(PreviewMode::Raking);
        p->setRakingElevation(45.0);
        QTRY_VERIFY_WITH_TIMEOUT(p->upToDate() && cpu->frame().cacheKey() != spec.cacheKey(),
                                 10000);
        const QImage high = cpu->frame();
        p->setRakingElevation(8.0);
        QTRY_VERIFY_WITH_TIMEOUT(p->upToDate() && cpu->frame().cacheKey() != high.cacheKey(),
                                 10000);
        const QImage low = cpu->frame();
        qInfo("raking: mean grey %.1f at 45 degrees, %.1f at 8", brightness(high), brightness(low));
        QVERIFY(brightness(low) < brightness(high));
    }

    void composeAppliesWhiteBalanceAndShowsSrgb() {
        // A linear-transfer source is shown sRGB-encoded too.
        const float mid = relume::srgbToLinear(128.0f / 255.0f); // 0.216
        relume::ImageF grey(2, 1, 3, mid);
        ComposeParams p;
        p.transfer = relume::Transfer::Linear;
        QImage img = composePreview(grey, p);
        QCOMPARE(qGreen(img.pixel(0, 0)), 128);
        p.exposureEv = 1.0;
        img = composePreview(grey, p);
        QVERIFY(std::abs(linearOf(qGreen(img.pixel(0, 0))) / mid - 2.0f) < 0.02f);
        p.exposureEv = 0.0;
        p.whiteBalance = whiteBalanceGains(0.0, 1.0); // more green
        img = composePreview(grey, p);
        QVERIFY(qGreen(img.pixel(0, 0)) > qRed(img.pixel(0, 0)));
        QCOMPARE(qRed(img.pixel(0, 0)), qBlue(img.pixel(0, 0)));
    }
};

QTEST_MAIN(ViewsTest)
#include "test_ui_views.moc"
