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
    expectError("a.png 0 0\n", 1, "number of images");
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
    EXPECT_NE(none.status().message().find("no light file (.lp, .dome or .relight)"),
              std::string::npos);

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

// ---- Inputs as real rigs write them (fixtures in tests/data/inputs) ----

namespace {

const fs::path kInputs = fs::path(RELUME_TEST_DATA_DIR) / "inputs";

// The four directions every fixture holds (in its own spelling).
const Eigen::Vector3d kFixtureDirs[4] = {Eigen::Vector3d(0, 0, 1),
                                         Eigen::Vector3d(0.5, 0, 0.8660254).normalized(),
                                         Eigen::Vector3d(-0.5, 0, 0.8660254).normalized(),
                                         Eigen::Vector3d(0, -0.7071068, 0.7071068).normalized()};

// Copies fixture REL into DIR (as NAME, default its own name) and creates the image files
// IMAGES beside it (empty: the parser only checks that they exist). Returns the copy's path.
std::string copyFixture(const TempDir& dir, const std::string& rel,
                        const std::vector<std::string>& images, std::string name = {}) {
    if (name.empty())
        name = fs::path(rel).filename().string();
    const fs::path target = dir.path / name;
    fs::create_directories(target.parent_path());
    fs::copy_file(kInputs / rel, target, fs::copy_options::overwrite_existing);
    for (const auto& image : images)
        dir.write(image, "");
    return target.string();
}

void expectFixtureDirections(const std::vector<LightEntry>& e) {
    ASSERT_EQ(e.size(), 4u);
    for (size_t i = 0; i < 4; ++i)
        EXPECT_NEAR((e[i].dir - kFixtureDirs[i]).norm(), 0.0, 1e-7) << "entry " << i;
}

const std::vector<std::string> kImages = {"img0.png", "img1.png", "img2.png", "img3.png"};

} // namespace

TEST(LightFileInputs, CommaDecimalSeparators) {
    TempDir dir("comma");
    const std::string lp = copyFixture(dir, "lp/comma_decimal.lp", kImages);
    std::vector<std::string> warnings;
    auto r = parseLightFile(lp, &warnings);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    expectFixtureDirections(*r);
    EXPECT_TRUE(warnings.empty());
    // A comma is a decimal separator only where it is the one separator of a number.
    expectError("1\na.png 0,1,2 0 1\n", 2, "x component '0,1,2'");
    expectError("1\na.png 0.1,2 0 1\n", 2, "x component '0.1,2'");
}

TEST(LightFileInputs, MissingCountLine) {
    TempDir dir("nocount");
    const std::string lp = copyFixture(dir, "lp/no_count.lp", kImages);
    auto r = parseLightFile(lp);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    expectFixtureDirections(*r);
    EXPECT_EQ((*r)[0].line, 2); // after the comment
    EXPECT_EQ((*r)[3].file, "img3.png");
    // A first line that is neither a count nor an image line is still an error.
    expectError("a.png 0 0\nb.png 0 0 1\n", 1, "number of images N (or a first image line");
}

TEST(LightFileInputs, NonUnitVectorsAreNormalisedWithAWarning) {
    TempDir dir("nonunit");
    const std::string lp = copyFixture(dir, "lp/non_unit.lp", kImages);
    std::vector<std::string> warnings;
    auto r = parseLightFile(lp, &warnings);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    expectFixtureDirections(*r);
    EXPECT_NEAR((*r)[2].length, 1.2, 1e-6);
    EXPECT_NEAR((*r)[2].dir.norm(), 1.0, 1e-15);
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find(lp), std::string::npos) << warnings[0];
    EXPECT_NE(warnings[0].find("1 of 4 light vectors are not unit length (up to 20% off, first "
                               "on line 4)"),
              std::string::npos)
        << warnings[0];
    // Within 5%: normalised silently.
    const std::string near = dir.write("near.lp", "2\na.png 0 0 1.04\nb.png 0.97 0 0\n");
    warnings.clear();
    ASSERT_TRUE(parseLightFile(near, &warnings).isOk());
    EXPECT_TRUE(warnings.empty()) << warnings[0];
}

TEST(LightFileInputs, CrlfAndCrLineEnds) {
    TempDir dir("crlf");
    const std::string lp = copyFixture(dir, "lp/crlf.lp", kImages);
    auto r = parseLightFile(lp);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    expectFixtureDirections(*r);
    EXPECT_EQ((*r)[1].file, "img1.png"); // no stray CR in the name
    EXPECT_EQ((*r)[3].line, 5);
    // Classic Mac OS: CR alone.
    const std::string cr = dir.write("cr.lp", "2\rimg0.png 0 0 1\rimg1.png 1 0 1\r");
    auto c = parseLightFile(cr);
    ASSERT_TRUE(c.isOk()) << c.status().message();
    ASSERT_EQ(c->size(), 2u);
    EXPECT_EQ((*c)[1].file, "img1.png");
    EXPECT_EQ((*c)[1].line, 3);
}

