// Image files cut short are bad input: readImage (and so the data set loader) refuses them with
// a message naming the file, instead of handing back a frame whose missing rows are grey.
// Fixtures are written here from a small image and truncated at several points.
#include "relume/dataset.h"
#include "relume/file_util.h"
#include "relume/image_io.h"
#include "relume/light_file.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace relume;

namespace {

struct TempDir : test::TempDir {
    explicit TempDir(const std::string& tag) : test::TempDir("truncated", tag) {}
};

// 64 x 48 RGB with detail everywhere (so every part of the file carries pixels).
RawImage texture() {
    RawImage img;
    const int w = 64, h = 48;
    img.info = {w, h, 3, SampleFormat::UInt8};
    img.u8.resize(size_t(w) * h * 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c)
                img.u8[(size_t(y) * w + x) * 3 + c] =
                    uint8_t((x * 7 + y * 13 + c * 50 + ((x ^ y) & 7) * 20) & 0xff);
    return img;
}

std::vector<uint8_t> bytesOf(const std::string& path) {
    auto b = readFile(path);
    EXPECT_TRUE(b.isOk()) << b.status().message();
    return b ? *b : std::vector<uint8_t>{};
}

void writeBytes(const std::string& path, const std::vector<uint8_t>& b, size_t n) {
    std::ofstream f(path, std::ios::binary);
    f.write(reinterpret_cast<const char*>(b.data()), std::streamsize(n));
}

// The whole file reads; every cut (fractions of its size) is refused naming the file.
void expectCutsRefused(const std::string& ext) {
    TempDir dir(ext);
    const std::string whole = dir.file("whole." + ext);
    ASSERT_TRUE(writeImage(whole, texture()).isOk());
    auto ok = readImage(whole);
    ASSERT_TRUE(ok.isOk()) << ok.status().message();
    const std::vector<uint8_t> b = bytesOf(whole);
    ASSERT_GT(b.size(), 200u);
    for (double f : {0.3, 0.5, 0.7, 0.9}) {
        const size_t n = size_t(f * double(b.size()));
        const std::string cut = dir.file("cut_" + std::to_string(int(f * 100)) + "." + ext);
        writeBytes(cut, b, n);
        auto r = readImage(cut);
        EXPECT_FALSE(r.isOk()) << ext << " cut at " << n << " of " << b.size()
                               << " bytes was read as an image";
        if (!r.isOk()) {
            EXPECT_NE(r.status().message().find(cut), std::string::npos) << r.status().message();
            EXPECT_EQ(r.status().code(), ErrorCode::BadInput) << r.status().message();
        }
    }
}

} // namespace

TEST(TruncatedImages, JpegCutAnywhereIsRefused) {
    expectCutsRefused("jpg");
}

TEST(TruncatedImages, PngCutAnywhereIsRefused) {
    expectCutsRefused("png");
}

TEST(TruncatedImages, TiffCutAnywhereIsRefused) {
    expectCutsRefused("tif");
}

// The loader behind `relume-cli encode` and the studio: a data set with one truncated JPEG
// fails, naming that file.
TEST(TruncatedImages, DataSetWithATruncatedJpegFailsNamingIt) {
    TempDir dir("dataset");
    std::vector<std::string> names;
    std::vector<Eigen::Vector3d> dirs;
    for (int i = 0; i < 4; ++i) {
        const std::string name = "img" + std::to_string(i) + ".jpg";
        ASSERT_TRUE(writeImage(dir.file(name), texture()).isOk());
        names.push_back(name);
        dirs.push_back(Eigen::Vector3d(0.3 * (i - 1.5), 0.2, 1.0).normalized());
    }
    const std::string lp = dir.file("lights.lp");
    ASSERT_TRUE(writeLightFile(lp, names, dirs).isOk());
    auto good = loadDataSet(lp);
    ASSERT_TRUE(good.isOk()) << good.status().message();

    const std::vector<uint8_t> b = bytesOf(dir.file("img2.jpg"));
    writeBytes(dir.file("img2.jpg"), b, b.size() / 2);
    auto bad = loadDataSet(lp);
    ASSERT_FALSE(bad.isOk()) << "a data set with a JPEG cut in half loaded";
    EXPECT_NE(bad.status().message().find("img2.jpg"), std::string::npos) << bad.status().message();
}
