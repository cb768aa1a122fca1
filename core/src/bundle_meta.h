// The META chunk: layout, settings, sample names and directions (private to the core).
#pragma once

#include "relume/bundle.h"
#include "relume/model.h"

#include <span>
#include <vector>

namespace relume::detail {

std::vector<uint8_t> writeMeta(const Model& header, const BundleSettings& settings);
// Fills layout, counts, names, directions and grid of `header`; validates every field.
Status readMeta(std::span<const uint8_t> payload, Model& header, BundleSettings& settings);

// A list of independently decodable parts: u32 count, then count x (u32 size, bytes).
std::vector<uint8_t> writeParts(const std::vector<std::vector<uint8_t>>& parts);
Status readParts(std::span<const uint8_t> payload, size_t expected,
                 std::vector<std::span<const uint8_t>>& parts, const char* what);

} // namespace relume::detail
