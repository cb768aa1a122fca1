// The block size of EncodeSettings::block = 0 (auto) under profile Rd: 16 and 32 are both coded
// on a sample of the image, at the settings' quality, and 8 too where 16 wins; the one with the
// lowest cost D + lambda R (lambda: the slope every rd decision is made at) is coded, 8 only
// with a margin. The sample is a mosaic of 64x64 regions spread over the image (every block grid
// tried aligns with them), about a sixteenth of its area and at most 64 regions, so the trial
// costs a fraction of the encode.
#include "relume/encoder.h"

#include "encode/encoder_rd.h"
#include "io/stack_rect.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>

namespace relume {

namespace {

constexpr int kRegion = 64;      // the mosaic's cell: a multiple of every block size tried
constexpr int kMaxRegions = 64;  // 64 cells: 512 x 512 pixels at most
constexpr int kSampleShare = 16; // about one region in 16
// 8 is taken only where it costs at least 3% less than 16. Four times the blocks and their side
// information: within that margin the sample misjudges the whole image (on the captures, 8 won
// trials by 0.1-1.5% and the image then coded 4-8% more bytes for 0-0.1 dB more), where the
// scenes that want 8 win by 14-54%.
constexpr double kSmallerBlockGain = 0.97;

} // namespace

std::vector<std::pair<int, int>> blockTrialRegions(int width, int height) {
    const int rx = width / kRegion, ry = height / kRegion, all = rx * ry;
    std::vector<std::pair<int, int>> out;
    if (all == 0)
        return out;
    const int want =
        std::clamp((all + kSampleShare - 1) / kSampleShare, std::min(all, 4), kMaxRegions);
    // Rows evenly spaced, columns along the golden ratio: spread without a regular pattern
    // that could line up with the scene's.
    std::set<std::pair<int, int>> picked;
    for (int i = 0; i < want; ++i) {
        const int y = std::min(ry - 1, int((i + 0.5) * ry / want));
        const double f = std::fmod(0.5 + i * 0.6180339887498949, 1.0);
        const int x = std::min(rx - 1, int(f * rx));
        picked.insert({y, x});
    }
    for (const auto& [y, x] : picked)
        out.push_back({x, y});
    return out;
}

Result<BlockChoice> chooseBlockSize(const DataSet& data, const EncodeSettings& settings,
                                    const ProgressFn& progress) {
    BlockChoice choice;
    choice.block = fixedBlock(settings);
    if (settings.block != 0 || settings.profile != Profile::Rd)
        return choice;
    const auto t0 = std::chrono::steady_clock::now();
    const ImageStack& st = data.stack;
    const std::vector<std::pair<int, int>> regions = blockTrialRegions(st.width, st.height);
    if (regions.empty() || st.count < 2)
        return choice; // under 64 pixels a side: no room for a 32-pixel block to pay
    // The mosaic: as square as the count allows (cols x rows exactly).
    const int n = int(regions.size());
    int cols = int(std::sqrt(double(n)));
    while (n % cols != 0)
        --cols;
    const int rows = n / cols;
    DataSet sample;
    sample.source = data.source;
    sample.names = data.names;
    sample.directions = data.directions;
    sample.grid = data.grid;
    sample.stack.allocate(cols * kRegion, rows * kRegion, st.count, st.format, st.transfer);
    for (int r = 0; r < n; ++r) // row-major over the rows x cols cells
        detail::copyStackRect(st, regions[size_t(r)].first * kRegion,
                              regions[size_t(r)].second * kRegion, kRegion, kRegion, sample.stack,
                              (r % cols) * kRegion, (r / cols) * kRegion);
    const double lambda = detail::rdLambda(settings.quality);
    const double values = double(sample.stack.width) * sample.stack.height * 3 * st.count;
    auto costAt = [&](int block, int index) -> Result<double> {
        EncodeSettings s = settings;
        s.block = block;
        s.evaluate = true;
        s.packedModel = false;
        auto r = encodeDataSet(sample, s, [&](std::string_view, double f) {
            return !progress || progress("block size", (index + f) / 3);
        });
        if (!r)
            return r.status();
        // D in the coded units of the 8-bit view ([0, 1] per value), R in bits.
        return values * r->stats.metrics.mse / (255.0 * 255.0) +
               lambda * 8.0 * double(r->stats.bundleBytes);
    };
    // 16 against 32; where 16 wins, 8 against 16 (the cost falls and rises once with the block
    // size: the scenes that want smaller blocks than 16 do not want 32).
    auto c16 = costAt(16, 0);
    if (!c16)
        return c16.status();
    auto c32 = costAt(32, 1);
    if (!c32)
        return c32.status();
    choice.trial = true;
    choice.regions = n;
    choice.cost16 = *c16;
    choice.cost32 = *c32;
    choice.block = *c32 < *c16 ? 32 : 16;
    if (choice.block == 16) {
        auto c8 = costAt(8, 2);
        if (!c8)
            return c8.status();
        choice.cost8 = *c8;
        if (*c8 < kSmallerBlockGain * *c16)
            choice.block = 8;
    }
    choice.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return choice;
}

} // namespace relume
