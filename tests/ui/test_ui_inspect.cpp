// Looking closely at a data set (issue 15's last items), on the offscreen platform: a tile's
// coefficients drawn over the light dome as a map (each light's pixel in its coefficient's
// colour), the tile grid toggled from the View menu and the panels (remembered), the Lights
// table flagging a light outside the captured directions, the eigenimage and tile views
// following the preview's zoom and pan, the rank map under the default profile, and a window
// asked for at 1024 x 700 keeping that size.
#include "main_window.h"
#include "models/lights_model.h"
#include "models/tile_model.h"
#include "panels/eigen/eigen_panel.h"
#include "panels/lights/lights_panel.h"
#include "panels/preview/preview_overlay.h"
#include "panels/preview/preview_panel.h"
#include "panels/settings/settings_panel.h"
#include "panels/tiles/tile_panel.h"
#include "session/studio_session.h"
#include "support/test_support.h"
#include "util/app_settings.h"
#include "util/color_maps.h"
#include "widgets/coefficient_map.h"
#include "widgets/image_view.h"

#include "relume/color.h"

#include <QAction>
#include <QComboBox>
#include <QDockWidget>
#include <QIcon>
#include <QTableView>
#include <QToolButton>
#include <QtTest>

#include <algorithm>
#include <cmath>
#include <numbers>

using namespace relume::ui;

namespace {

Eigen::Vector3d fromAngles(double elevationDeg, double azimuthDeg) {
    const double e = elevationDeg * std::numbers::pi / 180, a = azimuthDeg * std::numbers::pi / 180;
    return {std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e)};
}

// Pixels of `img` that differ between two grabs in the columns around widget x.
int changedAround(const QImage& a, const QImage& b, double x, int y0, int y1) {
    int n = 0;
    for (int cx = int(std::floor(x)) - 1; cx <= int(std::floor(x)) + 1; ++cx)
        for (int y = y0; y < y1; ++y)
            if (cx >= 0 && cx < a.width() && y >= 0 && y < a.height() &&
                a.pixel(cx, y) != b.pixel(cx, y))
                ++n;
    return n;
}

} // namespace

class InspectTest : public QObject {
    Q_OBJECT
    std::shared_ptr<const relume::DataSet> data_;

    std::unique_ptr<MainWindow> openWindow(int k = 4) {
        auto w = std::make_unique<MainWindow>();
        w->setQuiet(true);
        w->session()->setSweepsEnabled(false);
        w->session()->setRequestedSettings(test::quickSettings(k));
        w->session()->setRequestedGoal(RateGoal{});
        w->settingsPanel()->setRateGoal(RateGoal{});
        w->resize(1440, 900);
        w->show();
        w->resetLayout();
        w->session()->openDataSet(data_, QStringLiteral("inspect"));
        return w;
    }

private slots:
    void initTestCase() {
        test::setTestApplicationNames();
        QCOMPARE(QGuiApplication::platformName(), QStringLiteral("offscreen"));
        data_ = test::tinyData(96, 64, 5, 8);
    }

    // ---- 1. Coefficients over the light dome ---------------------------------------------

