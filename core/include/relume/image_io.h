// Image file I/O. The only place that knows OpenImageIO; nothing else in Relume includes it.
#pragma once

#include "relume/image.h"
#include "relume/status.h"

#include <string>

namespace relume {

struct ImageInfo {
    int width = 0;
    int height = 0;
    int channels = 0; // as stored in the file
    SampleFormat format = SampleFormat::UInt8;
};

// Pixels as stored in the file, interleaved, channels as in the file. Only the vector that
// matches info.format is filled.
struct RawImage {
    ImageInfo info;
    std::vector<uint8_t> u8;
    std::vector<uint16_t> u16;
    std::vector<float> f32;
};

Result<ImageInfo> readImageInfo(const std::string& path);
// 8-bit and 16-bit integer files keep their format; everything else is read as float.
Result<RawImage> readImage(const std::string& path);

// Writes by extension (.png .jpg .tif .exr ...), atomically: a temporary file beside the target
// is renamed over it only when complete. PNG/JPEG take UInt8 (PNG/TIFF also UInt16); EXR Float.
// PNG is written at zlib level 4 (fast; files ~6% larger than level 6).
Status writeImage(const std::string& path, const RawImage& image);

// Options of a write. quality: JPEG quality 1..100 (0: the writer's default); formats without
// a quality setting ignore it.
struct WriteOptions {
    int quality = 0;
    // JPEG: keep chroma at full resolution (4:4:4) instead of the writer's 4:2:0; for images
    // whose three channels are independent data (relume/web_export.h's coefficient planes).
    bool fullChroma = false;
};
Status writeImage(const std::string& path, const RawImage& image, const WriteOptions& options);

// Convenience: quantise linear float RGB(A) to 8-bit with the given transfer and write it.
Status writeImage8(const std::string& path, const ImageF& linear, Transfer transfer);

} // namespace relume
