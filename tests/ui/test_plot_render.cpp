// The shared plot renderer (ui/plot, Qt6::Gui only) and the bench's figures drawn by it, on the
// offscreen platform: points land at their pixels in their colours, log axes skip values <= 0,
// a non-finite point breaks its line, an empty plot still draws its axes, guides sit at their
// values, marker shapes differ, and the bench's PNG is written whole or not at all.
#include "bench_plot_render.h"
#include "plot/plot_render.h"

#include <QDir>
#include <QFile>
#include <QFontMetrics>
#include <QImage>
#include <QTemporaryDir>
#include <QtTest>

#include <cmath>

using namespace relume;
using namespace relume::plot;

namespace {

QFont testFont() {
    QFont f = QGuiApplication::font();
    f.setPixelSize(13);
    return f;
}

// The frame render() uses for an image of this size in the test font.
Frame frameOf(const Plot& plot, QSize size) {
    QImage probe(size, QImage::Format_ARGB32_Premultiplied);
    return layout(plot, QRectF(0, 0, size.width(), size.height()),
                  QFontMetrics(testFont(), &probe));
}

bool near(QColor a, QColor b, int tol = 40) {
    return std::abs(a.red() - b.red()) <= tol && std::abs(a.green() - b.green()) <= tol &&
           std::abs(a.blue() - b.blue()) <= tol;
}

// Pixels of about colour c in a w x h box centred at (x, y).
int countNear(const QImage& img, QPointF at, int w, int h, QColor c) {
    int n = 0;
    for (int y = int(at.y()) - h / 2; y <= int(at.y()) + h / 2; ++y)
        for (int x = int(at.x()) - w / 2; x <= int(at.x()) + w / 2; ++x)
            n += img.rect().contains(x, y) && near(img.pixelColor(x, y), c);
    return n;
}

Series series(QColor c, std::vector<Point> pts, bool lines = true, bool markers = true) {
    Series s;
    s.color = c;
    s.points = std::move(pts);
    s.lines = lines;
    s.markers = markers;
    return s;
}

} // namespace

class TestPlotRender : public QObject {
    Q_OBJECT
private slots:
    void ticksAreRoundAndLogTicksPositive() {
        QCOMPARE(niceTicks(20, 40, 3, false), (std::vector<double>{20, 30, 40}));
        QCOMPARE(niceTicks(1, 1e4, 8, true), (std::vector<double>{1, 10, 100, 1000, 1e4}));
        // Where there is room, 2 and 5 between the decades.
        QCOMPARE(niceTicks(1, 1000, 10, true),
                 (std::vector<double>{1, 2, 5, 10, 20, 50, 100, 200, 500, 1000}));
        // Many decades: every n-th decade, at most about maxTicks labels.
        const auto many = niceTicks(1e-3, 1e9, 5, true);
        QVERIFY(many.size() >= 2 && many.size() <= 7);
        // Inside one decade: linear ticks, all positive.
        const auto narrow = niceTicks(31, 62, 5, true);
        QVERIFY(narrow.size() >= 2);
        for (double v : narrow)
            QVERIFY(v >= 31 && v <= 62);
        QVERIFY(niceTicks(-1, 10, 5, true).empty());
        QVERIFY(niceTicks(NAN, 1, 5, false).empty());
        QCOMPARE(tickLabel(2.5, 0.5), QStringLiteral("2.5"));
        QCOMPARE(tickLabel(30, 10), QStringLiteral("30"));
        QCOMPARE(tickLabel(0.02, 0.01), QStringLiteral("0.02"));
        QCOMPARE(tickLabel(2000, 1000), QStringLiteral("2000"));
        QCOMPARE(tickLabel(0.075, 0.025), QStringLiteral("0.075"));
        QCOMPARE(tickLabel(5, 2.5), QStringLiteral("5.0"));
    }

