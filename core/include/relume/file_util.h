// Atomic file writes: a temporary file beside the target, renamed over it only when complete.
#pragma once

#include "relume/status.h"

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace relume {

Status writeFileAtomic(const std::string& path, std::span<const uint8_t> bytes);
Status writeTextFileAtomic(const std::string& path, const std::string& text);
// A copy of `from` at `to`, written as above (a file saved over itself is left as it is).
Status copyFileAtomic(const std::string& from, const std::string& to);
Result<std::vector<uint8_t>> readFile(const std::string& path, size_t maxBytes = size_t(1) << 32);
// A unique temporary name beside path (same folder, so rename is atomic).
std::string temporaryPathFor(const std::string& path);

} // namespace relume
