#include "relume/file_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <set>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace relume;

namespace {

struct TempDir {
    fs::path path;
    explicit TempDir(const std::string& tag) {
        path = fs::temp_directory_path() /
               ("relume-test-file_util-" + tag + "-" + std::to_string(::getpid()));
        fs::remove_all(path);
        fs::create_directories(path);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
    std::string file(const std::string& name) const { return (path / name).string(); }
    std::vector<std::string> entries() const {
        std::vector<std::string> names;
        for (const auto& e : fs::directory_iterator(path))
            names.push_back(e.path().filename().string());
        std::sort(names.begin(), names.end());
        return names;
    }
};

std::vector<uint8_t> bytesOf(const std::string& s) {
    return {s.begin(), s.end()};
}

} // namespace

TEST(FileUtil, WritesAndReadsBackAndOverwrites) {
    TempDir dir("rw");
    const std::string path = dir.file("data.bin");
    std::vector<uint8_t> bytes(100000);
    for (size_t i = 0; i < bytes.size(); ++i)
        bytes[i] = uint8_t(i * 7 + 3);
    ASSERT_TRUE(writeFileAtomic(path, bytes).isOk());
    auto back = readFile(path);
    ASSERT_TRUE(back.isOk()) << back.status().message();
    EXPECT_EQ(*back, bytes);

    ASSERT_TRUE(writeTextFileAtomic(path, "short").isOk());
    back = readFile(path);
    ASSERT_TRUE(back.isOk());
    EXPECT_EQ(*back, bytesOf("short"));
    // Only the target remains: the temporary files were renamed away.
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"data.bin"});
}

TEST(FileUtil, EmptyFileRoundTrips) {
    TempDir dir("empty");
    ASSERT_TRUE(writeFileAtomic(dir.file("e"), {}).isOk());
    auto back = readFile(dir.file("e"));
    ASSERT_TRUE(back.isOk());
    EXPECT_TRUE(back->empty());
}

TEST(FileUtil, WriteIntoMissingFolderFailsNamingThePath) {
    TempDir dir("missing");
    const std::string path = dir.file("no/such/folder/x.txt");
    Status s = writeTextFileAtomic(path, "x");
    ASSERT_FALSE(s.isOk());
    EXPECT_EQ(s.code(), ErrorCode::IoError);
    EXPECT_NE(s.message().find(path), std::string::npos) << s.message();
}

TEST(FileUtil, FailedRenameRemovesTheTemporaryFile) {
    TempDir dir("rename");
    // The target is a non-empty folder: the data is written but the rename must fail.
    fs::create_directories(dir.path / "target" / "inside");
    const std::string path = dir.file("target");
    Status s = writeTextFileAtomic(path, "payload");
    ASSERT_FALSE(s.isOk());
    EXPECT_EQ(s.code(), ErrorCode::IoError);
    EXPECT_NE(s.message().find(path), std::string::npos) << s.message();
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"target"});
}

TEST(FileUtil, ReadMissingFileNamesIt) {
    TempDir dir("readmissing");
    const std::string path = dir.file("absent.dat");
    auto r = readFile(path);
    ASSERT_FALSE(r.isOk());
    EXPECT_EQ(r.status().code(), ErrorCode::BadInput);
    EXPECT_NE(r.status().message().find(path), std::string::npos);
}

TEST(FileUtil, ReadFolderIsAnError) {
    TempDir dir("readfolder");
    auto r = readFile(dir.path.string());
    ASSERT_FALSE(r.isOk());
    EXPECT_NE(r.status().message().find("folder"), std::string::npos) << r.status().message();
}

TEST(FileUtil, ReadHonoursTheSizeLimit) {
    TempDir dir("limit");
    const std::string path = dir.file("big");
    ASSERT_TRUE(writeFileAtomic(path, std::vector<uint8_t>(1000, 1)).isOk());
    auto r = readFile(path, 999);
    ASSERT_FALSE(r.isOk());
    EXPECT_NE(r.status().message().find(path), std::string::npos);
    EXPECT_NE(r.status().message().find("999"), std::string::npos) << r.status().message();
    auto ok = readFile(path, 1000);
    ASSERT_TRUE(ok.isOk());
    EXPECT_EQ(ok->size(), 1000u);
}

TEST(FileUtil, TemporaryPathsAreUniqueBesideTheTargetWithItsExtension) {
    const std::string target = "/some/folder/image.png";
    std::set<std::string> seen;
    for (int i = 0; i < 100; ++i) {
        const std::string t = temporaryPathFor(target);
        EXPECT_EQ(fs::path(t).parent_path(), fs::path("/some/folder"));
        EXPECT_EQ(fs::path(t).extension(), ".png");
        EXPECT_NE(t, target);
        seen.insert(t);
    }
    EXPECT_EQ(seen.size(), 100u);
}
