// Image file I/O through OpenImageIO 2.4. No other Relume file includes OIIO.
#include "relume/image_io.h"

#include "relume/color.h"
#include "relume/file_util.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>

namespace relume {

namespace {

// The largest image Relume will allocate for (values, not bytes): 2^31 floats = 8 GiB.
constexpr size_t kMaxValues = size_t(1) << 31;

// OIIO's message on one line; the temporary file's name, if any, reads as the target's.
std::string oiioError(const std::string& fromObject, const std::string& temp = {},
                      const std::string& target = {}) {
    std::string message = fromObject.empty() ? OIIO::geterror() : fromObject;
    while (!message.empty() && (message.back() == '\n' || message.back() == ' '))
        message.pop_back();
    for (size_t at; (at = message.find('\n')) != std::string::npos;)
        message.replace(at, 1, "; ");
    if (!temp.empty())
        for (size_t at; (at = message.find(temp)) != std::string::npos;)
            message.replace(at, temp.size(), target);
    return message.empty() ? std::string("unknown OpenImageIO error") : message;
}

SampleFormat formatOf(const OIIO::TypeDesc& type) {
    if (type == OIIO::TypeDesc::UINT8)
        return SampleFormat::UInt8;
    if (type == OIIO::TypeDesc::UINT16)
        return SampleFormat::UInt16;
    return SampleFormat::Float;
}

OIIO::TypeDesc typeOf(SampleFormat format) {
    switch (format) {
    case SampleFormat::UInt8:
        return OIIO::TypeDesc::UINT8;
    case SampleFormat::UInt16:
        return OIIO::TypeDesc::UINT16;
    default:
        return OIIO::TypeDesc::FLOAT;
    }
}

Status missingFileStatus(const std::string& path) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec))
        return Status::error(ErrorCode::BadInput, "cannot read " + path + ": no such file");
    if (std::filesystem::is_directory(path, ec))
        return Status::error(ErrorCode::BadInput, "cannot read " + path + ": it is a folder");
    return Status::ok();
}

// Opens the file and validates the header. Alpha stays unassociated (as PNG stores it): Relume
// drops alpha, and premultiplying it into the colour would darken translucent pixels.
Result<ImageInfo> openInput(const std::string& path, std::unique_ptr<OIIO::ImageInput>& in) {
    RELUME_TRY(missingFileStatus(path));
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    in = OIIO::ImageInput::open(path, &config);
    if (!in)
        return Status::error(ErrorCode::BadInput,
                             "cannot read " + path + ": " + oiioError(std::string()));
    const OIIO::ImageSpec& spec = in->spec();
    if (spec.deep)
        return Status::error(ErrorCode::Unsupported,
                             "cannot read " + path + ": deep images are not supported");
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 || spec.depth > 1)
        return Status::error(ErrorCode::BadInput, "cannot read " + path + ": invalid image size " +
                                                      std::to_string(spec.width) + "x" +
                                                      std::to_string(spec.height) + " with " +
                                                      std::to_string(spec.nchannels) + " channels");
    if (size_t(spec.width) * size_t(spec.height) * size_t(spec.nchannels) > kMaxValues)
        return Status::error(ErrorCode::BadInput,
                             "cannot read " + path + ": image " + std::to_string(spec.width) + "x" +
                                 std::to_string(spec.height) + " is too large");
    ImageInfo info;
    info.width = spec.width;
    info.height = spec.height;
    info.channels = spec.nchannels;
    info.format = formatOf(spec.format);
    const int orientation = spec.get_int_attribute("Orientation", 1);
    info.orientation = orientation >= 1 && orientation <= 8 ? orientation : 1;
    if (info.orientation >= 5)
        std::swap(info.width, info.height); // a quarter turn
    const OIIO::ParamValue* icc = spec.find_attribute("ICCProfile");
    if (icc && icc->type().basetype == OIIO::TypeDesc::UINT8 && icc->type().numelements() > 0) {
        const auto* bytes = static_cast<const uint8_t*>(icc->data());
        const std::vector<uint8_t> profile(bytes, bytes + icc->type().numelements());
        info.iccProfile = iccProfileDescription(profile);
        if (info.iccProfile.empty())
            info.iccProfile = "unnamed";
        std::string lowered = info.iccProfile;
        for (char& ch : lowered)
            ch = char(std::tolower(static_cast<unsigned char>(ch)));
        info.iccIsSrgb = lowered.find("srgb") != std::string::npos;
    }
    return info;
}