    void theMapColoursEachLightByItsCoefficient() {
        // Scattered lights, as a dome or a handheld light gives them, with signed values.
        std::vector<Eigen::Vector3d> dirs;
        std::vector<double> values;
        const double el[] = {20, 35, 50, 65, 80};
        for (int i = 0; i < 25; ++i) {
            dirs.push_back(fromAngles(el[i % 5] + (i * 7 % 5), i * 47.0 + (i % 3) * 9.0));
            values.push_back(std::sin(i * 1.3) * (i % 4 == 0 ? 3.0 : 1.0));
        }
        CoefficientMap map;
        map.setValues(dirs, values, QStringLiteral("a1 of tile (0, 0)"));
        map.resize(320, 340);
        map.show();
        QVERIFY(QTest::qWaitForWindowExposed(&map));
        const QImage shot = map.grab().toImage();
        QCOMPARE(shot.size(), map.size());
        const double top = *std::max_element(values.begin(), values.end(), [](double a, double b) {
            return std::abs(a) < std::abs(b);
        });
        QCOMPARE(map.scale(), std::abs(top));
        for (size_t i = 0; i < dirs.size(); ++i) {
            const QPointF at = map.pointOf(dirs[i]);
            const QRgb px = shot.pixel(int(std::floor(at.x())), int(std::floor(at.y())));
            QVERIFY2(
                px == map.colorOf(values[i]),
                qPrintable(QStringLiteral("light %1 at %2,%3: %4, want %5")
                               .arg(i)
                               .arg(at.x())
                               .arg(at.y())
                               .arg(QColor(px).name(), QColor(map.colorOf(values[i])).name())));
            // The sign reads off the colour: red positive, blue negative; its size as saturation.
            if (values[i] > 0.2 * map.scale())
                QVERIFY(qRed(px) > qBlue(px) + 20);
            if (values[i] < -0.2 * map.scale())
                QVERIFY(qBlue(px) > qRed(px) + 20);
            QCOMPARE(map.sampleAt(at), int(i));
        }
        // The biggest |value| is the most saturated colour of the scale's end.
        QCOMPARE(map.colorOf(map.scale()), signedColor(1.0f));
        QCOMPARE(map.colorOf(-map.scale()), signedColor(-1.0f));
        // Far from every light (the opposite side of the rim from a cluster): not filled.
        CoefficientMap one;
        one.setValues({fromAngles(60, 0), fromAngles(62, 10), fromAngles(58, 20)}, {1, -1, 0.5},
                      QString());
        one.resize(200, 220);
        QCOMPARE(one.sampleAt(one.pointOf(fromAngles(10, 200))), -1);
        QCOMPARE(one.sampleAt(one.pointOf(fromAngles(61, 9))), 1);
    }

