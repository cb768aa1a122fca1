#include "relume/model.h"

#include "relume/color.h"
#include "relume/deblock.h"
#include "relume/parallel.h"

#include <algorithm>

namespace relume {

const char* colorModeName(ColorMode m) {
    return m == ColorMode::Mixed ? "mixed" : "separated";
}

void Model::buildRgb(int threads) {
    const size_t ps = planeSize();
    const int nc = components();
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

ImageF Model::reconstructCoded(int sample) const {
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