// Turns a stored image upright by its EXIF/TIFF orientation: the pixel at (x, y) of the upright
// image (W x H) comes from the stored one (w x h) at the position below.
template <class T>
void reorient(std::vector<T>& pixels, int w, int h, int channels, int orientation) {
    if (orientation <= 1 || orientation > 8 || pixels.size() != size_t(w) * h * channels)
        return; // upright already, or not the vector of this image's format
    const bool turn = orientation >= 5;
    const int W = turn ? h : w;
    const int H = turn ? w : h;
    std::vector<T> out(pixels.size());
    for (int y = 0; y < H; ++y) {
        for (int x = 0; x < W; ++x) {
            int sx = x, sy = y;
            switch (orientation) {
            case 2: // mirrored left-right
                sx = w - 1 - x;
                break;
            case 3: // upside down
                sx = w - 1 - x;
                sy = h - 1 - y;
                break;
            case 4: // mirrored top-bottom
                sy = h - 1 - y;
                break;
            case 5: // transposed
                sx = y;
                sy = x;
                break;
            case 6: // to be turned a quarter clockwise
                sx = y;
                sy = h - 1 - x;
                break;
            case 7: // transversed
                sx = w - 1 - y;
                sy = h - 1 - x;
                break;
            case 8: // to be turned a quarter counter-clockwise
                sx = w - 1 - y;
                sy = x;
                break;
            default:
                break;
            }
            const T* s = pixels.data() + (size_t(sy) * w + sx) * channels;
            std::copy(s, s + channels, out.data() + (size_t(y) * W + x) * channels);
        }
    }
    pixels.swap(out);
}

uint32_t be32(const std::vector<uint8_t>& b, size_t at) {
    return at + 4 <= b.size() ? (uint32_t(b[at]) << 24) | (uint32_t(b[at + 1]) << 16) |
                                    (uint32_t(b[at + 2]) << 8) | uint32_t(b[at + 3])
                              : 0;
}

} // namespace

std::string iccProfileDescription(const std::vector<uint8_t>& b) {
    // ICC.1: a 128-byte header ('acsp' at 36), a tag count and table of (signature, offset,
    // size); the 'desc' tag is of type 'desc' (v2: ASCII) or 'mluc' (v4: UTF-16BE records).
    if (b.size() < 132 || be32(b, 36) != 0x61637370u)
        return {};
    const uint32_t tags = be32(b, 128);
    std::string out;
    for (uint32_t t = 0; t < tags && t < 1024; ++t) {
        const size_t entry = 132 + size_t(t) * 12;
        if (entry + 12 > b.size())
            break;
        if (be32(b, entry) != 0x64657363u) // 'desc'
            continue;
        const size_t at = be32(b, entry + 4);
        const size_t size = be32(b, entry + 8);
        if (at >= b.size() || size > b.size() - at || size < 12)
            return {};
        const uint32_t type = be32(b, at);
        if (type == 0x64657363u) { // 'desc': count, then ASCII with its NUL
            const size_t n = std::min<size_t>(be32(b, at + 8), size - 12);
            for (size_t k = 0; k < n && b[at + 12 + k] != 0; ++k)
                out += char(b[at + 12 + k]);
        } else if (type == 0x6D6C7563u && size >= 28) { // 'mluc': the first record
            const size_t length = be32(b, at + 20);
            const size_t offset = be32(b, at + 24);
            if (offset < size && length <= size - offset) {
                for (size_t k = 0; k + 1 < length; k += 2) {
                    const unsigned code =
                        (unsigned(b[at + offset + k]) << 8) | b[at + offset + k + 1];
                    if (code == 0)
                        break;
                    out += code < 0x80 ? char(code) : '?';
                }
            }
        }
        break;
    }
    // One line of printable text.
    for (char& c : out)
        if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7E)
            c = '?';
    while (!out.empty() && out.back() == ' ')
        out.pop_back();
    return out;
}

