// Light files (.lp, Relight .dome/.relight): parsing with errors that name the file and line,
// and atomic writing of .lp.
#include "relume/light_file.h"

#include "relume/file_util.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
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
// Returns false for an unterminated quote. ends[k] is where field k ends in the line.
bool splitFields(const std::string& line, std::vector<std::string>& fields,
                 std::vector<size_t>& ends, std::vector<bool>& quoted) {
    fields.clear();
    ends.clear();
    quoted.clear();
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
            quoted.push_back(true);
        } else {
            size_t start = i;
            while (i < line.size() && !isSpace(line[i]))
                ++i;
            fields.push_back(line.substr(start, i - start));
            quoted.push_back(false);
        }
        ends.push_back(i);
    }
    return true;
}

bool parseDoubleExact(const std::string& text, double& value) {
    const char* begin = text.data();
    const char* end = text.data() + text.size();
    if (begin != end && *begin == '+')
        ++begin;
    auto [ptr, ec] = std::from_chars(begin, end, value);
    return ec == std::errc() && ptr == end && std::isfinite(value);
}

// A number as written by a dome: "0.25", "+1e-3", or with a decimal comma, "0,25".
bool parseDouble(const std::string& text, double& value) {
    if (parseDoubleExact(text, value))
        return true;
    if (std::count(text.begin(), text.end(), ',') == 1 && text.find('.') == std::string::npos) {
        std::string dotted = text;
        std::replace(dotted.begin(), dotted.end(), ',', '.');
        return parseDoubleExact(dotted, value);
    }
    return false;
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

bool pathExists(const fs::path& p) {
    std::error_code ec;
    return fs::exists(p, ec);
}

// Resolves FILE against FOLDER; *beside is set when the name as written does not exist and the
// file of the same name beside the light file was taken instead.
std::string resolvePath(const fs::path& folder, const std::string& file, bool* beside = nullptr) {
    std::string portable = file;
    std::replace(portable.begin(), portable.end(), '\\', '/');
    fs::path name(portable);
    fs::path resolved = name.is_absolute() ? name : (folder / name);
    resolved = resolved.lexically_normal();
    if (beside)
        *beside = false;
    if (!pathExists(resolved) && name.has_filename() && name.filename() != name) {
        fs::path near = (folder / name.filename()).lexically_normal();
        if (pathExists(near)) {
            if (beside)
                *beside = true;
            return near.string();
        }
    }
    return resolved.string();
}

std::string plural(size_t n, const std::string& word) {
    return std::to_string(n) + " " + word + (n == 1 ? "" : "s");
}

std::string formatPercent(double fraction) {
    char text[32];
    std::snprintf(text, sizeof text, "%.0f%%", fraction * 100.0);
    return text;
}

// Warnings shared by both formats: vectors more than 5% off unit length, paths found beside.
struct EntryNotes {
    size_t offUnit = 0;
    double worstOff = 0.0;
    int firstOffLine = 0;
    size_t beside = 0;
    std::string firstBesideFile;
    int firstBesideLine = 0;

    void addLength(double length, int line) {
        const double off = std::abs(length - 1.0);
        if (off <= 0.05)
            return;
        if (offUnit++ == 0)
            firstOffLine = line;
        worstOff = std::max(worstOff, off);
    }
    void addBeside(const std::string& file, int line) {
        if (beside++ == 0) {
            firstBesideFile = file;
            firstBesideLine = line;
        }
    }
    void report(const std::string& path, size_t total, std::vector<std::string>* warnings) const {
        if (!warnings)
            return;
        if (offUnit > 0)
            warnings->push_back(
                path + ": " + std::to_string(offUnit) + " of " + plural(total, "light vector") +
                " are not unit length (up to " + formatPercent(worstOff) + " off, first on line " +
                std::to_string(firstOffLine) + "); they were normalised to directions");
        if (beside > 0)
            warnings->push_back(path + ": " + std::to_string(beside) + " of " +
                                plural(total, "image path") + " do not exist as written (first " +
                                firstBesideFile + ", line " + std::to_string(firstBesideLine) +
                                "); the files of the same name beside the light file were read");
    }
};

// Duplicates: sort indices, then compare neighbours (paths) or a sliding window (directions).
Status checkDuplicates(const std::string& lpPath, const std::vector<LightEntry>& entries) {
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
    return Status::ok();
}

// ---- A small JSON reader (Relight's .dome and .relight files), with line numbers ----

struct Json {
    enum class Type { Null, Bool, Number, String, Array, Object };
    Type type = Type::Null;
    bool boolean = false;
    double number = 0.0;
    std::string text;
    std::vector<Json> items;
    std::vector<std::pair<std::string, Json>> members;
    int line = 0;

    const Json* get(const std::string& key) const {
        for (const auto& [k, v] : members)
            if (k == key)
                return &v;
        return nullptr;
    }
    bool isNumber() const { return type == Type::Number; }
};

class JsonReader {
public:
    JsonReader(const std::string& path, const std::string& text) : path_(path), s_(text) {}

    Result<Json> document() {
        Json root;
        RELUME_TRY(value(root, 0));
        skipSpace();
        if (i_ != s_.size())
            return fail("unexpected text after the JSON document");
        return root;
    }

private:
    static constexpr int kMaxDepth = 64;
    const std::string& path_;
    const std::string& s_;
    size_t i_ = 0;
    int line_ = 1;

    Status fail(const std::string& what) const {
        return lineError(path_, line_, "invalid JSON: " + what);
    }
    void skipSpace() {
        while (i_ < s_.size()) {
            const char c = s_[i_];
            if (c == '\n')
                ++line_;
            else if (c != ' ' && c != '\t' && c != '\r')
                break;
            ++i_;
        }
    }
    bool literal(const char* word) {
        const size_t n = std::strlen(word);
        if (s_.compare(i_, n, word) != 0)
            return false;
        i_ += n;
        return true;
    }
    Status string(std::string& out) {
        ++i_; // opening quote
        out.clear();
        while (true) {
            if (i_ >= s_.size())
                return fail("unterminated string");
            const char c = s_[i_++];
            if (c == '"')
                return Status::ok();
            if (c == '\n' || static_cast<unsigned char>(c) < 0x20)
                return fail("control character in a string");
            if (c != '\\') {
                out += c;
                continue;
            }
            if (i_ >= s_.size())
                return fail("unterminated string");
            const char e = s_[i_++];
            switch (e) {
            case '"':
            case '\\':
            case '/':
                out += e;
                break;
            case 'b':
                out += '\b';
                break;
            case 'f':
                out += '\f';
                break;
            case 'n':
                out += '\n';
                break;
            case 'r':
                out += '\r';
                break;
            case 't':
                out += '\t';
                break;
            case 'u': {
                if (i_ + 4 > s_.size())
                    return fail("bad \\u escape");
                unsigned code = 0;
                for (int k = 0; k < 4; ++k) {
                    const char h = s_[i_++];
                    code <<= 4;
                    if (h >= '0' && h <= '9')
                        code |= unsigned(h - '0');
                    else if (h >= 'a' && h <= 'f')
                        code |= unsigned(h - 'a' + 10);
                    else if (h >= 'A' && h <= 'F')
                        code |= unsigned(h - 'A' + 10);
                    else
                        return fail("bad \\u escape");
                }
                // UTF-8 of the code unit (a surrogate pair's halves are kept as they come).
                if (code < 0x80) {
                    out += char(code);
                } else if (code < 0x800) {
                    out += char(0xC0 | (code >> 6));
                    out += char(0x80 | (code & 0x3F));
                } else {
                    out += char(0xE0 | (code >> 12));
                    out += char(0x80 | ((code >> 6) & 0x3F));
                    out += char(0x80 | (code & 0x3F));
                }
                break;
            }
            default:
                return fail(std::string("bad escape \\") + e);
            }
        }
    }
    Status value(Json& out, int depth) {
        if (depth > kMaxDepth)
            return fail("nested too deeply");
        skipSpace();
        out.line = line_;
        if (i_ >= s_.size())
            return fail("unexpected end of file");
        const char c = s_[i_];
        if (c == '{') {
            out.type = Json::Type::Object;
            ++i_;
            skipSpace();
            if (i_ < s_.size() && s_[i_] == '}') {
                ++i_;
                return Status::ok();
            }
            while (true) {
                skipSpace();
                if (i_ >= s_.size() || s_[i_] != '"')
                    return fail("expected a quoted key");
                std::string key;
                RELUME_TRY(string(key));
                skipSpace();
                if (i_ >= s_.size() || s_[i_] != ':')
                    return fail("expected ':' after the key \"" + key + "\"");
                ++i_;
                Json member;
                RELUME_TRY(value(member, depth + 1));
                out.members.emplace_back(std::move(key), std::move(member));
                skipSpace();
                if (i_ < s_.size() && s_[i_] == ',') {
                    ++i_;
                    continue;
                }
                if (i_ < s_.size() && s_[i_] == '}') {
                    ++i_;
                    return Status::ok();
                }
                return fail("expected ',' or '}' in an object");
            }
        }
        if (c == '[') {
            out.type = Json::Type::Array;
            ++i_;
            skipSpace();
            if (i_ < s_.size() && s_[i_] == ']') {
                ++i_;
                return Status::ok();
            }
            while (true) {
                Json item;
                RELUME_TRY(value(item, depth + 1));
                out.items.push_back(std::move(item));
                skipSpace();
                if (i_ < s_.size() && s_[i_] == ',') {
                    ++i_;
                    continue;
                }
                if (i_ < s_.size() && s_[i_] == ']') {
                    ++i_;
                    return Status::ok();
                }
                return fail("expected ',' or ']' in an array");
            }
        }
        if (c == '"') {
            out.type = Json::Type::String;
            return string(out.text);
        }
        if (literal("true")) {
            out.type = Json::Type::Bool;
            out.boolean = true;
            return Status::ok();
        }
        if (literal("false")) {
            out.type = Json::Type::Bool;
            return Status::ok();
        }
        if (literal("null"))
            return Status::ok();
        size_t end = i_;
        while (end < s_.size() &&
               (std::isdigit(static_cast<unsigned char>(s_[end])) || s_[end] == '-' ||
                s_[end] == '+' || s_[end] == '.' || s_[end] == 'e' || s_[end] == 'E'))
            ++end;
        if (end == i_)
            return fail(std::string("unexpected character '") + c + "'");
        if (!parseDoubleExact(s_.substr(i_, end - i_), out.number))
            return fail("bad number '" + s_.substr(i_, end - i_) + "'");
        out.type = Json::Type::Number;
        i_ = end;
        return Status::ok();
    }
};

// A vector written as {"x":..,"y":..,"z":..} or [x, y, z].
bool jsonVector(const Json& v, Eigen::Vector3d& out) {
    if (v.type == Json::Type::Array) {
        if (v.items.size() != 3)
            return false;
        for (int k = 0; k < 3; ++k) {
            if (!v.items[size_t(k)].isNumber())
                return false;
            out[k] = v.items[size_t(k)].number;
        }
        return true;
    }
    if (v.type != Json::Type::Object)
        return false;
    for (int k = 0; k < 3; ++k) {
        const Json* c = v.get(std::string(1, "xyz"[k]));
        if (!c || !c->isNumber())
            return false;
        out[k] = c->number;
    }
    return true;
}

bool isImageName(const std::string& name, bool jpegOnly) {
    const std::string ext = lower(fs::path(name).extension().string());
    if (ext == ".jpg" || ext == ".jpeg")
        return true;
    return !jpegOnly && (ext == ".png" || ext == ".tif" || ext == ".tiff" || ext == ".exr");
}

// The images of FOLDER in Relight's order: by name, ignoring case.
Result<std::vector<std::string>> listImages(const std::string& where, const fs::path& folder,
                                            bool jpegOnly) {
    std::vector<std::string> names;
    std::error_code ec;
    for (fs::directory_iterator it(folder.empty() ? fs::path(".") : folder, ec), end;
         !ec && it != end; it.increment(ec)) {
        const std::string name = it->path().filename().string();
        if (name.empty() || name[0] == '.' || name.find(".relume-tmp-") != std::string::npos)
            continue;
        std::error_code e2;
        if (it->is_directory(e2) || !isImageName(name, jpegOnly))
            continue;
        names.push_back(name);
    }
    if (ec)
        return Status::error(ErrorCode::IoError, where + ": cannot list the folder " +
                                                     folder.string() + " (" + ec.message() + ")");
    std::sort(names.begin(), names.end(), [](const std::string& a, const std::string& b) {
        const std::string la = lower(a), lb = lower(b);
        return la != lb ? la < lb : a < b;
    });
    return names;
}

// Relight's light directions of a dome object, with the line of each.
// *positions is set when the dome holds light positions only (read as directions from the centre).
Status domeDirections(const std::string& path, const Json& dome, std::vector<Eigen::Vector3d>& dirs,
                      std::vector<int>& lines, bool* positions,
                      std::vector<std::string>* warnings) {
    std::string config = "directional";
    if (const Json* c = dome.get("lightConfiguration"); c && c->type == Json::Type::String)
        config = c->text;
    const Json* list = dome.get("directions");
    std::string key = "directions";
    const bool haveDirections = list && list->type == Json::Type::Array && !list->items.empty();
    if (!haveDirections) {
        for (const char* k : {"positionsSphere", "positions3d", "positions"}) {
            const Json* p = dome.get(k);
            if (p && p->type == Json::Type::Array && !p->items.empty()) {
                list = p;
                key = k;
                break;
            }
        }
    }
    if (!list || list->type != Json::Type::Array || list->items.empty())
        return lineError(path, dome.line,
                         "the dome lists no light directions (expected a \"directions\" array)");
    for (const Json& item : list->items) {
        Eigen::Vector3d v;
        if (!jsonVector(item, v))
            return lineError(path, item.line,
                             "expected a light vector {\"x\": .., \"y\": .., \"z\": ..} in \"" +
                                 key + "\"");
        if (!v.allFinite())
            return lineError(path, item.line, "the light vector is not finite");
        dirs.push_back(v);
        lines.push_back(item.line);
    }
    *positions = key != "directions";
    if (warnings && (key != "directions" || config != "directional"))
        warnings->push_back(path + ": the dome's lights are '" + config + "' (" + key +
                            " read); Relume models each light as a direction from the centre (no "
                            "near-light position or falloff)");
    return Status::ok();
}

Result<std::vector<LightEntry>> parseRelightFile(const std::string& path, const std::string& text,
                                                 std::vector<std::string>* warnings) {
    JsonReader reader(path, text);
    auto doc = reader.document();
    if (!doc)
        return doc.status();
    const Json& root = *doc;
    if (root.type != Json::Type::Object)
        return lineError(path, root.line, "expected a JSON object (a Relight .dome or project)");
    const fs::path folder = fs::path(path).parent_path();
    std::vector<LightEntry> entries;
    std::vector<Eigen::Vector3d> dirs;
    std::vector<int> lines;
    std::vector<std::string> notes;
    bool positions = false;
    EntryNotes checks;
    const Json* images = root.get("images");
    const Json* domeObject = root.get("dome");
    if (images && images->type == Json::Type::Array) {
        // A Relight project: the dome's directions go, in order, with the images not skipped;
        // images marked invisible are then left out.
        if (!domeObject || domeObject->type != Json::Type::Object)
            return lineError(path, root.line, "the project has no \"dome\" with light directions");
        RELUME_TRY(domeDirections(path, *domeObject, dirs, lines, &positions, &notes));
        fs::path imageFolder = folder;
        if (const Json* f = root.get("folder"); f && f->type == Json::Type::String)
            imageFolder = (folder / f->text).lexically_normal();
        size_t used = 0;
        for (const Json& image : images->items) {
            if (image.type != Json::Type::Object)
                return lineError(path, image.line, "expected an image {\"filename\": ..}");
            const Json* name = image.get("filename");
            if (!name || name->type != Json::Type::String || name->text.empty())
                return lineError(path, image.line, "the image has no \"filename\"");
            const Json* skip = image.get("skip");
            if (skip && skip->type == Json::Type::Bool && skip->boolean)
                continue;
            const Json* visible = image.get("visible");
            const size_t index = used++;
            if (index >= dirs.size())
                continue; // counted below
            if (visible && visible->type == Json::Type::Bool && !visible->boolean)
                continue;
            LightEntry e;
            e.file = name->text;
            e.line = image.line;
            e.dir = dirs[index];
            entries.push_back(std::move(e));
        }
        if (used != dirs.size())
            return lineError(path, images->line,
                             "the project lists " + plural(used, "image") +
                                 " (not skipped) but its dome has " +
                                 plural(dirs.size(), "light direction"));
        for (LightEntry& e : entries) {
            bool beside = false;
            e.path = resolvePath(imageFolder, e.file, &beside);
            if (beside)
                checks.addBeside(e.file, e.line);
        }
    } else {
        // A .dome: its directions go, in order, with its folder's images sorted by name.
        RELUME_TRY(domeDirections(
            path, domeObject && domeObject->type == Json::Type::Object ? *domeObject : root, dirs,
            lines, &positions, &notes));
        auto jpegs = listImages(path, folder, true);
        if (!jpegs)
            return jpegs.status();
        std::vector<std::string> names = *jpegs;
        if (names.size() != dirs.size()) {
            auto all = listImages(path, folder, false);
            if (!all)
                return all.status();
            if (all->size() == dirs.size())
                names = *all;
            else
                return lineError(path, lines.front(),
                                 "the dome lists " + plural(dirs.size(), "light direction") +
                                     " but its folder holds " +
                                     plural(jpegs->size(), "JPEG image") + " (" +
                                     plural(all->size(), "image") +
                                     " in all); its images are taken in name order, one per "
                                     "direction, so the counts must agree");
        }
        for (size_t i = 0; i < dirs.size(); ++i) {
            LightEntry e;
            e.file = names[i];
            e.line = lines[i];
            e.dir = dirs[i];
            e.path = (folder / names[i]).lexically_normal().string();
            entries.push_back(std::move(e));
        }
    }
    if (entries.empty())
        return lineError(path, root.line, "no image is left to read (all skipped or hidden)");
    for (LightEntry& e : entries) {
        e.length = e.dir.norm();
        if (!(e.length > 1e-12))
            return lineError(path, e.line,
                             "the light direction of " + e.file + " is the zero vector");
        e.dir /= e.length;
        if (!positions) // positions are far from unit length by nature
            checks.addLength(e.length, e.line);
    }
    RELUME_TRY(checkDuplicates(path, entries));
    checks.report(path, entries.size(), warnings);
    if (warnings)
        warnings->insert(warnings->end(), notes.begin(), notes.end());
    return entries;
}

bool isJsonLightFile(const std::string& path) {
    const std::string ext = lower(fs::path(path).extension().string());
    return ext == ".dome" || ext == ".relight" || ext == ".json";
}

Result<std::vector<LightEntry>> parseLp(const std::string& lpPath, const std::string& text,
                                        std::vector<std::string>* warnings) {
    const fs::path folder = fs::path(lpPath).parent_path();
    // Line ends: LF or CRLF (the CR is white space), or CR alone (classic Mac OS).
    const char newline = text.find('\n') == std::string::npos ? '\r' : '\n';

    long long declared = -1; // -1: not seen yet; 0: the file has no count line
    int countLine = 0;
    std::vector<LightEntry> entries;
    std::vector<std::string> fields;
    std::vector<size_t> ends;
    std::vector<bool> quoted;
    EntryNotes notes;
    size_t pos = 0;
    int lineNo = 0;
    while (pos <= text.size()) {
        size_t end = text.find(newline, pos);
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
        if (!splitFields(line, fields, ends, quoted))
            return lineError(lpPath, lineNo, "unterminated quote in the file name");
        if (declared < 0) {
            if (fields.size() == 1) {
                if (!parseCount(fields[0], declared))
                    return lineError(lpPath, lineNo,
                                     "expected the number of images N, found '" + line + "'");
                if (declared <= 0)
                    return lineError(lpPath, lineNo,
                                     "the number of images N must be positive, found " + fields[0]);
                countLine = lineNo;
                continue;
            }
            double probe = 0.0;
            if (fields.size() < 4 || !parseDouble(fields[fields.size() - 1], probe))
                return lineError(lpPath, lineNo,
                                 "expected the number of images N (or a first image line "
                                 "'imagefile x y z'), found '" +
                                     line + "'");
            declared = 0; // no count line: every image line counts
        }
        if (fields.size() < 4)
            return lineError(lpPath, lineNo,
                             "expected 'imagefile x y z', found " + std::to_string(fields.size()) +
                                 " field" + (fields.size() == 1 ? "" : "s"));
        if (fields.size() > 4) {
            // An unquoted name with spaces (Relight writes them so): the text before the last
            // three fields, taken when that file exists.
            const size_t nameFields = fields.size() - 3;
            std::string joined = line.substr(first, ends[nameFields - 1] - first);
            const bool anyQuoted = std::any_of(quoted.begin(), quoted.begin() + long(nameFields),
                                               [](bool q) { return q; });
            bool beside = false;
            if (anyQuoted || !pathExists(resolvePath(folder, joined, &beside)))
                return lineError(lpPath, lineNo,
                                 "expected 'imagefile x y z', found " +
                                     std::to_string(fields.size()) +
                                     " fields (quote a file name that holds spaces)");
            fields.erase(fields.begin(), fields.begin() + long(nameFields));
            fields.insert(fields.begin(), joined);
        }
        if (declared > 0 && static_cast<long long>(entries.size()) >= declared)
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
        entry.length = norm;
        notes.addLength(norm, lineNo);
        bool beside = false;
        entry.path = resolvePath(folder, entry.file, &beside);
        if (beside)
            notes.addBeside(entry.file, lineNo);
        entries.push_back(std::move(entry));
    }
    if (declared < 0)
        return Status::error(ErrorCode::BadInput,
                             lpPath + ": empty light file (expected the number of images N)");
    if (declared > 0 && static_cast<long long>(entries.size()) != declared)
        return lineError(lpPath, countLine,
                         "N = " + std::to_string(declared) + " but the file lists " +
                             std::to_string(entries.size()) + " image line" +
                             (entries.size() == 1 ? "" : "s"));
    RELUME_TRY(checkDuplicates(lpPath, entries));
    notes.report(lpPath, entries.size(), warnings);
    return entries;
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
    std::vector<std::string> found;   // .lp
    std::vector<std::string> relight; // .dome, .relight
    for (fs::directory_iterator it(path, ec), end; !ec && it != end; it.increment(ec)) {
        // Skip the temporary files of an interrupted atomic write (file_util.h).
        const std::string name = it->path().filename().string();
        if (it->is_directory(ec) || name.find(".relume-tmp-") != std::string::npos)
            continue;
        const std::string ext = lower(it->path().extension().string());
        if (ext == ".lp")
            found.push_back(it->path().string());
        else if (ext == ".dome" || ext == ".relight")
            relight.push_back(it->path().string());
    }
    if (ec)
        return Status::error(ErrorCode::IoError,
                             input + ": cannot list the folder (" + ec.message() + ")");
    std::string kind = ".lp";
    if (found.empty()) {
        found = relight;
        kind = ".dome or .relight";
    }
    if (found.empty())
        return Status::error(ErrorCode::BadInput,
                             input + ": the folder holds no light file (.lp, .dome or .relight)");
    if (found.size() > 1) {
        std::sort(found.begin(), found.end());
        std::string names;
        for (const auto& f : found)
            names += (names.empty() ? "" : ", ") + fs::path(f).filename().string();
        return Status::error(ErrorCode::BadInput,
                             input + ": the folder holds " + std::to_string(found.size()) + " " +
                                 kind + " light files (" + names + "); name the one to use");
    }
    return found.front();
}

Result<std::vector<LightEntry>> parseLightFile(const std::string& lightPath) {
    return parseLightFile(lightPath, nullptr);
}

Result<std::vector<LightEntry>> parseLightFile(const std::string& lightPath,
                                               std::vector<std::string>* warnings) {
    auto bytes = readFile(lightPath, kMaxLightFileBytes);
    if (!bytes)
        return bytes.status();
    std::string text(bytes->begin(), bytes->end());
    if (text.size() >= 3 && text.compare(0, 3, "\xEF\xBB\xBF") == 0)
        text.erase(0, 3); // UTF-8 byte order mark
    if (isJsonLightFile(lightPath))
        return parseRelightFile(lightPath, text, warnings);
    return parseLp(lightPath, text, warnings);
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
