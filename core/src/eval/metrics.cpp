#include "relume/metrics.h"

#include "relume/color.h"
#include "relume/deblock.h"
#include "relume/parallel.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <mutex>

namespace relume {

double psnrFromMse(double mse, double peak) {
    if (!(mse > 0))
        return 99.0;
    return std::min(99.0, 10.0 * std::log10(peak * peak / mse));
}

std::vector<uint8_t> toDisplay8(const ImageF& img, Transfer transfer) {
    std::vector<uint8_t> out(size_t(img.width) * img.height * 3);
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x)
            for (int c = 0; c < 3; ++c) {
                const float v = img.at(x, y, c);
                out[(size_t(y) * img.width + x) * 3 + c] =
                    transfer == Transfer::SRGB ? linearToSrgb8(v) : linearTo8(v);
            }
    return out;
}

namespace {

// Model::reconstruct(sample) of `count` samples from `first` into buffers reused from group to
// group, with the same arithmetic per value (mean, then each component in order, then the filter
// and the curve) except that a product whose coefficient is zero is not formed: adding it changes
// no value, and beyond a block's rank (adaptive ranks keep few of the k components) every
// coefficient is zero. So the 8-bit view is exactly that of the images `decode` writes. The
// samples of a group are built row by row together: each row of an eigenimage is read once for
// the group (from cache for all but the first), not once per sample (the planes of a 512^2
// k 32 model are 100 MB: streaming them once per image made the pass memory-bound).
void reconstructGroup(const Model& model, int first, int count, const DeblockParams& filter,
                      std::vector<ImageF>& out) {
    const BlockLayout& L = model.layout;
    const int pw = L.paddedWidth, nc = model.components(), blocks = L.count(), B = L.block;
    const size_t ps = model.planeSize();
    if (out.size() < size_t(count))
        out.resize(size_t(count));
    for (int g = 0; g < count; ++g)
        if (out[size_t(g)].width != L.width || out[size_t(g)].height != L.height ||
            out[size_t(g)].channels != 3)
            out[size_t(g)] = ImageF(L.width, L.height, 3);
    const size_t perSample = size_t(nc) * blocks;
    const float* coeffs = model.coeff.data() + size_t(first) * perSample;
    for (int y = 0; y < L.height; ++y) {
        const int rowBlock = (y / B) * L.blocksX;
        const float* mean = &model.meanRgb[size_t(y) * pw * 3];
        for (int g = 0; g < count; ++g)
            std::copy(mean, mean + size_t(L.width) * 3,
                      &out[size_t(g)].data[size_t(y) * L.width * 3]);
        for (int c = 0; c < nc; ++c) {
            const float* eig = &model.eigenRgb[(size_t(c) * ps + size_t(y) * pw) * 3];
            for (int g = 0; g < count; ++g) {
                float* dst = &out[size_t(g)].data[size_t(y) * L.width * 3];
                const float* cb = coeffs + size_t(g) * perSample + size_t(c) * blocks + rowBlock;
                for (int bx = 0; bx < L.blocksX; ++bx) {
                    const float a = cb[bx];
                    if (a == 0.0f)
                        continue;
                    const int x1 = std::min(L.width, (bx + 1) * B);
                    for (int x = bx * B; x < x1; ++x) {
                        dst[x * 3 + 0] += a * eig[x * 3 + 0];
                        dst[x * 3 + 1] += a * eig[x * 3 + 1];
                        dst[x * 3 + 2] += a * eig[x * 3 + 2];
                    }
                }
            }
        }
    }
    for (int g = 0; g < count; ++g) {
        ImageF& img = out[size_t(g)];
        deblockImage(img, filter);
        if (model.domain != CodedDomain::Linear)
            for (float& v : img.data)
                v = domainToLinear(model.domain, model.transfer, v);
    }
}

// Samples rebuilt together: up to 16, their float images within 48 MiB per thread, and at least
// four groups per thread where the stack allows (the work is shared by groups).
int groupSize(const BlockLayout& L, int samples, int threads) {
    const double imageBytes = double(L.width) * L.height * 3 * sizeof(float);
    const int byMemory = int(std::clamp(48.0 * 1048576.0 / std::max(imageBytes, 1.0), 1.0, 16.0));
    const int byWork = std::max(1, samples / std::max(1, 4 * threads));
    return std::max(1, std::min(byMemory, byWork));
}

} // namespace