TEST(LightFileInputs, AbsoluteAndWindowsPathsResolveBesideTheLpAndSaySo) {
    TempDir dir("winpaths");
    const std::string lp = copyFixture(dir, "lp/windows_paths.lp", kImages);
    std::vector<std::string> warnings;
    auto r = parseLightFile(lp, &warnings);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    expectFixtureDirections(*r);
    for (size_t i = 0; i < 4; ++i)
        EXPECT_EQ((*r)[i].path, (dir.path / kImages[i]).string());
    EXPECT_EQ((*r)[0].file, "C:\\caps\\img0.png");
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find("4 of 4 image paths do not exist as written (first "
                               "C:\\caps\\img0.png, line 2)"),
              std::string::npos)
        << warnings[0];
    EXPECT_NE(warnings[0].find("beside the light file"), std::string::npos) << warnings[0];
    // Paths that exist as written are taken as written, without a warning.
    dir.write("sub/img0.png", "");
    const std::string rel = dir.write("rel.lp", "1\nsub/img0.png 0 0 1\n");
    warnings.clear();
    auto s = parseLightFile(rel, &warnings);
    ASSERT_TRUE(s.isOk());
    EXPECT_EQ((*s)[0].path, (dir.path / "sub" / "img0.png").string());
    EXPECT_TRUE(warnings.empty());
}

TEST(LightFileInputs, ImageNamesWithSpaces) {
    TempDir dir("spaces");
    const std::string lp =
        copyFixture(dir, "lp/spaces.lp", {"img 0.png", "img 1.png", "img 2.png", "img3.png"});
    auto r = parseLightFile(lp);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    expectFixtureDirections(*r);
    EXPECT_EQ((*r)[0].file, "img 0.png");
    EXPECT_EQ((*r)[1].path, (dir.path / "img 1.png").string());
    EXPECT_EQ((*r)[2].file, "img 2.png"); // unquoted, as Relight writes it: that file exists
    // Unquoted and no such file: the line is too long, and the message says to quote.
    fs::remove(dir.path / "img 2.png");
    expectError("1\nimg 2.png -0.5 0 0.8660254\n", 2, "quote a file name that holds spaces");
}

TEST(LightFileInputs, TrailingBlankLines) {
    TempDir dir("trailing");
    const std::string lp = copyFixture(dir, "lp/trailing_blank.lp", kImages);
    auto r = parseLightFile(lp);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    expectFixtureDirections(*r);
}

TEST(LightFileInputs, UnparseableLineIsNamed) {
    TempDir dir("badnum");
    const std::string lp = copyFixture(dir, "lp/bad_number.lp", kImages);
    auto r = parseLightFile(lp);
    ASSERT_FALSE(r.isOk());
    EXPECT_EQ(r.status().code(), ErrorCode::BadInput);
    EXPECT_EQ(r.status().message(), lp + ":4: the y component 'zero' is not a finite number");
    EXPECT_EQ(r.status().message().find('\n'), std::string::npos);
}

TEST(LightFileInputs, RelightDomeFile) {
    TempDir dir("dome");
    // Written out of order, and with a PNG that is not part of the capture: the JPEGs, by name.
    const std::string dome = copyFixture(
        dir, "dome/lights.dome", {"b_01.JPG", "a_00.jpg", "d_03.jpg", "c_02.jpeg", "notes.png"});
    dir.write("readme.txt", "");
    std::vector<std::string> warnings;
    auto r = parseLightFile(dome, &warnings);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    expectFixtureDirections(*r);
    EXPECT_EQ((*r)[0].file, "a_00.jpg");
    EXPECT_EQ((*r)[1].file, "b_01.JPG");
    EXPECT_EQ((*r)[2].file, "c_02.jpeg");
    EXPECT_EQ((*r)[3].path, (dir.path / "d_03.jpg").string());
    EXPECT_EQ((*r)[0].line, 3); // the line of its direction in the JSON
    EXPECT_TRUE(warnings.empty()) << warnings[0];

    // A folder holding the .dome (and no .lp) is an input too.
    auto found = findLightFile(dir.path.string());
    ASSERT_TRUE(found.isOk()) << found.status().message();
    EXPECT_EQ(*found, dome);

    // One image too many: the counts are named.
    dir.write("e_04.jpg", "");
    auto extra = parseLightFile(dome);
    ASSERT_FALSE(extra.isOk());
    EXPECT_NE(
        extra.status().message().find(
            dome + ":3: the dome lists 4 light directions but its folder holds 5 JPEG images"),
        std::string::npos)
        << extra.status().message();
}

