#include "util/color_maps.h"

#include "render/preview_compose.h"

#include "relume/color.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace relume::ui {

namespace {
struct Stop {
    float t, r, g, b;
};

QRgb interpolate(const Stop* stops, int n, float t) {
    if (!std::isfinite(t))
        t = 0;
    t = std::clamp(t, stops[0].t, stops[n - 1].t);
    for (int i = 1; i < n; ++i)
        if (t <= stops[i].t) {
            const Stop& a = stops[i - 1];
            const Stop& b = stops[i];
            const float u = (t - a.t) / std::max(1e-6f, b.t - a.t);
            return qRgb(int(a.r + (b.r - a.r) * u), int(a.g + (b.g - a.g) * u),
                        int(a.b + (b.b - a.b) * u));
        }
    return qRgb(int(stops[n - 1].r), int(stops[n - 1].g), int(stops[n - 1].b));
}

// ColorBrewer RdBu, reversed so that positive is red.
constexpr std::array<Stop, 7> kSigned{{{-1.0f, 33, 102, 172},
                                       {-0.6f, 103, 169, 207},
                                       {-0.25f, 209, 229, 240},
                                       {0.0f, 247, 247, 247},
                                       {0.25f, 253, 219, 199},
                                       {0.6f, 239, 138, 98},
                                       {1.0f, 178, 24, 43}}};
// Inferno-like.
constexpr std::array<Stop, 6> kHeat{{{0.0f, 0, 0, 4},
                                     {0.2f, 66, 10, 104},
                                     {0.45f, 147, 38, 103},
                                     {0.65f, 221, 81, 58},
                                     {0.85f, 252, 165, 10},
                                     {1.0f, 252, 255, 164}}};
} // namespace

QRgb signedColor(float t) {
    return interpolate(kSigned.data(), int(kSigned.size()), t);
}
QRgb heatColor(float t) {
    return interpolate(kHeat.data(), int(kHeat.size()), t);
}

QImage signedPlaneImage(const float* plane, int stride, int w, int h, float scale) {
    QImage img(w, h, QImage::Format_RGB32);
    const float inv = scale > 0 ? 1.0f / scale : 0.0f;
    for (int y = 0; y < h; ++y) {
        auto* row = reinterpret_cast<QRgb*>(img.scanLine(y));
        const float* src = plane + size_t(y) * stride;
        for (int x = 0; x < w; ++x)
            row[x] = signedColor(src[x] * inv);
    }
    return img;
}

QImage greyPlaneImage(const float* plane, int stride, int w, int h, bool srgb) {
    QImage img(w, h, QImage::Format_RGB32);
    const auto transfer = srgb ? relume::Transfer::SRGB : relume::Transfer::Linear;
    for (int y = 0; y < h; ++y) {
        auto* row = reinterpret_cast<QRgb*>(img.scanLine(y));
        const float* src = plane + size_t(y) * stride;
        for (int x = 0; x < w; ++x) {
            // sRGB: the table-driven code (no pow per value, as rgbImage)
            const int v = srgb ? int(relume::linearToSrgb8(src[x]))
                               : int(std::lround(encodeDisplay(src[x], transfer) * 255.0f));
            row[x] = qRgb(v, v, v);
        }
    }
    return img;
}

QImage rgbImage(const float* rgb, int stride, int w, int h, relume::Transfer transfer) {
    QImage img(w, h, QImage::Format_RGB32);
    for (int y = 0; y < h; ++y) {
        auto* row = reinterpret_cast<QRgb*>(img.scanLine(y));
        const float* src = rgb + size_t(y) * stride * 3;
        for (int x = 0; x < w; ++x) {
            int c[3];
            for (int k = 0; k < 3; ++k) // sRGB: the table-driven code, no pow per value
                c[k] = transfer == relume::Transfer::SRGB
                           ? int(relume::linearToSrgb8(src[x * 3 + k]))
                           : int(std::lround(encodeDisplay(src[x * 3 + k], transfer) * 255.0f));
            row[x] = qRgb(c[0], c[1], c[2]);
        }
    }
    return img;
}

const float* meanForDisplay(const relume::Model& m, const float* v, size_t n,
                            std::vector<float>& scratch, bool& curve) {
    if (m.domain == relume::CodedDomain::Log) {
        scratch.resize(n);
        for (size_t i = 0; i < n; ++i)
            scratch[i] = relume::domainToLinear(m.domain, m.transfer, v[i]);
        curve = true;
        return scratch.data();
    }
    curve = m.domain == relume::CodedDomain::Linear && m.transfer == relume::Transfer::SRGB;
    return v;
}

QImage legendImage(bool signedMap, int width, int height) {
    QImage img(std::max(1, width), std::max(1, height), QImage::Format_RGB32);
    for (int x = 0; x < img.width(); ++x) {
        const float u = img.width() > 1 ? float(x) / float(img.width() - 1) : 0.0f;
        const QRgb c = signedMap ? signedColor(2.0f * u - 1.0f) : heatColor(u);
        for (int y = 0; y < img.height(); ++y)
            img.setPixel(x, y, c);
    }
    return img;
}

} // namespace relume::ui
