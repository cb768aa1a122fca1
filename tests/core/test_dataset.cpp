#include "relume/dataset.h"

#include "relume/color.h"
#include "relume/file_util.h"
#include "relume/image_io.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace relume;

namespace {

struct TempDir {
    fs::path path;
    explicit TempDir(const std::string& tag) {
        path = fs::temp_directory_path() /
               ("relume-test-dataset-" + tag + "-" + std::to_string(::getpid()));
        fs::remove_all(path);
        fs::create_directories(path);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
    std::string file(const std::string& name) const { return (path / name).string(); }
    void text(const std::string& name, const std::string& t) const {
        ASSERT_TRUE(writeTextFileAtomic(file(name), t).isOk());
    }
};

// A w x h image with c channels whose values depend on (image, pixel, channel).
RawImage pattern(int w, int h, int c, SampleFormat f, int seed) {
    RawImage img;
    img.info = {w, h, c, f};
    const size_t n = size_t(w) * h * c;
    for (size_t k = 0; k < n; ++k) {
        const unsigned v = unsigned(k * 53 + seed * 101 + 7);
        if (f == SampleFormat::UInt8)
            img.u8.push_back(uint8_t(v % 256));
        else if (f == SampleFormat::UInt16)
            img.u16.push_back(uint16_t((v * 257) % 65536));
        else
            img.f32.push_back(float(v % 1000) / 400.0f - 0.1f);
    }
    return img;
}

void writeThree(const TempDir& dir, int channels, SampleFormat f, const std::string& ext) {
    std::string lp = "3\n";
    const char* names[] = {"a", "b", "c"};
    const char* dirs[] = {" 0 0 1\n", " 1 0 1\n", " 0 1 1\n"};
    for (int i = 0; i < 3; ++i) {
        ASSERT_TRUE(writeImage(dir.file(std::string(names[i]) + ext), pattern(5, 4, channels, f, i))
                        .isOk());
        lp += std::string(names[i]) + ext + dirs[i];
    }
    dir.text("lights.lp", lp);
}

void expectErrorNaming(const Result<DataSet>& r, const std::vector<std::string>& parts) {
    ASSERT_FALSE(r.isOk());
    if (std::getenv("RELUME_TEST_PRINT"))
        std::printf("  message: %s\n", r.status().message().c_str());
    for (const auto& p : parts)
        EXPECT_NE(r.status().message().find(p), std::string::npos)
            << "message: " << r.status().message() << "\nmissing: " << p;
}

} // namespace

TEST(DataSet, StackLinearAndDisplayForEachFormat) {
    ImageStack s8;
    s8.allocate(2, 2, 2, SampleFormat::UInt8, Transfer::SRGB);
    ASSERT_EQ(s8.u8.size(), 24u);
    s8.u8Image(1)[3 * 3 + 1] = 128; // image 1, pixel (1, 1), green
    EXPECT_FLOAT_EQ(s8.linear(1, 1, 1, 1), srgbToLinear(128.0f / 255.0f));
    EXPECT_FLOAT_EQ(s8.linear(1, 5, 9, 1), s8.linear(1, 1, 1, 1)); // clamped coordinates
    EXPECT_FLOAT_EQ(s8.linear(1, -3, -3, 1), s8.linear(1, 0, 0, 1));
    EXPECT_EQ(s8.display8(1)[3 * 3 + 1], 128);
    ImageF img = s8.linearImage(1);
    EXPECT_FLOAT_EQ(img.at(1, 1, 1), s8.linear(1, 1, 1, 1));

    ImageStack lin8;
    lin8.allocate(1, 1, 1, SampleFormat::UInt8, Transfer::Linear);
    lin8.u8[0] = 51;
    EXPECT_FLOAT_EQ(lin8.linear(0, 0, 0, 0), 51.0f / 255.0f);
    EXPECT_EQ(lin8.display8(0)[0], 51); // 8-bit: the stored bytes whatever the transfer

    ImageStack s16;
    s16.allocate(1, 1, 1, SampleFormat::UInt16, Transfer::SRGB);
    s16.u16[0] = 32768;
    EXPECT_FLOAT_EQ(s16.linear(0, 0, 0, 0), srgbToLinear(32768.0f / 65535.0f));
    EXPECT_EQ(s16.display8(0)[0], 128);
    s16.u16[1] = 65535;
    EXPECT_EQ(s16.display8(0)[1], 255);

    ImageStack l16;
    l16.allocate(1, 1, 1, SampleFormat::UInt16, Transfer::Linear);
    l16.u16[0] = 13107; // 0.2 linear
    EXPECT_FLOAT_EQ(l16.linear(0, 0, 0, 0), 0.2f);
    EXPECT_EQ(l16.display8(0)[0], linearToSrgb8(0.2f));

    ImageStack f;
    f.allocate(1, 1, 1, SampleFormat::Float, Transfer::Linear);
    f.f32 = {0.5f, 2.0f, -1.0f};
    EXPECT_FLOAT_EQ(f.linear(0, 0, 0, 0), 0.5f);
    EXPECT_FLOAT_EQ(f.linear(0, 0, 0, 1), 2.0f); // float: as is, beyond 1 too
    auto d = f.display8(0);
    EXPECT_EQ(d[0], linearToSrgb8(0.5f));
    EXPECT_EQ(d[1], 255);
    EXPECT_EQ(d[2], 0);
}

TEST(DataSet, StackFollowsATransferChangedAfterAllocate) {
    ImageStack s;
    s.allocate(1, 1, 1, SampleFormat::UInt16, Transfer::SRGB);
    s.u16[0] = 13107;
    EXPECT_FLOAT_EQ(s.linear(0, 0, 0, 0), srgbToLinear(0.2f));
    s.transfer = Transfer::Linear; // e.g. the user overrides the transfer of a loaded set
    EXPECT_FLOAT_EQ(s.linear(0, 0, 0, 0), 0.2f);
    EXPECT_FLOAT_EQ(s.linearImage(0).data[0], 0.2f);
    // Out-of-range requests and a mismatched buffer return nothing rather than crash.
    EXPECT_EQ(s.linear(1, 0, 0, 0), 0.0f);
    EXPECT_EQ(s.linear(0, 0, 0, 3), 0.0f);
    EXPECT_TRUE(s.display8(-1).empty());
    s.u16.clear();
    EXPECT_EQ(s.linear(0, 0, 0, 0), 0.0f);
    EXPECT_TRUE(s.linearImage(0).empty());
    EXPECT_TRUE(s.display8(0).empty());
}

TEST(DataSet, LoadsAnEightBitSet) {
    TempDir dir("load8");
    writeThree(dir, 3, SampleFormat::UInt8, ".png");
    std::vector<double> fractions;
    auto r = loadDataSet(dir.path.string(), {}, [&](std::string_view stage, double f) {
        EXPECT_EQ(stage, "read");
        fractions.push_back(f);
        return true;
    });
    ASSERT_TRUE(r.isOk()) << r.status().message();
    const DataSet& set = *r;
    EXPECT_EQ(set.source, dir.file("lights.lp"));
    EXPECT_EQ(set.count(), 3);
    EXPECT_EQ(set.names, (std::vector<std::string>{"a.png", "b.png", "c.png"}));
    EXPECT_NEAR((set.directions[1] - Eigen::Vector3d(1, 0, 1).normalized()).norm(), 0, 1e-15);
    EXPECT_FALSE(set.grid.isGrid);
    EXPECT_EQ(set.stack.format, SampleFormat::UInt8);
    EXPECT_EQ(set.stack.transfer, Transfer::SRGB);
    EXPECT_EQ(set.stack.width, 5);
    EXPECT_EQ(set.stack.height, 4);
    for (int i = 0; i < 3; ++i) {
        RawImage expect = pattern(5, 4, 3, SampleFormat::UInt8, i);
        EXPECT_EQ(set.stack.display8(i), expect.u8);
    }
    ASSERT_FALSE(fractions.empty());
    EXPECT_DOUBLE_EQ(fractions.front(), 0.0);
    EXPECT_DOUBLE_EQ(fractions.back(), 1.0);
    for (size_t k = 1; k < fractions.size(); ++k)
        EXPECT_GE(fractions[k], fractions[k - 1]);
}

TEST(DataSet, GreyIsReplicatedAndAlphaDropped) {
    for (int channels : {1, 2, 4}) {
        TempDir dir("chan" + std::to_string(channels));
        writeThree(dir, channels, SampleFormat::UInt8, ".png");
        auto r = loadDataSet(dir.file("lights.lp"));
        ASSERT_TRUE(r.isOk()) << r.status().message();
        RawImage src = pattern(5, 4, channels, SampleFormat::UInt8, 2);
        auto got = r->stack.display8(2);
        for (int p = 0; p < 20; ++p)
            for (int c = 0; c < 3; ++c) {
                const int from = channels < 3 ? 0 : c;
                EXPECT_EQ(got[size_t(p) * 3 + c], src.u8[size_t(p) * channels + from]);
            }
    }
}

TEST(DataSet, SixteenBitAndFloatSets) {
    TempDir d16("load16");
    writeThree(d16, 3, SampleFormat::UInt16, ".png");
    auto r16 = loadDataSet(d16.path.string());
    ASSERT_TRUE(r16.isOk()) << r16.status().message();
    EXPECT_EQ(r16->stack.format, SampleFormat::UInt16);
    EXPECT_EQ(r16->stack.transfer, Transfer::SRGB);
    EXPECT_EQ(std::vector<uint16_t>(r16->stack.u16.begin() + 60, r16->stack.u16.begin() + 120),
              pattern(5, 4, 3, SampleFormat::UInt16, 1).u16);

    TempDir df("loadf");
    writeThree(df, 3, SampleFormat::Float, ".exr");
    auto rf = loadDataSet(df.path.string());
    ASSERT_TRUE(rf.isOk()) << rf.status().message();
    EXPECT_EQ(rf->stack.format, SampleFormat::Float);
    EXPECT_EQ(rf->stack.transfer, Transfer::Linear); // Auto: float is linear
    RawImage src = pattern(5, 4, 3, SampleFormat::Float, 2);
    EXPECT_FLOAT_EQ(rf->stack.linear(2, 3, 1, 2), src.f32[(1 * 5 + 3) * 3 + 2]);

    // Forced transfers.
    LoadOptions linear;
    linear.transfer = TransferOption::Linear;
    auto forced = loadDataSet(d16.path.string(), linear);
    ASSERT_TRUE(forced.isOk());
    EXPECT_EQ(forced->stack.transfer, Transfer::Linear);
    EXPECT_FLOAT_EQ(forced->stack.linear(0, 0, 0, 0), float(forced->stack.u16[0]) / 65535.0f);
    LoadOptions srgb;
    srgb.transfer = TransferOption::SRGB;
    auto fs = loadDataSet(df.path.string(), srgb);
    ASSERT_TRUE(fs.isOk());
    EXPECT_EQ(fs->stack.transfer, Transfer::SRGB);
}

TEST(DataSet, DetectsAGrid) {
    TempDir dir("grid");
    std::string lp = "6\n";
    int k = 0;
    for (double theta : {0.4, 0.8})
        for (double phi : {0.0, 2.0944, 4.1888}) {
            const std::string name = "g" + std::to_string(k) + ".png";
            ASSERT_TRUE(
                writeImage(dir.file(name), pattern(2, 2, 3, SampleFormat::UInt8, k)).isOk());
            char line[128];
            std::snprintf(line, sizeof line, "%s %.17g %.17g %.17g\n", name.c_str(),
                          std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                          std::cos(theta));
            lp += line;
            ++k;
        }
    dir.text("l.lp", lp);
    auto r = loadDataSet(dir.file("l.lp"));
    ASSERT_TRUE(r.isOk()) << r.status().message();
    EXPECT_TRUE(r->grid.isGrid);
    EXPECT_EQ(r->grid.p(), 2);
    EXPECT_EQ(r->grid.q(), 3);
}

TEST(DataSet, MismatchedImagesNameTheFileAndLine) {
    TempDir dir("mismatch");
    writeThree(dir, 3, SampleFormat::UInt8, ".png");
    ASSERT_TRUE(writeImage(dir.file("c.png"), pattern(6, 4, 3, SampleFormat::UInt8, 2)).isOk());
    expectErrorNaming(loadDataSet(dir.path.string()),
                      {dir.file("lights.lp") + ":4:", dir.file("c.png"), "6x4", "5x4"});

    ASSERT_TRUE(writeImage(dir.file("c.png"), pattern(5, 4, 1, SampleFormat::UInt8, 2)).isOk());
    expectErrorNaming(loadDataSet(dir.path.string()),
                      {"lights.lp:4:", "c.png", "1 channel", "3 channels"});

    ASSERT_TRUE(writeImage(dir.file("c.png"), pattern(5, 4, 3, SampleFormat::UInt16, 2)).isOk());
    expectErrorNaming(loadDataSet(dir.path.string()), {"lights.lp:4:", "c.png", "16-bit"});
}

TEST(DataSet, MissingOrBrokenImageNamesTheFileAndLine) {
    TempDir dir("missing");
    writeThree(dir, 3, SampleFormat::UInt8, ".png");
    fs::remove(dir.file("b.png"));
    expectErrorNaming(loadDataSet(dir.path.string()),
                      {dir.file("lights.lp") + ":3:", dir.file("b.png")});
    dir.text("b.png", "garbage");
    expectErrorNaming(loadDataSet(dir.path.string()), {"lights.lp:3:", dir.file("b.png")});
    fs::remove(dir.file("a.png")); // the first image (read for the reference header)
    expectErrorNaming(loadDataSet(dir.path.string()), {"lights.lp:2:", dir.file("a.png")});
}

TEST(DataSet, NonFiniteFloatPixelsAreNamed) {
    TempDir dir("nan");
    writeThree(dir, 3, SampleFormat::Float, ".exr");
    RawImage bad = pattern(5, 4, 3, SampleFormat::Float, 1);
    bad.f32[(2 * 5 + 3) * 3 + 1] = std::numeric_limits<float>::quiet_NaN(); // pixel (3, 2)
    ASSERT_TRUE(writeImage(dir.file("b.exr"), bad).isOk());
    expectErrorNaming(loadDataSet(dir.path.string()),
                      {"lights.lp:3:", dir.file("b.exr"), "pixel (3, 2)", "NaN"});
    bad.f32[(2 * 5 + 3) * 3 + 1] = 1.0f;
    bad.f32[0] = std::numeric_limits<float>::infinity();
    ASSERT_TRUE(writeImage(dir.file("b.exr"), bad).isOk());
    expectErrorNaming(loadDataSet(dir.path.string()), {"pixel (0, 0)", "infinite"});
}

TEST(DataSet, LightFileErrorsPassThrough) {
    TempDir dir("lperr");
    dir.text("lights.lp", "2\na.png 0 0 1\n");
    expectErrorNaming(loadDataSet(dir.path.string()), {"lights.lp:1:", "N = 2"});
    TempDir none("nolp");
    expectErrorNaming(loadDataSet(none.path.string()), {none.path.string(), "no light file"});
}

TEST(DataSet, CancelStopsTheLoad) {
    TempDir dir("cancel");
    writeThree(dir, 3, SampleFormat::UInt8, ".png");
    int calls = 0;
    auto r = loadDataSet(dir.path.string(), {}, [&](std::string_view, double f) {
        ++calls;
        return f < 0.3; // allow the start and the first image, then cancel
    });
    ASSERT_FALSE(r.isOk());
    EXPECT_EQ(r.status().code(), ErrorCode::Cancelled);
    auto now = loadDataSet(dir.path.string(), {}, [](std::string_view, double) { return false; });
    ASSERT_FALSE(now.isOk());
    EXPECT_EQ(now.status().code(), ErrorCode::Cancelled);
}

TEST(DataSet, ThreadCountDoesNotChangeTheResult) {
    TempDir dir("threads");
    std::string lp = "12\n";
    for (int i = 0; i < 12; ++i) {
        const std::string name = "i" + std::to_string(i) + ".png";
        ASSERT_TRUE(writeImage(dir.file(name), pattern(9, 7, 3, SampleFormat::UInt8, i)).isOk());
        lp += name + " " + std::to_string(i) + " 1 3\n";
    }
    dir.text("l.lp", lp);
    LoadOptions one, two;
    one.threads = 1;
    two.threads = 2;
    auto a = loadDataSet(dir.path.string(), one);
    auto b = loadDataSet(dir.path.string(), two);
    ASSERT_TRUE(a.isOk() && b.isOk());
    EXPECT_EQ(a->stack.u8, b->stack.u8);
}

// ---- Inputs as real rigs write them (light-file fixtures in tests/data/inputs) ----

namespace {

const fs::path kInputs = fs::path(RELUME_TEST_DATA_DIR) / "inputs";

// Four 6x4 PNGs img0..img3.png in DIR (pattern seeds 0..3).
void writeFourImages(const TempDir& dir, const std::string& sub = {},
                     const std::vector<std::string>& names = {"img0.png", "img1.png", "img2.png",
                                                              "img3.png"}) {
    if (!sub.empty())
        fs::create_directories(dir.path / sub);
    for (int i = 0; i < 4; ++i)
        ASSERT_TRUE(writeImage((dir.path / sub / names[size_t(i)]).string(),
                               pattern(6, 4, 3, SampleFormat::UInt8, i))
                        .isOk());
}

bool anyWarningHas(const DataSet& d, const std::string& text) {
    for (const auto& w : d.warnings)
        if (w.find(text) != std::string::npos)
            return true;
    return false;
}

} // namespace

// Each .lp variant loads the same four images and directions; warnings say what was adjusted.
TEST(DataSetInputs, LpVariantsLoad) {
    struct Case {
        const char* fixture;
        std::vector<std::string> images;
        const char* warning; // nullptr: none expected
    };
    const std::vector<Case> cases = {
        {"comma_decimal.lp", {"img0.png", "img1.png", "img2.png", "img3.png"}, nullptr},
        {"no_count.lp", {"img0.png", "img1.png", "img2.png", "img3.png"}, nullptr},
        {"non_unit.lp", {"img0.png", "img1.png", "img2.png", "img3.png"}, "not unit length"},
        {"crlf.lp", {"img0.png", "img1.png", "img2.png", "img3.png"}, nullptr},
        {"windows_paths.lp", {"img0.png", "img1.png", "img2.png", "img3.png"}, "as written"},
        {"spaces.lp", {"img 0.png", "img 1.png", "img 2.png", "img3.png"}, nullptr},
        {"trailing_blank.lp", {"img0.png", "img1.png", "img2.png", "img3.png"}, nullptr},
    };
    for (const Case& c : cases) {
        TempDir dir(std::string("lp-") + c.fixture);
        writeFourImages(dir, {}, c.images);
        fs::copy_file(kInputs / "lp" / c.fixture, dir.path / c.fixture);
        auto r = loadDataSet(dir.path.string());
        ASSERT_TRUE(r.isOk()) << c.fixture << ": " << r.status().message();
        ASSERT_EQ(r->count(), 4) << c.fixture;
        EXPECT_NEAR((r->directions[1] - Eigen::Vector3d(0.5, 0, 0.8660254)).norm(), 0.0, 1e-7)
            << c.fixture;
        const RawImage expect = pattern(6, 4, 3, SampleFormat::UInt8, 3);
        EXPECT_TRUE(std::equal(expect.u8.begin(), expect.u8.end(), r->stack.u8Image(3)))
            << c.fixture;
        if (c.warning) {
            ASSERT_EQ(r->warnings.size(), 1u) << c.fixture;
            EXPECT_TRUE(anyWarningHas(*r, c.warning)) << c.fixture << ": " << r->warnings[0];
            EXPECT_TRUE(anyWarningHas(*r, c.fixture)) << "the warning names the light file";
        } else {
            EXPECT_TRUE(r->warnings.empty()) << c.fixture << ": " << r->warnings[0];
        }
    }
    // An unparseable line: one line naming the file and the line.
    TempDir dir("lp-bad");
    writeFourImages(dir);
    fs::copy_file(kInputs / "lp" / "bad_number.lp", dir.path / "bad_number.lp");
    expectErrorNaming(loadDataSet(dir.path.string()),
                      {dir.file("bad_number.lp") + ":4:", "'zero' is not a finite number"});
}

TEST(DataSetInputs, RelightDomeAndProjectLoad) {
    TempDir dome("dome");
    writeFourImages(dome, {}, {"a.jpg", "b.jpg", "c.jpg", "d.jpg"});
    fs::copy_file(kInputs / "dome" / "lights.dome", dome.path / "lights.dome");
    auto d = loadDataSet(dome.path.string());
    ASSERT_TRUE(d.isOk()) << d.status().message();
    EXPECT_EQ(d->source, dome.file("lights.dome"));
    ASSERT_EQ(d->count(), 4);
    EXPECT_EQ(d->names[2], "c.jpg");
    EXPECT_NEAR((d->directions[3] - Eigen::Vector3d(0, -1, 1).normalized()).norm(), 0.0, 1e-7);
    EXPECT_TRUE(d->warnings.empty());

    TempDir project("project");
    writeFourImages(project, "captures");
    fs::copy_file(kInputs / "project" / "capture.relight", project.path / "capture.relight");
    auto p = loadDataSet(project.file("capture.relight"));
    ASSERT_TRUE(p.isOk()) << p.status().message();
    ASSERT_EQ(p->count(), 3); // one image skipped, one hidden
    EXPECT_EQ(p->names, (std::vector<std::string>{"img0.png", "img1.png", "img3.png"}));
    const RawImage third = pattern(6, 4, 3, SampleFormat::UInt8, 3);
    EXPECT_TRUE(std::equal(third.u8.begin(), third.u8.end(), p->stack.u8Image(2)));
    EXPECT_TRUE(anyWarningHas(*p, "'spherical'"));
}

// A portrait shot among landscape ones: stored landscape with EXIF orientation 8, it loads
// upright and matches the others; its pixels are turned.
TEST(DataSetInputs, ExifOrientationIsHonoured) {
    TempDir dir("exif");
    // 16 x 32 upright: top half bright, bottom half dark (JPEG keeps such blocks).
    auto upright = [](int tone) {
        RawImage img;
        img.info = {16, 32, 3, SampleFormat::UInt8};
        for (int y = 0; y < 32; ++y)
            for (int x = 0; x < 16; ++x)
                for (int c = 0; c < 3; ++c)
                    img.u8.push_back(uint8_t(y < 16 ? tone : 30));
        return img;
    };
    ASSERT_TRUE(writeImage(dir.file("a.jpg"), upright(200)).isOk());
    ASSERT_TRUE(writeImage(dir.file("b.jpg"), upright(180)).isOk());
    // c.jpg: the same scene stored as the camera held it, turned a quarter counter-clockwise
    // to upright, so stored 32 x 16 with the bright half on the right, tagged 8.
    RawImage stored;
    stored.info = {32, 16, 3, SampleFormat::UInt8};
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 32; ++x)
            for (int c = 0; c < 3; ++c)
                stored.u8.push_back(uint8_t(x >= 16 ? 220 : 30));
    WriteOptions options;
    options.orientation = 8;
    ASSERT_TRUE(writeImage(dir.file("c.jpg"), stored, options).isOk());
    dir.text("lights.lp", "3\na.jpg 0 0 1\nb.jpg 1 0 1\nc.jpg 0 1 1\n");
    auto r = loadDataSet(dir.path.string());
    ASSERT_TRUE(r.isOk()) << r.status().message();
    EXPECT_EQ(r->stack.width, 16);
    EXPECT_EQ(r->stack.height, 32);
    const uint8_t* c = r->stack.u8Image(2);
    EXPECT_GT(int(c[(size_t(4) * 16 + 8) * 3]), 180); // upper half bright
    EXPECT_LT(int(c[(size_t(28) * 16 + 8) * 3]), 60); // lower half dark
}

