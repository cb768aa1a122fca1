#include "relume/model.h"

#include "relume/color.h"
#include "relume/deblock.h"
#include "relume/parallel.h"
#include "util/fresh_memory.h"

#include <algorithm>

namespace relume {

const char* colorModeName(ColorMode m) {
    return m == ColorMode::Mixed ? "mixed" : "separated";
}

void Model::buildRgb(int threads) {
    const size_t ps = planeSize();
    // A packed model without full planes converts its mean only.
    const int nc = eigenYcc.size() == size_t(components()) * ps * 3 ? components() : 0;
    // Every value is written below: arrays already of the right size are not cleared first.
    if (eigenRgb.size() != size_t(nc) * ps * 3)
        eigenRgb.assign(size_t(nc) * ps * 3, 0.0f);
    if (meanRgb.size() != ps * 3)
        meanRgb.assign(ps * 3, 0.0f);
    auto convert = [ps](const float* ycc, float* rgb, size_t from, size_t to) {
        for (size_t p = from; p < to; ++p) {
            float r, g, b;
            yccToRgb(ycc[p], ycc[ps + p], ycc[2 * ps + p], r, g, b);
            rgb[p * 3 + 0] = r;
            rgb[p * 3 + 1] = g;
            rgb[p * 3 + 2] = b;
        }
    };
    // Every plane (the mean, then each component) in slices of 64K pixels, in parallel.
    constexpr size_t kSlice = size_t(1) << 16;
    const size_t slices = (ps + kSlice - 1) / kSlice;
    parallelFor(int(size_t(nc + 1) * slices), threads, [&](int job, int) {
        const int c = int(size_t(job) / slices) - 1;
        const size_t from = (size_t(job) % slices) * kSlice, to = std::min(ps, from + kSlice);
        if (c < 0)
            convert(meanYcc.data(), meanRgb.data(), from, to);
        else
            convert(eigenYcc.data() + size_t(c) * 3 * ps, eigenRgb.data() + size_t(c) * ps * 3,
                    from, to);
    });
}

void Model::allocatePacked() {
    const int nc = components(), blocks = layout.count(), B = layout.block;
    const size_t tile = size_t(B) * B * 3;
    packedAt.assign(size_t(nc) * blocks, -1);
    int64_t total = 0;
    for (int b = 0; b < blocks; ++b)
        for (int j = 0; j < nc; ++j) {
            const int group = k > 0 ? j / k : 0, order = k > 0 ? j % k : 0;
            if (order < rankOf(group, b)) {
                packedAt[size_t(j) * blocks + b] = total;
                total += int64_t(tile);
            }
        }
    detail::assignZeroed(packedYcc, size_t(total));
}

void Model::packedPlaneInto(int j, int ch, float* plane) const {
    const int B = layout.block, pw = layout.paddedWidth;
    for (int b = 0; b < layout.count(); ++b) {
        const float* t = packedTile(j, b);
        if (!t)
            continue;
        t += size_t(ch) * B * B;
        float* dst =
            plane + size_t((b / layout.blocksX) * B) * pw + size_t((b % layout.blocksX) * B);
        for (int y = 0; y < B; ++y)
            std::copy_n(t + size_t(y) * B, B, dst + size_t(y) * pw);
    }
}

void Model::expandPlanes(int threads) {
    if (!packed() || hasPlanes())
        return;
    const int nc = components();
    const size_t ps = planeSize();
    detail::assignZeroed(eigenYcc, size_t(nc) * ps * 3);
    parallelFor(nc, threads, [&](int j, int) {
        for (int ch = 0; ch < 3; ++ch)
            packedPlaneInto(j, ch, eigenYcc.data() + (size_t(j) * 3 + ch) * ps);
    });
    buildRgb(threads);
}

namespace {

// reconstructCoded of a packed model: the same sums in the same order as over the full planes
// (a component beyond a block's rank adds 0 x 0 there), so the same values.
ImageF reconstructPacked(const Model& m, int sample) {
    const BlockLayout& L = m.layout;
    const int pw = L.paddedWidth, B = L.block, nc = m.components(), blocks = L.count();
    ImageF out(L.width, L.height, 3);
    const float* coeffs = m.coeff.data() + size_t(sample) * nc * blocks;
    for (int y = 0; y < L.height; ++y) {
        const int by = y / B, ty = y % B;
        float* dst = &out.data[size_t(y) * L.width * 3];
        const float* mean = &m.meanRgb[size_t(y) * pw * 3];
        for (int i = 0; i < L.width * 3; ++i)
            dst[i] = mean[i];
        for (int c = 0; c < nc; ++c)
            for (int bx = 0; bx * B < L.width; ++bx) {
                const int b = by * L.blocksX + bx;
                const float* t = m.packedTile(c, b);
                if (!t)
                    continue;
                const float a = coeffs[size_t(c) * blocks + b];
                const size_t tb = size_t(B) * B;
                for (int x = bx * B; x < std::min(L.width, (bx + 1) * B); ++x) {
                    const size_t at = size_t(ty) * B + size_t(x - bx * B);
                    float r, g, bl;
                    yccToRgb(t[at], t[tb + at], t[2 * tb + at], r, g, bl);
                    dst[x * 3 + 0] += a * r;
                    dst[x * 3 + 1] += a * g;
                    dst[x * 3 + 2] += a * bl;
                }
            }
    }
    return out;
}

} // namespace

ImageF Model::reconstructCoded(int sample) const {
    if (!hasPlanes() && packed())
        return reconstructPacked(*this, sample);
    const int pw = layout.paddedWidth;
    const int nc = components();
    const int blocks = layout.count();
    const size_t ps = planeSize();
    ImageF out(layout.width, layout.height, 3);
    const float* coeffs = coeff.data() + size_t(sample) * nc * blocks;
    for (int y = 0; y < layout.height; ++y) {
        const int rowBlock = (y / layout.block) * layout.blocksX;
        float* dst = &out.data[size_t(y) * layout.width * 3];
        const float* mean = &meanRgb[size_t(y) * pw * 3];
        for (int i = 0; i < layout.width * 3; ++i)
            dst[i] = mean[i];
        for (int c = 0; c < nc; ++c) {
            const float* eig = &eigenRgb[(size_t(c) * ps + size_t(y) * pw) * 3];
            const float* cb = coeffs + size_t(c) * blocks + rowBlock;
            for (int x = 0; x < layout.width; ++x) {
                const float a = cb[x / layout.block];
                dst[x * 3 + 0] += a * eig[x * 3 + 0];
                dst[x * 3 + 1] += a * eig[x * 3 + 1];
                dst[x * 3 + 2] += a * eig[x * 3 + 2];
            }
        }
    }
    return out;
}

ImageF Model::reconstruct(int sample) const {
    ImageF out = reconstructCoded(sample);
    deblockImage(out, deblockParams(*this));
    if (domain != CodedDomain::Linear)
        for (float& v : out.data)
            v = domainToLinear(domain, transfer, v);
    return out;
}

} // namespace relume
