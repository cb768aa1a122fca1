#include "export/exporter.h"

#include "models/history_model.h"
#include "models/sweep_model.h"
#include "session/tile_streamer.h"

#include "relume/color.h"
#include "relume/file_util.h"
#include "relume/metrics.h"

#include <QBuffer>
#include <QDateTime>
#include <QFileInfo>
#include <QJsonArray>
#include <QJsonDocument>

namespace relume::ui {

QString saveImageAtomic(const QImage& image, const QString& path) {
    if (image.isNull())
        return QObject::tr("%1: nothing to write (no image)").arg(path);
    QByteArray bytes;
    QBuffer buffer(&bytes);
    buffer.open(QIODevice::WriteOnly);
    const QByteArray format = QFileInfo(path).suffix().toLower().toLatin1();
    if (!image.save(&buffer, format.isEmpty() ? "PNG" : format.constData()))
        return QObject::tr("%1: the image could not be encoded as %2")
            .arg(path, QString::fromLatin1(format));
    const auto st = relume::writeFileAtomic(
        path.toStdString(),
        std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(bytes.constData()),
                                 size_t(bytes.size())));
    return st ? QString() : QString::fromStdString(st.message());
}

QString saveBundle(const EncodeSnapshot& snap, const QString& path) {
    if (snap.tiled) { // a tiled bundle open from its file: a copy of that file
        const auto st = relume::copyFileAtomic(snap.tiled->path(), path.toStdString());
        return st ? QString() : QString::fromStdString(st.message());
    }
    if (!snap.result || snap.result->bundle.empty())
        return QObject::tr("%1: there is no encoded bundle to write").arg(path);
    const auto st = relume::writeFileAtomic(path.toStdString(), snap.result->bundle);
    return st ? QString() : QString::fromStdString(st.message());
}

// The profile's knobs: the quality (and the domain asked for) under rd, the rates and the split
// under paper.
static QJsonObject settingsJson(const relume::EncodeSettings& s) {
    QJsonObject o{
        {QStringLiteral("profile"), QString::fromLatin1(relume::profileName(s.profile))},
        {QStringLiteral("k"), s.k},
        {QStringLiteral("block"), s.block},
        {QStringLiteral("color"), QString::fromLatin1(relume::colorModeName(s.color))},
        {QStringLiteral("rank"), QString::fromLatin1(relume::rankModeName(s.rank))},
        {QStringLiteral("solver"), QString::fromLatin1(relume::pcaSolverName(s.pca.solver))}};
    if (s.profile == relume::Profile::Rd) {
        o[QStringLiteral("quality")] = s.quality;
    } else {
        o[QStringLiteral("rateEigen")] = s.rates.eigen;
        o[QStringLiteral("rateCoeff")] = s.rates.coeff;
        o[QStringLiteral("rateMean")] = s.rates.mean;
        o[QStringLiteral("split")] =
            QString::fromLatin1(relume::rateSplitName(relume::effectiveSplit(s)));
    }
    if (s.domain)
        o[QStringLiteral("domain")] = QString::fromLatin1(relume::codedDomainName(*s.domain));
    return o;
}