Result<ImageInfo> readImageInfo(const std::string& path) {
    std::unique_ptr<OIIO::ImageInput> in;
    auto info = openInput(path, in);
    if (in)
        in->close();
    return info;
}

Result<RawImage> readImage(const std::string& path) {
    std::unique_ptr<OIIO::ImageInput> in;
    auto info = openInput(path, in);
    if (!info)
        return info.status();
    RawImage image;
    image.info = *info;
    const size_t values = size_t(info->width) * info->height * info->channels;
    const int storedWidth = in->spec().width;
    const int storedHeight = in->spec().height;
    void* data = nullptr;
    try {
        switch (info->format) {
        case SampleFormat::UInt8:
            image.u8.resize(values);
            data = image.u8.data();
            break;
        case SampleFormat::UInt16:
            image.u16.resize(values);
            data = image.u16.data();
            break;
        case SampleFormat::Float:
            image.f32.resize(values);
            data = image.f32.data();
            break;
        }
    } catch (const std::bad_alloc&) {
        return Status::error(ErrorCode::BadInput,
                             "cannot read " + path + ": not enough memory for the image");
    }
    // A file cut short may still "read": libjpeg fills the missing rows with grey and warns
    // ("Premature end of JPEG file"), which OpenImageIO keeps as the input's error. Either way
    // the pixels are not the file's: bad input, named.
    const bool read = in->read_image(0, 0, 0, info->channels, typeOf(info->format), data);
    if (!read || in->has_error()) {
        std::string message = oiioError(in->geterror());
        return Status::error(ErrorCode::BadInput, "cannot read " + path + ": " + message);
    }
    in->close();
    if (info->orientation > 1) {
        try {
            reorient(image.u8, storedWidth, storedHeight, info->channels, info->orientation);
            reorient(image.u16, storedWidth, storedHeight, info->channels, info->orientation);
            reorient(image.f32, storedWidth, storedHeight, info->channels, info->orientation);
        } catch (const std::bad_alloc&) {
            return Status::error(ErrorCode::BadInput,
                                 "cannot read " + path + ": not enough memory for the image");
        }
    }
    return image;
}

struct RowReader::Impl {
    std::string path;
    std::unique_ptr<OIIO::ImageInput> in;
    ImageInfo info;
    int next = 0; // the first row a sequential read continues from
};

RowReader::RowReader() : impl_(std::make_unique<Impl>()) {}
RowReader::~RowReader() {
    close();
}
RowReader::RowReader(RowReader&&) noexcept = default;
RowReader& RowReader::operator=(RowReader&&) noexcept = default;

Status RowReader::open(const std::string& path) {
    close();
    if (!impl_)
        impl_ = std::make_unique<Impl>();
    auto info = openInput(path, impl_->in);
    if (!info) {
        impl_->in.reset();
        return info.status();
    }
    impl_->path = path;
    impl_->info = *info;
    impl_->next = 0;
    return Status::ok();
}

bool RowReader::isOpen() const {
    return impl_ && impl_->in;
}

const ImageInfo& RowReader::info() const {
    return impl_->info;
}

void RowReader::close() {
    if (impl_ && impl_->in) {
        impl_->in->close();
        impl_->in.reset();
    }
}

