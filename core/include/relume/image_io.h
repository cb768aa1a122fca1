// Image file I/O. The only place that knows OpenImageIO; nothing else in Relume includes it.
#pragma once

#include "relume/image.h"
#include "relume/status.h"

#include <memory>
#include <string>

namespace relume {

struct ImageInfo {
    int width = 0; // as displayed: after the file's orientation is applied
    int height = 0;
    int channels = 0; // as stored in the file
    SampleFormat format = SampleFormat::UInt8;
    // EXIF/TIFF orientation the file carries (1 upright .. 8); readImage applies it to the pixels
    // (rotates and flips them upright), so width and height above are the upright ones.
    int orientation = 1;
    // An embedded ICC profile: its description ("" when the file carries no profile, "unnamed"
    // when the profile has no description) and whether it is sRGB. Pixels are NOT converted
    // from the profile: they are read as stored, and Relume takes 8/16-bit values as sRGB.
    std::string iccProfile = {};
    bool iccIsSrgb = true;
};

// Pixels as stored in the file (turned upright by its orientation), interleaved, channels as in
// the file. Only the vector that matches info.format is filled.
struct RawImage {
    ImageInfo info;
    std::vector<uint8_t> u8;
    std::vector<uint16_t> u16;
    std::vector<float> f32;
};

Result<ImageInfo> readImageInfo(const std::string& path);
// 8-bit and 16-bit integer files keep their format; everything else is read as float.
Result<RawImage> readImage(const std::string& path);

// Rows of an image without the whole image in memory (the out-of-core encoder's reads): the file
// stays open between calls, and rows asked for in increasing order are decoded once (OpenImageIO
// scanline reads; PNG and JPEG decode row by row). Rows before the last ones read re-open the
// file (sequential formats decode again from the top). A file stored turned (EXIF orientation
// other than 1) is read whole on each call and its rows copied out.
class RowReader {
public:
    RowReader();
    ~RowReader();
    RowReader(RowReader&&) noexcept;
    RowReader& operator=(RowReader&&) noexcept;

    Status open(const std::string& path); // errors name the file
    bool isOpen() const;
    const ImageInfo& info() const; // as readImageInfo gives it
    // Rows [y0, y1) of the upright image (0 <= y0 < y1 <= height), interleaved, channels as in
    // the file, into the vector of out.info.format (out.info is info() with height y1 - y0).
    Status readRows(int y0, int y1, RawImage& out);
    void close();

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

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
    // Metadata recorded where the format has a place for it (JPEG, TIFF, PNG); the pixels are
    // written as given. orientation: EXIF orientation 1..8 (0: none written); iccProfile: the
    // bytes of an ICC profile to embed (empty: none).
    int orientation = 0;
    std::vector<uint8_t> iccProfile = {};
};
Status writeImage(const std::string& path, const RawImage& image, const WriteOptions& options);

// The description of an ICC profile ("" when BYTES is not a profile or has no description).
std::string iccProfileDescription(const std::vector<uint8_t>& bytes);

// Convenience: quantise linear float RGB(A) to 8-bit with the given transfer and write it.
Status writeImage8(const std::string& path, const ImageF& linear, Transfer transfer);

} // namespace relume