TEST(DataSetInputs, SixteenBitTiffAndPngLoadAtFullPrecision) {
    for (const char* ext : {".tif", ".png"}) {
        TempDir dir(std::string("deep") + ext);
        writeThree(dir, 3, SampleFormat::UInt16, ext);
        auto r = loadDataSet(dir.path.string());
        ASSERT_TRUE(r.isOk()) << r.status().message();
        EXPECT_EQ(r->stack.format, SampleFormat::UInt16) << ext;
        const RawImage b = pattern(5, 4, 3, SampleFormat::UInt16, 1);
        EXPECT_TRUE(std::equal(b.u16.begin(), b.u16.end(), r->stack.u16Image(1))) << ext;
        // Values an 8-bit read would have lost: not multiples of 257.
        EXPECT_TRUE(std::any_of(b.u16.begin(), b.u16.end(), [](uint16_t v) { return v % 257; }));
        // Linear values come from the 16-bit codes.
        EXPECT_FLOAT_EQ(r->stack.linear(1, 2, 1, 0),
                        srgbToLinear(float(b.u16[(1 * 5 + 2) * 3]) / 65535.0f));
    }
}

// A profile other than sRGB is not converted, and the warning says so plainly.
TEST(DataSetInputs, NonSrgbIccProfileIsReportedNotConverted) {
    // A minimal ICC header with a 'desc' tag "Adobe RGB (1998)".
    const std::string name = "Adobe RGB (1998)";
    std::vector<uint8_t> icc(144 + 12 + name.size() + 1 + 74, 0);
    auto put32 = [&](size_t at, uint32_t v) {
        for (int k = 0; k < 4; ++k)
            icc[at + size_t(k)] = uint8_t(v >> (24 - 8 * k));
    };
    while (icc.size() % 4)
        icc.push_back(0);
    put32(0, uint32_t(icc.size()));
    put32(8, 0x02100000);
    put32(12, 0x6D6E7472);
    put32(16, 0x52474220);
    put32(20, 0x58595A20);
    put32(36, 0x61637370);
    put32(128, 1);
    put32(132, 0x64657363);
    put32(136, 144);
    put32(140, uint32_t(icc.size() - 144));
    put32(144, 0x64657363);
    put32(152, uint32_t(name.size() + 1));
    std::copy(name.begin(), name.end(), icc.begin() + 156);

    TempDir dir("icc");
    WriteOptions options;
    options.iccProfile = icc;
    for (const char* n : {"a.jpg", "b.jpg"})
        ASSERT_TRUE(
            writeImage(dir.file(n), pattern(8, 8, 3, SampleFormat::UInt8, 1), options).isOk());
    ASSERT_TRUE(writeImage(dir.file("c.jpg"), pattern(8, 8, 3, SampleFormat::UInt8, 2)).isOk());
    dir.text("lights.lp", "3\na.jpg 0 0 1\nb.jpg 0.6 0 0.8\nc.jpg 0 0.6 0.8\n");
    auto r = loadDataSet(dir.path.string());
    ASSERT_TRUE(r.isOk()) << r.status().message();
    EXPECT_EQ(r->colorProfile, "Adobe RGB (1998)");
    ASSERT_EQ(r->warnings.size(), 1u) << r->warnings[0];
    const std::string& w = r->warnings[0];
    EXPECT_NE(w.find("2 of 3 images carry the ICC profile 'Adobe RGB (1998)'"), std::string::npos)
        << w;
    EXPECT_NE(w.find(dir.file("a.jpg")), std::string::npos) << w;
    EXPECT_NE(w.find("not converted"), std::string::npos) << w;
}

// Mixed sizes: the error names the image that differs from the others, and both sizes, also
// when it is the first one.
TEST(DataSetInputs, MixedSizesNameTheOddImage) {
    TempDir dir("mixed");
    writeThree(dir, 3, SampleFormat::UInt8, ".png");
    ASSERT_TRUE(writeImage(dir.file("a.png"), pattern(7, 4, 3, SampleFormat::UInt8, 0)).isOk());
    auto r = loadDataSet(dir.path.string());
    expectErrorNaming(r, {dir.file("lights.lp") + ":2: " + dir.file("a.png") + " is 7x4",
                          "but " + dir.file("b.png") + " is 5x4", "every image must match"});
    ASSERT_FALSE(r.isOk());
    EXPECT_EQ(r.status().message().find('\n'), std::string::npos);
    // The last one odd.
    writeThree(dir, 3, SampleFormat::UInt8, ".png");
    ASSERT_TRUE(writeImage(dir.file("c.png"), pattern(5, 6, 3, SampleFormat::UInt8, 2)).isOk());
    expectErrorNaming(loadDataSet(dir.path.string()),
                      {"lights.lp:4: " + dir.file("c.png") + " is 5x6", "a.png is 5x4"});
}
