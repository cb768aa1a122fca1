// Every item model of the studio under QAbstractItemModelTester, plus what each one must say.
#include "models/history_model.h"
#include "models/lights_model.h"
#include "models/plane_model.h"
#include "models/settings_columns.h"
#include "models/stats_model.h"
#include "models/sweep_model.h"
#include "models/tile_model.h"
#include "panels/settings/settings_panel.h"
#include "session/snapshot_builder.h"
#include "support/test_support.h"
#include "util/format.h"

#include "relume/light_grid.h"
#include "relume/metrics.h"

#include <QAbstractItemModelTester>
#include <QComboBox>
#include <QtTest>

#include <cmath>

using namespace relume::ui;

class ModelsTest : public QObject {
    Q_OBJECT
    std::shared_ptr<const relume::DataSet> data_;
    SnapshotPtr mixed_, separated_; // profile paper (separated colour is paper's only)
    SnapshotPtr rd_;                // the default profile
    DataInfo info_;

    static QAbstractItemModelTester* tester(QAbstractItemModel* m) {
        return new QAbstractItemModelTester(
            m, QAbstractItemModelTester::FailureReportingMode::QtTest, m);
    }

private slots:
    void initTestCase() {
        test::setTestApplicationNames();
        data_ = test::tinyData();
        mixed_ = test::encodeSnapshot(*data_, test::paperSettings(3));
        auto sep = test::paperSettings(2);
        sep.color = relume::ColorMode::Separated;
        separated_ = test::encodeSnapshot(*data_, sep);
        rd_ = test::encodeSnapshot(*data_, test::quickSettings(3));
        QVERIFY(mixed_ && separated_ && rd_);
        QVERIFY(rd_->evaluated());
        QVERIFY(mixed_->evaluated());
        info_ = describeDataSet(*data_, QStringLiteral("sample"), 0.0);
    }

    void statsModel() {
        StatsModel m;
        tester(&m);
        QCOMPARE(m.rowCount(), 0);
        m.setData(info_, mixed_);
        QVERIFY(m.rowCount() > 10);
        QCOMPARE(m.columnCount(), 2);
        QCOMPARE(m.value(QStringLiteral("PSNR")), formatDb(mixed_->psnr()));
        QCOMPARE(m.value(QStringLiteral("Bundle size")), formatBytes(mixed_->stats().bundleBytes));
        QCOMPARE(m.value(QStringLiteral("Ratio")), formatRatio(mixed_->stats().ratio));
        // Paper: the rates coded, the profile and its domain.
        QVERIFY2(m.value(QStringLiteral("Codec")).startsWith(QStringLiteral("Profile paper")),
                 qPrintable(m.value(QStringLiteral("Codec"))));
        QVERIFY(m.value(QStringLiteral("Rates coded")).startsWith(QStringLiteral("R_B ")));
        // An in-memory stack has no files: no ratio against them.
        QVERIFY(m.value(QStringLiteral("Input files")).isEmpty());
        QVERIFY(m.value(QStringLiteral("Ratio to files")).isEmpty());
        m.setData(info_, nullptr);
        QVERIFY(m.value(QStringLiteral("PSNR")).isEmpty());
        m.clear();
        QCOMPARE(m.rowCount(), 0);
    }

    void statsModelUnderRd() {
        StatsModel m;
        tester(&m);
        m.setData(info_, rd_);
        // The quality and the coded domain instead of rates the profile does not use.
        QCOMPARE(m.value(QStringLiteral("Codec")),
                 QStringLiteral("Profile rd, quality 38.0 dB, stored domain"));
        QVERIFY(m.value(QStringLiteral("Rates coded")).isEmpty());
        QVERIFY(m.value(QStringLiteral("Settings")).contains(QStringLiteral("quality = 38.0 dB")));
        QVERIFY(!m.value(QStringLiteral("Settings")).contains(QStringLiteral("R_B")));
        QCOMPARE(m.value(QStringLiteral("Ratio")), formatRatio(rd_->stats().ratio));
        // Against the input files: 5 times the bundle, then half of it.
        const uint64_t bundle = rd_->stats().bundleBytes;
        DataInfo files = info_;
        files.fileBytes = bundle * 5;
        m.setData(files, rd_);
        QCOMPARE(m.value(QStringLiteral("Input files")), formatBytes(bundle * 5));
        QCOMPARE(m.value(QStringLiteral("Ratio to files")),
                 QStringLiteral("5.0:1 against the input files"));
        files.fileBytes = bundle / 2;
        m.setData(files, rd_);
        const QString worse = m.value(QStringLiteral("Ratio to files"));
        QVERIFY2(worse.startsWith(QStringLiteral("0.5:1")) &&
                     worse.contains(QStringLiteral("not smaller than the input files")),
                 qPrintable(worse));
    }

