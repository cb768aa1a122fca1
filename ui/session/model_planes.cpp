#include "session/model_planes.h"

#include "relume/color.h"

#include <algorithm>

namespace relume::ui {

namespace {

bool fromTiles(const relume::Model& m) {
    return !m.hasPlanes() && m.packed();
}

} // namespace

const float* eigenPlaneYcc(const relume::Model& m, int comp, int ch, std::vector<float>& out) {
    const size_t ps = m.planeSize();
    if (!fromTiles(m))
        return m.eigenYcc.size() >= (size_t(comp) * 3 + ch + 1) * ps
                   ? m.eigenYcc.data() + (size_t(comp) * 3 + ch) * ps
                   : nullptr;
    out.assign(ps, 0.0f);
    m.packedPlaneInto(comp, ch, out.data());
    return out.data();
}

const float* eigenPlaneRgb(const relume::Model& m, int comp, std::vector<float>& out) {
    const size_t ps = m.planeSize();
    if (!fromTiles(m))
        return m.eigenRgb.size() >= (size_t(comp) + 1) * ps * 3
                   ? m.eigenRgb.data() + size_t(comp) * ps * 3
                   : nullptr;
    const relume::BlockLayout& L = m.layout;
    const int B = L.block, pw = L.paddedWidth;
    const size_t tile = size_t(B) * B;
    out.assign(ps * 3, 0.0f);
    for (int b = 0; b < L.count(); ++b) {
        const float* t = m.packedTile(comp, b);
        if (!t)
            continue;
        const int x0 = (b % L.blocksX) * B, y0 = (b / L.blocksX) * B;
        for (int y = 0; y < B; ++y)
            for (int x = 0; x < B; ++x) {
                const size_t at = size_t(y) * B + x;
                float* px = out.data() + (size_t(y0 + y) * pw + x0 + x) * 3;
                yccToRgb(t[at], t[tile + at], t[2 * tile + at], px[0], px[1], px[2]);
            }
    }
    return out.data();
}

} // namespace relume::ui
