// The decoded (or encoder-reconstructed) compressed representation, laid out for relighting.
#pragma once

#include "relume/block_layout.h"
#include "relume/direction_interpolator.h"
#include "relume/image.h"
#include "relume/light_grid.h"

#include <Eigen/Core>
#include <string>
#include <vector>

namespace relume {

enum class ColorMode : uint8_t {
    Mixed = 0,     // one PCA per block over Y, Cr and Cb together (n = 3 B^2)
    Separated = 1, // one PCA per block and channel (n = B^2 each, 3k components)
};

const char* colorModeName(ColorMode m);

struct Model {
    BlockLayout layout;
    int count = 0; // m, the number of light samples
    int k = 0;     // components kept per PCA
    ColorMode color = ColorMode::Mixed;
    Transfer transfer = Transfer::SRGB; // of the source images (for output)
    // What the planes and coefficients hold (see CodedDomain). Not Linear: an image is rebuilt
    // in that domain, clamped at 0 and taken to linear (domainToLinear) before any light sum.
    CodedDomain domain = CodedDomain::Linear;
    SampleFormat sourceFormat = SampleFormat::UInt8;
    std::vector<std::string> names;          // one per sample, as in the .lp
    std::vector<Eigen::Vector3d> directions; // one per sample
    LightGrid grid;
    // How relighting interpolates between the samples (the INTP chunk; absent: piecewise).
    InterpolationParams interpolation;
    // The deblocking filter at tile edges (relume/deblock.h), in the coded domain, in
    // reconstruct() and in the relighting engine. codedStep: the quantisers' base step D of a
    // profile rd bundle (the decoder sets it; 0 for profile paper: no filter); deblock false
    // turns the filter off (relume-cli --no-deblock).
    float codedStep = 0;
    bool deblock = true;

    // Components: k (mixed) or 3k (separated: Y components, then Cr, then Cb).
    int components() const { return color == ColorMode::Mixed ? k : 3 * k; }
    size_t planeSize() const { return size_t(layout.paddedWidth) * layout.paddedHeight; }

    // Tiled eigenimages, YCrCb planes: eigenYcc[(comp * 3 + channel) * planeSize() + y * pw + x].
    std::vector<float> eigenYcc;
    // Mean image, YCrCb planes: meanYcc[channel * planeSize() + y * pw + x].
    std::vector<float> meanYcc;
    // The same in linear RGB, interleaved per pixel (converted once at load time):
    // eigenRgb[((comp * ph + y) * pw + x) * 3 + c], meanRgb[(y * pw + x) * 3 + c].
    std::vector<float> eigenRgb;
    std::vector<float> meanRgb;
    // Block-packed eigenimages, the form a first frame needs (loadBundle with
    // ModelPlanes::Packed): only the components each block keeps, YCrCb. Component j of block b
    // is 3 tiles of B x B values (Y, Cr, Cb; row by row) from packedYcc[packedAt[j * blocks +
    // b]]; packedAt is -1 beyond the block's rank. A packed model leaves eigenYcc and eigenRgb
    // empty until expandPlanes() builds them; the relighting engine and reconstruct() read
    // either form.
    std::vector<float> packedYcc;
    std::vector<int64_t> packedAt;
    bool packed() const { return !packedAt.empty(); }
    // Whether eigenRgb holds every component's full planes (what relighting reads of them; a
    // decoded model has eigenYcc with them).
    bool hasPlanes() const { return eigenRgb.size() == size_t(components()) * planeSize() * 3; }
    // Component j's tile in block b (its Y tile; Cr and Cb follow, B * B values apart), or
    // null beyond the block's rank. Packed models only.
    const float* packedTile(int j, int b) const {
        const int64_t at = packedAt[size_t(j) * layout.count() + b];
        return at < 0 ? nullptr : packedYcc.data() + at;
    }
    // Lays out packedAt for the ranks (every component a block keeps) and sizes packedYcc
    // (zeros).
    void allocatePacked();
    // Channel ch (0 Y, 1 Cr, 2 Cb) of component j from the packed tiles into `plane`, a full
    // plane (planeSize() values, row stride layout.paddedWidth) that holds zeros: the tiles the
    // blocks keep are written, the rest is left as it is. Packed models only.
    void packedPlaneInto(int j, int ch, float* plane) const;
    // Full planes (eigenYcc and eigenRgb) from the packed tiles; the packed tiles are kept.
    void expandPlanes(int threads = 0);

    // Relighting coefficients: coeff[(sample * components() + comp) * blocks + block], so one
    // relighting pass reads the blocks of one order of one sample contiguously.
    std::vector<float> coeff;

    // Components kept per PCA group and block: rank[group * blocks + block] (groups: 1 mixed,
    // 3 separated). Coefficients of components at or beyond a block's rank are zero. Empty
    // means k everywhere.
    std::vector<uint8_t> rank;
    int groups() const { return color == ColorMode::Mixed ? 1 : 3; }
    int rankOf(int group, int block) const {
        return rank.empty() ? k : rank[size_t(group) * layout.count() + block];
    }

    float coefficient(int sample, int comp, int block) const {
        return coeff[(size_t(sample) * components() + comp) * layout.count() + block];
    }
    // Fills eigenRgb and meanRgb from the YCrCb planes (threads <= 0: all cores).
    void buildRgb(int threads = 0);
    // Image `sample` rebuilt: linear RGB, width x height (padding cropped); in a non-linear
    // domain, rebuilt there, deblocked (when the model asks for it) and taken to linear
    // (negative values to 0).
    ImageF reconstruct(int sample) const;
    // The same in the coded domain, before the filter and the curve.
    ImageF reconstructCoded(int sample) const;
};

} // namespace relume
