// Division of an image into B x B blocks. Images whose size is not a multiple of B are padded
// (edge pixels repeated) to paddedWidth x paddedHeight and cropped back on output.
#pragma once

namespace relume {

struct BlockLayout {
    int width = 0, height = 0;
    int block = 16;
    int blocksX = 0, blocksY = 0;
    int paddedWidth = 0, paddedHeight = 0;

    BlockLayout() = default;
    BlockLayout(int w, int h, int b)
        : width(w), height(h), block(b), blocksX((w + b - 1) / b), blocksY((h + b - 1) / b),
          paddedWidth(blocksX * b), paddedHeight(blocksY * b) {}
    int count() const { return blocksX * blocksY; }
    int blockOf(int x, int y) const { return (y / block) * blocksX + (x / block); }
};

} // namespace relume