Result<StackMetrics> evaluateModel(const DataSet& data, const Model& model, int threads,
                                   const ProgressFn& progress) {
    if (!model.hasPlanes() && model.packed()) { // the images are rebuilt from full planes
        Model full = model;
        full.expandPlanes(threads);
        return evaluateModel(data, full, threads, progress);
    }
    const ImageStack& st = data.stack;
    if (st.count != model.count || st.width != model.layout.width ||
        st.height != model.layout.height)
        return Status::error(ErrorCode::BadInput,
                             "the bundle (" + std::to_string(model.layout.width) + "x" +
                                 std::to_string(model.layout.height) + ", " +
                                 std::to_string(model.count) +
                                 " images) does not match the "
                                 "data set (" +
                                 std::to_string(st.width) + "x" + std::to_string(st.height) + ", " +
                                 std::to_string(st.count) + " images)");
    const int m = st.count, w = st.width, h = st.height, blocks = model.layout.count();
    // Per image sums kept separately and reduced in index order: the figures do not depend on
    // the thread count.
    std::vector<std::array<long long, 3>> sse(static_cast<size_t>(m));
    std::vector<std::vector<double>> tileSse(size_t(resolveThreads(threads)),
                                             std::vector<double>(size_t(blocks), 0.0));
    std::atomic<int> done{0};
    std::atomic<bool> cancelled{false};
    std::mutex progressMutex;
    // One pass over the images, each rebuilt into its thread's buffer and compared as it comes
    // (nothing is kept but the sums): memory is one image per thread whatever the stack.
    const int slots = resolveThreads(threads);
    std::vector<std::vector<ImageF>> rebuilt(static_cast<size_t>(slots));
    std::vector<std::vector<uint8_t>> refs(static_cast<size_t>(slots));
    const DeblockParams filter = deblockParams(model);
    const bool srgbView = displayTransfer(model.sourceFormat, model.transfer) == Transfer::SRGB;
    const int B = model.layout.block;
    const int group = groupSize(model.layout, m, slots);
    const int groups = (m + group - 1) / group;
    parallelFor(groups, threads, [&](int gi, int slot) {
        if (cancelled)
            return;
        const int first = gi * group, count = std::min(group, m - first);
        reconstructGroup(model, first, count, filter, rebuilt[size_t(slot)]);
        for (int g = 0; g < count; ++g) {
            const int i = first + g;
            const uint8_t* ref = nullptr;
            if (st.format == SampleFormat::UInt8 && !st.u8.empty()) {
                ref = st.u8.data() + size_t(i) * w * h * 3; // display8 is the stored bytes
            } else {
                refs[size_t(slot)] = st.display8(i);
                ref = refs[size_t(slot)].data();
            }
            const ImageF& img = rebuilt[size_t(slot)][size_t(g)];
            std::array<long long, 3> s{0, 0, 0};
            std::vector<double>& tiles = tileSse[size_t(slot)];
            const int bw = model.layout.blocksX;
            std::vector<long long> rowTiles(static_cast<size_t>(bw));
            for (int y = 0; y < h; ++y) {
                std::fill(rowTiles.begin(), rowTiles.end(), 0);
                const float* got = img.data.data() + size_t(y) * w * 3;
                const uint8_t* want = ref + size_t(y) * w * 3;
                for (int x = 0; x < w; ++x) {
                    long long px = 0;
                    for (int c = 0; c < 3; ++c) {
                        const float v = got[x * 3 + c];
                        const int d =
                            int(want[x * 3 + c]) - int(srgbView ? linearToSrgb8(v) : linearTo8(v));
                        s[size_t(c)] += d * d;
                        px += d * d;
                    }
                    rowTiles[size_t(x / B)] += px;
                }
                const int rowBlock = (y / B) * bw;
                for (int bx = 0; bx < bw; ++bx)
                    tiles[size_t(rowBlock + bx)] += double(rowTiles[size_t(bx)]);
            }
            sse[size_t(i)] = s;
            if (progress) {
                std::lock_guard lock(progressMutex);
                if (!progress("evaluate", double(++done) / m))
                    cancelled = true;
            }
        }
    });
    if (cancelled)
        return Status::error(ErrorCode::Cancelled, "evaluation cancelled");

    StackMetrics r;
    const double perImage = double(w) * h * 3;
    double total = 0, ch[3] = {0, 0, 0};
    r.psnrPerImage.resize(size_t(m));
    double worst = 1e300;
    for (int i = 0; i < m; ++i) {
        const auto& s = sse[size_t(i)];
        const double e = double(s[0] + s[1] + s[2]);
        total += e;
        for (int c = 0; c < 3; ++c)
            ch[c] += double(s[size_t(c)]);
        r.psnrPerImage[size_t(i)] = psnrFromMse(e / perImage);
        if (r.psnrPerImage[size_t(i)] < worst) {
            worst = r.psnrPerImage[size_t(i)];
            r.worstImage = i;
        }
    }
    r.mse = total / (perImage * m);
    r.psnr = psnrFromMse(r.mse);
    for (int c = 0; c < 3; ++c)
        r.psnrChannel[c] = psnrFromMse(ch[c] / (double(w) * h * m));
    // Tile MSE over the pixels of the tile that lie inside the image.
    r.msePerTile.assign(size_t(blocks), 0.0);
    for (const auto& t : tileSse)
        for (int b = 0; b < blocks; ++b)
            r.msePerTile[size_t(b)] += t[size_t(b)];
    const BlockLayout& L = model.layout;
    double worstTile = -1;
    for (int b = 0; b < blocks; ++b) {
        const int bx = b % L.blocksX, by = b / L.blocksX;
        const int tw = std::min(L.block, w - bx * L.block);
        const int th = std::min(L.block, h - by * L.block);
        r.msePerTile[size_t(b)] /= double(tw) * th * 3 * m;
        if (r.msePerTile[size_t(b)] > worstTile) {
            worstTile = r.msePerTile[size_t(b)];
            r.worstTile = b;
        }
    }
    r.worstTilePsnr = psnrFromMse(worstTile);
    return r;
}

} // namespace relume
