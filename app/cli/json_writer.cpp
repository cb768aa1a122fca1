#include "json_writer.h"

#include <cmath>
#include <cstdio>

namespace relume::cli {

std::string jsonEscape(const std::string& s) {
    std::string o = "\"";
    for (unsigned char c : s) {
        switch (c) {
        case '"':
            o += "\\\"";
            break;
        case '\\':
            o += "\\\\";
            break;
        case '\n':
            o += "\\n";
            break;
        case '\t':
            o += "\\t";
            break;
        case '\r':
            o += "\\r";
            break;
        default:
            if (c < 0x20) {
                char buf[8];
                std::snprintf(buf, sizeof buf, "\\u%04x", c);
                o += buf;
            } else {
                o += char(c);
            }
        }
    }
    return o + "\"";
}

void JsonWriter::prefix(const char* key) {
    if (!first_.empty()) {
        if (!first_.back())
            out_ += ",";
        first_.back() = false;
        out_ += "\n" + std::string(first_.size() * 2, ' ');
    }
    if (key)
        out_ += jsonEscape(key) + ": ";
}

JsonWriter& JsonWriter::beginObject(const char* key) {
    prefix(key);
    out_ += "{";
    first_.push_back(true);
    return *this;
}

JsonWriter& JsonWriter::endObject() {
    first_.pop_back();
    out_ += "\n" + std::string(first_.size() * 2, ' ') + "}";
    if (first_.empty())
        out_ += "\n";
    return *this;
}

JsonWriter& JsonWriter::beginArray(const char* key) {
    prefix(key);
    out_ += "[";
    first_.push_back(true);
    return *this;
}

JsonWriter& JsonWriter::endArray() {
    first_.pop_back();
    out_ += "]";
    return *this;
}

JsonWriter& JsonWriter::value(const char* key, const std::string& v) {
    prefix(key);
    out_ += jsonEscape(v);
    return *this;
}

JsonWriter& JsonWriter::value(const char* key, double v) {
    prefix(key);
    if (!std::isfinite(v)) {
        out_ += "null";
        return *this;
    }
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    out_ += buf;
    return *this;
}

JsonWriter& JsonWriter::value(const char* key, long long v) {
    prefix(key);
    out_ += std::to_string(v);
    return *this;
}

JsonWriter& JsonWriter::value(const char* key, bool v) {
    prefix(key);
    out_ += v ? "true" : "false";
    return *this;
}

} // namespace relume::cli