    void tileModel() {
        TileModel m;
        tester(&m);
        QCOMPARE(m.rowCount(), 0);
        m.setSnapshot(mixed_);
        const auto& L = mixed_->model->layout;
        QCOMPARE(m.rowCount(), L.count()); // 48 x 32 at 16: 3 x 2 tiles
        QCOMPARE(m.rowCount(), 6);
        const auto& mse = mixed_->stats().metrics.msePerTile;
        for (int t = 0; t < m.rowCount(); ++t) {
            QCOMPARE(m.tilePsnr(t), relume::psnrFromMse(mse[size_t(t)]));
            QVERIFY(m.captured(t) >= 0.0 && m.captured(t) <= 1.0);
            QVERIFY(m.tileK(t) >= 1 && m.tileK(t) <= 3);
            QVERIFY(std::isfinite(m.tileBytes(t)) && m.tileBytes(t) > 0);
            QCOMPARE(m.data(m.index(t, TileModel::Psnr), TileModel::SortRole).toDouble(),
                     m.tilePsnr(t));
        }
        QCOMPARE(m.data(m.index(4, TileModel::Position)).toString(), QStringLiteral("16, 16"));
        QCOMPARE(m.tilePsnr(-1), 0.0);
        QCOMPARE(m.tilePsnr(99), 0.0);
        m.setSnapshot(nullptr);
        QCOMPARE(m.rowCount(), 0);
    }

    void planeModelMixed() {
        PlaneModel m;
        tester(&m);
        m.setSnapshot(mixed_);
        QCOMPARE(m.rowCount(), 3 + 3 * 3); // mean Y Cr Cb + 3 components x 3 channels
        QVERIFY(m.plane(0)->mean);
        QCOMPARE(m.rowOf(-1, 2), 2);
        const int row = m.rowOf(1, 0);
        QVERIFY(row > 2);
        QCOMPARE(m.plane(row)->comp, 1);
        // Energies fall with the order within a channel (singular values are sorted).
        QVERIFY(m.plane(m.rowOf(0, 0))->energy >= m.plane(m.rowOf(2, 0))->energy);
        // Shares of a channel add up to 100 %.
        double share = 0;
        for (int r = 0; r < m.rowCount(); ++r)
            if (!m.plane(r)->mean && m.plane(r)->channel == 0)
                share += m.data(m.index(r, PlaneModel::Share)).toString().remove(" %").toDouble();
        QVERIFY(std::abs(share - 100.0) < 0.5);
        QVERIFY(m.plane(99) == nullptr);
    }

    void planeModelUnderRd() {
        PlaneModel m;
        tester(&m);
        m.setSnapshot(rd_);
        QCOMPARE(m.rowCount(), 3 + 3 * 3);
        // Rd's eigenimages are unit vectors; the energies still weigh them by s_j per tile, so
        // they fall with the order as under paper.
        QVERIFY(m.plane(m.rowOf(0, 0))->energy > m.plane(m.rowOf(2, 0))->energy);
        double unit = 0; // what a unit-vector plane sums to: about the tiles that keep it
        const size_t ps = rd_->model->planeSize();
        for (size_t i = 0; i < ps; ++i)
            unit += double(rd_->model->eigenYcc[i]) * rd_->model->eigenYcc[i];
        QVERIFY(m.plane(m.rowOf(0, 0))->energy > 2 * unit);
        QCOMPARE(m.plane(0)->rate, 0.0); // rd codes no per-plane rate
    }

    void planeModelSeparated() {
        PlaneModel m;
        tester(&m);
        m.setSnapshot(separated_);
        // k = 2 per channel: 6 components, each with one non-zero channel.
        QCOMPARE(separated_->model->components(), 6);
        QCOMPARE(m.rowCount(), 3 + 6);
        QCOMPARE(m.plane(m.rowOf(2, 1))->channel, 1); // component 2 is the first Cr one
        QCOMPARE(m.rowOf(2, 0), -1);
    }

