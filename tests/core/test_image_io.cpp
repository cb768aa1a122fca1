#include "relume/image_io.h"

#include "relume/color.h"
#include "relume/file_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace relume;

namespace {

struct TempDir {
    fs::path path;
    explicit TempDir(const std::string& tag) {
        path = fs::temp_directory_path() /
               ("relume-test-image_io-" + tag + "-" + std::to_string(::getpid()));
        fs::remove_all(path);
        fs::create_directories(path);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
    std::string file(const std::string& name) const { return (path / name).string(); }
    size_t count() const {
        return size_t(std::distance(fs::directory_iterator(path), fs::directory_iterator()));
    }
};

RawImage makeU8(int w, int h, int c) {
    RawImage img;
    img.info = {w, h, c, SampleFormat::UInt8};
    img.u8.resize(size_t(w) * h * c);
    for (size_t i = 0; i < img.u8.size(); ++i)
        img.u8[i] = uint8_t((i * 37 + 11) % 256);
    return img;
}

} // namespace

TEST(ImageIo, Png8RoundTripIsExact) {
    TempDir dir("png8");
    for (int channels : {1, 3, 4}) {
        const std::string path = dir.file("a" + std::to_string(channels) + ".png");
        RawImage img = makeU8(7, 5, channels);
        ASSERT_TRUE(writeImage(path, img).isOk());
        auto info = readImageInfo(path);
        ASSERT_TRUE(info.isOk()) << info.status().message();
        EXPECT_EQ(info->width, 7);
        EXPECT_EQ(info->height, 5);
        EXPECT_EQ(info->channels, channels);
        EXPECT_EQ(info->format, SampleFormat::UInt8);
        auto back = readImage(path);
        ASSERT_TRUE(back.isOk()) << back.status().message();
        // RGBA included: alpha is neither premultiplied on write nor on read.
        EXPECT_EQ(back->u8, img.u8) << channels << " channels";
        EXPECT_TRUE(back->u16.empty());
        EXPECT_TRUE(back->f32.empty());
    }
    EXPECT_EQ(dir.count(), 3u); // no temporary files left behind
}

TEST(ImageIo, Png16RoundTripKeeps16Bits) {
    TempDir dir("png16");
    RawImage img;
    img.info = {6, 4, 3, SampleFormat::UInt16};
    img.u16.resize(6 * 4 * 3);
    for (size_t i = 0; i < img.u16.size(); ++i)
        img.u16[i] = uint16_t((i * 2741 + 5) % 65536);
    const std::string path = dir.file("deep.png");
    ASSERT_TRUE(writeImage(path, img).isOk());
    auto back = readImage(path);
    ASSERT_TRUE(back.isOk()) << back.status().message();
    EXPECT_EQ(back->info.format, SampleFormat::UInt16);
    EXPECT_EQ(back->u16, img.u16);
}

TEST(ImageIo, FloatExrRoundTripIsExact) {
    TempDir dir("exr");
    RawImage img;
    img.info = {5, 3, 3, SampleFormat::Float};
    img.f32.resize(5 * 3 * 3);
    for (size_t i = 0; i < img.f32.size(); ++i)
        img.f32[i] = float(i) * 0.173f - 1.25f + 1e-4f * float(i * i); // negatives and > 1
    const std::string path = dir.file("hdr.exr");
    ASSERT_TRUE(writeImage(path, img).isOk());
    auto back = readImage(path);
    ASSERT_TRUE(back.isOk()) << back.status().message();
    EXPECT_EQ(back->info.format, SampleFormat::Float);
    EXPECT_EQ(back->info.channels, 3);
    EXPECT_EQ(back->f32, img.f32);
}

TEST(ImageIo, WriteImage8AppliesTheTransfer) {
    TempDir dir("w8");
    ImageF lin(3, 2, 4);
    const float values[] = {0.0f, 0.2f, 0.5f, 1.0f, 0.0031f, 0.9f};
    for (int p = 0; p < 6; ++p) {
        for (int c = 0; c < 3; ++c)
            lin.data[size_t(p) * 4 + c] = values[p];
        lin.data[size_t(p) * 4 + 3] = 0.5f; // alpha: never curved
    }
    ASSERT_TRUE(writeImage8(dir.file("s.png"), lin, Transfer::SRGB).isOk());
    ASSERT_TRUE(writeImage8(dir.file("l.png"), lin, Transfer::Linear).isOk());
    auto s = readImage(dir.file("s.png"));
    auto l = readImage(dir.file("l.png"));
    ASSERT_TRUE(s.isOk() && l.isOk());
    for (int p = 0; p < 6; ++p) {
        EXPECT_EQ(s->u8[size_t(p) * 4], linearToSrgb8(values[p]));
        EXPECT_EQ(l->u8[size_t(p) * 4], linearTo8(values[p]));
        EXPECT_EQ(s->u8[size_t(p) * 4 + 3], 128);
        EXPECT_EQ(l->u8[size_t(p) * 4 + 3], 128);
    }
}

TEST(ImageIo, MissingFileIsNamed) {
    TempDir dir("missing");
    const std::string path = dir.file("nothing.png");
    auto r = readImage(path);
    ASSERT_FALSE(r.isOk());
    EXPECT_EQ(r.status().code(), ErrorCode::BadInput);
    EXPECT_NE(r.status().message().find(path), std::string::npos) << r.status().message();
    auto i = readImageInfo(path);
    ASSERT_FALSE(i.isOk());
    EXPECT_NE(i.status().message().find(path), std::string::npos);
}

TEST(ImageIo, CorruptFileIsNamed) {
    TempDir dir("corrupt");
    const std::string path = dir.file("broken.png");
    const std::string junk = "this is not a PNG file at all";
    ASSERT_TRUE(writeTextFileAtomic(path, junk).isOk());
    auto r = readImage(path);
    ASSERT_FALSE(r.isOk());
    EXPECT_NE(r.status().message().find(path), std::string::npos) << r.status().message();

    // A truncated real PNG: the header reads, the pixels do not.
    RawImage img = makeU8(64, 64, 3);
    const std::string good = dir.file("good.png");
    ASSERT_TRUE(writeImage(good, img).isOk());
    auto bytes = readFile(good);
    ASSERT_TRUE(bytes.isOk());
    bytes->resize(bytes->size() / 2);
    const std::string cut = dir.file("cut.png");
    ASSERT_TRUE(writeFileAtomic(cut, *bytes).isOk());
    auto c = readImage(cut);
    ASSERT_FALSE(c.isOk());
    EXPECT_NE(c.status().message().find(cut), std::string::npos) << c.status().message();
}

TEST(ImageIo, WriteRejectsBadBuffersAndUnknownFormats) {
    TempDir dir("badwrite");
    RawImage img = makeU8(4, 4, 3);
    img.u8.pop_back();
    Status s = writeImage(dir.file("short.png"), img);
    ASSERT_FALSE(s.isOk());
    EXPECT_EQ(s.code(), ErrorCode::InvalidArgument);
    EXPECT_NE(s.message().find("short.png"), std::string::npos);

    Status u = writeImage(dir.file("x.unknownext"), makeU8(4, 4, 3));
    ASSERT_FALSE(u.isOk());
    EXPECT_NE(u.message().find("x.unknownext"), std::string::npos) << u.message();

    const std::string nowhere = dir.file("no/folder/x.png");
    Status n = writeImage(nowhere, makeU8(4, 4, 3));
    ASSERT_FALSE(n.isOk());
    EXPECT_NE(n.message().find(nowhere), std::string::npos) << n.message();
    EXPECT_EQ(dir.count(), 0u);
}

TEST(ImageIo, OverwriteReplacesTheFile) {
    TempDir dir("overwrite");
    const std::string path = dir.file("a.png");
    ASSERT_TRUE(writeImage(path, makeU8(4, 4, 3)).isOk());
    ASSERT_TRUE(writeImage(path, makeU8(8, 2, 1)).isOk());
    auto info = readImageInfo(path);
    ASSERT_TRUE(info.isOk());
    EXPECT_EQ(info->width, 8);
    EXPECT_EQ(info->channels, 1);
    EXPECT_EQ(dir.count(), 1u);
}

// ---- Inputs as real cameras write them ----

namespace {

void put32(std::vector<uint8_t>& b, size_t at, uint32_t v) {
    b[at] = uint8_t(v >> 24);
    b[at + 1] = uint8_t(v >> 16);
    b[at + 2] = uint8_t(v >> 8);
    b[at + 3] = uint8_t(v);
}

// A minimal, well-formed RGB display ICC profile whose only tag is its description: 'desc'
// (ICC v2, ASCII) or, when mluc is set, 'mluc' (ICC v4, UTF-16BE).
std::vector<uint8_t> iccProfile(const std::string& description, bool mluc = false) {
    std::vector<uint8_t> tag;
    auto append32 = [&](uint32_t v) {
        tag.resize(tag.size() + 4);
        put32(tag, tag.size() - 4, v);
    };
    if (!mluc) {
        append32(0x64657363); // 'desc'
        append32(0);
        append32(uint32_t(description.size() + 1));
        tag.insert(tag.end(), description.begin(), description.end());
        tag.push_back(0);
        tag.resize(tag.size() + 4 + 2 + 1 + 67, 0); // empty Unicode and ScriptCode parts
    } else {
        append32(0x6D6C7563); // 'mluc'
        append32(0);
        append32(1);  // one record
        append32(12); // record size
        tag.push_back('e');
        tag.push_back('n');
        tag.push_back('U');
        tag.push_back('S');
        append32(uint32_t(description.size() * 2));
        append32(28);
        for (char c : description) {
            tag.push_back(0);
            tag.push_back(uint8_t(c));
        }
    }
    while (tag.size() % 4)
        tag.push_back(0);
    std::vector<uint8_t> b(144, 0);
    put32(b, 8, mluc ? 0x04200000 : 0x02100000); // version
    put32(b, 12, 0x6D6E7472);                    // 'mntr'
    put32(b, 16, 0x52474220);                    // 'RGB '
    put32(b, 20, 0x58595A20);                    // 'XYZ '
    put32(b, 36, 0x61637370);                    // 'acsp'
    put32(b, 68, 0x0000F6D6);                    // D50 illuminant
    put32(b, 72, 0x00010000);
    put32(b, 76, 0x0000D32D);
    put32(b, 128, 1); // one tag
    put32(b, 132, 0x64657363);
    put32(b, 136, 144);
    put32(b, 140, uint32_t(tag.size()));
    // Grown then copied: GCC 12 warns -Warray-bounds (falsely) on insert at the end here.
    b.resize(144 + tag.size());
    std::copy(tag.begin(), tag.end(), b.begin() + 144);
    put32(b, 0, uint32_t(b.size()));
    return b;
}

} // namespace

// Every EXIF/TIFF orientation, on a lossless TIFF: the pixels come back upright, as the TIFF 6.0
// and EXIF definitions say ("the 0th row is the visual ... side, the 0th column the visual ...").
// (OpenImageIO 2.4's ImageBufAlgo::reorient swaps 5 and 7, its issue #4661: not used.)
TEST(ImageIo, EveryOrientationIsTurnedUpright) {
    TempDir dir("orient");
    RawImage img;
    img.info = {3, 2, 1, SampleFormat::UInt8};
    img.u8 = {10, 20, 30, 40, 50, 60}; // stored rows: 10 20 30 / 40 50 60
    const std::vector<std::vector<uint8_t>> upright = {
        {10, 20, 30, 40, 50, 60}, // 1: as stored
        {30, 20, 10, 60, 50, 40}, // 2: mirrored left-right
        {60, 50, 40, 30, 20, 10}, // 3: upside down
        {40, 50, 60, 10, 20, 30}, // 4: mirrored top-bottom
        {10, 40, 20, 50, 30, 60}, // 5: transposed (2 x 3 from here on)
        {40, 10, 50, 20, 60, 30}, // 6: stored turned a quarter clockwise
        {60, 30, 50, 20, 40, 10}, // 7: transversed
        {30, 60, 20, 50, 10, 40}, // 8: stored turned a quarter counter-clockwise
    };
    for (int o = 1; o <= 8; ++o) {
        const std::string path = dir.file("o" + std::to_string(o) + ".tif");
        WriteOptions options;
        options.orientation = o;
        ASSERT_TRUE(writeImage(path, img, options).isOk());
        auto info = readImageInfo(path);
        ASSERT_TRUE(info.isOk()) << info.status().message();
        EXPECT_EQ(info->orientation, o);
        EXPECT_EQ(info->width, o >= 5 ? 2 : 3) << "orientation " << o;
        EXPECT_EQ(info->height, o >= 5 ? 3 : 2) << "orientation " << o;
        auto back = readImage(path);
        ASSERT_TRUE(back.isOk()) << back.status().message();
        EXPECT_EQ(back->info.width, info->width);
        EXPECT_EQ(back->u8, upright[size_t(o - 1)]) << "orientation " << o;
    }
}

// A portrait photo as cameras write it: landscape pixels and EXIF orientation 6.
TEST(ImageIo, JpegExifOrientationIsHonoured) {
    TempDir dir("exif");
    RawImage img;
    img.info = {32, 16, 3, SampleFormat::UInt8};
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 32; ++x) {
            const bool left = x < 16; // stored left half red, right half blue
            img.u8.push_back(left ? 220 : 20);
            img.u8.push_back(20);
            img.u8.push_back(left ? 20 : 220);
        }
    const std::string path = dir.file("portrait.jpg");
    WriteOptions options;
    options.orientation = 6;
    options.quality = 95;
    ASSERT_TRUE(writeImage(path, img, options).isOk());
    auto back = readImage(path);
    ASSERT_TRUE(back.isOk()) << back.status().message();
    EXPECT_EQ(back->info.orientation, 6);
    ASSERT_EQ(back->info.width, 16);
    ASSERT_EQ(back->info.height, 32);
    // Turned a quarter clockwise: the stored left half is now the top half.
    auto at = [&](int x, int y, int c) { return int(back->u8[(size_t(y) * 16 + x) * 3 + c]); };
    EXPECT_GT(at(8, 4, 0), 180);
    EXPECT_LT(at(8, 4, 2), 60);
    EXPECT_LT(at(8, 27, 0), 60);
    EXPECT_GT(at(8, 27, 2), 180);
}

