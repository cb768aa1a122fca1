// Error of a model against the original stack, measured as a person sees it: on the 8-bit
// images `decode` writes (peak 255), against the 8-bit view of the input.
#pragma once

#include "relume/dataset.h"
#include "relume/model.h"
#include "relume/progress.h"
#include "relume/status.h"

#include <vector>

namespace relume {

double psnrFromMse(double mse, double peak = 255.0); // 99 dB cap for mse == 0

struct StackMetrics {
    double mse = 0; // over all images, pixels and RGB channels
    double psnr = 0;
    double psnrChannel[3] = {0, 0, 0}; // R, G, B
    std::vector<double> psnrPerImage;
    int worstImage = 0;
    // Per tile (block position), over all images.
    std::vector<double> msePerTile;
    int worstTile = 0;
    double worstTilePsnr = 0;
};

// 8-bit output of a linear RGB image (cropped WxH, 3 channels) with the model's transfer.
std::vector<uint8_t> toDisplay8(const ImageF& linear, Transfer transfer);

// The transfer of the 8-bit view of a source, as ImageStack::display8 defines it: an 8-bit
// source's own transfer (its stored bytes); sRGB for 16-bit and float sources.
inline Transfer displayTransfer(SampleFormat source, Transfer transfer) {
    return source == SampleFormat::UInt8 ? transfer : Transfer::SRGB;
}

Result<StackMetrics> evaluateModel(const DataSet& data, const Model& model, int threads = 0,
                                   const ProgressFn& progress = {});

} // namespace relume
