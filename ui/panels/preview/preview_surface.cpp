#include "panels/preview/preview_surface.h"

#include <algorithm>
#include <cmath>

namespace relume::ui {

std::vector<QRectF> previewRects(QSize widget, QSize image, PreviewMode mode, bool haveOriginal) {
    if (image.isEmpty() || widget.isEmpty())
        return {};
    const bool two = mode == PreviewMode::SideBySide && haveOriginal;
    const double totalW = two ? 2.0 * image.width() + kSideBySideGap : image.width();
    const double s = std::min(widget.width() / totalW, double(widget.height()) / image.height());
    // Whole multiples from 2 up keep screen pixels even; below that the image fills the space
    // (and at exactly 1 maps one to one onto the screen).
    const double scale = s >= 2.0 ? std::floor(s) : s;
    const double w = std::round(image.width() * scale), h = std::round(image.height() * scale);
    const double gap = two ? std::round(kSideBySideGap * scale) : 0.0;
    const double x0 = std::floor((widget.width() - (two ? 2 * w + gap : w)) / 2.0);
    const double y0 = std::floor((widget.height() - h) / 2.0);
    std::vector<QRectF> r{QRectF(x0, y0, w, h)};
    if (two)
        r.push_back(QRectF(x0 + w + gap, y0, w, h));
    return r;
}

} // namespace relume::ui