    void lightsModel() {
        LightsModel m;
        tester(&m);
        relume::Light l;
        l.dir = Eigen::Vector3d(0, 0, 1);
        QCOMPARE(m.addLight(l), 0);
        QCOMPARE(m.rowCount(), 1);
        // Theta / phi edits round-trip through the direction.
        QVERIFY(m.setData(m.index(0, LightsModel::Theta), 60.0));
        QVERIFY(m.setData(m.index(0, LightsModel::Phi), 90.0));
        double t = 0, p = 0;
        relume::directionToAngles(m.lights()[0].dir, t, p);
        QVERIFY(std::abs(t * 180 / M_PI - 60.0) < 1e-6);
        QVERIFY(std::abs(p * 180 / M_PI - 90.0) < 1e-6);
        QVERIFY(std::abs(m.lights()[0].dir.norm() - 1.0) < 1e-9);
        // Below the horizon is clamped onto it; junk is refused.
        m.setDirection(0, Eigen::Vector3d(1, 0, -1));
        QVERIFY(m.lights()[0].dir.z() >= 0);
        QVERIFY(!m.setData(m.index(0, LightsModel::Intensity), QStringLiteral("bright")));
        QVERIFY(m.setData(m.index(0, LightsModel::Intensity), 1e9));
        QCOMPARE(m.lights()[0].intensity, 100.0);
        m.setDirection(0, Eigen::Vector3d(NAN, 0, 1));
        QVERIFY(m.lights()[0].dir.allFinite());
        QVERIFY(m.setData(m.index(0, LightsModel::Colour), QColor(255, 0, 0)));
        QCOMPARE(m.lights()[0].color, Eigen::Vector3d(1, 0, 0));
        for (int i = 1; i < LightsModel::kMaxLights; ++i)
            QCOMPARE(m.addLight(l), i);
        QCOMPARE(m.addLight(l), -1);
        QVERIFY(m.removeLight(3));
        QVERIFY(!m.removeLight(99));
        QCOMPARE(m.rowCount(), LightsModel::kMaxLights - 1);
        m.setLights({});
        QCOMPARE(m.rowCount(), 0);
    }

    void sweepModel() {
        SweepModel m;
        tester(&m);
        auto base = test::paperSettings(4);
        for (double rb : {4.0, 1.0, 2.0}) {
            SweepPoint p;
            p.settings = base;
            p.settings.rates.eigen = rb;
            p.psnr = 20 + rb;
            m.addPoint(p);
        }
        SweepPoint other; // differs in R_A too: not on the R_B curve through `base`
        other.settings = base;
        other.settings.rates.eigen = 5.0;
        other.settings.rates.coeff = 7.0;
        m.addPoint(other);
        QCOMPARE(m.rowCount(), 4);
        auto along = m.along(SweepAxis::RateEigen, base);
        QCOMPARE(int(along.size()), 3);
        QCOMPARE(along[0].value, 1.0);
        QCOMPARE(along[2].value, 4.0);
        QCOMPARE(int(m.along(SweepAxis::K, base).size()), 0); // none has base's R_B = 3
        // The same settings again replace the point.
        SweepPoint again;
        again.settings = base;
        again.settings.rates.eigen = 1.0;
        again.psnr = 30;
        m.addPoint(again);
        QCOMPARE(m.rowCount(), 4);
        QCOMPARE(m.along(SweepAxis::RateEigen, base)[0].psnr, 30.0);
        QVERIFY(m.contains(again.settings));
        m.clear();
        QCOMPARE(m.rowCount(), 0);
    }

    void sweepModelUnderRd() {
        SweepModel m;
        tester(&m);
        const auto base = test::quickSettings(4);
        for (double q : {44.0, 30.0, 38.0}) {
            SweepPoint p;
            p.settings = base;
            p.settings.quality = q;
            p.psnr = q - 4;
            m.addPoint(p);
        }
        QCOMPARE(m.rowCount(), 3);
        const auto along = m.along(SweepAxis::Quality, base);
        QCOMPARE(int(along.size()), 3);
        QCOMPARE(along[0].value, 30.0);
        QCOMPARE(along[2].value, 44.0);
        // The rates do nothing under rd: a point that differs only in them is the same point.
        SweepPoint same;
        same.settings = base;
        same.settings.quality = 30.0;
        same.settings.rates.eigen = 7.0;
        same.psnr = 27;
        m.addPoint(same);
        QCOMPARE(m.rowCount(), 3);
        QCOMPARE(m.along(SweepAxis::Quality, base)[0].psnr, 27.0);
        // The same knobs under paper are another setting.
        SweepPoint paper;
        paper.settings = base;
        paper.settings.profile = relume::Profile::Paper;
        m.addPoint(paper);
        QCOMPARE(m.rowCount(), 4);
        QCOMPARE(int(m.along(SweepAxis::Quality, base).size()), 3);
    }

