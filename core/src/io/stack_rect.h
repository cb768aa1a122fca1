// Rectangles of an image stack copied in its stored format (8-bit, 16-bit or float), every image
// alike: the tiled encoder's bands and tiles, the block trial's mosaic.
#pragma once

#include "relume/dataset.h"

namespace relume::detail {

// Bytes of one stored value.
int bytesPerValue(SampleFormat f);

// The w x h rectangle at (sx, sy) of every image of src into dst at (dx, dy). Both stacks hold
// the same count and format, and both rectangles lie inside their images.
void copyStackRect(const ImageStack& src, int sx, int sy, int w, int h, ImageStack& dst, int dx,
                   int dy);

} // namespace relume::detail
