// Atomic writes: write a uniquely named temporary file beside the target, flush it to disk, then
// rename it over the target. On any failure the temporary file is removed.
#include "relume/file_util.h"

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <sys/stat.h>
#include <unistd.h>

namespace relume {

namespace {

std::string errnoText() {
    return std::strerror(errno);
}

// Writes every byte, retrying on short writes and EINTR.
bool writeAll(int fd, const uint8_t* data, size_t size) {
    while (size > 0) {
        ssize_t n = ::write(fd, data, size);
        if (n < 0) {
            if (errno == EINTR)
                continue;
            return false;
        }
        data += n;
        size -= size_t(n);
    }
    return true;
}

} // namespace

std::string temporaryPathFor(const std::string& path) {
    static std::atomic<unsigned long long> counter{0};
    namespace fs = std::filesystem;
    fs::path target(path);
    // Keep the extension last so format-by-extension writers (image I/O) still recognise it.
    const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
    std::string unique = ".relume-tmp-" + std::to_string(::getpid()) + "-" +
                         std::to_string(counter.fetch_add(1)) + "-" +
                         std::to_string((unsigned long long)(stamp) % 1000000007ull);
    std::string name = "." + target.stem().string() + unique + target.extension().string();
    return (target.parent_path() / name).string();
}

Status writeFileAtomic(const std::string& path, std::span<const uint8_t> bytes) {
    if (path.empty())
        return Status::error(ErrorCode::InvalidArgument, "cannot write: empty file path");
    const std::string temp = temporaryPathFor(path);
    int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0)
        return Status::error(ErrorCode::IoError, "cannot write " + path +
                                                     ": cannot create a temporary file (" +
                                                     errnoText() + ")");
    auto fail = [&](const std::string& what) {
        std::string message = "cannot write " + path + ": " + what + " (" + errnoText() + ")";
        if (fd >= 0)
            ::close(fd);
        ::unlink(temp.c_str());
        return Status::error(ErrorCode::IoError, message);
    };
    if (!writeAll(fd, bytes.data(), bytes.size()))
        return fail("write failed");
    if (::fsync(fd) != 0 && errno != EINVAL && errno != EROFS)
        return fail("flush failed");
    int closeResult = ::close(fd);
    fd = -1;
    if (closeResult != 0)
        return fail("close failed");
    if (::rename(temp.c_str(), path.c_str()) != 0)
        return fail("rename failed");
    return Status::ok();
}

Status copyFileAtomic(const std::string& from, const std::string& to) {
    if (from.empty() || to.empty())
        return Status::error(ErrorCode::InvalidArgument, "cannot copy: empty file path");
    std::error_code ec;
    if (std::filesystem::exists(to, ec) && std::filesystem::equivalent(from, to, ec))
        return Status::ok(); // saving a file over itself
    int in = ::open(from.c_str(), O_RDONLY | O_CLOEXEC);
    if (in < 0)
        return Status::error(errno == ENOENT ? ErrorCode::BadInput : ErrorCode::IoError,
                             "cannot read " + from + ": " + errnoText());
    const std::string temp = temporaryPathFor(to);
    int out = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (out < 0) {
        std::string message =
            "cannot write " + to + ": cannot create a temporary file (" + errnoText() + ")";
        ::close(in);
        return Status::error(ErrorCode::IoError, message);
    }
    auto fail = [&](const std::string& message) {
        ::close(in);
        if (out >= 0)
            ::close(out);
        ::unlink(temp.c_str());
        return Status::error(ErrorCode::IoError, message);
    };
    std::vector<uint8_t> buffer(size_t(1) << 20);
    for (;;) {
        const ssize_t n = ::read(in, buffer.data(), buffer.size());
        if (n < 0) {
            if (errno == EINTR)
                continue;
            return fail("cannot read " + from + ": " + errnoText());
        }
        if (n == 0)
            break;
        if (!writeAll(out, buffer.data(), size_t(n)))
            return fail("cannot write " + to + ": write failed (" + errnoText() + ")");
    }
    if (::fsync(out) != 0 && errno != EINVAL && errno != EROFS)
        return fail("cannot write " + to + ": flush failed (" + errnoText() + ")");
    const int closed = ::close(out);
    out = -1;
    if (closed != 0)
        return fail("cannot write " + to + ": close failed (" + errnoText() + ")");
    if (::rename(temp.c_str(), to.c_str()) != 0)
        return fail("cannot write " + to + ": rename failed (" + errnoText() + ")");
    ::close(in);
    return Status::ok();
}

Status writeTextFileAtomic(const std::string& path, const std::string& text) {
    return writeFileAtomic(
        path, std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(text.data()), text.size()));
}

Result<std::vector<uint8_t>> readFile(const std::string& path, size_t maxBytes) {
    int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
        ErrorCode code =
            (errno == ENOENT || errno == ENOTDIR) ? ErrorCode::BadInput : ErrorCode::IoError;
        return Status::error(code, "cannot read " + path + ": " + errnoText());
    }
    struct stat st {};
    if (::fstat(fd, &st) != 0 || S_ISDIR(st.st_mode)) {
        bool isDir = S_ISDIR(st.st_mode);
        ::close(fd);
        return Status::error(isDir ? ErrorCode::BadInput : ErrorCode::IoError,
                             "cannot read " + path + ": " +
                                 (isDir ? std::string("it is a folder") : errnoText()));
    }
    if (S_ISREG(st.st_mode) && size_t(st.st_size) > maxBytes) {
        ::close(fd);
        return Status::error(ErrorCode::BadInput,
                             "cannot read " + path + ": file is " + std::to_string(st.st_size) +
                                 " bytes, more than the limit of " + std::to_string(maxBytes));
    }
    std::vector<uint8_t> bytes;
    if (S_ISREG(st.st_mode))
        bytes.reserve(size_t(st.st_size));
    uint8_t buffer[1 << 16];
    for (;;) {
        ssize_t n = ::read(fd, buffer, sizeof buffer);
        if (n < 0) {
            if (errno == EINTR)
                continue;
            std::string message = "cannot read " + path + ": " + errnoText();
            ::close(fd);
            return Status::error(ErrorCode::IoError, message);
        }
        if (n == 0)
            break;
        if (bytes.size() + size_t(n) > maxBytes) {
            ::close(fd);
            return Status::error(ErrorCode::BadInput, "cannot read " + path +
                                                          ": file is more than the limit of " +
                                                          std::to_string(maxBytes) + " bytes");
        }
        bytes.insert(bytes.end(), buffer, buffer + n);
    }
    ::close(fd);
    return bytes;
}

} // namespace relume