TEST(ImageIo, Tiff16RoundTripKeeps16Bits) {
    TempDir dir("tif16");
    RawImage img;
    img.info = {6, 4, 3, SampleFormat::UInt16};
    for (size_t i = 0; i < 6 * 4 * 3; ++i)
        img.u16.push_back(uint16_t((i * 2741 + 3) % 65536)); // most are not 257 * an 8-bit value
    const std::string path = dir.file("deep.tif");
    ASSERT_TRUE(writeImage(path, img).isOk());
    auto info = readImageInfo(path);
    ASSERT_TRUE(info.isOk());
    EXPECT_EQ(info->format, SampleFormat::UInt16);
    auto back = readImage(path);
    ASSERT_TRUE(back.isOk()) << back.status().message();
    EXPECT_EQ(back->info.format, SampleFormat::UInt16);
    EXPECT_EQ(back->u16, img.u16);
}

TEST(ImageIo, IccProfileDescriptions) {
    EXPECT_EQ(iccProfileDescription(iccProfile("Adobe RGB (1998)")), "Adobe RGB (1998)");
    EXPECT_EQ(iccProfileDescription(iccProfile("Display P3", true)), "Display P3");
    EXPECT_EQ(iccProfileDescription({}), "");
    std::vector<uint8_t> broken = iccProfile("Adobe RGB (1998)");
    broken.resize(150); // the tag points past the end
    EXPECT_EQ(iccProfileDescription(broken), "");
    broken = iccProfile("x");
    broken[36] = 'X'; // not 'acsp'
    EXPECT_EQ(iccProfileDescription(broken), "");
}

