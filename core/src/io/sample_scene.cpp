// The built-in procedural scene. A G-buffer (position, normal, albedo, gloss, object) is built
// once for the fixed orthographic top view; each light then costs one shading pass with soft
// cast shadows found analytically against the (all convex) objects.
//
// Scene, in world units (the view spans 2.2 units across the smaller image side):
//   floor   z = -0.2, uniform matte slate: the flat backdrop around the table (or, with
//           Backdrop::Dark, a black cloth the lights do not reach: only the fill term);
//   table   slab [-0.85, 0.85]^2 x [-0.06, 0], planked wood with grain and fine noise;
//   spheres red glossy, gold mirror-like, blue striped matte, small white glossy;
//   box     teal with a checkered top; cylinder ivory with turned rings on its cap (the box
//           and cylinder tops have rounded-edge shading: a normal bevel, not geometry);
//   with SampleSceneOptions::sphere, a black glossy reference sphere (radius 0.2) on the
//           table's front right corner, shaded kFill * albedo + vis * (N.L * albedo + (R.V)^n)
//           where N.L > 0, R the mirror of L: a Phong lobe without the cosine, whose peak is
//           exactly where N is the half vector of L and V (what highlight RTI reads),
//           supersampled 2x2 in every pixel.
// Shading: radiance = S * vis * max(N.L, 0) * (albedo + ks * c * max(N.H, 0)^n)
//          + kFill * albedo, with V = +z, S = kExposure and c = min((n + 8) / 8, 3). The
//          constant fill term (3% of the albedo, the same in every image) keeps shadows from
//          being pure black; note that it makes a sum of two images hold it twice.
// Soft shadows: the light subtends about kPenumbra radians; for each occluder the minimum over
// the ray of sdf(p + tL) / (kPenumbra * t) (quasi-convex for a convex object, so a golden
// section search finds it) is mapped through a smoothstep.
#include "relume/sample_scene.h"

#include "relume/color.h"
#include "relume/file_util.h"
#include "relume/image_io.h"
#include "relume/light_file.h"
#include "relume/light_grid.h"
#include "relume/parallel.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <numbers>
#include <optional>

