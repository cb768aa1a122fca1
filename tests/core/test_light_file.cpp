#include "relume/light_file.h"

#include "relume/file_util.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace relume;

namespace {

struct TempDir {
    fs::path path;
    explicit TempDir(const std::string& tag) {
        path = fs::temp_directory_path() /
               ("relume-test-light_file-" + tag + "-" + std::to_string(::getpid()));
        fs::remove_all(path);
        fs::create_directories(path);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
    std::string write(const std::string& name, const std::string& text) const {
        const std::string p = (path / name).string();
        fs::create_directories(fs::path(p).parent_path());
        EXPECT_TRUE(writeTextFileAtomic(p, text).isOk());
        return p;
    }
};

// Parses TEXT as a .lp and expects a BadInput error naming the file, LINE (0: no line) and WHAT.
void expectError(const std::string& text, int line, const std::string& what) {
    TempDir dir("err");
    const std::string lp = dir.write("bad.lp", text);
    auto r = parseLightFile(lp);
    ASSERT_FALSE(r.isOk()) << "accepted:\n" << text;
    EXPECT_EQ(r.status().code(), ErrorCode::BadInput);
    const std::string& m = r.status().message();
    EXPECT_NE(m.find(lp), std::string::npos) << m;
    if (line > 0) {
        EXPECT_NE(m.find(lp + ":" + std::to_string(line) + ":"), std::string::npos) << m;
    }
    EXPECT_NE(m.find(what), std::string::npos) << "message: " << m << "\nexpected: " << what;
}

} // namespace

TEST(LightFile, ParsesEntriesCommentsAndPaths) {
    TempDir dir("parse");
    const std::string lp = dir.write("set/lights.lp", "# a dome\n"
                                                      "3\r\n"
                                                      "\n"
                                                      "a.png 0 0 2\r\n"
                                                      "  # skipped\n"
                                                      "sub/b.png\t1 0 0\n"
                                                      "/abs/c.png -0.5 +0.5 1e-1");
    auto r = parseLightFile(lp);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    ASSERT_EQ(r->size(), 3u);
    const auto& e = *r;
    EXPECT_EQ(e[0].file, "a.png");
    EXPECT_EQ(e[0].path, (dir.path / "set" / "a.png").string());
    EXPECT_EQ(e[0].line, 4);
    EXPECT_NEAR((e[0].dir - Eigen::Vector3d(0, 0, 1)).norm(), 0.0, 1e-15);
    EXPECT_EQ(e[1].file, "sub/b.png");
    EXPECT_EQ(e[1].path, (dir.path / "set" / "sub" / "b.png").string());
    EXPECT_EQ(e[1].line, 6);
    EXPECT_EQ(e[2].path, "/abs/c.png");
    EXPECT_NEAR(e[2].dir.norm(), 1.0, 1e-15);
    EXPECT_NEAR(e[2].dir.x(), -0.5 / std::sqrt(0.51), 1e-15);
}

TEST(LightFile, QuotedNamesMayHoldSpaces) {
    TempDir dir("quoted");
    const std::string lp = dir.write("l.lp", "2\n\"my image.png\" 0 0 1\n\"b.png\" 1 0 1\n");
    auto r = parseLightFile(lp);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    EXPECT_EQ((*r)[0].file, "my image.png");
    EXPECT_EQ((*r)[1].file, "b.png");
}

TEST(LightFile, WindowsPathsFallBackToTheFileBesideTheLp) {
    TempDir dir("windows");
    dir.write("img1.jpg", "x");
    const std::string lp = dir.write("l.lp", "1\nC:\\dome\\captures\\img1.jpg 0 0 1\n");
    auto r = parseLightFile(lp);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    EXPECT_EQ((*r)[0].file, "C:\\dome\\captures\\img1.jpg");
    EXPECT_EQ((*r)[0].path, (dir.path / "img1.jpg").string());
}

TEST(LightFile, RejectsAMissingOrBadCount) {
    expectError("", 0, "empty light file");
    expectError("# only a comment\n\n", 0, "empty light file");
    expectError("a.png 0 0 1\n", 1, "number of images");
    expectError("3x\na.png 0 0 1\n", 1, "number of images");
    expectError("2.5\na.png 0 0 1\n", 1, "number of images");
    expectError("0\n", 1, "must be positive");
    expectError("-2\na.png 0 0 1\n", 1, "must be positive");
}

TEST(LightFile, RejectsACountThatDisagreesWithTheLines) {
    expectError("# c\n3\na.png 0 0 1\nb.png 1 0 1\n", 2, "N = 3 but the file lists 2 image lines");
    expectError("1\na.png 0 0 1\nb.png 1 0 1\n", 3, "more image lines than N = 1");
}

TEST(LightFile, RejectsShortAndLongLines) {
    expectError("2\na.png 0 0 1\nb.png 1 0\n", 3, "found 3 fields");
    expectError("1\na.png\n", 2, "found 1 field");
    expectError("1\nmy image.png 0 0 1\n", 2, "quote a file name");
    expectError("1\n\"a.png 0 0 1\n", 2, "unterminated quote");
}

TEST(LightFile, RejectsBadNumbers) {
    expectError("1\na.png 0 x 1\n", 2, "y component 'x'");
    expectError("1\na.png nan 0 1\n", 2, "x component 'nan'");
    expectError("1\na.png 0 0 inf\n", 2, "z component 'inf'");
    expectError("1\na.png 0 0 1e999\n", 2, "not a finite number");
    expectError("1\na.png 0 0 1.0.0\n", 2, "not a finite number");
    expectError("2\na.png 0 0 1\nb.png 0 0 0\n", 3, "zero vector");
}

TEST(LightFile, RejectsDuplicates) {
    expectError("2\na.png 0 0 1\na.png 1 0 1\n", 3, "duplicate image a.png (also on line 2)");
    expectError("2\na.png 0 0 1\n./a.png 1 0 1\n", 3, "duplicate image");
    // Directions compare after normalisation: (0 0 2) is (0 0 1).
    expectError("3\na.png 0 0 1\nb.png 1 0 1\nc.png 0 0 2\n", 4,
                "duplicate light direction: c.png has the direction of a.png (line 2)");
    expectError("2\na.png 0.6 0 0.8\nb.png 0.6000000000001 0 0.8\n", 3,
                "duplicate light direction");
}

TEST(LightFile, NearbyButDistinctDirectionsAreFine) {
    TempDir dir("near");
    const std::string lp = dir.write("l.lp", "2\na.png 0.6 0 0.8\nb.png 0.60001 0 0.8\n");
    EXPECT_TRUE(parseLightFile(lp).isOk());
}

TEST(LightFile, MissingLightFileIsNamed) {
    TempDir dir("missing");
    const std::string lp = (dir.path / "none.lp").string();
    auto r = parseLightFile(lp);
    ASSERT_FALSE(r.isOk());
    EXPECT_NE(r.status().message().find(lp), std::string::npos);
}

TEST(LightFile, FindsTheLightFileOfAFolder) {
    TempDir dir("find");
    const std::string lp = dir.write("one/x.lp", "1\na.png 0 0 1\n");
    dir.write("one/a.png", "");
    auto direct = findLightFile(lp);
    ASSERT_TRUE(direct.isOk());
    EXPECT_EQ(*direct, lp);
    dir.write("one/.x.relume-tmp-12-0-99.lp", "1\na.png 0 0 1\n"); // an interrupted write
    auto inFolder = findLightFile((dir.path / "one").string());
    ASSERT_TRUE(inFolder.isOk()) << inFolder.status().message();
    EXPECT_EQ(*inFolder, lp);

    fs::create_directories(dir.path / "none");
    auto none = findLightFile((dir.path / "none").string());
    ASSERT_FALSE(none.isOk());
    EXPECT_NE(none.status().message().find((dir.path / "none").string()), std::string::npos);
    EXPECT_NE(none.status().message().find("no .lp"), std::string::npos);

    dir.write("two/a.lp", "1\na.png 0 0 1\n");
    dir.write("two/b.LP", "1\na.png 0 0 1\n");
    auto two = findLightFile((dir.path / "two").string());
    ASSERT_FALSE(two.isOk());
    const std::string& m = two.status().message();
    EXPECT_NE(m.find((dir.path / "two").string()), std::string::npos) << m;
    EXPECT_NE(m.find("a.lp"), std::string::npos) << m;
    EXPECT_NE(m.find("b.LP"), std::string::npos) << m;

    auto missing = findLightFile((dir.path / "nowhere").string());
    ASSERT_FALSE(missing.isOk());
    EXPECT_NE(missing.status().message().find("nowhere"), std::string::npos);
}

TEST(LightFile, WriteReadRoundTrip) {
    TempDir dir("write");
    std::vector<std::string> files{"img_000.png", "with space.png", "c.png"};
    std::vector<Eigen::Vector3d> dirs{Eigen::Vector3d(0.1, 0.2, 0.9).normalized(),
                                      Eigen::Vector3d(-1, 0, 1).normalized(),
                                      Eigen::Vector3d(1.0 / 3.0, -0.7, 0.5).normalized()};
    const std::string lp = (dir.path / "lights.lp").string();
    ASSERT_TRUE(writeLightFile(lp, files, dirs).isOk());
    auto r = parseLightFile(lp);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    ASSERT_EQ(r->size(), 3u);
    for (size_t i = 0; i < 3; ++i) {
        EXPECT_EQ((*r)[i].file, files[i]);
        EXPECT_NEAR(((*r)[i].dir - dirs[i]).norm(), 0.0, 1e-15);
    }
    EXPECT_EQ(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator()), 1);
}

TEST(LightFile, WriteRejectsBadInput) {
    TempDir dir("writebad");
    const std::string lp = (dir.path / "l.lp").string();
    EXPECT_EQ(writeLightFile(lp, {"a.png"}, {}).code(), ErrorCode::InvalidArgument);
    EXPECT_EQ(writeLightFile(lp, {}, {}).code(), ErrorCode::InvalidArgument);
    EXPECT_EQ(writeLightFile(lp, {"a\"b.png"}, {Eigen::Vector3d(0, 0, 1)}).code(),
              ErrorCode::InvalidArgument);
    EXPECT_EQ(writeLightFile(lp, {"a.png"}, {Eigen::Vector3d::Zero()}).code(),
              ErrorCode::InvalidArgument);
    EXPECT_FALSE(fs::exists(lp));
}
