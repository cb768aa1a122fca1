#include "relume/image_io.h"

#include "relume/color.h"
#include "relume/file_util.h"

#include <gtest/gtest.h>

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