    void pointsLandAtTheirPixelsInTheirColours() {
        Plot plot;
        plot.title = "t";
        plot.xLabel = "x";
        plot.yLabel = "y";
        const QColor blue(0x12, 0x34, 0xd6), red(0xd0, 0x10, 0x10);
        plot.series = {series(blue, {{1, 10}, {2, 20}, {3, 15}}, false, true),
                       series(red, {{1, 5}, {3, 5}}, true, false)};
        const QSize size(400, 300);
        const QImage img = render(plot, size, Style{}, testFont());
        QCOMPARE(img.size(), size);
        const Frame f = frameOf(plot, size);
        QVERIFY(f.plot.width() > 200 && f.plot.height() > 150);
        // The marker's centre is its colour; the background away from everything is white.
        QVERIFY(near(img.pixelColor(QPointF(f.tx(2), f.ty(20)).toPoint()), blue, 30));
        QVERIFY(near(img.pixelColor(QPointF(f.tx(3), f.ty(15)).toPoint()), blue, 30));
        // The red line runs through x = 2 at y = 5.
        QVERIFY(countNear(img, {f.tx(2), f.ty(5)}, 1, 5, red) >= 1);
        QVERIFY(near(img.pixelColor(QPointF(f.tx(2), f.ty(12)).toPoint()), Qt::white, 5));
        // Larger x further right, larger y higher up; the frame is drawn (dark) on its left edge.
        QVERIFY(f.tx(3) > f.tx(1) && f.ty(20) < f.ty(10));
        QVERIFY(countNear(img, {f.plot.left(), f.plot.center().y()}, 3, 1, Qt::black) >= 1);
    }

    void logAxesSkipValuesAtOrBelowZero() {
        Plot plot;
        plot.logX = plot.logY = true;
        const QColor c(0x20, 0xa0, 0x20);
        plot.series = {series(c, {{-1, 5}, {0, 6}, {1, 1}, {10, 10}, {100, 100}, {50, -3}})};
        const QSize size(400, 300);
        const Frame f = frameOf(plot, size);
        QVERIFY(!f.empty);
        QVERIFY(f.x0 > 0.5 && f.x0 < 1); // the range comes from the positive points only
        QVERIFY(f.y0 > 0.5 && f.y0 < 1);
        QVERIFY(f.x1 > 100 && f.x1 < 200);
        QVERIFY(!f.drawable(0, 5) && !f.drawable(50, -3) && f.drawable(10, 10));
        const QImage img = render(plot, size, Style{}, testFont());
        // Decades are equally spaced.
        QVERIFY(std::abs((f.tx(10) - f.tx(1)) - (f.tx(100) - f.tx(10))) < 0.5);
        QVERIFY(near(img.pixelColor(QPointF(f.tx(10), f.ty(10)).toPoint()), c, 30));
        // Only non-positive data: nothing drawable, the plot says so.
        Plot none;
        none.logX = true;
        none.series = {series(c, {{0, 1}, {-2, 3}})};
        QVERIFY(frameOf(none, size).empty);
    }

    void aNonFinitePointBreaksTheLine() {
        Plot plot;
        const QColor c(0xd0, 0x10, 0x10);
        plot.series = {series(c, {{1, 1}, {2, NAN}, {3, 1}, {3, 3}}, true, false)};
        const QSize size(400, 300);
        const Frame f = frameOf(plot, size);
        const QImage img = render(plot, size, Style{}, testFont());
        QCOMPARE(countNear(img, {f.tx(2), f.ty(1)}, 1, 5, c), 0);  // no segment 1 -> 3 at y 1
        QVERIFY(countNear(img, {f.tx(3), f.ty(2)}, 5, 1, c) >= 1); // the segment (3,1)-(3,3)
    }

    void anEmptyPlotStillDrawsItsAxes() {
        for (const bool log : {false, true}) {
            Plot plot;
            plot.logX = plot.logY = log;
            plot.xLabel = "x";
            plot.yLabel = "y";
            if (log)
                plot.series = {series(Qt::red, {{NAN, 1}, {0, 2}})};
            const QSize size(320, 240);
            const QImage img = render(plot, size, Style{}, testFont());
            const Frame f = frameOf(plot, size);
            QVERIFY(f.empty);
            QVERIFY(countNear(img, {f.plot.left(), f.plot.center().y()}, 3, 1, Qt::black) >= 1);
            QVERIFY(countNear(img, {f.plot.center().x(), f.plot.bottom()}, 1, 3, Qt::black) >= 1);
            // "no data" in the placeholder grey in the middle, and tick labels left of the frame.
            QVERIFY(countNear(img, f.plot.center(), 80, 16, Style{}.placeholder) > 5);
            int dark = 0;
            for (int y = int(f.plot.top()); y < int(f.plot.bottom()); ++y)
                for (int x = 0; x < int(f.plot.left()) - 3; ++x)
                    dark += img.pixelColor(x, y).lightness() < 100;
            QVERIFY(dark > 20);
        }
    }

