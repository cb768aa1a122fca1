// Number formatting shared by the models and panels.
#pragma once

#include <QString>

#include <cstdint>

namespace relume::ui {

QString formatBytes(uint64_t bytes);   // "1.23 MB", "512 B"
QString formatSeconds(double seconds); // "12 ms", "3.40 s"
QString formatDb(double db);           // "38.21 dB"
QString formatRatio(double ratio);     // "98.7:1"
QString channelName(int channel);      // Y, Cr, Cb
// A tile as the command line names it: "(column, row) at pixel (x, y)".
QString tileName(int tile, int blocksX, int block);

} // namespace relume::ui
