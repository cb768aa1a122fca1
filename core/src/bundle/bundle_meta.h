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

// The optional INTP chunk (how to interpolate between the light samples). readInterp leaves
// `params` at the default (piecewise) for a revision it does not know (a newer writer's choice
// falls back as an old reader's would) and rejects a known revision with bad values.
std::vector<uint8_t> writeInterp(const InterpolationParams& params);
Status readInterp(std::span<const uint8_t> payload, InterpolationParams& params);

// A list of independently decodable parts: u32 count, then count x (u32 size, bytes).
std::vector<uint8_t> writeParts(const std::vector<std::vector<uint8_t>>& parts);
Status readParts(std::span<const uint8_t> payload, size_t expected,
                 std::vector<std::span<const uint8_t>>& parts, const char* what);

} // namespace relume::detail
