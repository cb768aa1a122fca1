// A small streaming JSON writer for the CLI's --json output.
#pragma once

#include <string>
#include <vector>

namespace relume::cli {

class JsonWriter {
public:
    JsonWriter& beginObject(const char* key = nullptr);
    JsonWriter& endObject();
    JsonWriter& beginArray(const char* key = nullptr);
    JsonWriter& endArray();
    JsonWriter& value(const char* key, const std::string& v);
    JsonWriter& value(const char* key, const char* v) { return value(key, std::string(v)); }
    JsonWriter& value(const char* key, double v);
    JsonWriter& value(const char* key, int v) { return value(key, double(v)); }
    JsonWriter& value(const char* key, long long v);
    JsonWriter& value(const char* key, unsigned long long v) { return value(key, (long long)v); }
    JsonWriter& value(const char* key, unsigned long v) { return value(key, (long long)v); }
    JsonWriter& value(const char* key, long v) { return value(key, (long long)v); }
    JsonWriter& value(const char* key, bool v);
    const std::string& str() const { return out_; }

private:
    std::string out_;
    std::vector<bool> first_;
    void prefix(const char* key);
};

std::string jsonEscape(const std::string& s);

} // namespace relume::cli
