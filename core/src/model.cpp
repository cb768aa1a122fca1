#include "relume/model.h"

#include "relume/color.h"

namespace relume {

const char* colorModeName(ColorMode m) {
    return m == ColorMode::Mixed ? "mixed" : "separated";
}

void Model::buildRgb() {
    const size_t ps = planeSize();
    const int nc = components();
    eigenRgb.assign(size_t(nc) * ps * 3, 0.0f);
    meanRgb.assign(ps * 3, 0.0f);
    auto convert = [ps](const float* ycc, float* rgb) {
        for (size_t p = 0; p < ps; ++p) {
            float r, g, b;
            yccToRgb(ycc[p], ycc[ps + p], ycc[2 * ps + p], r, g, b);
            rgb[p * 3 + 0] = r;
            rgb[p * 3 + 1] = g;
            rgb[p * 3 + 2] = b;
        }
    };
    for (int c = 0; c < nc; ++c)
        convert(eigenYcc.data() + size_t(c) * 3 * ps, eigenRgb.data() + size_t(c) * ps * 3);
    convert(meanYcc.data(), meanRgb.data());
}

ImageF Model::reconstruct(int sample) const {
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

} // namespace relume
