// Writing what the studio shows: the bundle, images (eigenimages, error maps, plots, the
// preview) and a JSON report of the settings and stats. Every file is written atomically
// (a temporary file beside the target, renamed over it when complete).
#pragma once

#include "session/session_types.h"

#include <QImage>
#include <QJsonObject>
#include <QString>

#include <vector>

namespace relume::ui {

class HistoryModel;
class SweepModel;

// Error message, or empty on success.
QString saveImageAtomic(const QImage& image, const QString& path);
// The snapshot's bundle at path (a tiled bundle open from its file: a copy of that file; safe on
// any thread).
QString saveBundle(const EncodeSnapshot& snap, const QString& path);

// The report's JSON (also used by tests).
QJsonObject buildReport(const DataInfo& info, const SnapshotPtr& snap, const HistoryModel* history,
                        const SweepModel* sweeps);
QString saveReport(const QJsonObject& report, const QString& path);

// Scales a per-tile image (one pixel per tile) up to the image size, nearest neighbour, cropped
// to the image (the padded tiles extend past it).
QImage tileMapToImage(const QImage& perTile, int block, int width, int height);

} // namespace relume::ui