TEST(LightFileInputs, RelightDomeWithPngImages) {
    TempDir dir("domepng");
    const std::string dome = copyFixture(dir, "dome/lights.dome", kImages, "capture.dome");
    auto r = parseLightFile(dome);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    expectFixtureDirections(*r);
    EXPECT_EQ((*r)[2].file, "img2.png");
}

TEST(LightFileInputs, RelightProjectFile) {
    TempDir dir("project");
    const std::string project = copyFixture(
        dir, "project/capture.relight",
        {"captures/img0.png", "captures/img1.png", "captures/img2.png", "captures/img3.png"});
    std::vector<std::string> warnings;
    auto r = parseLightFile(project, &warnings);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    // junk.png is skipped (no direction), img2.png is hidden (its direction is dropped with it).
    ASSERT_EQ(r->size(), 3u);
    EXPECT_EQ((*r)[0].file, "img0.png");
    EXPECT_EQ((*r)[0].path, (dir.path / "captures" / "img0.png").string());
    EXPECT_EQ((*r)[1].file, "img1.png");
    EXPECT_EQ((*r)[2].file, "img3.png");
    EXPECT_NEAR(((*r)[1].dir - kFixtureDirs[1]).norm(), 0.0, 1e-7);
    EXPECT_NEAR(((*r)[2].dir - kFixtureDirs[3]).norm(), 0.0, 1e-7);
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find("'spherical'"), std::string::npos) << warnings[0];
    EXPECT_NE(warnings[0].find("as a direction"), std::string::npos) << warnings[0];
    auto found = findLightFile(dir.path.string());
    ASSERT_TRUE(found.isOk()) << found.status().message();
    EXPECT_EQ(*found, project);
}

TEST(LightFileInputs, RelightJsonPositionsAndErrors) {
    TempDir dir("json");
    for (const auto& image : kImages)
        dir.write(image, "");
    // Positions only (mm from the dome centre): read as directions from the centre.
    const std::string positions =
        dir.write("pos.json", "{\"lightConfiguration\": \"lights3d\", \"positions3d\": [\n"
                              "[0, 0, 300], [150, 0, 259.8076], [-150, 0, 259.8076],\n"
                              "{\"x\": 0, \"y\": -212.132, \"z\": 212.132}]}\n");
    std::vector<std::string> warnings;
    auto r = parseLightFile(positions, &warnings);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    expectFixtureDirections(*r);
    EXPECT_NEAR((*r)[0].length, 300.0, 1e-9);
    ASSERT_EQ(warnings.size(), 1u) << "no unit-length warning for positions";
    EXPECT_NE(warnings[0].find("positions3d"), std::string::npos) << warnings[0];

    auto jsonError = [&](const std::string& text, int line, const std::string& what) {
        const std::string p = dir.write("bad.dome", text);
        auto e = parseLightFile(p);
        ASSERT_FALSE(e.isOk()) << text;
        EXPECT_EQ(e.status().code(), ErrorCode::BadInput);
        const std::string& m = e.status().message();
        EXPECT_NE(m.find(p + ":" + std::to_string(line) + ": "), std::string::npos) << m;
        EXPECT_NE(m.find(what), std::string::npos) << m << "\nexpected: " << what;
        EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    };
    jsonError("{\n\"directions\": [\n{\"x\": 0, \"y\": 0 \"z\": 1}]}", 3,
              "invalid JSON: expected ',' or '}'");
    jsonError("{\"directions\": [\n", 2, "invalid JSON: unexpected end of file");
    jsonError("{\"directions\": []}", 1, "no light directions");
    jsonError("{\"directions\": [\n{\"x\": 0, \"y\": 0}]}", 2, "expected a light vector");
    jsonError("[1, 2, 3]", 1, "expected a JSON object");
    jsonError("{\"directions\": [{\"x\": 0, \"y\": 0, \"z\": 1},\n{\"x\": 0, \"y\": 0, \"z\": "
              "1},\n{\"x\": 1, \"y\": 0, \"z\": 1},\n{\"x\": 0, \"y\": 1, \"z\": 1}]}",
              2, "duplicate light direction");
    jsonError(std::string(200, '[') + std::string(200, ']'), 1, "nested too deeply");
}
