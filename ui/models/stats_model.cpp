#include "models/stats_model.h"

#include "util/format.h"
#include "widgets/input_warnings_bar.h"

#include "relume/color.h"

#include <QFont>

namespace relume::ui {

StatsModel::StatsModel(QObject* parent) : QAbstractTableModel(parent) {}

void StatsModel::clear() {
    beginResetModel();
    rows_.clear();
    endResetModel();
}

void StatsModel::setData(const DataInfo& info, const SnapshotPtr& snap) {
    beginResetModel();
    rows_.clear();
    auto section = [&](const QString& name) { rows_.push_back({name, {}, {}, true}); };
    auto row = [&](const QString& name, const QString& value, const QString& tip = {}) {
        rows_.push_back({name, value, tip, false});
    };
    section(tr("Data set"));
    row(tr("Source"), info.source);
    row(tr("Images"),
        QStringLiteral("%1 x %2, %3 lights").arg(info.width).arg(info.height).arg(info.count));
    row(tr("Light grid"), info.isGrid
                              ? QStringLiteral("%1 x %2 (theta x phi)").arg(info.p).arg(info.q)
                              : tr("scattered"));
    row(tr("Format"), info.format);
    if (info.hasImages) {
        row(tr("Colour profile"), describeColorProfile(info.colorProfile),
            tr("The images' embedded ICC profile. Pixels are not converted from it: 8- and "
               "16-bit values are taken as sRGB"));
        if (!info.warnings.isEmpty())
            row(tr("Input warnings"), QString::number(info.warnings.size()),
                info.warnings.join(QLatin1Char('\n')));
    }
    row(tr("Input size"), formatBytes(info.inputBytes), tr("m x W x H x 3 at 8 bits"));
    if (info.fileBytes > 0)
        row(tr("Input files"), formatBytes(info.fileBytes),
            tr("The image files as read (compressed PNG, JPEG, ...)"));
    if (snap && snap->result) {
        const auto& s = snap->stats();
        section(snap->fromBundle ? tr("Bundle") : tr("Encode"));
        row(tr("Settings"),
            describeSettings(snap->settings, snap->model ? snap->model->layout.block : 0));
        if (snap->rateControl.used)
            row(tr("Rate control"), describeRateControl(*snap),
                snap->settings.profile == relume::Profile::Rd
                    ? tr("The quality (and k) above are the ones rate control chose")
                    : tr("The rates above are the ones rate control chose"));
        const bool rd = snap->settings.profile == relume::Profile::Rd;
        const QString domain =
            snap->model ? QString::fromLatin1(relume::codedDomainName(snap->model->domain))
                        : QStringLiteral("-");
        if (rd)
            row(tr("Codec"),
                tr("Profile rd, quality %1 dB, %2 domain")
                    .arg(snap->settings.quality, 0, 'f', 1)
                    .arg(domain),
                tr("One quality sets every quantiser step; each block keeps the components "
                   "worth their bits (k is the cap). The rates and the split are not used"));
        else
            row(tr("Codec"), tr("Profile paper (as published), %1 domain").arg(domain),
                tr("Lloyd-Max quantisers, bit allocation, the R_B / R_A / mean rates"));
        if (!rd)
            row(tr("Rates asked"),
                tr("R_B %1, R_A %2, mean %3")
                    .arg(snap->settings.rates.eigen, 0, 'f', 2)
                    .arg(snap->settings.rates.coeff, 0, 'f', 2)
                    .arg(snap->settings.rates.mean, 0, 'f', 2),
                snap->rateControl.used
                    ? tr("What rate control asked the encoder for (the sliders show them)")
                    : tr("The sliders: what the encoder was asked for"));
        if (!rd && !snap->fromBundle && s.codingPasses > 0)
            row(tr("Rates coded"),
                tr("R_B %1, R_A %2, mean %3 (%4 split)")
                    .arg(s.rates.eigen, 0, 'f', 2)
                    .arg(s.rates.coeff, 0, 'f', 2)
                    .arg(s.rates.mean, 0, 'f', 2)
                    .arg(s.split == relume::RateSplit::Balanced ? tr("balanced") : tr("manual")),
                s.split == relume::RateSplit::Balanced
                    ? tr("The settings' rates are the budget; the encoder moved bits between the "
                         "mean, the eigenimages and the coefficients until each buys the same "
                         "error per bit")
                    : tr("Exactly the settings' rates, as the method publishes them"));
        if (snap->model)
            row(tr("Mean rank"),
                tr("%1 of k = %2").arg(meanRankOf(*snap->model), 0, 'f', 2).arg(snap->model->k),
                tr("Components kept per block (and channel when separated), averaged: the rank "
                   "map in Tiles"));
        row(tr("Bundle size"), formatBytes(s.bundleBytes));
        row(tr("  header"), formatBytes(s.metaBytes));
        row(tr("  mean images"), formatBytes(s.meanBytes));
        row(tr("  eigenimages"), formatBytes(s.eigenBytes));
        row(tr("  coefficients"), formatBytes(s.coeffBytes));
        row(tr("Ratio"), formatRatio(s.ratio), tr("against m x W x H x 3 bytes (8-bit RGB)"));
        if (info.fileBytes > 0 && s.bundleBytes > 0) {
            const double r = double(info.fileBytes) / double(s.bundleBytes);
            row(tr("Ratio to files"),
                s.bundleBytes < info.fileBytes
                    ? tr("%1 against the input files").arg(formatRatio(r))
                    : tr("%1: the bundle is not smaller than the input files (%2 against %3)")
                          .arg(formatRatio(r), formatBytes(s.bundleBytes),
                               formatBytes(info.fileBytes)),
                tr("The image files as read: %1").arg(formatBytes(info.fileBytes)));
        }
        if (s.evaluated) {
            const auto& m = s.metrics;
            row(tr("PSNR"), formatDb(m.psnr), tr("over all images, on the 8-bit view"));
            row(tr("PSNR R / G / B"), QStringLiteral("%1 / %2 / %3")
                                          .arg(m.psnrChannel[0], 0, 'f', 2)
                                          .arg(m.psnrChannel[1], 0, 'f', 2)
                                          .arg(m.psnrChannel[2], 0, 'f', 2));
            if (!m.psnrPerImage.empty() && m.worstImage >= 0 &&
                size_t(m.worstImage) < m.psnrPerImage.size())
                row(tr("Worst image"), QStringLiteral("#%1 (%2)")
                                           .arg(m.worstImage)
                                           .arg(formatDb(m.psnrPerImage[size_t(m.worstImage)])));
            row(tr("Worst tile"),
                snap->model
                    ? QStringLiteral("%1: %2").arg(tileName(m.worstTile,
                                                            snap->model->layout.blocksX,
                                                            snap->model->layout.block),
                                                   formatDb(m.worstTilePsnr))
                    : QStringLiteral("#%1 (%2)").arg(m.worstTile).arg(formatDb(m.worstTilePsnr)),
                tr("(column, row) of the codec's blocks, as relume-cli names it"));
        } else {
            row(tr("PSNR"), tr("n/a"), tr("needs the source images"));
        }
        if (!snap->fromBundle) {
            row(tr("PCA MSE"), QString::number(s.pcaMse, 'g', 4), tr("linear units, unquantised"));
            row(tr("Eigenimage MSE"), QString::number(s.eigenPlaneMse, 'g', 4));
            row(tr("Mean image MSE"), QString::number(s.meanPlaneMse, 'g', 4));
            row(tr("Coefficient MSE"), QString::number(s.coeffMse, 'g', 4));
        }
        section(tr("Time"));
        row(snap->fromBundle ? tr("Decode") : tr("Encode"), formatSeconds(snap->encodeSeconds));
        // The phases are those of the last encode run; under rate control it is the last of
        // the trial encodes, and a PCA reused from an earlier one took no time.
        if (snap->rateControl.used && snap->rateControl.trials > 1)
            row(tr("  phases below"),
                tr("of the last of %n trial encodes", nullptr, snap->rateControl.trials),
                tr("The encode time above is the whole search"));
        for (const auto& ph : s.phases) {
            const QString name = QString::fromStdString(ph.name);
            row(QStringLiteral("  ") + name,
                name == QLatin1String("pca") && s.pcaReused
                    ? tr("%1 (reused from an earlier encode)").arg(formatSeconds(ph.seconds))
                    : formatSeconds(ph.seconds));
        }
        row(tr("Relight (CPU, 1 frame)"), formatSeconds(snap->relightSeconds()));
    }
    endResetModel();
}

int StatsModel::rowCount(const QModelIndex& parent) const {
    return parent.isValid() ? 0 : int(rows_.size());
}

int StatsModel::columnCount(const QModelIndex& parent) const {
    return parent.isValid() ? 0 : 2;
}

QVariant StatsModel::data(const QModelIndex& index, int role) const {
    if (!index.isValid() || index.row() >= int(rows_.size()))
        return {};
    const Row& r = rows_[size_t(index.row())];
    switch (role) {
    case Qt::DisplayRole:
        return index.column() == 0 ? r.name : r.value;
    case Qt::ToolTipRole: // the value too, for when the column elides it
        return r.tip.isEmpty() ? QVariant(r.value)
                               : QVariant(r.value + QStringLiteral("\n") + r.tip);
    case Qt::FontRole:
        if (r.header) {
            QFont f;
            f.setBold(true);
            return f;
        }
        return {};
    default:
        return {};
    }
}

QVariant StatsModel::headerData(int section, Qt::Orientation o, int role) const {
    if (o != Qt::Horizontal || role != Qt::DisplayRole)
        return {};
    return section == 0 ? tr("Quantity") : tr("Value");
}

QString StatsModel::value(const QString& name) const {
    for (const auto& r : rows_)
        if (r.name == name)
            return r.value;
    return {};
}

} // namespace relume::ui
