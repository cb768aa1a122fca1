// ImageStack storage and conversion, and loading a data set from a .lp file and its images.
#include "relume/dataset.h"

#include "relume/color.h"
#include "relume/image_io.h"
#include "relume/light_file.h"
#include "relume/parallel.h"

#include <algorithm>
#include <atomic>
#include <climits>
#include <cmath>
#include <filesystem>
#include <mutex>

namespace relume {

namespace {

const char* formatName(SampleFormat f) {
    switch (f) {
    case SampleFormat::UInt8:
        return "8-bit";
    case SampleFormat::UInt16:
        return "16-bit";
    default:
        return "float";
    }
}

std::string describe(const ImageInfo& info) {
    return std::to_string(info.width) + "x" + std::to_string(info.height) + ", " +
           std::to_string(info.channels) + " channel" + (info.channels == 1 ? "" : "s") + ", " +
           formatName(info.format);
}

float decode(SampleFormat format, Transfer transfer, float v) {
    if (format == SampleFormat::UInt8)
        v /= 255.0f;
    else if (format == SampleFormat::UInt16)
        v /= 65535.0f;
    return transfer == Transfer::SRGB ? srgbToLinear(v) : v;
}

// Copies a file's pixels into a 3-channel slot: grey replicated, channels past RGB dropped.
template <class T> void copyToRgb(const std::vector<T>& src, int channels, size_t pixels, T* dst) {
    for (size_t p = 0; p < pixels; ++p) {
        const T* s = src.data() + p * channels;
        T* d = dst + p * 3;
        if (channels < 3) {
            d[0] = d[1] = d[2] = s[0];
        } else {
            d[0] = s[0];
            d[1] = s[1];
            d[2] = s[2];
        }
    }
}

} // namespace

void ImageStack::allocate(int w, int h, int m, SampleFormat f, Transfer t) {
    width = w;
    height = h;
    count = m;
    format = f;
    transfer = t;
    const size_t values =
        size_t(std::max(w, 0)) * size_t(std::max(h, 0)) * size_t(std::max(m, 0)) * 3;
    u8.clear();
    u16.clear();
    f32.clear();
    u8.shrink_to_fit();
    u16.shrink_to_fit();
    f32.shrink_to_fit();
    switch (f) {
    case SampleFormat::UInt8:
        u8.assign(values, 0);
        break;
    case SampleFormat::UInt16:
        u16.assign(values, 0);
        break;
    case SampleFormat::Float:
        f32.assign(values, 0.0f);
        break;
    }
    lut_.clear();
    lutTransfer_ = t;
    if (f != SampleFormat::Float) {
        const int levels = f == SampleFormat::UInt8 ? 256 : 65536;
        lut_.resize(size_t(levels));
        for (int v = 0; v < levels; ++v)
            lut_[size_t(v)] = decode(f, t, float(v));
    }
}

bool ImageStack::lutFits() const {
    // The fields are public: a stack filled by hand, or whose transfer was changed after
    // allocate(), falls back to the curve instead of reading a stale table.
    const size_t levels = format == SampleFormat::UInt8 ? 256 : 65536;
    return format != SampleFormat::Float && lut_.size() == levels && lutTransfer_ == transfer;
}

float ImageStack::linear(int i, int x, int y, int c) const {
    if (i < 0 || i >= count || width <= 0 || height <= 0 || c < 0 || c > 2)
        return 0.0f;
    x = std::clamp(x, 0, width - 1);
    y = std::clamp(y, 0, height - 1);
    const size_t k = ((size_t(i) * height + y) * width + x) * 3 + c;
    if (k >= storedValues())
        return 0.0f; // a stack whose buffer does not match its size fields
    switch (format) {
    case SampleFormat::UInt8:
        return lutFits() ? lut_[u8[k]] : decode(format, transfer, float(u8[k]));
    case SampleFormat::UInt16:
        return lutFits() ? lut_[u16[k]] : decode(format, transfer, float(u16[k]));
    default:
        return transfer == Transfer::SRGB ? srgbToLinear(f32[k]) : f32[k];
    }
}

ImageF ImageStack::linearImage(int i) const {
    if (i < 0 || i >= count || width <= 0 || height <= 0)
        return {};
    ImageF img(width, height, 3);
    const size_t n = size_t(width) * height * 3;
    const size_t base = size_t(i) * n;
    if (base + n > storedValues())
        return {};
    const bool haveLut = lutFits();
    for (size_t k = 0; k < n; ++k) {
        switch (format) {
        case SampleFormat::UInt8:
            img.data[k] = haveLut ? lut_[u8[base + k]] : decode(format, transfer, u8[base + k]);
            break;
        case SampleFormat::UInt16:
            img.data[k] = haveLut ? lut_[u16[base + k]] : decode(format, transfer, u16[base + k]);
            break;
        default:
            img.data[k] = transfer == Transfer::SRGB ? srgbToLinear(f32[base + k]) : f32[base + k];
        }
    }
    return img;
}

std::vector<uint8_t> ImageStack::display8(int i) const {
    if (i < 0 || i >= count || width <= 0 || height <= 0)
        return {};
    const size_t n = size_t(width) * height * 3;
    const size_t base = size_t(i) * n;
    if (base + n > storedValues())
        return {};
    std::vector<uint8_t> out(n);
    switch (format) {
    case SampleFormat::UInt8:
        std::copy(u8.begin() + base, u8.begin() + base + n, out.begin());
        break;
    case SampleFormat::UInt16:
        for (size_t k = 0; k < n; ++k) {
            const uint16_t v = u16[base + k];
            out[k] = transfer == Transfer::SRGB ? uint8_t((uint32_t(v) * 255 + 32767) / 65535)
                                                : linearToSrgb8(float(v) / 65535.0f);
        }
        break;
    default:
        for (size_t k = 0; k < n; ++k)
            out[k] = transfer == Transfer::SRGB ? linearTo8(f32[base + k])
                                                : linearToSrgb8(f32[base + k]);
    }
    return out;
}

Result<DataSet> loadDataSet(const std::string& input, const LoadOptions& options,
                            const ProgressFn& progress) {
    auto lp = findLightFile(input);
    if (!lp)
        return lp.status();
    std::vector<std::string> warnings;
    auto parsed = parseLightFile(*lp, &warnings);
    if (!parsed)
        return parsed.status();
    const std::vector<LightEntry>& entries = *parsed;
    const int m = int(entries.size());
    auto where = [&](int i) { return *lp + ":" + std::to_string(entries[size_t(i)].line) + ": "; };

    if (progress && !progress("read", 0.0))
        return Status::error(ErrorCode::Cancelled, "loading " + *lp + " was cancelled");

    auto first = readImageInfo(entries[0].path);
    if (!first)
        return Status::error(first.status().code(), where(0) + first.status().message());
    const ImageInfo ref = *first;
    if (size_t(ref.width) * size_t(ref.height) > size_t(INT_MAX) / 4)
        return Status::error(ErrorCode::BadInput, where(0) + entries[0].path + " is too large");

    Transfer transfer = Transfer::SRGB;
    if (options.transfer == TransferOption::Linear)
        transfer = Transfer::Linear;
    else if (options.transfer == TransferOption::Auto && ref.format == SampleFormat::Float)
        transfer = Transfer::Linear;

    DataSet set;
    set.source = *lp;
    try {
        set.stack.allocate(ref.width, ref.height, m, ref.format, transfer);
    } catch (const std::bad_alloc&) {
        return Status::error(ErrorCode::BadInput, "not enough memory for " + std::to_string(m) +
                                                      " images of " + describe(ref) + " (" + *lp +
                                                      ")");
    }
    const size_t pixels = size_t(ref.width) * ref.height;

    // An image unlike the first: name the one that differs from the others (the first image
    // itself when the rest agree on another size), with both sizes.
    auto mismatch = [&](int i, const ImageInfo& info) -> Status {
        int odd = i;
        ImageInfo oddInfo = info, usual = ref;
        int usualIndex = 0;
        for (int j = 1; j < m && j <= 2; ++j) {
            if (j == i)
                continue;
            auto other = readImageInfo(entries[size_t(j)].path);
            if (!other)
                break;
            const bool likeOdd = other->width == info.width && other->height == info.height &&
                                 other->channels == info.channels && other->format == info.format;
            if (likeOdd) { // two agree against the first: the first is the odd one
                odd = 0;
                oddInfo = ref;
                usual = info;
                usualIndex = i;
            }
            break;
        }
        return Status::error(ErrorCode::BadInput, where(odd) + entries[size_t(odd)].path + " is " +
                                                      describe(oddInfo) + " but " +
                                                      entries[size_t(usualIndex)].path + " is " +
                                                      describe(usual) + "; every image must match");
    };
    std::mutex profileMutex;
    int profiled = 0, firstProfiled = m;
    std::string profileName;

    std::vector<Status> results(static_cast<size_t>(m));
    std::atomic<int> firstFailure{m}; // lowest failing index: later images are skipped
    std::atomic<bool> cancelled{false};
    std::mutex progressMutex;
    int done = 0;
    ImageStack& stack = set.stack;
    parallelFor(m, options.threads, [&](int i, int) {
        if (cancelled.load() || i > firstFailure.load())
            return;
        Status status = [&]() -> Status {
            auto image = readImage(entries[size_t(i)].path);
            if (!image)
                return Status::error(image.status().code(), where(i) + image.status().message());
            const ImageInfo& info = image->info;
            if (info.width != ref.width || info.height != ref.height ||
                info.channels != ref.channels || info.format != ref.format)
                return mismatch(i, info);
            if (!info.iccProfile.empty() && !info.iccIsSrgb) {
                std::lock_guard<std::mutex> lock(profileMutex);
                if (profiled++ == 0 || i < firstProfiled) {
                    firstProfiled = i;
                    profileName = info.iccProfile;
                }
            }
            switch (ref.format) {
            case SampleFormat::UInt8:
                copyToRgb(image->u8, info.channels, pixels, stack.u8Image(i));
                break;
            case SampleFormat::UInt16:
                copyToRgb(image->u16, info.channels, pixels, stack.u16Image(i));
                break;
            case SampleFormat::Float: {
                const float* data = image->f32.data();
                for (size_t k = 0; k < image->f32.size(); ++k) {
                    if (!std::isfinite(data[k])) {
                        const size_t p = k / size_t(info.channels);
                        return Status::error(
                            ErrorCode::BadInput,
                            where(i) + entries[size_t(i)].path + ": pixel (" +
                                std::to_string(p % size_t(info.width)) + ", " +
                                std::to_string(p / size_t(info.width)) + ") channel " +
                                std::to_string(k % size_t(info.channels)) + " is " +
                                (std::isnan(data[k]) ? "NaN" : "infinite"));
                    }
                }
                copyToRgb(image->f32, info.channels, pixels, stack.f32Image(i));
                break;
            }
            }
            return Status::ok();
        }();
        if (!status) {
            results[size_t(i)] = std::move(status);
            int seen = firstFailure.load();
            while (i < seen && !firstFailure.compare_exchange_weak(seen, i)) {
            }
            return;
        }
        std::lock_guard<std::mutex> lock(progressMutex);
        ++done;
        if (progress && !cancelled.load() && !progress("read", double(done) / m))
            cancelled.store(true);
    });
    if (cancelled.load())
        return Status::error(ErrorCode::Cancelled, "loading " + *lp + " was cancelled");
    if (firstFailure.load() < m)
        return results[size_t(firstFailure.load())];

    set.names.reserve(size_t(m));
    set.directions.reserve(size_t(m));
    for (const LightEntry& e : entries) {
        set.names.push_back(e.file);
        set.directions.push_back(e.dir);
        std::error_code ec;
        const auto bytes = std::filesystem::file_size(e.path, ec);
        if (!ec)
            set.fileBytes += uint64_t(bytes);
    }
    set.grid = detectGrid(set.directions);
    set.colorProfile = ref.iccProfile;
    if (profiled > 0)
        warnings.push_back(std::to_string(profiled) + " of " + std::to_string(m) +
                           " images carry the ICC profile '" + profileName + "' (first " +
                           entries[size_t(firstProfiled)].path +
                           "), which is not sRGB; it is not converted: the pixels are read as "
                           "sRGB values, so colours may be off");
    set.warnings = std::move(warnings);
    return set;
}

} // namespace relume