Status RowReader::readRows(int y0, int y1, RawImage& out) {
    if (!isOpen())
        return Status::error(ErrorCode::Internal, "RowReader: no file open");
    Impl& d = *impl_;
    const ImageInfo& info = d.info;
    if (y0 < 0 || y1 > info.height || y0 >= y1)
        return Status::error(ErrorCode::InvalidArgument,
                             "cannot read rows " + std::to_string(y0) + ".." + std::to_string(y1) +
                                 " of " + d.path + " (" + std::to_string(info.height) + " rows)");
    out.info = info;
    out.info.height = y1 - y0;
    const size_t rowValues = size_t(info.width) * info.channels;
    const size_t values = rowValues * size_t(y1 - y0);
    out.u8.clear();
    out.u16.clear();
    out.f32.clear();
    if (info.orientation != 1) { // rows of the upright image are not rows of the file
        auto whole = readImage(d.path);
        if (!whole)
            return whole.status();
        auto copyRows = [&](const auto& src, auto& dst) {
            dst.assign(src.begin() + ptrdiff_t(rowValues * y0),
                       src.begin() + ptrdiff_t(rowValues * y1));
        };
        copyRows(whole->u8, out.u8);
        copyRows(whole->u16, out.u16);
        copyRows(whole->f32, out.f32);
        return Status::ok();
    }
    if (y0 < d.next) { // before the rows already read: start again
        const std::string path = d.path;
        RELUME_TRY(open(path));
    }
    void* data = nullptr;
    try {
        switch (info.format) {
        case SampleFormat::UInt8:
            out.u8.resize(values);
            data = out.u8.data();
            break;
        case SampleFormat::UInt16:
            out.u16.resize(values);
            data = out.u16.data();
            break;
        case SampleFormat::Float:
            out.f32.resize(values);
            data = out.f32.data();
            break;
        }
    } catch (const std::bad_alloc&) {
        return Status::error(ErrorCode::BadInput,
                             "cannot read " + d.path + ": not enough memory for its rows");
    }
    const OIIO::ImageSpec& spec = d.in->spec();
    if (!d.in->read_scanlines(0, 0, spec.y + y0, spec.y + y1, 0, 0, info.channels,
                              typeOf(info.format), data)) {
        const std::string message = oiioError(d.in->geterror());
        d.next = info.height + 1; // the next read starts again
        return Status::error(ErrorCode::BadInput, "cannot read " + d.path + ": " + message);
    }
    d.next = y1;
    return Status::ok();
}

Status writeImage(const std::string& path, const RawImage& image) {
    return writeImage(path, image, WriteOptions{});
}