namespace relume {

namespace {

struct V3 {
    float x = 0, y = 0, z = 0;
};
inline V3 operator+(V3 a, V3 b) {
    return {a.x + b.x, a.y + b.y, a.z + b.z};
}
inline V3 operator-(V3 a, V3 b) {
    return {a.x - b.x, a.y - b.y, a.z - b.z};
}
inline V3 operator*(float s, V3 a) {
    return {s * a.x, s * a.y, s * a.z};
}
inline float dot(V3 a, V3 b) {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}
inline float length(V3 a) {
    return std::sqrt(dot(a, a));
}
inline V3 normalize(V3 a) {
    const float n = length(a);
    return n > 0 ? (1.0f / n) * a : V3{0, 0, 1};
}
inline float clamp01(float v) {
    return std::min(std::max(v, 0.0f), 1.0f);
}
inline float mix(float a, float b, float t) {
    return a + (b - a) * t;
}
inline V3 mix(V3 a, V3 b, float t) {
    return {mix(a.x, b.x, t), mix(a.y, b.y, t), mix(a.z, b.z, t)};
}
inline float smoothstep01(float t) {
    t = clamp01(t);
    return t * t * (3.0f - 2.0f * t);
}

constexpr float kExposure = 1.0f;
constexpr float kFill = 0.03f;
constexpr float kPenumbra = 0.025f; // tan of the light's apparent half-size
constexpr float kViewSpan = 2.2f;
constexpr float kFloorZ = -0.2f;
constexpr float kBevel = 0.03f;
// The reference sphere (SampleSceneOptions::sphere): centre and radius, its albedo and exponent.
constexpr float kRefX = 0.63f, kRefY = -0.63f, kRefRadius = 0.2f;
constexpr float kRefAlbedo = 0.02f;
constexpr float kRefExponent = 100.0f;

// ---- procedural texture helpers -------------------------------------------------------------

inline float hash2(int x, int y, int seed) {
    uint32_t h = uint32_t(x) * 374761393u + uint32_t(y) * 668265263u + uint32_t(seed) * 2246822519u;
    h = (h ^ (h >> 13)) * 1274126177u;
    h ^= h >> 16;
    return float(h & 0xffffffu) / float(0xffffff);
}

float valueNoise(float x, float y, int seed) {
    const float fx = std::floor(x), fy = std::floor(y);
    const int ix = int(fx), iy = int(fy);
    const float tx = smoothstep01(x - fx), ty = smoothstep01(y - fy);
    const float a = hash2(ix, iy, seed), b = hash2(ix + 1, iy, seed);
    const float c = hash2(ix, iy + 1, seed), d = hash2(ix + 1, iy + 1, seed);
    return mix(mix(a, b, tx), mix(c, d, tx), ty);
}

float fbm(float x, float y, int seed, int octaves) {
    float sum = 0, amp = 0.5f, norm = 0;
    for (int o = 0; o < octaves; ++o) {
        sum += amp * valueNoise(x, y, seed + o * 17);
        norm += amp;
        amp *= 0.5f;
        x *= 2.03f;
        y *= 2.03f;
    }
    return sum / norm;
}

// Planks along x, 0.17 wide, each with its own tone and ring offset; grain wobbles with noise.
V3 woodAlbedo(float x, float y) {
    const float plankWidth = 0.17f;
    const float row = std::floor((y + 0.85f) / plankWidth);
    const float within = (y + 0.85f) / plankWidth - row; // 0..1 across the plank
    const int plank = int(row);
    // Planks are cut in lengths: a butt joint at a per-row offset.
    const float shift = hash2(plank, 3, 11) * 0.9f;
    const float seg = std::floor((x + 0.85f + shift) / 0.9f);
    const int piece = plank * 31 + int(seg);
    const float tone = hash2(piece, 7, 5);
    const float wobble = 0.35f * fbm(x * 2.5f, y * 9.0f + piece, 3, 4);
    // Rings as long waving arcs (flat-sawn "cathedral" grain).
    const float arc = 0.7f * std::sin(x * (2.5f + tone) + 6.0f * hash2(piece, 2, 4));
    const float rings =
        std::sin((within * 2.8f + arc + wobble + hash2(piece, 1, 9) * 3.0f) * 6.2832f);
    const float grain = 0.5f + 0.5f * rings;
    const float fine = fbm(x * 160.0f, y * 22.0f, 21, 3); // fine streaks along the grain
    const V3 light{0.58f, 0.37f, 0.19f}, dark{0.30f, 0.16f, 0.07f};
    V3 c = mix(light, dark, clamp01(0.75f * grain * grain + 0.45f * fine - 0.1f));
    c = (0.85f + 0.3f * tone) * c;
    // Dark seams between planks and at the joints.
    const float seamY = std::min(within, 1.0f - within) * plankWidth;
    const float jointX = std::abs((x + 0.85f + shift) / 0.9f - seg - 0.5f) * 0.9f;
    const float seam = std::min(seamY, 0.45f - jointX);
    if (seam < 0.004f)
        c = 0.35f * c;
    return c;
}

// ---- objects --------------------------------------------------------------------------------

enum class Kind { Sphere, Box, Cylinder };

struct Object {
    Kind kind;
    V3 a;           // sphere/cylinder: centre (cylinder: of its base); box: min corner
    V3 b;           // box: max corner; cylinder: (radius, height, 0); sphere: (radius, 0, 0)
    V3 boundCentre; // bounding sphere, for the quick shadow rejection
    float boundRadius = 0;
    float zLow = 0, zHigh = 0; // height range, to clip the shadow search
};

float sdf(const Object& o, V3 p) {
    switch (o.kind) {
    case Kind::Sphere:
        return length(p - o.a) - o.b.x;
    case Kind::Box: {
        const V3 c = 0.5f * (o.a + o.b), h = 0.5f * (o.b - o.a);
        const V3 q{std::abs(p.x - c.x) - h.x, std::abs(p.y - c.y) - h.y, std::abs(p.z - c.z) - h.z};
        const V3 outside{std::max(q.x, 0.0f), std::max(q.y, 0.0f), std::max(q.z, 0.0f)};
        return length(outside) + std::min(std::max(q.x, std::max(q.y, q.z)), 0.0f);
    }
    case Kind::Cylinder: {
        const float r = std::hypot(p.x - o.a.x, p.y - o.a.y) - o.b.x;
        const float half = 0.5f * o.b.y;
        const float h = std::abs(p.z - (o.a.z + half)) - half;
        const float ox = std::max(r, 0.0f), oz = std::max(h, 0.0f);
        return std::sqrt(ox * ox + oz * oz) + std::min(std::max(r, h), 0.0f);
    }
    }
    return 1e9f;
}

Object makeSphere(V3 c, float r) {
    return {Kind::Sphere, c, {r, 0, 0}, c, r, c.z - r, c.z + r};
}
Object makeBox(V3 lo, V3 hi) {
    const V3 c = 0.5f * (lo + hi);
    return {Kind::Box, lo, hi, c, length(0.5f * (hi - lo)), lo.z, hi.z};
}
Object makeCylinder(V3 base, float r, float h) {
    const V3 c = base + V3{0, 0, 0.5f * h};
    return {Kind::Cylinder, base, {r, h, 0}, c, std::hypot(r, 0.5f * h), base.z, base.z + h};
}

// Object ids (index into the scene's object list; the floor is not an occluder).
enum Id : uint8_t { kTable, kRed, kGold, kBlue, kWhite, kBox, kCylinder, kObjects, kFloor = 255 };
// The reference sphere, when there is one, comes after the scene's own objects.
constexpr uint8_t kReference = kObjects;

struct Material {
    V3 albedo;
    float ks = 0; // specular strength
    float n = 1;  // Blinn-Phong exponent
};

// Peak of the highlight: energy-normalised Blinn-Phong, (n + 8) / 8, capped at 3 so that the
// linear ground truth of tight highlights stays near what an 8-bit image can hold.
float specularScale(const Material& m) {
    return m.ks * std::min((m.n + 8.0f) / 8.0f, 3.0f);
}

struct GSample {
    V3 pos;
    V3 normal;
    Material mat;
    float specScale = 0; // specularScale(mat)
    float specFrom = 0;  // N.H below which the highlight adds < 1e-4 (skips the pow)
    float weight = 1;    // 1 / samples in the pixel
    uint8_t id = kFloor;
};

std::vector<Object> sceneObjects(bool sphere) {
    std::vector<Object> o(kObjects);
    o[kTable] = makeBox({-0.85f, -0.85f, -0.06f}, {0.85f, 0.85f, 0.0f});
    o[kRed] = makeSphere({-0.40f, 0.38f, 0.24f}, 0.24f);
    o[kGold] = makeSphere({0.46f, 0.52f, 0.13f}, 0.13f);
    o[kBlue] = makeSphere({0.08f, -0.50f, 0.17f}, 0.17f);
    o[kWhite] = makeSphere({0.06f, 0.16f, 0.085f}, 0.085f);
    o[kBox] = makeBox({0.22f, -0.22f, 0.0f}, {0.62f, 0.14f, 0.28f});
    o[kCylinder] = makeCylinder({-0.46f, -0.36f, 0.0f}, 0.15f, 0.5f);
    if (sphere)
        o.push_back(makeSphere({kRefX, kRefY, kRefRadius}, kRefRadius));
    return o;
}

// Rounded-edge shading for a flat top: tilts the normal outward within kBevel of the rim.
V3 bevelNormal(float edgeDistance, float outX, float outY) {
    if (edgeDistance >= kBevel)
        return {0, 0, 1};
    const float a = (1.0f - edgeDistance / kBevel) * 1.3f; // up to ~75 degrees
    return normalize(V3{std::sin(a) * outX, std::sin(a) * outY, std::cos(a)});
}

// The topmost surface under the vertical ray through (x, y).
GSample primaryHit(const std::vector<Object>& objs, float x, float y) {
    GSample s;
    float bestZ = kFloorZ;
    s.pos = {x, y, kFloorZ};
    s.normal = {0, 0, 1};
    s.mat = {{0.16f, 0.18f, 0.22f}, 0.0f, 1.0f};
    s.id = kFloor;
    auto take = [&](float z, uint8_t id) {
        if (z <= bestZ)
            return false;
        bestZ = z;
        s.id = id;
        s.pos = {x, y, z};
        return true;
    };
    const Object& table = objs[kTable];
    if (x >= table.a.x && x <= table.b.x && y >= table.a.y && y <= table.b.y &&
        take(table.b.z, kTable)) {
        s.normal = {0, 0, 1};
        s.mat = {woodAlbedo(x, y), 0.015f, 20.0f};
    }
    for (uint8_t id : {kRed, kGold, kBlue, kWhite}) {
        const Object& o = objs[id];
        const float dx = x - o.a.x, dy = y - o.a.y, r = o.b.x;
        const float d2 = dx * dx + dy * dy;
        if (d2 >= r * r)
            continue;
        const float z = o.a.z + std::sqrt(r * r - d2);
        if (!take(z, id))
            continue;
        s.normal = normalize(s.pos - o.a);
        switch (id) {
        case kRed:
            s.mat = {{0.62f, 0.06f, 0.05f}, 0.45f, 90.0f};
            break;
        case kGold:
            s.mat = {{0.55f, 0.38f, 0.10f}, 0.9f, 250.0f};
            break;
        case kBlue: {
            // Latitude stripes, tilted: a beach-ball look that shows the sphere's curvature.
            const V3 n = s.normal;
            const float band = std::sin((n.z * 0.8f + n.x * 0.6f) * 14.0f);
            s.mat = {band > 0 ? V3{0.08f, 0.20f, 0.62f} : V3{0.70f, 0.68f, 0.62f}, 0.08f, 12.0f};
            break;
        }
        default:
            s.mat = {{0.72f, 0.72f, 0.70f}, 0.5f, 120.0f};
        }
    }
    if (objs.size() > kReference) {
        const Object& o = objs[kReference];
        const float dx = x - o.a.x, dy = y - o.a.y, r = o.b.x;
        const float d2 = dx * dx + dy * dy;
        if (d2 < r * r && take(o.a.z + std::sqrt(r * r - d2), kReference)) {
            s.normal = normalize(s.pos - o.a);
            s.mat = {{kRefAlbedo, kRefAlbedo, kRefAlbedo}, 1.0f, kRefExponent};
        }
    }
    const Object& box = objs[kBox];
    if (x >= box.a.x && x <= box.b.x && y >= box.a.y && y <= box.b.y && take(box.b.z, kBox)) {
        const float ex = std::min(x - box.a.x, box.b.x - x),
                    ey = std::min(y - box.a.y, box.b.y - y);
        const bool alongX = ex < ey;
        const float ox = alongX ? (x - box.a.x < box.b.x - x ? -1.0f : 1.0f) : 0.0f;
        const float oy = alongX ? 0.0f : (y - box.a.y < box.b.y - y ? -1.0f : 1.0f);
        s.normal = bevelNormal(std::min(ex, ey), ox, oy);
        const int cx = int(std::floor((x - box.a.x) / 0.05f)),
                  cy = int(std::floor((y - box.a.y) / 0.05f));
        const bool dark = ((cx + cy) & 1) != 0;
        s.mat = {dark ? V3{0.05f, 0.32f, 0.30f} : V3{0.62f, 0.60f, 0.52f}, 0.025f, 30.0f};
    }
    const Object& cyl = objs[kCylinder];
    const float rx = x - cyl.a.x, ry = y - cyl.a.y, rr = std::hypot(rx, ry);
    if (rr < cyl.b.x && take(cyl.a.z + cyl.b.y, kCylinder)) {
        s.normal = rr > 0 ? bevelNormal(cyl.b.x - rr, rx / rr, ry / rr) : V3{0, 0, 1};
        const float rings = 0.5f + 0.5f * std::sin(rr * 260.0f);
        s.mat = {mix(V3{0.70f, 0.66f, 0.56f}, V3{0.58f, 0.52f, 0.42f}, 0.5f * rings), 0.03f, 25.0f};
    }
    return s;
}

// Visibility of the light from p (1 lit, 0 in shadow), soft at the edges.
float visibility(const std::vector<Object>& objs, V3 p, V3 L, uint8_t own) {
    float vis = 1.0f;
    for (uint8_t id = 0; id < uint8_t(objs.size()); ++id) {
        if (id == own)
            continue; // every object is convex: it cannot shadow its own lit side
        const Object& o = objs[id];
        if (id == kTable && p.z >= o.b.z - 1e-5f && L.z >= 0.0f)
            continue;
        const V3 oc = o.boundCentre - p;
        const float tc = dot(oc, L);
        const float R = o.boundRadius;
        if (tc + R <= 0.0f)
            continue; // behind
        const float reach = R + kPenumbra * (tc + R);
        if (dot(oc, oc) - tc * tc > reach * reach)
            continue; // passes beyond the penumbra
        float t0 = std::max(tc - R, 1e-4f), t1 = tc + R;
        // Only where the ray is within the object's height range (plus the penumbra) can g be
        // small; clipping there also makes the search short for thin objects (the table).
        if (std::abs(L.z) > 1e-6f) {
            const float margin = kPenumbra * t1;
            float za = (o.zLow - margin - p.z) / L.z, zb = (o.zHigh + margin - p.z) / L.z;
            if (za > zb)
                std::swap(za, zb);
            t0 = std::max(t0, za);
            t1 = std::min(t1, zb);
            if (t1 <= t0)
                continue;
        }
        // The SDF is 1-Lipschitz along the ray: one evaluation at the middle bounds it on the
        // whole interval, which settles most lit points at once.
        const float mid = 0.5f * (t0 + t1);
        if (sdf(o, p + mid * L) - 0.5f * (t1 - t0) > kPenumbra * t1)
            continue;
        auto g = [&](float t) { return sdf(o, p + t * L) / (kPenumbra * t); };
        // Golden section search for the minimum of the quasi-convex g on [t0, t1], to a step
        // that moves g by less than ~0.05.
        const float phi = 0.618034f;
        float x1 = t1 - phi * (t1 - t0), x2 = t0 + phi * (t1 - t0);
        float g1 = g(x1), g2 = g(x2);
        for (int it = 0; it < 30 && t1 - t0 > 1e-3f * t1 + 1e-5f; ++it) {
            if (g1 < g2) {
                t1 = x2;
                x2 = x1;
                g2 = g1;
                x1 = t1 - phi * (t1 - t0);
                g1 = g(x1);
            } else {
                t0 = x1;
                x1 = x2;
                g1 = g2;
                x2 = t0 + phi * (t1 - t0);
                g2 = g(x2);
            }
            if (std::min(g1, g2) < -1.0f)
                return 0.0f; // fully inside the umbra
        }
        const float gmin = std::min(g1, g2);
        if (gmin < 1.0f)
            vis *= smoothstep01(0.5f + 0.5f * gmin);
        if (vis <= 0.0f)
            return 0.0f;
    }
    return vis;
}

} // namespace

struct SampleScene::Impl {
    int width = 0, height = 0;
    Backdrop backdrop = Backdrop::Lit;
    std::vector<Object> objects;
    std::vector<GSample> samples;
    std::vector<uint32_t> firstSample; // per pixel, plus one past the end

