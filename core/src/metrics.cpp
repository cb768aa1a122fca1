#include "relume/metrics.h"

#include "relume/color.h"
#include "relume/parallel.h"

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

Result<StackMetrics> evaluateModel(const DataSet& data, const Model& model, int threads,
                                   const ProgressFn& progress) {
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
    std::vector<std::array<double, 3>> sse(static_cast<size_t>(m));
    std::vector<std::vector<double>> tileSse(size_t(resolveThreads(threads)),
                                             std::vector<double>(size_t(blocks), 0.0));
    std::atomic<int> done{0};
    std::atomic<bool> cancelled{false};
    std::mutex progressMutex;
    parallelFor(m, threads, [&](int i, int slot) {
        if (cancelled)
            return;
        const std::vector<uint8_t> ref = st.display8(i);
        const std::vector<uint8_t> got =
            toDisplay8(model.reconstruct(i), displayTransfer(model.sourceFormat, model.transfer));
        std::array<double, 3> s{0, 0, 0};
        std::vector<double>& tiles = tileSse[size_t(slot)];
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                double px = 0;
                for (int c = 0; c < 3; ++c) {
                    const size_t at = (size_t(y) * w + x) * 3 + c;
                    const double d = double(ref[at]) - double(got[at]);
                    s[size_t(c)] += d * d;
                    px += d * d;
                }
                tiles[size_t(model.layout.blockOf(x, y))] += px;
            }
        sse[size_t(i)] = s;
        if (progress) {
            std::lock_guard lock(progressMutex);
            if (!progress("evaluate", double(++done) / m))
                cancelled = true;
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
        const double e = s[0] + s[1] + s[2];
        total += e;
        for (int c = 0; c < 3; ++c)
            ch[c] += s[size_t(c)];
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
