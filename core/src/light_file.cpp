// .lp light files: parsing with errors that name the file and line, and atomic writing.
#include "relume/light_file.h"

#include "relume/file_util.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <system_error>

namespace fs = std::filesystem;

namespace relume {

namespace {

constexpr size_t kMaxLightFileBytes = size_t(64) << 20;
constexpr double kDuplicateDirection = 1e-9;

std::string lower(std::string s) {
    for (char& c : s)
        c = char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

bool isSpace(char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
}

// Splits a line into fields; a field may be a double-quoted string (without the quotes).
// Returns false for an unterminated quote.
bool splitFields(const std::string& line, std::vector<std::string>& fields) {
    fields.clear();
    size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && isSpace(line[i]))
            ++i;
        if (i >= line.size())
            break;
        if (line[i] == '"') {
            size_t end = line.find('"', i + 1);
            if (end == std::string::npos)
                return false;
            fields.push_back(line.substr(i + 1, end - i - 1));
            i = end + 1;
        } else {
            size_t start = i;
            while (i < line.size() && !isSpace(line[i]))
                ++i;
            fields.push_back(line.substr(start, i - start));
        }
    }
    return true;
}

bool parseDouble(const std::string& text, double& value) {
    const char* begin = text.data();
    const char* end = text.data() + text.size();
    if (begin != end && *begin == '+')
        ++begin;
    auto [ptr, ec] = std::from_chars(begin, end, value);
    return ec == std::errc() && ptr == end && std::isfinite(value);
}

bool parseCount(const std::string& text, long long& value) {
    const char* begin = text.data();
    const char* end = text.data() + text.size();
    if (begin != end && *begin == '+')
        ++begin;
    auto [ptr, ec] = std::from_chars(begin, end, value);
    return ec == std::errc() && ptr == end;
}

Status lineError(const std::string& lpPath, int line, const std::string& what) {
    return Status::error(ErrorCode::BadInput, lpPath + ":" + std::to_string(line) + ": " + what);
}

std::string resolvePath(const fs::path& folder, const std::string& file) {
    std::string portable = file;
    std::replace(portable.begin(), portable.end(), '\\', '/');
    fs::path name(portable);
    fs::path resolved = name.is_absolute() ? name : (folder / name);
    resolved = resolved.lexically_normal();
    std::error_code ec;
    if (!fs::exists(resolved, ec) && name.has_filename()) {
        fs::path beside = (folder / name.filename()).lexically_normal();
        if (fs::exists(beside, ec))
            return beside.string();
    }
    return resolved.string();
}

} // namespace

Result<std::string> findLightFile(const std::string& input) {
    std::error_code ec;
    fs::path path(input);
    if (input.empty())
        return Status::error(ErrorCode::InvalidArgument, "no light file or folder given");
    if (!fs::exists(path, ec))
        return Status::error(ErrorCode::BadInput, input + ": no such file or folder");
    if (!fs::is_directory(path, ec))
        return input;
    std::vector<std::string> found;
    for (fs::directory_iterator it(path, ec), end; !ec && it != end; it.increment(ec)) {
        // Skip the temporary files of an interrupted atomic write (file_util.h).
        const std::string name = it->path().filename().string();
        if (lower(it->path().extension().string()) == ".lp" && !it->is_directory(ec) &&
            name.find(".relume-tmp-") == std::string::npos)
            found.push_back(it->path().string());
    }
    if (ec)
        return Status::error(ErrorCode::IoError,
                             input + ": cannot list the folder (" + ec.message() + ")");
    if (found.empty())
        return Status::error(ErrorCode::BadInput, input + ": the folder holds no .lp light file");
    if (found.size() > 1) {
        std::sort(found.begin(), found.end());
        std::string names;
        for (const auto& f : found)
            names += (names.empty() ? "" : ", ") + fs::path(f).filename().string();
        return Status::error(ErrorCode::BadInput,
                             input + ": the folder holds " + std::to_string(found.size()) +
                                 " .lp light files (" + names + "); name the one to use");
    }
    return found.front();
}