// The embedded profile is reported (not converted); sRGB is recognised by its description.
TEST(ImageIo, EmbeddedIccProfileIsReported) {
    TempDir dir("icc");
    RawImage img = makeU8(8, 8, 3);
    for (const char* ext : {".jpg", ".png", ".tif"}) {
        const std::string path = dir.file(std::string("adobe") + ext);
        WriteOptions options;
        options.iccProfile = iccProfile("Adobe RGB (1998)");
        ASSERT_TRUE(writeImage(path, img, options).isOk()) << ext;
        auto info = readImageInfo(path);
        ASSERT_TRUE(info.isOk()) << info.status().message();
        EXPECT_EQ(info->iccProfile, "Adobe RGB (1998)") << ext;
        EXPECT_FALSE(info->iccIsSrgb) << ext;
        auto back = readImage(path);
        ASSERT_TRUE(back.isOk());
        EXPECT_EQ(back->info.iccProfile, "Adobe RGB (1998)") << ext;
        if (std::string(ext) != ".jpg") {
            EXPECT_EQ(back->u8, img.u8) << ext << ": the pixels are read as stored";
        }
    }
    const std::string srgb = dir.file("srgb.jpg");
    WriteOptions options;
    options.iccProfile = iccProfile("sRGB IEC61966-2.1");
    ASSERT_TRUE(writeImage(srgb, img, options).isOk());
    auto info = readImageInfo(srgb);
    ASSERT_TRUE(info.isOk());
    EXPECT_EQ(info->iccProfile, "sRGB IEC61966-2.1");
    EXPECT_TRUE(info->iccIsSrgb);
    const std::string none = dir.file("none.jpg");
    ASSERT_TRUE(writeImage(none, img).isOk());
    auto plain = readImageInfo(none);
    ASSERT_TRUE(plain.isOk());
    EXPECT_EQ(plain->iccProfile, "");
    EXPECT_TRUE(plain->iccIsSrgb);
}
