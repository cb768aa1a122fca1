// Stage 1 of the encoder: per block position, the m x n data matrix (Y, Cr, Cb of every image's
// block), its mean and its PCA, scattered into tiled planes and the coefficient table.
#pragma once

#include "relume/dataset.h"
#include "relume/encoder.h"
#include "relume/model.h"

#include <atomic>
#include <functional>
#include <memory>
#include <vector>

namespace relume::detail {

struct Decomposition {
    std::vector<float> meanYcc;  // 3 planes
    std::vector<float> eigenYcc; // components * 3 planes
    std::vector<float> coeff;    // Model::coeff layout
    std::vector<TileStats> tiles;
    // Singular values of the kept components: singular[(group * blocks + block) * k + j]
    // (0 beyond a block's numerical rank).
    std::vector<float> singular;
    int k = 0;
    double discardedEnergy = 0; // sum over blocks
};

// The header EncoderSession::encode builds for `st` under (resolved) `settings`: layout, counts,
// colour, transfer and coded domain, what decomposeBlocks reads.
Model pcaHeader(const EncodeSettings& settings, const ImageStack& st);

// Runs the PCA of every block; onBlockDone() is called after each block (from worker threads)
// and returns false to stop early (then the result is incomplete and `cancelled` is set).
Decomposition decomposeBlocks(const DataSet& data, const Model& header,
                              const EncodeSettings& settings,
                              const std::function<bool()>& onBlockDone, bool& cancelled);

// The samples themselves as planes of the layout, in the coded domain: channel ch (Y, Cr, Cb) of
// image i, padded by repeating the last row and column (as decomposeBlocks reads them).
class SamplePlanes {
public:
    SamplePlanes(const DataSet& data, const Model& header);
    ~SamplePlanes();
    // out: paddedWidth x paddedHeight floats.
    void plane(int i, int ch, float* out) const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

} // namespace relume::detail
