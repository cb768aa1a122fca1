// A relighting data set: m images of one view, image i lit by light direction i.
#pragma once

#include "relume/image.h"
#include "relume/light_grid.h"
#include "relume/progress.h"
#include "relume/status.h"

#include <Eigen/Core>
#include <string>
#include <vector>

namespace relume {

// The m images as stored in their files (8-bit, 16-bit or float), always 3 channels (grey is
// replicated, alpha dropped), image-major and interleaved. Keeping the stored format bounds the
// memory of a large stack to its file size; linear() converts a value on the fly.
class ImageStack {
public:
    int width = 0;
    int height = 0;
    int count = 0;
    SampleFormat format = SampleFormat::UInt8;
    Transfer transfer = Transfer::SRGB;

    void allocate(int w, int h, int m, SampleFormat f, Transfer t);
    // Linear radiance of image i at (x, y), channel c (x, y clamped to the image).
    float linear(int i, int x, int y, int c) const;
    // Linear RGB of a whole image.
    ImageF linearImage(int i) const;
    // 8-bit sRGB (or 8-bit of the stored transfer for 8-bit data) as a person sees it: the exact
    // stored bytes for 8-bit input; for 16-bit/float input the 8-bit quantisation of the stored
    // value (float: sRGB-encoded, clamped). This is what PSNR is measured on. Precisely:
    //   UInt8: the stored bytes, whatever the transfer;
    //   UInt16 SRGB: round(v * 255 / 65535);      UInt16 Linear: linearToSrgb8(v / 65535);
    //   Float Linear: linearToSrgb8(v);           Float SRGB (sRGB-encoded floats): linearTo8(v).
    std::vector<uint8_t> display8(int i) const;

    uint8_t* u8Image(int i) { return u8.data() + size_t(i) * width * height * 3; }
    uint16_t* u16Image(int i) { return u16.data() + size_t(i) * width * height * 3; }
    float* f32Image(int i) { return f32.data() + size_t(i) * width * height * 3; }

    std::vector<uint8_t> u8;
    std::vector<uint16_t> u16;
    std::vector<float> f32;

private:
    std::vector<float> lut_;                // stored value -> linear, for 8- and 16-bit data
    Transfer lutTransfer_ = Transfer::SRGB; // the transfer lut_ was built for
    bool lutFits() const;                   // lut_ matches the current format and transfer
    size_t storedValues() const {           // values held by the vector of the current format
        return format == SampleFormat::UInt8    ? u8.size()
               : format == SampleFormat::UInt16 ? u16.size()
                                                : f32.size();
    }
};

struct DataSet {
    std::string source;             // the .lp path (or "sample")
    std::vector<std::string> names; // image file names as written in the .lp
    std::vector<Eigen::Vector3d> directions;
    LightGrid grid;
    ImageStack stack;
    // The bytes of the image files as read (0 for a stack made in memory): what the user has.
    uint64_t fileBytes = 0;
    // What was read otherwise than as written, one line each, for the user to see (the CLI prints
    // them on stderr): light vectors normalised, image paths found beside the light file, dome
    // positions read as directions, an embedded ICC profile that is not sRGB (not converted).
    std::vector<std::string> warnings = {};
    // The images' embedded ICC profile description ("" when none; the first image's).
    std::string colorProfile = {};

    int count() const { return stack.count; }
};

enum class TransferOption { Auto, Linear, SRGB }; // Auto: sRGB for integer files, linear for float

struct LoadOptions {
    TransferOption transfer = TransferOption::Auto;
    int threads = 0; // 0: all cores
};

// Reads a light file (.lp, Relight .dome/.relight/.json; or a folder holding one: see
// light_file.h) and every image it names, each turned upright by its EXIF orientation. Errors
// name the file (and the light file's line): missing or unreadable image, size or channel-count
// mismatch (naming the image that differs from the others), NaN or Inf in a float image (file
// and pixel), plus every light-file error. Warnings go to DataSet::warnings.
Result<DataSet> loadDataSet(const std::string& input, const LoadOptions& options = {},
                            const ProgressFn& progress = {});

} // namespace relume
