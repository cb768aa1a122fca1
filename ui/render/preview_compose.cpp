#include "render/preview_compose.h"

#include "relume/color.h"
#include "relume/parallel.h"

#include <algorithm>
#include <cmath>

namespace relume::ui {

float encodeDisplay(float linear, relume::Transfer transfer) {
    const float v = std::clamp(std::isfinite(linear) ? linear : 0.0f, 0.0f, 1.0f);
    return transfer == relume::Transfer::SRGB ? relume::linearToSrgb(v) : v;
}

float decodeDisplay(float display, relume::Transfer transfer) {
    return transfer == relume::Transfer::SRGB ? relume::srgbToLinear(display) : display;
}

static inline int to8(float v) {
    return int(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
}

Eigen::Vector3f whiteBalanceGains(double temperature, double tint) {
    const double t = std::isfinite(temperature) ? std::clamp(temperature, -4.0, 4.0) : 0.0;
    const double g = std::isfinite(tint) ? std::clamp(tint, -4.0, 4.0) : 0.0;
    Eigen::Vector3d gains(std::exp2(0.5 * t), std::exp2(0.5 * g), std::exp2(-0.5 * t));
    gains /= 0.2126 * gains[0] + 0.7152 * gains[1] + 0.0722 * gains[2];
    return gains.cast<float>();
}

QImage linearToImage(const relume::ImageF& linear, relume::Transfer transfer, double ev,
                     const Eigen::Vector3f& whiteBalance) {
    QImage out(linear.width, linear.height, QImage::Format_RGB888);
    const float gain = float(std::exp2(ev));
    const float g[3] = {gain * whiteBalance[0], gain * whiteBalance[1], gain * whiteBalance[2]};
    const int ch = linear.channels;
    const bool srgb = transfer == relume::Transfer::SRGB;
    // Bands of rows over the threads (each row is written by one: the same bytes).
    const int bands = std::min(linear.height, 32);
    uchar* const bits = out.bits(); // detached here, once, not by every thread's scanLine
    const qsizetype bytesPerLine = out.bytesPerLine();
    relume::parallelFor(bands, 0, [&](int band, int) {
        const int y0 = int(int64_t(linear.height) * band / bands);
        const int y1 = int(int64_t(linear.height) * (band + 1) / bands);
        for (int y = y0; y < y1; ++y) {
            uchar* row = bits + qsizetype(y) * bytesPerLine;
            for (int x = 0; x < linear.width; ++x)
                for (int c = 0; c < 3; ++c) {
                    const float v = (ch >= 3 ? linear.at(x, y, c) : linear.at(x, y, 0)) * g[c];
                    // sRGB: the table-driven code (no pow per value; a frame is ~1M values).
                    row[x * 3 + c] =
                        srgb ? relume::linearToSrgb8(v) : uchar(to8(encodeDisplay(v, transfer)));
                }
        }
    });
    return out;
}

float autoDifferenceGain(const std::vector<uint64_t>& histogram) {
    uint64_t total = 0;
    for (uint64_t n : histogram)
        total += n;
    if (total == 0)
        return kMaxDifferenceGain;
    const double want = kDifferencePercentile * double(total);
    uint64_t seen = 0;
    size_t level = 0;
    for (; level < histogram.size(); ++level) {
        seen += histogram[level];
        if (double(seen) >= want)
            break;
    }
    if (level == 0)
        return kMaxDifferenceGain;
    return std::clamp(255.0f / float(level), kMinDifferenceGain, kMaxDifferenceGain);
}

QImage composePreview(const relume::ImageF& relit, const ComposeParams& p) {
    const bool haveNormals =
        p.normals && p.normals->width == relit.width && p.normals->height == relit.height;
    if (p.mode == PreviewMode::Normals && haveNormals) // data, not light: shown as stored
        return linearToImage(relume::normalMapImage(*p.normals), relume::Transfer::Linear, 0.0);
    if (p.mode == PreviewMode::Specular && haveNormals) {
        relume::ImageF spec = relit;
        relume::addSpecular(spec, *p.normals, p.lights, p.specular);
        return linearToImage(spec, relume::Transfer::SRGB, p.exposureEv, p.whiteBalance);
    }
    QImage lit = linearToImage(relit, relume::Transfer::SRGB, p.exposureEv, p.whiteBalance);
    if (!comparesOriginal(p.mode) || p.original.isNull())
        return lit;
    const QImage orig = p.original.convertToFormat(QImage::Format_RGB888);
    const int w = std::min(lit.width(), orig.width());
    const int h = std::min(lit.height(), orig.height());
    const float gain = float(std::exp2(p.exposureEv));
    // The original under the chosen light's intensity and colour, with the same display
    // adjustments.
    QImage shown(w, h, QImage::Format_RGB888);
    for (int y = 0; y < h; ++y) {
        const uchar* src = orig.constScanLine(y);
        uchar* dst = shown.scanLine(y);
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c) {
                const float lin = decodeDisplay(src[x * 3 + c] / 255.0f, p.transfer);
                dst[x * 3 + c] = uchar(to8(encodeDisplay(
                    lin * p.originalScale[c] * gain * p.whiteBalance[c], relume::Transfer::SRGB)));
            }
    }
    if (p.mode == PreviewMode::Difference) {
        std::vector<uint64_t> histogram(256, 0);
        for (int y = 0; y < h; ++y) {
            const uchar* a = lit.constScanLine(y);
            const uchar* b = shown.constScanLine(y);
            for (int i = 0; i < w * 3; ++i)
                ++histogram[size_t(std::abs(a[i] - b[i]))];
        }
        const float diffGain = autoDifferenceGain(histogram);
        QImage diff(w, h, QImage::Format_RGB888);
        for (int y = 0; y < h; ++y) {
            const uchar* a = lit.constScanLine(y);
            const uchar* b = shown.constScanLine(y);
            uchar* d = diff.scanLine(y);
            for (int i = 0; i < w * 3; ++i)
                d[i] = uchar(to8(std::abs(a[i] - b[i]) / 255.0f * diffGain));
        }
        diff.setText(QString::fromLatin1(kDifferenceGainKey), QString::number(diffGain));
        return diff;
    }
    if (p.mode == PreviewMode::Split) {
        // One image: the relit columns left of the divider, the captured ones right of it.
        QImage split = lit.copy(0, 0, w, h);
        const int at = std::clamp(int(std::lround(p.split * w)), 0, w);
        for (int y = 0; y < h; ++y)
            std::copy_n(shown.constScanLine(y) + at * 3, (w - at) * 3, split.scanLine(y) + at * 3);
        return split;
    }
    QImage both(lit.width() + kSideBySideGap + w, std::max(lit.height(), h), QImage::Format_RGB888);
    both.fill(QColor(40, 40, 40));
    for (int y = 0; y < lit.height(); ++y)
        std::copy_n(lit.constScanLine(y), lit.width() * 3, both.scanLine(y));
    for (int y = 0; y < h; ++y)
        std::copy_n(shown.constScanLine(y), w * 3,
                    both.scanLine(y) + (lit.width() + kSideBySideGap) * 3);
    return both;
}

} // namespace relume::ui
