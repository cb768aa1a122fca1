// Opening a tiled bundle (format version 2) in the studio: a snapshot whose model is the
// overview (what the preview relights first, stretched over the whole image) and whose
// `tiled` streamer decodes the full-resolution tiles the view needs, on demand.
#pragma once

#include "session/session_types.h"

#include "relume/status.h"

#include <QSize>
#include <QString>

namespace relume::ui {

// Whether the file is a tiled bundle (its magic and version 2).
bool isTiledBundlePath(const QString& path);

// Opens the bundle (header, index and overview only; no tile is read) as a snapshot, and its
// DataInfo (the whole image's size). Errors name the file.
relume::Result<SnapshotPtr> buildTiledSnapshot(const QString& path, int serial, DataInfo& info);

// The image the preview shows for a snapshot: the whole image of a tiled bundle, else the
// model's size.
QSize previewImageSize(const EncodeSnapshot& snap);

} // namespace relume::ui
