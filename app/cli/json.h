// The CLI's --json output and bench.json: nlohmann-json, keys in the order they are set.
#pragma once

#include <nlohmann/json.hpp>

#include <string>

namespace relume::cli {

using Json = nlohmann::ordered_json;

// The text written: indented by 2, one final newline. Doubles are printed round-trip exact
// (shortest form that reads back to the same value), unsigned 64-bit integers in full, NaN and
// infinities as null; bytes that are not UTF-8 (a file name from disk) are replaced, not fatal.
inline std::string jsonText(const Json& j) {
    return j.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
}

} // namespace relume::cli
