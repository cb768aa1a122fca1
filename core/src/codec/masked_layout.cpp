#include "codec/masked_layout.h"

#include <cmath>

namespace relume::detail {

std::vector<int> activeTiles(const Model& h, const std::vector<uint8_t>& ranks, int comp) {
    const int blocks = h.layout.count();
    const int g = h.k > 0 ? comp / h.k : 0, j = h.k > 0 ? comp % h.k : 0;
    std::vector<int> t;
    for (int b = 0; b < blocks; ++b)
        if (j < ranks[size_t(g) * blocks + b])
            t.push_back(b);
    return t;
}

PackedPlane packLayout(const BlockLayout& L, const std::vector<int>& tiles) {
    PackedPlane p;
    if (int(tiles.size()) == L.count()) {
        p.identity = true;
        p.width = L.paddedWidth;
        p.height = L.paddedHeight;
        return p;
    }
    const int per = L.block / 8, dctW = L.paddedWidth / 8;
    for (int b : tiles) {
        const int bx = b % L.blocksX, by = b / L.blocksX;
        for (int dy = 0; dy < per; ++dy)
            for (int dx = 0; dx < per; ++dx)
                p.dctBlocks.push_back((by * per + dy) * dctW + bx * per + dx);
    }
    const int n = int(p.dctBlocks.size());
    if (n == 0)
        return p;
    const int cols = int(std::ceil(std::sqrt(double(n))));
    const int rows = (n + cols - 1) / cols;
    p.width = cols * 8;
    p.height = rows * 8;
    return p;
}

namespace {
template <class Fn> void forBlocks(const PackedPlane& p, const BlockLayout& L, Fn fn) {
    const int dctW = L.paddedWidth / 8, cols = p.width / 8;
    for (size_t i = 0; i < p.dctBlocks.size(); ++i) {
        const int src = p.dctBlocks[i];
        const int sx = (src % dctW) * 8, sy = (src / dctW) * 8;
        const int px = int(i % size_t(cols)) * 8, py = int(i / size_t(cols)) * 8;
        for (int y = 0; y < 8; ++y)
            for (int x = 0; x < 8; ++x)
                fn(size_t(sy + y) * L.paddedWidth + size_t(sx + x),
                   size_t(py + y) * p.width + size_t(px + x));
    }
}
} // namespace

std::vector<float> gather(const PackedPlane& p, const BlockLayout& L, const float* plane) {
    if (p.identity)
        return std::vector<float>(plane, plane + size_t(L.paddedWidth) * L.paddedHeight);
    std::vector<float> out(size_t(p.width) * p.height, 0.0f);
    forBlocks(p, L, [&](size_t full, size_t packed) { out[packed] = plane[full]; });
    return out;
}

void scatter(const PackedPlane& p, const BlockLayout& L, const float* packed, float* plane) {
    if (p.identity) {
        std::copy(packed, packed + size_t(L.paddedWidth) * L.paddedHeight, plane);
        return;
    }
    forBlocks(p, L, [&](size_t full, size_t pk) { plane[full] = packed[pk]; });
}

} // namespace relume::detail