    void theTilePanelMapsTheSelectedTilesComponent() {
        auto w = openWindow(4);
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 60000);
        const relume::Model& m = *w->session()->current()->model;
        TilePanel* tiles = w->tilePanel();
        w->showView(QStringLiteral("tiles"));
        tiles->selectTile(5);
        CoefficientMap* map = tiles->coefficientMap();
        QCOMPARE(tiles->componentBox()->count(), m.components());
        for (int j : {0, 1}) {
            tiles->setComponent(j);
            QCOMPARE(int(map->values().size()), m.count);
            for (int i = 0; i < m.count; ++i)
                QCOMPARE(map->values()[size_t(i)], double(m.coefficient(i, j, 5)));
            QVERIFY2(map->title().startsWith(QStringLiteral("a%1 of tile (").arg(j + 1)),
                     qPrintable(map->title()));
        }
        // On screen: the pixel of the brightest light's direction is its coefficient's colour.
        QTRY_VERIFY_WITH_TIMEOUT(map->isVisible() && map->width() > 100, 5000);
        const QImage shot = map->grab().toImage();
        int checked = 0;
        for (int i = 0; i < m.count; ++i) {
            const QPointF at = map->pointOf(m.directions[size_t(i)]);
            if (map->sampleAt(at) != i)
                continue; // two grid lights on one pixel (the zenith ring)
            QCOMPARE(shot.pixel(int(std::floor(at.x())), int(std::floor(at.y()))),
                     map->colorOf(m.coefficient(i, 1, 5)));
            ++checked;
        }
        QVERIFY2(checked >= m.count / 2, qPrintable(QString::number(checked)));
        // Another tile: its own coefficients.
        tiles->selectTile(0);
        QCOMPARE(map->values()[3], double(m.coefficient(3, 1, 0)));
    }

    // ---- 2. The tile grid, toggled -------------------------------------------------------

    void theTileGridToggles() {
        auto w = openWindow(3);
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 60000);
        QAction* grid = w->tileGridAction();
        QVERIFY(grid && grid->isCheckable());
        grid->setChecked(true);
        TilePanel* tiles = w->tilePanel();
        tiles->setOverlay(TilePanel::Overlay::None);
        w->showView(QStringLiteral("tiles"));
        ImageView* view = tiles->imageView();
        QTRY_VERIFY_WITH_TIMEOUT(view->isVisible() && view->width() > 100, 5000);
        const int block = w->session()->current()->model->layout.block;
        QVERIFY(block * view->zoom() >= 6.0); // the grid is drawn at this zoom
        const double gx = view->imageToWidget(QPointF(block, 0)).x();
        const double cx = view->imageToWidget(QPointF(block / 2.0, 0)).x();
        // Rows inside the first row of tiles (no horizontal grid line).
        const int y0 = int(view->imageToWidget(QPointF(0, 2)).y());
        const int y1 = int(view->imageToWidget(QPointF(0, block - 2)).y());
        const QImage on = view->grab().toImage();
        grid->setChecked(false);
        QVERIFY(!tiles->gridShown());
        QVERIFY(!tiles->gridButton()->isChecked());
        QVERIFY(!w->eigenPanel()->gridShown());
        QVERIFY(!AppSettings::tileGridShown());
        const QImage off = view->grab().toImage();
        QVERIFY2(changedAround(on, off, gx, y0, y1) > (y1 - y0) / 2,
                 qPrintable(QString::number(changedAround(on, off, gx, y0, y1))));
        QCOMPARE(changedAround(on, off, cx, y0, y1), 0); // inside a tile: the image as it was
        // The panel's button: back on, the menu follows, and it is remembered.
        tiles->gridButton()->click();
        QVERIFY(grid->isChecked());
        QVERIFY(w->eigenPanel()->gridShown());
        QVERIFY(AppSettings::tileGridShown());
        QCOMPARE(changedAround(on, view->grab().toImage(), gx, y0, y1), 0);
        w->eigenPanel()->gridButton()->click();
        QVERIFY(!grid->isChecked());
        MainWindow again;
        QVERIFY(!again.tileGridAction()->isChecked());
        QVERIFY(!again.tilePanel()->gridShown());
        grid->setChecked(true);
    }

    // ---- 3. The rank map under the default profile ---------------------------------------

    void theRankMapShowsTheRdRanks() {
        auto w = openWindow(16); // 40 lights > 2k: no block keeps its samples
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 60000);
        const auto snap = w->session()->current();
        const relume::Model& m = *snap->model;
        QCOMPARE(snap->settings.profile, relume::Profile::Rd);
        TilePanel* tiles = w->tilePanel();
        tiles->setOverlay(TilePanel::Overlay::Rank);
        const QImage img = tiles->heatMapImage(TilePanel::Overlay::Rank);
        QCOMPARE(img.size(), QSize(m.layout.blocksX, m.layout.blocksY));
        int lo = 99, hi = -1;
        for (int t = 0; t < m.layout.count(); ++t) {
            QCOMPARE(img.pixel(t % m.layout.blocksX, t / m.layout.blocksX),
                     tiles->rankColor(m.rankOf(0, t)));
            lo = std::min(lo, m.rankOf(0, t));
            hi = std::max(hi, m.rankOf(0, t));
        }
        qInfo("rd ranks %d..%d of k %d", lo, hi, m.k);
        QVERIFY2(lo < hi, "the flat backdrop keeps fewer components than the objects");
        QVERIFY(tiles->rankColor(lo) != tiles->rankColor(hi));
        // The scale spans the ranks present: the highest is the scale's end, even far below k.
        QCOMPARE(tiles->rankScaleTop(), hi);
        QCOMPARE(tiles->rankColor(hi), heatColor(1.0f));
        QCOMPARE(tiles->rankColor(0), heatColor(0.0f));
        QVERIFY2(tiles->legendText().contains(QStringLiteral("of at most %1").arg(m.k)),
                 qPrintable(tiles->legendText()));
    }

    // ---- 4. The Lights table flags a light outside the captured directions ---------------

    void theLightsTableFlagsALightOutsideTheCapture() {
        auto w = openWindow(3);
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 60000);
        LightsModel* lights = w->lightsModel();
        auto* table = w->lightsPanel()->findChild<QTableView*>();
        QVERIFY(table);
        QCOMPARE(table->model(), lights);
        const auto& captured = w->session()->info().directions;
        lights->setDirection(0, captured[3]);
        const QModelIndex theta = lights->index(0, LightsModel::Theta);
        QVERIFY(lights->outsideReason(0).isEmpty());
        QVERIFY(lights->data(theta, Qt::DecorationRole).isNull());
        QVERIFY(
            !lights->data(theta, Qt::DisplayRole).toString().contains(QStringLiteral("outside")));
        // Near the horizon, under the lowest captured ring.
        lights->setDirection(0, Eigen::Vector3d(0.99, 0, 0.05));
        QVERIFY(!lights->outsideReason(0).isEmpty());
        QVERIFY2(
            lights->data(theta, Qt::DisplayRole).toString().endsWith(QStringLiteral("outside")),
            qPrintable(lights->data(theta, Qt::DisplayRole).toString()));
        QVERIFY(!lights->data(theta, Qt::DecorationRole).value<QIcon>().isNull());
        for (int c = 0; c < LightsModel::ColumnCount; ++c) {
            const QString tip = lights->data(lights->index(0, c), Qt::ToolTipRole).toString();
            QVERIFY2(tip.contains(QStringLiteral("Outside the captured directions")) &&
                         tip.contains(QStringLiteral("lowest captured")),
                     qPrintable(tip));
        }
        // A second light, inside: not flagged; the first one again as it comes back.
        relume::Light l;
        l.dir = captured[5];
        const int row = lights->addLight(l);
        QVERIFY(lights->outsideReason(row).isEmpty());
        QVERIFY(lights->data(lights->index(row, 0), Qt::ToolTipRole).isNull());
        lights->setDirection(0, captured[1]);
        QVERIFY(lights->data(theta, Qt::DecorationRole).isNull());
    }

    // The mean in the eigenimage and tile views: values coded in the stored (display) domain are
    // shown as they are, not put through the sRGB curve a second time.
    void theMeanInTheStoredDomainIsShownAsStored() {
        auto w = openWindow(3);
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 60000);
        const relume::Model& m = *w->session()->current()->model;
        QCOMPARE(int(m.domain), int(relume::CodedDomain::Stored));
        const QImage img = w->eigenPanel()->planeImage(0); // the mean's Y plane
        QCOMPARE(img.size(), QSize(m.layout.width, m.layout.height));
        int checked = 0, curveWouldDiffer = 0;
        for (int y = 0; y < m.layout.height; y += 3)
            for (int x = 0; x < m.layout.width; x += 3) {
                const float v = m.meanYcc[size_t(y) * m.layout.paddedWidth + x];
                const int want = int(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
                QCOMPARE(qGray(img.pixel(x, y)), want);
                ++checked;
                if (int(relume::linearToSrgb8(v)) != want)
                    ++curveWouldDiffer;
            }
        QVERIFY(checked > 100);
        QVERIFY2(curveWouldDiffer > checked / 4, "the scene's mean is too dark or bright to tell");
        // The tile panel's image of the mean, in colour, the same way.
        const QImage tiles = w->tilePanel()->imageView()->image();
        QCOMPARE(tiles.size(), img.size());
        for (int y = 1; y < m.layout.height; y += 7)
            for (int x = 1; x < m.layout.width; x += 7) {
                const float* rgb = m.meanRgb.data() + (size_t(y) * m.layout.paddedWidth + x) * 3;
                const QRgb px = tiles.pixel(x, y);
                const int got[3] = {qRed(px), qGreen(px), qBlue(px)};
                for (int c = 0; c < 3; ++c)
                    QCOMPARE(got[c], int(std::lround(std::clamp(rgb[c], 0.0f, 1.0f) * 255.0f)));
            }
    }

    // ---- 5. The eigenimage and tile views follow the preview -----------------------------

    void theViewsFollowThePreviewsZoomAndPan() {
        auto w = openWindow(3);
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 60000);
        PreviewPanel* p = w->previewPanel();
        PreviewOverlay* o = p->overlay();
        QVERIFY(o);
        ImageView* eigen = w->eigenPanel()->imageView();
        ImageView* tiles = w->tilePanel()->imageView();
        w->showView(QStringLiteral("eigen"));
        QTRY_VERIFY_WITH_TIMEOUT(eigen->isVisible() && eigen->width() > 100, 5000);
        // Zoom the preview in about a point right of the centre (the wheel, as the user does).
        const QPointF at(o->width() * 0.65, o->height() * 0.4);
        QWheelEvent wheel(at, o->mapToGlobal(at), QPoint(), QPoint(0, 360), Qt::NoButton,
                          Qt::NoModifier, Qt::NoScrollPhase, false);
        QCoreApplication::sendEvent(o, &wheel);
        QVERIFY(!p->view().fit());
        QRectF shown = p->visibleImageRect();
        QVERIFY(!shown.isEmpty());
        const QSize image(w->session()->current()->model->layout.width,
                          w->session()->current()->model->layout.height);
        QVERIFY2(shown.width() < image.width(), "the preview shows part of the image");
        auto matches = [&](ImageView* v) {
            const QRectF r = v->visibleImageRect();
            const bool centre = std::abs(r.center().x() - shown.center().x()) < 0.75 &&
                                std::abs(r.center().y() - shown.center().y()) < 0.75;
            // All the preview shows, and one side exactly (the view's aspect ratio differs).
            const bool contains = r.adjusted(-0.5, -0.5, 0.5, 0.5).contains(shown);
            const bool side = std::abs(r.width() - shown.width()) < 0.75 ||
                              std::abs(r.height() - shown.height()) < 0.75;
            if (!(centre && contains && side))
                qWarning("view %g,%g %gx%g; preview %g,%g %gx%g", r.x(), r.y(), r.width(),
                         r.height(), shown.x(), shown.y(), shown.width(), shown.height());
            return centre && contains && side;
        };
        QVERIFY(eigen->following());
        QVERIFY(matches(eigen));
        w->showView(QStringLiteral("tiles"));
        QTRY_VERIFY_WITH_TIMEOUT(tiles->isVisible() && tiles->width() > 100, 5000);
        QTRY_VERIFY_WITH_TIMEOUT(matches(tiles), 3000);
        // Pan the preview (middle drag): they follow.
        const QPointF from(o->width() / 2.0, o->height() / 2.0), to = from + QPointF(-60, 25);
        QTest::mousePress(o, Qt::MiddleButton, {}, from.toPoint());
        QMouseEvent move(QEvent::MouseMove, to, o->mapToGlobal(to), Qt::NoButton, Qt::MiddleButton,
                         Qt::NoModifier);
        QCoreApplication::sendEvent(o, &move);
        QTest::mouseRelease(o, Qt::MiddleButton, {}, to.toPoint());
        const QRectF panned = p->visibleImageRect();
        QVERIFY(std::abs(panned.center().x() - shown.center().x()) > 1.0);
        shown = panned;
        QVERIFY(matches(tiles));
        w->showView(QStringLiteral("eigen"));
        QTRY_VERIFY_WITH_TIMEOUT(matches(eigen), 3000);
        // Back to fit: the views fit too.
        p->setView(PreviewView{});
        QVERIFY(!eigen->following());
        QVERIFY(!tiles->following());
        QVERIFY(eigen->visibleImageRect().contains(QRectF(0, 0, image.width(), image.height())));
    }

    // ---- 6. The window keeps the size asked for ------------------------------------------

    void aWindowOf1024x700KeepsItsSize() {
        auto w = openWindow(3);
        w->resize(1024, 700);
        w->resetLayout();
        QTRY_VERIFY_WITH_TIMEOUT(w->ready(), 60000);
        QTest::qWait(100);
        if (w->size() != QSize(1024, 700)) { // what asks for the width
            for (auto* d : w->findChildren<QDockWidget*>())
                qInfo("%s: %dx%d, minimum %dx%d", qPrintable(d->objectName()), d->width(),
                      d->height(), d->minimumSizeHint().width(), d->minimumSizeHint().height());
            QWidget* c = w->centralWidget();
            qInfo("central: minimum %dx%d", c->minimumSizeHint().width(),
                  c->minimumSizeHint().height());
            for (auto* k : w->previewPanel()->findChildren<QWidget*>())
                if (k->minimumSizeHint().width() > 300)
                    qInfo("  %s %s: min %dx%d", k->metaObject()->className(),
                          qPrintable(k->objectName()), k->minimumSizeHint().width(),
                          k->minimumSizeHint().height());
        }
        QVERIFY2(w->minimumSizeHint().width() <= 1024,
                 qPrintable(QString::number(w->minimumSizeHint().width())));
        QCOMPARE(w->size(), QSize(1024, 700));
    }
};

QTEST_MAIN(InspectTest)
#include "test_ui_inspect.moc"