    void historyModel() {
        HistoryModel m;
        tester(&m);
        const HistoryEntry a = historyEntryOf(*mixed_);
        HistoryEntry b = a;
        b.settings.k = 7;
        m.add(a);
        m.add(b);
        QCOMPARE(m.rowCount(), 2);
        QCOMPARE(m.latestRow(), 1);
        HistoryEntry a2 = a;
        a2.psnr = 12.5;
        m.add(a2); // the same setting tried again: its row is updated
        QCOMPARE(m.rowCount(), 2);
        QCOMPARE(m.latestRow(), 0);
        QCOMPARE(m.data(m.index(0, HistoryModel::Psnr), Qt::UserRole).toDouble(), 12.5);
        QCOMPARE(m.data(m.index(1, 0)).toInt(), 7);
        // Adaptive and fixed rank are different settings, told apart by the Rank column.
        HistoryEntry c = a;
        c.settings.rank = a.settings.rank == relume::RankMode::Adaptive
                              ? relume::RankMode::Fixed
                              : relume::RankMode::Adaptive;
        m.add(c);
        QCOMPARE(m.rowCount(), 3);
        QCOMPARE(m.headerData(ColRank, Qt::Horizontal, Qt::DisplayRole).toString(),
                 QStringLiteral("Rank"));
        QVERIFY(m.data(m.index(0, ColRank)).toString() != m.data(m.index(2, ColRank)).toString());
        QCOMPARE(m.data(m.index(2, ColRank)).toString(), c.settings.rank == relume::RankMode::Fixed
                                                             ? QStringLiteral("fixed")
                                                             : QStringLiteral("adaptive"));
        // A paper row shows its rates and no quality; an rd row its quality and no rates.
        QCOMPARE(m.headerData(ColQuality, Qt::Horizontal, Qt::DisplayRole).toString(),
                 QStringLiteral("Quality"));
        QCOMPARE(m.headerData(ColRateEigen, Qt::Horizontal, Qt::DisplayRole).toString(),
                 QStringLiteral("R_B"));
        QCOMPARE(m.data(m.index(0, ColProfile)).toString(), QStringLiteral("paper"));
        QCOMPARE(m.data(m.index(0, ColRateEigen)).toString(), QStringLiteral("3.00"));
        QCOMPARE(m.data(m.index(0, ColRateCoeff)).toString(), QStringLiteral("4.00"));
        QVERIFY(m.data(m.index(0, ColQuality)).toString().isEmpty());
        HistoryEntry rd = historyEntryOf(*rd_);
        rd.settings.quality = 41.5;
        m.add(rd);
        QCOMPARE(m.rowCount(), 4);
        QCOMPARE(m.data(m.index(3, ColProfile)).toString(), QStringLiteral("rd"));
        QCOMPARE(m.data(m.index(3, ColQuality)).toString(), QStringLiteral("41.5"));
        QCOMPARE(m.data(m.index(3, ColQuality), Qt::UserRole).toDouble(), 41.5);
        for (int col : {int(ColRateEigen), int(ColRateCoeff), int(ColRateMean)})
            QVERIFY(m.data(m.index(3, col)).toString().isEmpty());
        QVERIFY(m.data(m.index(3, 0), Qt::ToolTipRole).toString().contains("quality = 41.5 dB"));
        // Asked for auto, a row names the block coded beside it; sorting reads the setting (0).
        QCOMPARE(rd.settings.block, 0);
        QCOMPARE(rd.block, rd_->model->layout.block);
        QCOMPARE(m.data(m.index(3, ColBlock)).toString(),
                 QStringLiteral("%1 (auto)").arg(rd.block));
        QCOMPARE(m.data(m.index(3, ColBlock), Qt::UserRole).toInt(), 0);
        QVERIFY(m.data(m.index(3, 0), Qt::ToolTipRole)
                    .toString()
                    .contains(QStringLiteral("block %1 (auto)").arg(rd.block)));
        HistoryEntry given = rd;
        given.settings.block = 8;
        given.block = 8;
        m.add(given);
        QCOMPARE(m.data(m.index(4, ColBlock)).toString(), QStringLiteral("8"));
        m.clear();
        QCOMPARE(m.rowCount(), 0);
        QCOMPARE(m.latestRow(), -1);

        // The settings panel offers auto first, and it is the default.
        SettingsPanel panel;
        panel.setSettings(relume::EncodeSettings{});
        QCOMPARE(panel.blockBox()->currentData().toInt(), 0);
        QCOMPARE(panel.blockBox()->currentText(), QStringLiteral("Auto"));
        QCOMPARE(panel.settings().block, 0);
        // Shown an encode whose trial chose a block, auto names it.
        EncodeSnapshot chosen = *rd_;
        auto result = std::make_shared<relume::EncodeResult>(*rd_->result);
        result->stats.block.trial = true;
        result->stats.block.block = 32;
        chosen.result = result;
        panel.showSnapshot(std::make_shared<const EncodeSnapshot>(chosen));
        QCOMPARE(panel.blockBox()->currentText(), QStringLiteral("Auto (32 × 32)"));
        QCOMPARE(panel.settings().block, 0);
        relume::EncodeSettings b32;
        b32.block = 32;
        panel.setSettings(b32);
        QCOMPARE(panel.settings().block, 32);
    }
};

QTEST_MAIN(ModelsTest)
#include "test_ui_models.moc"
