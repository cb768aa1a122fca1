// The window at 1366 x 768, 1440 x 900 and 1920 x 1080 (the default layout for that size), with
// a data set open, under both profiles and in target mode: no visible control reaches outside
// its parent's visible area or is squeezed below its minimum size, the compression controls fit
// without a scroll bar, the light dome stays at least 200 px across, and the eigenimage table's
// column headers fit their columns. Runs under Xvfb (ctest) and saves layout_WxH*.png to look
// at.
#include "main_window.h"
#include "panels/lights/lights_panel.h"
#include "panels/preview/preview_panel.h"
#include "panels/settings/settings_panel.h"
#include "panels/tiles/tile_panel.h"
#include "session/studio_session.h"
#include "support/test_support.h"
#include "widgets/light_dome.h"

#include <QAbstractButton>
#include <QAbstractScrollArea>
#include <QAbstractSlider>
#include <QComboBox>
#include <QDir>
#include <QDockWidget>
#include <QHeaderView>
#include <QLabel>
#include <QLineEdit>
#include <QScrollArea>
#include <QScrollBar>
#include <QSpinBox>
#include <QTabBar>
#include <QTableView>
#include <QtTest>

using namespace relume::ui;

namespace {

QString describe(const QWidget* w) {
    QString path;
    for (const QWidget* p = w; p; p = p->parentWidget()) {
        QString n = QString::fromLatin1(p->metaObject()->className());
        if (!p->objectName().isEmpty())
            n += QStringLiteral("#") + p->objectName();
        if (auto* l = qobject_cast<const QLabel*>(p); l && !l->text().isEmpty())
            n += QStringLiteral("'") + l->text().left(30) + QStringLiteral("'");
        if (auto* b = qobject_cast<const QAbstractButton*>(p); b && !b->text().isEmpty())
            n += QStringLiteral("'") + b->text().left(30) + QStringLiteral("'");
        path = path.isEmpty() ? n : n + QStringLiteral(" > ") + path;
        if (p->isWindow())
            break;
    }
    return path;
}

bool isControl(const QWidget* w) {
    return qobject_cast<const QAbstractButton*>(w) || qobject_cast<const QComboBox*>(w) ||
           qobject_cast<const QAbstractSlider*>(w) || qobject_cast<const QAbstractSpinBox*>(w) ||
           qobject_cast<const QLineEdit*>(w) || qobject_cast<const QLabel*>(w);
}

// Widgets whose children move inside a viewport or are drawn by their parent's style.
bool skipChildren(const QWidget* w) {
    return qobject_cast<const QAbstractScrollArea*>(w) != nullptr ||
           qobject_cast<const QTabBar*>(w) != nullptr ||
           qobject_cast<const QAbstractSpinBox*>(w) != nullptr ||
           qobject_cast<const QComboBox*>(w) != nullptr;
}

void collectClipped(QWidget* parent, QWidget* root, QStringList& out) {
    for (QObject* o : parent->children()) {
        auto* w = qobject_cast<QWidget*>(o);
        if (!w || w->isWindow() || !w->isVisibleTo(root) || w->size().isEmpty())
            continue;
        const QRect g = w->geometry();
        // A dock tabbed behind another is parked off screen by QMainWindow: not shown.
        if (qobject_cast<QDockWidget*>(w) && !g.intersects(parent->rect()))
            continue;
        // The dock title's float and close buttons are drawn by the style at its own size.
        if (w->inherits("QDockWidgetTitleButton"))
            continue;
        if (!parent->rect().adjusted(-1, -1, 1, 1).contains(g))
            out << QStringLiteral("%1: %2,%3 %4x%5 outside its parent %6x%7")
                       .arg(describe(w))
                       .arg(g.x())
                       .arg(g.y())
                       .arg(g.width())
                       .arg(g.height())
                       .arg(parent->width())
                       .arg(parent->height());
        if (isControl(w)) {
            const QSize min = w->minimumSizeHint();
            auto* label = qobject_cast<QLabel*>(w);
            const bool elastic =
                label && (label->wordWrap() || label->text().isEmpty() ||
                          label->sizePolicy().horizontalPolicy() == QSizePolicy::Ignored);
            if (!elastic && min.isValid() &&
                (w->width() + 1 < min.width() || w->height() + 1 < min.height()))
                out << QStringLiteral("%1: %2x%3 squeezed below its minimum %4x%5")
                           .arg(describe(w))
                           .arg(w->width())
                           .arg(w->height())
                           .arg(min.width())
                           .arg(min.height());
        }
        if (!skipChildren(w))
            collectClipped(w, root, out);
    }
}

} // namespace

