// relume-cli's side of the tiled bundle (relume/tiled_bundle.h): encode --tile / --memory,
// relight and decode --region, info of a tiled bundle.
#pragma once

#include "relume/bundle.h"
#include "relume/dataset.h"
#include "relume/encoder.h"
#include "relume/model.h"
#include "relume/status.h"

#include <cstdint>
#include <string>

namespace relume::cli {

// The tiled encode, when --tile asks for it or the input is large (over 16 MP per image, or a
// stack that does not fit --memory): returns the exit code; -1 when the encode is not tiled
// (the caller encodes as before). tileOption: --tile's value ("" when absent; "0": never tile).
int encodeTiledIfAsked(const std::string& input, const std::string& out, const EncodeSettings& s,
                       const LoadOptions& load, const std::string& tileOption,
                       const std::string& memoryOption, const std::string& overviewOption,
                       bool json, bool hasTarget);

// A bundle loaded for a region: the whole model of a plain bundle, or (tiled) the model of the
// tiles the region touches; crop is the region within the model.
struct RegionModel {
    Model model;
    bool tiled = false;
    bool cropped = false;
    int cropX = 0, cropY = 0, cropW = 0, cropH = 0;
    uint64_t bytesRead = 0, fileBytes = 0;
    int tilesRead = 0, tilesTotal = 0;
};
// region: "X,Y,W,H" or "" (the whole image). Errors name the file or the option.
// planes: what a plain bundle's model holds (tiles are joined into full planes).
Result<RegionModel> loadRegion(const std::string& path, const std::string& region, int threads,
                               ModelPlanes planes = ModelPlanes::Full);
// "read 12345 of 67890 bytes (4 of 16 tiles)" for a tiled bundle, "" otherwise.
std::string regionNote(const RegionModel& r);
// Crops an image of r.model's size to the region (no-op when not cropped).
ImageF cropToRegion(const RegionModel& r, const ImageF& img);

// The header of a tiled bundle (the whole image's size); false when the file is not one.
bool tiledBundleInfo(const std::string& path, BundleInfo& out);

// info of a tiled bundle; -1 when the file is not one.
int infoTiled(const std::string& path, bool json);

} // namespace relume::cli