    Impl(int w, int h, Backdrop b, bool sphere)
        : width(w), height(h), backdrop(b), objects(sceneObjects(sphere)) {
        const float pixel = kViewSpan / float(std::min(w, h));
        firstSample.resize(size_t(w) * h + 1);
        std::vector<std::vector<GSample>> rows(static_cast<size_t>(h));
        parallelFor(h, 0, [&](int y, int) {
            std::vector<GSample>& row = rows[size_t(y)];
            for (int x = 0; x < w; ++x) {
                GSample sub[4];
                for (int k = 0; k < 4; ++k) {
                    const float fx = (float(x) + 0.25f + 0.5f * float(k & 1) - 0.5f * w) * pixel;
                    const float fy = (0.5f * h - float(y) - 0.25f - 0.5f * float(k >> 1)) * pixel;
                    sub[k] = primaryHit(objects, fx, fy);
                }
                // The reference sphere is always shaded at all four samples: its highlight is
                // sharper than a pixel at small sizes.
                const bool same = sub[0].id == sub[1].id && sub[0].id == sub[2].id &&
                                  sub[0].id == sub[3].id && sub[0].id != kReference;
                if (same) {
                    // One surface: one shading sample with the averaged texture and normal.
                    GSample s = sub[0];
                    V3 pos{}, n{}, alb{};
                    for (const GSample& g : sub) {
                        pos = pos + 0.25f * g.pos;
                        n = n + g.normal;
                        alb = alb + 0.25f * g.mat.albedo;
                    }
                    s.pos = pos;
                    s.normal = normalize(n);
                    s.mat.albedo = alb;
                    s.weight = 1.0f;
                    row.push_back(s);
                } else {
                    for (GSample& g : sub) { // a silhouette: shade all four
                        g.weight = 0.25f;
                        row.push_back(g);
                    }
                }
            }
        });
        // Per-pixel offsets: count per pixel again (rows hold 1 or 4 samples per pixel).
        size_t total = 0;
        for (const auto& r : rows)
            total += r.size();
        samples.reserve(total);
        for (int y = 0; y < h; ++y) {
            const auto& row = rows[size_t(y)];
            size_t k = 0;
            for (int x = 0; x < w; ++x) {
                firstSample[size_t(y) * w + x] = uint32_t(samples.size());
                const size_t n = row[k].weight < 1.0f ? 4 : 1;
                samples.insert(samples.end(), row.begin() + k, row.begin() + k + n);
                k += n;
            }
        }
        firstSample.back() = uint32_t(samples.size());
        for (GSample& g : samples) {
            const Material& m = g.mat;
            g.specScale = specularScale(m);
            g.specFrom = g.specScale > 0 ? std::pow(1e-4f / g.specScale, 1.0f / m.n) : 2.0f;
        }
    }