    void guidesSitAtTheirValues() {
        Plot plot;
        plot.series = {series(Qt::blue, {{0, 0}, {10, 30}})};
        Guide h;
        h.vertical = false;
        h.value = 12;
        h.label = "target";
        h.color = QColor(200, 0, 200);
        Guide v;
        v.value = 7;
        v.color = QColor(0, 170, 170);
        plot.guides = {h, v};
        const QSize size(400, 300);
        const Frame f = frameOf(plot, size);
        const QImage img = render(plot, size, Style{}, testFont());
        // Dashed: many of the pixels along the line, none a few pixels off it.
        int onH = 0, offH = 0, onV = 0;
        for (int x = int(f.plot.left()) + 80; x < int(f.plot.right()) - 10; ++x) {
            onH += countNear(img, {double(x), f.ty(12)}, 1, 3, h.color) > 0;
            offH += near(img.pixelColor(x, int(f.ty(12)) + 8), h.color);
        }
        for (int y = int(f.plot.top()) + 20; y < int(f.plot.bottom()) - 10; ++y)
            onV += countNear(img, {f.tx(7), double(y)}, 3, 1, v.color) > 0;
        QVERIFY2(onH > 100, qPrintable(QString::number(onH)));
        QCOMPARE(offH, 0);
        QVERIFY2(onV > 80, qPrintable(QString::number(onV)));
        // A guide outside the data widens the range to show it.
        Plot wide = plot;
        wide.guides = {h};
        wide.guides[0].value = 50;
        const Frame fw = frameOf(wide, size);
        QVERIFY(fw.y1 > 50 && fw.ty(50) > fw.plot.top());
    }

    void markerShapesDiffer() {
        auto cornerLit = [](Shape shape) {
            Plot plot;
            plot.series = {series(Qt::red, {{0, 0}, {10, 10}}, false, true)};
            plot.series[0].shape = shape;
            const QSize size(300, 200);
            const Frame f = frameOf(plot, size);
            const QImage img = render(plot, size, Style{}, testFont());
            const QPointF c(f.tx(10), f.ty(10));
            return near(img.pixelColor((c + QPointF(-3, 3)).toPoint()), Qt::red, 60);
        };
        QVERIFY(cornerLit(Shape::Square));
        QVERIFY(!cornerLit(Shape::Disc));
        QVERIFY(!cornerLit(Shape::Diamond));
    }

    void benchSpecMapsToThePlot() {
        PlotSpec s;
        s.title = "PSNR against k";
        s.logY = true;
        relume::PlotSeries a, b, g;
        a.name = "a";
        a.x = {1, 2, 3};
        a.y = {10, 20, 0};
        a.labels = {"k1", "k2", "k3"};
        b.name = "b";
        b.x = {1};
        b.y = {5};
        b.color = 0x010101;
        g.x = {1};
        g.y = {7};
        g.paletteIndex = 4;
        g.marker = 7; // cycled onto the five shapes
        s.series = {a, b, g};
        s.guides = {{false, 15, "guide"}};
        const Plot p = toPlot(s);
        QCOMPARE(p.series.size(), size_t(3));
        QCOMPARE(p.series[0].color, paletteColor(0));
        QCOMPARE(p.series[1].color, QColor(1, 1, 1));
        QCOMPARE(p.series[2].color, paletteColor(4));
        QCOMPARE(p.series[1].shape, Shape::Square); // by series index
        QCOMPARE(p.series[2].shape, Shape::Triangle);
        QCOMPARE(p.series[0].points[1].label, QStringLiteral("k2"));
        QCOMPARE(p.guides.size(), size_t(1));
        QVERIFY(!p.guides[0].vertical);
        QCOMPARE(p.legend, Legend::Right);
        const QImage img = renderPlot(s);
        QCOMPARE(img.size(), QSize(900, 560));
        // The point labels are drawn beside their markers (dark pixels of the series colour).
        const Frame f = frameOf(p, img.size());
        QVERIFY(countNear(img, {f.tx(2) + 14, f.ty(20) - 8}, 20, 12, paletteColor(0).darker(115)) >
                3);
    }

    void benchPngIsWrittenWholeOrNotAtAll() {
        QTemporaryDir dir;
        PlotSpec s;
        s.title = "empty";
        s.width = 300;
        s.height = 200;
        const std::string path = QDir(dir.path()).filePath("plot.png").toStdString();
        const Status st = writePlotPng(path, s);
        QVERIFY2(st.isOk(), st.message().c_str());
        QImage back(QString::fromStdString(path));
        QCOMPARE(back.size(), QSize(300, 200));
        QCOMPARE(QDir(dir.path()).entryList(QDir::Files), QStringList{"plot.png"}); // no temp left
        const std::string bad = QDir(dir.path()).filePath("no/such/dir/plot.png").toStdString();
        const Status e = writePlotPng(bad, s);
        QVERIFY(!e.isOk());
        QVERIFY2(e.message().find("plot.png") != std::string::npos, e.message().c_str());
    }
};

QTEST_MAIN(TestPlotRender)
#include "test_plot_render.moc"