class LayoutTest : public QObject {
    Q_OBJECT
    std::shared_ptr<const relume::DataSet> data_;

    void check(QSize size, const relume::EncodeSettings& settings, const RateGoal& goal,
               const QString& tag) {
        MainWindow w;
        w.setQuiet(true);
        w.session()->setSweepsEnabled(false);
        w.session()->setRequestedSettings(settings);
        w.session()->setRequestedGoal(goal);
        w.settingsPanel()->setSettings(settings);
        w.settingsPanel()->setRateGoal(goal);
        w.resize(size);
        w.show();
        QVERIFY(QTest::qWaitForWindowExposed(&w));
        w.resetLayout();
        if (qEnvironmentVariableIsSet("RELUME_DEBUG_LAYOUT"))
            qInfo("after the layout: %dx%d", w.width(), w.height());
        w.session()->openDataSet(data_, QStringLiteral("layout"));
        QTRY_VERIFY_WITH_TIMEOUT(w.ready(), 60000);
        QTest::qWait(200); // docks settle
        // The Compression dock is fitted to its contents once they are laid out, which under a
        // loaded machine can come after the first 200 ms: wait for it (at most 5 s) before
        // judging the layout.
        if (auto* dock = w.findChild<QDockWidget*>(QStringLiteral("dock_settings")))
            if (auto* area = qobject_cast<QScrollArea*>(dock->widget()))
                QTRY_VERIFY_WITH_TIMEOUT(!area->verticalScrollBar()->isVisible(), 5000);
        if (qEnvironmentVariableIsSet("RELUME_DEBUG_LAYOUT"))
            for (auto* d : w.findChildren<QDockWidget*>())
                qInfo("%s: %dx%d, minimum %dx%d", qPrintable(d->objectName()), d->width(),
                      d->height(), d->minimumSizeHint().width(), d->minimumSizeHint().height());
        if (qEnvironmentVariableIsSet("RELUME_DEBUG_LAYOUT")) {
            QWidget* c = w.centralWidget();
            qInfo("central: %dx%d, minimum %dx%d; window minimum %dx%d", c->width(), c->height(),
                  c->minimumSizeHint().width(), c->minimumSizeHint().height(),
                  w.minimumSizeHint().width(), w.minimumSizeHint().height());
            for (auto* k : w.previewPanel()->findChildren<QWidget*>(Qt::FindDirectChildrenOnly))
                qInfo("  %s %s: min %dx%d", k->metaObject()->className(),
                      qPrintable(k->objectName()), k->minimumSizeHint().width(),
                      k->minimumSizeHint().height());
        }
        QCOMPARE(w.size(), size);

        const QImage shot = w.grab().toImage();
        const QString path = QDir::current().filePath(
            QStringLiteral("layout_%1x%2_%3.png").arg(size.width()).arg(size.height()).arg(tag));
        QVERIFY(shot.save(path));
        qInfo("screenshot %s", qPrintable(path));

        QStringList clipped;
        collectClipped(&w, &w, clipped);
        QVERIFY2(clipped.isEmpty(), qPrintable(clipped.join(QLatin1Char('\n'))));

        // The compression controls fit: no vertical scroll bar.
        auto* settingsDock = w.findChild<QDockWidget*>(QStringLiteral("dock_settings"));
        QVERIFY(settingsDock);
        auto* scroll = qobject_cast<QScrollArea*>(settingsDock->widget());
        QVERIFY(scroll);
        QVERIFY2(!scroll->verticalScrollBar()->isVisible(),
                 qPrintable(QStringLiteral("Compression dock scrolls: %1 of %2 px shown")
                                .arg(scroll->viewport()->height())
                                .arg(scroll->widget()->height())));

        // The dome stays usable.
        LightDome* dome = w.lightsPanel()->dome();
        QVERIFY(dome->isVisible());
        QVERIFY2(dome->width() >= 200 && dome->height() >= 200,
                 qPrintable(QStringLiteral("dome %1 x %2").arg(dome->width()).arg(dome->height())));

        // The eigenimage table's headers fit their columns.
        w.showView(QStringLiteral("eigen"));
        QTest::qWait(50);
        auto* eigenDock = w.findChild<QDockWidget*>(QStringLiteral("dock_eigen"));
        QVERIFY(eigenDock);
        auto* table = eigenDock->findChild<QTableView*>();
        QVERIFY(table);
        QHeaderView* header = table->horizontalHeader();
        const QFontMetrics fm(header->font());
        for (int c = 0; c < header->count(); ++c) {
            if (header->isSectionHidden(c))
                continue;
            const QString text = table->model()->headerData(c, Qt::Horizontal).toString();
            const int need = fm.horizontalAdvance(text) + 8;
            QVERIFY2(header->sectionSize(c) >= need,
                     qPrintable(QStringLiteral("column '%1': %2 px, its header needs %3")
                                    .arg(text)
                                    .arg(header->sectionSize(c))
                                    .arg(need)));
        }
        // The columns are all on screen (no horizontal scrolling of the table).
        QVERIFY2(header->length() <= table->viewport()->width() + 1,
                 qPrintable(QStringLiteral("eigen table %1 px wide in %2")
                                .arg(header->length())
                                .arg(table->viewport()->width())));

        // The Tiles panel fits its dock's width, the rank map's legend included (it scrolled
        // sideways at 1366x768, the legend cut at the dock's edge).
        w.showView(QStringLiteral("tiles"));
        auto* tilePanel = w.findChild<TilePanel*>();
        QVERIFY(tilePanel);
        tilePanel->setOverlay(TilePanel::Overlay::Rank);
        auto* tilesDock = w.findChild<QDockWidget*>(QStringLiteral("dock_tiles"));
        QVERIFY(tilesDock);
        auto* tilesScroll = qobject_cast<QScrollArea*>(tilesDock->widget());
        QVERIFY(tilesScroll);
        QTest::qWait(100);
        QVERIFY2(!tilesScroll->horizontalScrollBar()->isVisible(),
                 qPrintable(QStringLiteral("Tiles panel %1 px wide in a %2 px dock")
                                .arg(tilesScroll->widget()->width())
                                .arg(tilesScroll->viewport()->width())));
    }

private slots:
    void initTestCase() {
        test::setTestApplicationNames();
        data_ = test::tinyData(96, 64, 5, 8);
    }

    void sizes_data() {
        QTest::addColumn<QSize>("size");
        QTest::addColumn<bool>("paper");
        QTest::addColumn<bool>("target");
        for (QSize s : {QSize(1366, 768), QSize(1440, 900), QSize(1920, 1080)}) {
            const QString n = QStringLiteral("%1x%2").arg(s.width()).arg(s.height());
            QTest::newRow(qPrintable(n + QStringLiteral(" rd"))) << s << false << false;
            QTest::newRow(qPrintable(n + QStringLiteral(" paper target"))) << s << true << true;
        }
    }

    void sizes() {
        QFETCH(QSize, size);
        QFETCH(bool, paper);
        QFETCH(bool, target);
        RateGoal goal;
        if (target) {
            goal.mode = RateMode::TargetPsnr;
            goal.psnr = 30.0;
        }
        check(size, paper ? test::paperSettings(3) : test::quickSettings(3), goal,
              QStringLiteral("%1%2").arg(paper ? QStringLiteral("paper") : QStringLiteral("rd"),
                                         target ? QStringLiteral("_target") : QString()));
    }
};

QTEST_MAIN(LayoutTest)
#include "test_ui_layout.moc"