Result<std::vector<LightEntry>> parseLightFile(const std::string& lpPath) {
    auto bytes = readFile(lpPath, kMaxLightFileBytes);
    if (!bytes)
        return bytes.status();
    std::string text(bytes->begin(), bytes->end());
    if (text.size() >= 3 && text.compare(0, 3, "\xEF\xBB\xBF") == 0)
        text.erase(0, 3); // UTF-8 byte order mark
    const fs::path folder = fs::path(lpPath).parent_path();

    long long declared = -1;
    int countLine = 0;
    std::vector<LightEntry> entries;
    std::vector<std::string> fields;
    size_t pos = 0;
    int lineNo = 0;
    while (pos <= text.size()) {
        size_t end = text.find('\n', pos);
        if (end == std::string::npos)
            end = text.size();
        std::string line = text.substr(pos, end - pos);
        pos = end + 1;
        ++lineNo;
        if (line.find('\0') != std::string::npos)
            return lineError(lpPath, lineNo, "not a text file (NUL byte)");
        size_t first = 0;
        while (first < line.size() && isSpace(line[first]))
            ++first;
        if (first == line.size() || line[first] == '#')
            continue;
        if (!splitFields(line, fields))
            return lineError(lpPath, lineNo, "unterminated quote in the file name");
        if (declared < 0) {
            if (fields.size() != 1 || !parseCount(fields[0], declared))
                return lineError(lpPath, lineNo,
                                 "expected the number of images N, found '" + line + "'");
            if (declared <= 0)
                return lineError(lpPath, lineNo,
                                 "the number of images N must be positive, found " + fields[0]);
            countLine = lineNo;
            continue;
        }
        if (fields.size() < 4)
            return lineError(lpPath, lineNo,
                             "expected 'imagefile x y z', found " + std::to_string(fields.size()) +
                                 " field" + (fields.size() == 1 ? "" : "s"));
        if (fields.size() > 4)
            return lineError(lpPath, lineNo,
                             "expected 'imagefile x y z', found " + std::to_string(fields.size()) +
                                 " fields (quote a file name that holds spaces)");
        if (static_cast<long long>(entries.size()) >= declared)
            return lineError(lpPath, lineNo,
                             "more image lines than N = " + std::to_string(declared) +
                                 " declared on line " + std::to_string(countLine));
        LightEntry entry;
        entry.file = fields[0];
        entry.line = lineNo;
        if (entry.file.empty())
            return lineError(lpPath, lineNo, "empty image file name");
        for (int k = 0; k < 3; ++k) {
            if (!parseDouble(fields[1 + k], entry.dir[k]))
                return lineError(lpPath, lineNo,
                                 std::string("the ") + "xyz"[k] + " component '" + fields[1 + k] +
                                     "' is not a finite number");
        }
        const double norm = entry.dir.norm();
        if (!(norm > 1e-12) || !std::isfinite(norm))
            return lineError(lpPath, lineNo,
                             "the light direction of " + entry.file + " is the zero vector");
        entry.dir /= norm;
        entry.path = resolvePath(folder, entry.file);
        entries.push_back(std::move(entry));
    }
    if (declared < 0)
        return Status::error(ErrorCode::BadInput,
                             lpPath + ": empty light file (expected the number of images N)");
    if (static_cast<long long>(entries.size()) != declared)
        return lineError(lpPath, countLine,
                         "N = " + std::to_string(declared) + " but the file lists " +
                             std::to_string(entries.size()) + " image line" +
                             (entries.size() == 1 ? "" : "s"));

    // Duplicates: sort indices, then compare neighbours (paths) or a sliding window (directions).
    std::vector<size_t> order(entries.size());
    std::iota(order.begin(), order.end(), size_t(0));
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
        return entries[a].path != entries[b].path ? entries[a].path < entries[b].path
                                                  : entries[a].line < entries[b].line;
    });
    for (size_t k = 1; k < order.size(); ++k) {
        const LightEntry& a = entries[order[k - 1]];
        const LightEntry& b = entries[order[k]];
        if (a.path == b.path)
            return lineError(lpPath, b.line,
                             "duplicate image " + b.file + " (also on line " +
                                 std::to_string(a.line) + ")");
    }
    std::sort(order.begin(), order.end(),
              [&](size_t a, size_t b) { return entries[a].dir.x() < entries[b].dir.x(); });
    for (size_t k = 0; k < order.size(); ++k) {
        for (size_t l = k + 1; l < order.size(); ++l) {
            const LightEntry& a = entries[order[k]];
            const LightEntry& b = entries[order[l]];
            if (b.dir.x() - a.dir.x() > kDuplicateDirection)
                break;
            if ((a.dir - b.dir).norm() <= kDuplicateDirection) {
                const LightEntry& later = a.line > b.line ? a : b;
                const LightEntry& earlier = a.line > b.line ? b : a;
                return lineError(lpPath, later.line,
                                 "duplicate light direction: " + later.file +
                                     " has the direction of " + earlier.file + " (line " +
                                     std::to_string(earlier.line) + ")");
            }
        }
    }
    return entries;
}

Status writeLightFile(const std::string& lpPath, const std::vector<std::string>& files,
                      const std::vector<Eigen::Vector3d>& dirs) {
    if (files.size() != dirs.size())
        return Status::error(ErrorCode::InvalidArgument,
                             "cannot write " + lpPath + ": " + std::to_string(files.size()) +
                                 " file names but " + std::to_string(dirs.size()) + " directions");
    if (files.empty())
        return Status::error(ErrorCode::InvalidArgument, "cannot write " + lpPath + ": no images");
    std::string text = std::to_string(files.size()) + "\n";
    char number[64];
    for (size_t i = 0; i < files.size(); ++i) {
        const std::string& f = files[i];
        if (f.empty() || f.find_first_of("\"\n\r") != std::string::npos)
            return Status::error(ErrorCode::InvalidArgument, "cannot write " + lpPath +
                                                                 ": invalid image file name '" + f +
                                                                 "'");
        if (!dirs[i].allFinite() || !(dirs[i].norm() > 1e-12))
            return Status::error(ErrorCode::InvalidArgument,
                                 "cannot write " + lpPath + ": invalid direction for " + f);
        const bool quote = std::any_of(f.begin(), f.end(), isSpace) || f[0] == '#';
        text += quote ? "\"" + f + "\"" : f;
        for (int k = 0; k < 3; ++k) {
            // Shortest text that reads back to the same double.
            auto [ptr, ec] = std::to_chars(number, number + sizeof number, dirs[i][k]);
            text += ' ';
            text.append(number, ptr);
        }
        text += '\n';
    }
    return writeTextFileAtomic(lpPath, text);
}

} // namespace relume