    void renderRows(const Eigen::Vector3d& lightDir, float* out, int threads) const {
        const double norm = lightDir.norm();
        const bool lit = std::isfinite(norm) && norm > 0.0;
        const V3 L = lit ? V3{float(lightDir.x() / norm), float(lightDir.y() / norm),
                              float(lightDir.z() / norm)}
                         : V3{0, 0, 1};
        const V3 H = normalize(L + V3{0, 0, 1});
        parallelFor(height, threads, [&](int y, int) {
            for (int x = 0; x < width; ++x) {
                const size_t pix = size_t(y) * width + x;
                float rgb[3] = {0, 0, 0};
                for (uint32_t k = firstSample[pix]; k < firstSample[pix + 1]; ++k) {
                    const GSample& s = samples[k];
                    V3 c = kFill * s.mat.albedo;
                    const float nl = dot(s.normal, L);
                    const bool reached = backdrop == Backdrop::Lit || s.id != kFloor;
                    if (s.id == kReference) {
                        if (lit && nl > 0.0f) {
                            const float vis = visibility(objects, s.pos, L, s.id);
                            // R.V with R = 2 (N.L) N - L and V = +z.
                            const float rv = 2.0f * nl * s.normal.z - L.z;
                            const float spec = rv > 0.0f ? s.mat.ks * std::pow(rv, s.mat.n) : 0.0f;
                            const float e = vis * (nl * s.mat.albedo.x + spec);
                            c = c + V3{e, e, e};
                        }
                    } else if (lit && reached && nl > 0.0f) {
                        const float vis = visibility(objects, s.pos, L, s.id);
                        if (vis > 0.0f) {
                            const float nh = dot(s.normal, H);
                            const float spec =
                                nh > s.specFrom ? s.specScale * std::pow(nh, s.mat.n) : 0.0f;
                            const float e = kExposure * vis * nl;
                            c = c + V3{e * (s.mat.albedo.x + spec), e * (s.mat.albedo.y + spec),
                                       e * (s.mat.albedo.z + spec)};
                        }
                    }
                    rgb[0] += s.weight * c.x;
                    rgb[1] += s.weight * c.y;
                    rgb[2] += s.weight * c.z;
                }
                float* o = out + pix * 3;
                o[0] = rgb[0];
                o[1] = rgb[1];
                o[2] = rgb[2];
            }
        });
    }
};

SampleScene::SampleScene(int width, int height, Backdrop backdrop, bool sphere)
    : impl_(std::make_unique<Impl>(std::max(width, 1), std::max(height, 1), backdrop, sphere)) {}

SampleSphereCircle sampleSphereCircle(int width, int height) {
    width = std::max(width, 1);
    height = std::max(height, 1);
    // World x = (px + 0.5 - width / 2) * pixel for pixel column px (its centre), y likewise down.
    const double pixel = double(kViewSpan) / double(std::min(width, height));
    SampleSphereCircle c;
    c.cx = double(kRefX) / pixel + 0.5 * width - 0.5;
    c.cy = 0.5 * height - double(kRefY) / pixel - 0.5;
    c.radius = double(kRefRadius) / pixel;
    return c;
}

const char* backdropName(Backdrop b) {
    return b == Backdrop::Dark ? "dark" : "lit";
}

bool parseBackdrop(const std::string& name, Backdrop& out) {
    if (name == "lit")
        out = Backdrop::Lit;
    else if (name == "dark")
        out = Backdrop::Dark;
    else
        return false;
    return true;
}
SampleScene::~SampleScene() = default;
SampleScene::SampleScene(SampleScene&&) noexcept = default;
SampleScene& SampleScene::operator=(SampleScene&&) noexcept = default;

int SampleScene::width() const {
    return impl_->width;
}
int SampleScene::height() const {
    return impl_->height;
}

ImageF SampleScene::render(const Eigen::Vector3d& lightDir) const {
    return render(lightDir, 0);
}

ImageF SampleScene::render(const Eigen::Vector3d& lightDir, int threads) const {
    ImageF img(impl_->width, impl_->height, 3);
    impl_->renderRows(lightDir, img.data.data(), threads);
    return img;
}

ImageF SampleScene::normals() const {
    const Impl& s = *impl_;
    ImageF out(s.width, s.height, 4);
    for (size_t pix = 0; pix + 1 < s.firstSample.size(); ++pix) {
        V3 n{};
        for (uint32_t k = s.firstSample[pix]; k < s.firstSample[pix + 1]; ++k)
            n = n + s.samples[k].weight * s.samples[k].normal;
        n = normalize(n);
        float* o = out.data.data() + pix * 4;
        o[0] = n.x;
        o[1] = n.y;
        o[2] = n.z;
        o[3] = s.firstSample[pix + 1] - s.firstSample[pix] == 1 ? 1.0f : 0.0f;
    }
    return out;
}

std::vector<Eigen::Vector3d> SampleScene::gridDirections(int thetaCount, int phiCount) {
    std::vector<Eigen::Vector3d> dirs;
    if (thetaCount <= 0 || phiCount <= 0)
        return dirs;
    dirs.reserve(size_t(thetaCount) * phiCount);
    for (int i = 0; i < thetaCount; ++i) {
        const double theta = (i + 0.5) / thetaCount * 0.5 * std::numbers::pi;
        for (int j = 0; j < phiCount; ++j)
            dirs.push_back(anglesToDirection(theta, double(j) / phiCount * 2.0 * std::numbers::pi));
    }
    return dirs;
}

namespace {

std::string sampleName(int i, int j) {
    char name[32];
    std::snprintf(name, sizeof name, "img_%03d_%03d.png", i, j);
    return name;
}

Status checkOptions(const SampleSceneOptions& o) {
    if (o.width < 1 || o.height < 1 || o.width > 16384 || o.height > 16384)
        return Status::error(ErrorCode::InvalidArgument,
                             "sample scene size must be 1..16384 pixels a side, got " +
                                 std::to_string(o.width) + "x" + std::to_string(o.height));
    if (o.thetaCount < 1 || o.phiCount < 1 || o.thetaCount > 999 || o.phiCount > 999)
        return Status::error(ErrorCode::InvalidArgument,
                             "sample scene light grid must be 1..999 by 1..999, got " +
                                 std::to_string(o.thetaCount) + "x" + std::to_string(o.phiCount));
    return Status::ok();
}

} // namespace

Status writeSampleDataSet(const std::string& outDir, const SampleSceneOptions& options,
                          const ProgressFn& progress) {
    RELUME_TRY(checkOptions(options));
    std::error_code ec;
    std::filesystem::create_directories(outDir, ec);
    if (ec || !std::filesystem::is_directory(outDir, ec))
        return Status::error(ErrorCode::IoError, "cannot create the folder " + outDir +
                                                     (ec ? ": " + ec.message() : ""));
    std::optional<SampleScene> built;
    try {
        built.emplace(options.width, options.height, options.backdrop, options.sphere);
    } catch (const std::bad_alloc&) {
        return Status::error(ErrorCode::InvalidArgument,
                             "not enough memory for a " + std::to_string(options.width) + "x" +
                                 std::to_string(options.height) + " sample scene");
    }
    const SampleScene& scene = *built;
    const auto dirs = SampleScene::gridDirections(options.thetaCount, options.phiCount);
    const int m = int(dirs.size()), q = options.phiCount;
    std::vector<std::string> names(static_cast<size_t>(m));
    for (int k = 0; k < m; ++k)
        names[size_t(k)] = sampleName(k / q, k % q);
    if (progress && !progress("render", 0.0))
        return Status::error(ErrorCode::Cancelled, "writing the sample data set was cancelled");

    std::vector<Status> results(static_cast<size_t>(m));
    std::atomic<bool> stop{false}, cancelled{false};
    std::mutex progressMutex;
    int done = 0;
    // One image per thread at a time: rendering and PNG compression both scale that way.
    parallelFor(m, 0, [&](int k, int) {
        if (stop.load())
            return;
        const ImageF img = scene.render(dirs[size_t(k)], 1);
        Status s = writeImage8((std::filesystem::path(outDir) / names[size_t(k)]).string(), img,
                               Transfer::SRGB);
        if (!s) {
            results[size_t(k)] = std::move(s);
            stop.store(true);
            return;
        }
        std::lock_guard<std::mutex> lock(progressMutex);
        ++done;
        if (progress && !cancelled.load() && !progress("render", double(done) / m)) {
            cancelled.store(true);
            stop.store(true);
        }
    });
    if (cancelled.load())
        return Status::error(ErrorCode::Cancelled, "writing the sample data set was cancelled");
    for (Status& s : results)
        if (!s)
            return s;
    // The light file last: a folder with lights.lp is complete.
    return writeLightFile((std::filesystem::path(outDir) / "lights.lp").string(), names, dirs);
}

DataSet makeSampleDataSet(const SampleSceneOptions& options) {
    SampleSceneOptions o = options;
    o.width = std::clamp(o.width, 1, 16384);
    o.height = std::clamp(o.height, 1, 16384);
    o.thetaCount = std::clamp(o.thetaCount, 1, 999);
    o.phiCount = std::clamp(o.phiCount, 1, 999);
    const SampleScene scene(o.width, o.height, o.backdrop, o.sphere);
    DataSet set;
    set.source = "sample";
    set.directions = SampleScene::gridDirections(o.thetaCount, o.phiCount);
    const int m = int(set.directions.size());
    for (int k = 0; k < m; ++k)
        set.names.push_back(sampleName(k / o.phiCount, k % o.phiCount));
    set.grid = detectGrid(set.directions);
    set.stack.allocate(o.width, o.height, m, SampleFormat::UInt8, Transfer::SRGB);
    parallelFor(m, 0, [&](int k, int) {
        const ImageF img = scene.render(set.directions[size_t(k)], 1);
        uint8_t* dst = set.stack.u8Image(k);
        for (size_t v = 0; v < img.data.size(); ++v)
            dst[v] = linearToSrgb8(img.data[v]); // exactly what writeImage8 stores
    });
    return set;
}

} // namespace relume
