// The encoder's block PCA on its own, before any quantisation: what the studio's before/after
// eigenimage comparison shows. The same code path as EncoderSession::encode's first stage
// (parallel over blocks), so the reference cannot drift from what is coded.
#pragma once

#include "relume/dataset.h"
#include "relume/encoder.h"
#include "relume/progress.h"
#include "relume/status.h"

#include <vector>

namespace relume {

struct PcaReference {
    int components = 0; // Model::components() of the settings
    int paddedWidth = 0, paddedHeight = 0;
    int block = 0;
    // Model::eigenYcc layout: [(comp * 3 + channel) * plane + y * paddedWidth + x], each block's
    // rows B = sqrt(S) V^T of its PCA.
    std::vector<float> eigenYcc;
};

// settings as for encode (resolved the same way); progress stage "pca"; cancellable.
Result<PcaReference> computePcaReference(const DataSet& data, const EncodeSettings& settings,
                                         const ProgressFn& progress = {});

} // namespace relume