Status writeImage(const std::string& path, const RawImage& image, const WriteOptions& options) {
    const ImageInfo& info = image.info;
    if (info.width <= 0 || info.height <= 0 || info.channels <= 0)
        return Status::error(ErrorCode::InvalidArgument, "cannot write " + path + ": empty image");
    const size_t values = size_t(info.width) * info.height * info.channels;
    const void* data = nullptr;
    size_t have = 0;
    switch (info.format) {
    case SampleFormat::UInt8:
        data = image.u8.data();
        have = image.u8.size();
        break;
    case SampleFormat::UInt16:
        data = image.u16.data();
        have = image.u16.size();
        break;
    case SampleFormat::Float:
        data = image.f32.data();
        have = image.f32.size();
        break;
    }
    if (have != values)
        return Status::error(ErrorCode::InvalidArgument,
                             "cannot write " + path + ": the pixel buffer holds " +
                                 std::to_string(have) + " values, the image needs " +
                                 std::to_string(values));

    std::error_code ec;
    const std::filesystem::path folder = std::filesystem::path(path).parent_path();
    if (!folder.empty() && !std::filesystem::is_directory(folder, ec))
        return Status::error(ErrorCode::IoError, "cannot write " + path + ": the folder " +
                                                     folder.string() + " does not exist");
    // The writer is chosen by the target's extension; the temporary name keeps it too.
    auto out = OIIO::ImageOutput::create(path);
    if (!out)
        return Status::error(ErrorCode::InvalidArgument,
                             "cannot write " + path + ": no image writer for its extension (" +
                                 oiioError(std::string()) + ")");
    const std::string temp = temporaryPathFor(path);
    auto fail = [&](const std::string& what) {
        out.reset(); // closes the file before it is removed
        std::remove(temp.c_str());
        return Status::error(ErrorCode::IoError,
                             "cannot write " + path + ": " + oiioError(what, temp, path));
    };
    OIIO::ImageSpec spec(info.width, info.height, info.channels, typeOf(info.format));
    spec.attribute("oiio:UnassociatedAlpha", 1); // write the given values, do not un-premultiply
    if (options.quality > 0) {
        const int q = std::min(options.quality, 100);
        spec.attribute("Compression", "jpeg:" + std::to_string(q));
        spec.attribute("CompressionQuality", q);
    }
    if (options.fullChroma)
        spec.attribute("jpeg:subsampling", "4:4:4");
    if (options.orientation >= 1 && options.orientation <= 8)
        spec.attribute("Orientation", options.orientation);
    if (!options.iccProfile.empty())
        spec.attribute("ICCProfile",
                       OIIO::TypeDesc(OIIO::TypeDesc::UINT8, int(options.iccProfile.size())),
                       options.iccProfile.data());
    // zlib level 4 instead of OIIO's 6: 2.5x faster for ~6% larger files (data sets are big).
    spec.attribute("png:compressionLevel", 4);
    // Formats that can write to memory (PNG, EXR, TIFF, JPEG, ...) are encoded into a buffer and
    // written with writeFileAtomic, which checks every write() and the final flush: some of
    // OpenImageIO's writers ignore a failed write (a full disk, a size limit) and report success.
    if (out->supports("ioproxy")) {
        std::vector<unsigned char> buffer;
        OIIO::Filesystem::IOVecOutput proxy(buffer);
        if (!out->set_ioproxy(&proxy) || !out->open(path, spec)) {
            const std::string e = out->geterror();
            return Status::error(ErrorCode::IoError, "cannot write " + path + ": " + oiioError(e));
        }
        const bool wrote = out->write_image(typeOf(info.format), data);
        const bool closed = out->close();
        if (!wrote || !closed) {
            const std::string e = out->geterror();
            return Status::error(ErrorCode::IoError, "cannot write " + path + ": " + oiioError(e));
        }
        out.reset();
        return writeFileAtomic(path, std::span<const uint8_t>(buffer.data(), buffer.size()));
    }
    if (!out->open(temp, spec))
        return fail(out->geterror());
    if (!out->write_image(typeOf(info.format), data))
        return fail(out->geterror());
    if (!out->close())
        return fail(out->geterror());
    out.reset();
    // This writer goes straight to the file and may not report a failed write: read it back.
    {
        auto check = OIIO::ImageInput::open(temp);
        std::vector<float> back(values);
        const bool ok =
            check && check->spec().width == info.width && check->spec().height == info.height &&
            check->read_image(0, 0, 0, info.channels, OIIO::TypeDesc::FLOAT, back.data());
        if (check)
            check->close();
        if (!ok) {
            std::remove(temp.c_str());
            return Status::error(ErrorCode::IoError, "cannot write " + path +
                                                         ": the written file does not read back "
                                                         "(disk full or a size limit?)");
        }
    }
    if (std::rename(temp.c_str(), path.c_str()) != 0) {
        std::string reason = std::strerror(errno);
        std::remove(temp.c_str());
        return Status::error(ErrorCode::IoError,
                             "cannot write " + path + ": rename failed (" + reason + ")");
    }
    return Status::ok();
}

Status writeImage8(const std::string& path, const ImageF& linear, Transfer transfer) {
    if (linear.width <= 0 || linear.height <= 0 || linear.channels <= 0 ||
        linear.data.size() != size_t(linear.width) * linear.height * linear.channels)
        return Status::error(ErrorCode::InvalidArgument,
                             "cannot write " + path + ": empty or inconsistent image");
    RawImage raw;
    raw.info = {linear.width, linear.height, linear.channels, SampleFormat::UInt8};
    raw.u8.resize(linear.data.size());
    // Alpha (the 2nd of 2 or 4th of 4 channels) is coverage, not radiance: no curve on it.
    const int alpha = (linear.channels == 2 || linear.channels == 4) ? linear.channels - 1 : -1;
    for (size_t i = 0; i < linear.data.size(); ++i) {
        const int c = int(i % size_t(linear.channels));
        const float v = linear.data[i];
        raw.u8[i] = (transfer == Transfer::SRGB && c != alpha) ? linearToSrgb8(v) : linearTo8(v);
    }
    return writeImage(path, raw);
}

} // namespace relume