QJsonObject buildReport(const DataInfo& info, const SnapshotPtr& snap, const HistoryModel* history,
                        const SweepModel* sweeps) {
    QJsonObject r;
    r[QStringLiteral("tool")] = QStringLiteral("relume studio");
    r[QStringLiteral("version")] = QStringLiteral(RELUME_VERSION);
    r[QStringLiteral("written")] = QDateTime::currentDateTimeUtc().toString(Qt::ISODate);
    r[QStringLiteral("dataSet")] =
        QJsonObject{{QStringLiteral("source"), info.source},
                    {QStringLiteral("fromBundle"), info.fromBundle},
                    {QStringLiteral("width"), info.width},
                    {QStringLiteral("height"), info.height},
                    {QStringLiteral("images"), info.count},
                    {QStringLiteral("grid"), info.isGrid ? QJsonValue(QJsonArray{info.p, info.q})
                                                         : QJsonValue(QStringLiteral("scattered"))},
                    {QStringLiteral("format"), info.format},
                    {QStringLiteral("inputBytes"), double(info.inputBytes)},
                    {QStringLiteral("inputFileBytes"), double(info.fileBytes)}};
    if (snap && snap->result) {
        const auto& s = snap->stats();
        r[QStringLiteral("settings")] = settingsJson(snap->settings);
        QJsonObject st{{QStringLiteral("bundleBytes"), double(s.bundleBytes)},
                       {QStringLiteral("ratio"), s.ratio},
                       {QStringLiteral("metaBytes"), double(s.metaBytes)},
                       {QStringLiteral("meanBytes"), double(s.meanBytes)},
                       {QStringLiteral("eigenBytes"), double(s.eigenBytes)},
                       {QStringLiteral("coeffBytes"), double(s.coeffBytes)},
                       {QStringLiteral("encodeSeconds"), snap->encodeSeconds},
                       {QStringLiteral("relightSeconds"), snap->relightSeconds()}};
        if (info.fileBytes > 0 && s.bundleBytes > 0)
            st[QStringLiteral("ratioToFiles")] = double(info.fileBytes) / double(s.bundleBytes);
        if (snap->model)
            st[QStringLiteral("domain")] =
                QString::fromLatin1(relume::codedDomainName(snap->model->domain));
        if (!snap->fromBundle && snap->settings.profile == relume::Profile::Paper &&
            s.codingPasses > 0)
            st[QStringLiteral("ratesCoded")] = QJsonObject{
                {QStringLiteral("rateEigen"), s.rates.eigen},
                {QStringLiteral("rateCoeff"), s.rates.coeff},
                {QStringLiteral("rateMean"), s.rates.mean},
                {QStringLiteral("split"), QString::fromLatin1(relume::rateSplitName(s.split))}};
        if (!snap->fromBundle) {
            st[QStringLiteral("pcaMse")] = s.pcaMse;
            st[QStringLiteral("eigenPlaneMse")] = s.eigenPlaneMse;
            st[QStringLiteral("meanPlaneMse")] = s.meanPlaneMse;
            st[QStringLiteral("coeffMse")] = s.coeffMse;
            QJsonArray rates;
            for (double v : s.eigenPlaneRates)
                rates.append(v);
            st[QStringLiteral("eigenPlaneRates")] = rates;
            QJsonArray phases;
            for (const auto& p : s.phases)
                phases.append(QJsonObject{{QStringLiteral("name"), QString::fromStdString(p.name)},
                                          {QStringLiteral("seconds"), p.seconds}});
            st[QStringLiteral("phases")] = phases;
        }
        if (s.evaluated) {
            const auto& m = s.metrics;
            st[QStringLiteral("psnr")] = m.psnr;
            st[QStringLiteral("psnrRgb")] =
                QJsonArray{m.psnrChannel[0], m.psnrChannel[1], m.psnrChannel[2]};
            st[QStringLiteral("worstImage")] = m.worstImage;
            st[QStringLiteral("worstTile")] = m.worstTile;
            st[QStringLiteral("worstTilePsnr")] = m.worstTilePsnr;
            QJsonArray tilePsnr, tileBytes;
            for (size_t t = 0; t < m.msePerTile.size(); ++t)
                tilePsnr.append(relume::psnrFromMse(m.msePerTile[t]));
            for (const auto& t : s.tiles)
                tileBytes.append(t.bytes);
            st[QStringLiteral("tilePsnr")] = tilePsnr;
            st[QStringLiteral("tileBytes")] = tileBytes;
        }
        r[QStringLiteral("stats")] = st;
    }
    if (history) {
        QJsonArray h;
        for (const auto& e : history->entries())
            h.append(QJsonObject{{QStringLiteral("settings"), settingsJson(e.settings)},
                                 {QStringLiteral("psnr"), e.psnr},
                                 {QStringLiteral("bundleBytes"), double(e.bytes)},
                                 {QStringLiteral("ratio"), e.ratio},
                                 {QStringLiteral("encodeSeconds"), e.encodeSeconds},
                                 {QStringLiteral("relightSeconds"), e.relightSeconds}});
        r[QStringLiteral("history")] = h;
    }
    if (sweeps) {
        QJsonArray a;
        for (int i = 0; i < sweeps->rowCount(); ++i) {
            const auto& p = sweeps->point(i);
            a.append(QJsonObject{{QStringLiteral("settings"), settingsJson(p.settings)},
                                 {QStringLiteral("psnr"), p.psnr},
                                 {QStringLiteral("bundleBytes"), double(p.bytes)},
                                 {QStringLiteral("ratio"), p.ratio},
                                 {QStringLiteral("encodeSeconds"), p.encodeSeconds}});
        }
        r[QStringLiteral("sweeps")] = a;
    }
    return r;
}

QString saveReport(const QJsonObject& report, const QString& path) {
    const QByteArray json = QJsonDocument(report).toJson(QJsonDocument::Indented);
    const auto st = relume::writeTextFileAtomic(path.toStdString(), json.toStdString());
    return st ? QString() : QString::fromStdString(st.message());
}

QImage tileMapToImage(const QImage& perTile, int block, int width, int height) {
    if (perTile.isNull() || block <= 0)
        return {};
    const QImage big = perTile.scaled(perTile.width() * block, perTile.height() * block,
                                      Qt::IgnoreAspectRatio, Qt::FastTransformation);
    return big.copy(0, 0, width, height);
}

} // namespace relume::ui
