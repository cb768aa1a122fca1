#include "session/tiled_snapshot.h"

#include "session/snapshot_builder.h"
#include "session/tile_streamer.h"

#include "relume/bundle.h"
#include "relume/tiled_bundle.h"

#include <QElapsedTimer>
#include <QFileInfo>
#include <QSize>

namespace relume::ui {

bool isTiledBundlePath(const QString& path) {
    return relume::isTiledBundleFile(path.toStdString());
}

relume::Result<SnapshotPtr> buildTiledSnapshot(const QString& path, int serial, DataInfo& info) {
    QElapsedTimer t;
    t.start();
    const std::string name = path.toStdString();
    auto streamer = TileStreamer::open(name);
    if (!streamer) {
        const std::string msg = streamer.status().message();
        return relume::Status::error(streamer.status().code(),
                                     msg.find(name) == std::string::npos ? name + ": " + msg : msg);
    }
    const std::shared_ptr<TileStreamer>& s = *streamer;
    const relume::TiledIndex& x = s->index();
    const relume::Model& ov = *s->overview();
    const double seconds = double(t.nsecsElapsed()) * 1e-9;

    auto result = std::make_shared<relume::EncodeResult>();
    auto& st = result->stats;
    st.inputBytes = uint64_t(ov.count) * x.width * x.height * 3;
    st.bundleBytes = x.fileBytes;
    st.ratio = st.bundleBytes ? double(st.inputBytes) / double(st.bundleBytes) : 0.0;
    st.totalSeconds = seconds;

    EncodeSnapshot snap;
    snap.serial = serial;
    snap.fromBundle = true;
    snap.encodeSeconds = seconds;
    snap.result = result;
    snap.model = s->overview();
    snap.engine = std::make_shared<const relume::RelightEngine>(snap.model);
    snap.tiled = s;
    snap.settings.k = ov.k;
    snap.settings.block = ov.layout.block;
    snap.settings.color = ov.color;
    snap.settings.profile = relume::Profile::Rd; // tiles are profile rd
    snap.settings.domain = ov.domain;
    snap.lazyDetails =
        std::make_shared<const LazyDetails>([model = snap.model, settings = snap.settings] {
            SnapshotDetails d; // no timing frame: the preview relights tiles, not the overview
            d.planes = summarisePlanes(*model, nullptr, settings);
            return d;
        });

    info = DataInfo{};
    info.source = path;
    info.title = QFileInfo(path).fileName();
    info.fromBundle = true;
    info.hasImages = false;
    info.width = x.width;
    info.height = x.height;
    info.count = ov.count;
    info.isGrid = ov.grid.isGrid;
    info.p = ov.grid.p();
    info.q = ov.grid.q();
    info.format = QStringLiteral("tiled bundle, %1 tiles of %2 px, overview %3x%4, %5")
                      .arg(x.tiles.size())
                      .arg(x.tileSize)
                      .arg(x.overviewWidth)
                      .arg(x.overviewHeight)
                      .arg(ov.transfer == relume::Transfer::SRGB ? QStringLiteral("sRGB")
                                                                 : QStringLiteral("linear"));
    info.inputBytes = st.inputBytes;
    info.loadSeconds = seconds;
    info.directions = ov.directions;
    return SnapshotPtr(std::make_shared<const EncodeSnapshot>(std::move(snap)));
}

QSize previewImageSize(const EncodeSnapshot& snap) {
    if (snap.tiled)
        return {snap.tiled->index().width, snap.tiled->index().height};
    if (snap.model)
        return {snap.model->layout.width, snap.model->layout.height};
    return {};
}

} // namespace relume::ui
