// Bundle container: chunk framing, checksums, and whole-bundle encode/decode of a Model.
#pragma once

#include "relume/model.h"
#include "relume/status.h"
#include "relume/stream_rates.h"

#include <cstdint>
#include <string>
#include <vector>

namespace relume {

struct Chunk {
    uint32_t tag = 0;
    std::vector<uint8_t> payload;
};

std::vector<uint8_t> writeChunks(const std::vector<Chunk>& chunks);
// Validates magic, version, sizes (against the input length, before allocating) and checksums.
Result<std::vector<Chunk>> readChunks(const uint8_t* data, size_t size);

// Settings recorded in a bundle (for info and re-encoding).
struct BundleSettings {
    StreamRates rates; // profile Paper's rates (META: R_B, R_A, mean); 0 under profile Rd
    uint8_t solver = 2;
    uint8_t rankMode = 1; // 0 fixed, 1 adaptive
    // META revision 2 (revision 1 reads as method 0, domain Linear):
    // 0: Lloyd-Max streams (profile paper); 1-6: rd streams (profile rd; BUNDLE_FORMAT.md, META)
    uint8_t method = 0;
    double quality = 0; // method 1: the quality the steps derive from
};

struct BundleInfo {
    Model header; // layout, counts, names and directions; no planes or coefficients
    BundleSettings settings;
    size_t fileBytes = 0;
    std::vector<std::pair<std::string, size_t>> chunkBytes; // tag name, payload bytes
};

// Header-only read (META chunk), for `info`.
Result<BundleInfo> readBundleInfo(const std::vector<uint8_t>& bytes);
// What a decoded model holds of its eigenimages. Full: every component's full planes, YCrCb
// and RGB (eigenYcc, eigenRgb), as every client may read them. Packed: only the components each
// block keeps (Model::packedYcc), which is what relighting needs and the quickest to a first
// frame (a model with k up to 64 and 8 kept per block holds an eighth of the values, once);
// Model::expandPlanes() builds the full planes later. Profile paper's bundles always decode
// Full.
enum class ModelPlanes : uint8_t { Full, Packed };

// Full decode into a Model (RGB planes built). threads <= 0: all cores.
Result<Model> decodeBundle(const std::vector<uint8_t>& bytes, int threads = 0,
                           ModelPlanes planes = ModelPlanes::Full);
// Reads the file and decodes it; errors name the file.
Result<Model> loadBundle(const std::string& path, int threads = 0,
                         ModelPlanes planes = ModelPlanes::Full);

} // namespace relume
