#version 330 core
// Relighting in float precision. A model coded in linear radiance (uDomain 0): out =
// meanWeight * mean + sum_j coeff_j(block) * eigen_j, with the lights already summed in
// coefficient space (RelightEngine::combine). Any other coded domain: light adds in linear
// light only, so each light (up to 16, four to an RGBA texel of uLightCoeff) is rebuilt in the
// coded domain, clamped at 0, taken to linear (the curve of domainToLinear, core/src/color.cpp)
// and weighted by its intensity x colour; the weighted lights are summed. There each light's
// coded values are deblocked first (relume/deblock.h, as the CPU engine does): across a tile edge
// a pixel next to it moves toward its neighbour by a small delta that needs the coded values of
// two pixels each side, vertical edges first and horizontal ones over them (a pixel next to two
// edges rebuilds 16 pixels, next to one 4, any other only itself). The eigenimages are read once
// per group of four lights.
// Then the display step: exposure and white balance (linear gains, the preview's own; the
// bundle is not touched) and the sRGB encoding, whatever the source's transfer: the screen is
// sRGB. Specular mode adds a Blinn-Phong lobe per light from the normal map first
// (relume::addSpecular); Normals mode shows the map, (n + 1) / 2, as it is.
in vec2 vUv;
out vec4 fragColor;

const int kLightGroups = 4;     // 4 x 4 = 16 lights (GlPreview::kMaxLights)

uniform sampler2DArray uEigen;  // RGB32F, padded W x H, one layer per component
uniform sampler2DArray uCoeff;  // RGB32F, blocksX x blocksY, one layer per component
uniform sampler2D uMean;        // RGB32F, padded W x H
uniform sampler2D uOriginal;    // RGB8 display values of the nearest sample
uniform vec3 uMeanWeight;
uniform int uComponents;
uniform int uBlock;
uniform ivec2 uSize;            // cropped image size
uniform float uGain;            // 2^exposure
uniform vec3 uWhite;            // white-balance gains (linear)
uniform int uOriginalSrgb;      // what the original's 8-bit values hold: 1 sRGB, 0 linear
uniform int uMode;              // 0 relit, 1 original, 2 difference, 3 raw linear (readback),
                                // 4 normal map
uniform vec3 uOriginalScale;    // chosen light's intensity x colour
uniform float uDiffGain;
// Per-light evaluation (uDomain != 0).
uniform int uDomain;            // 0 linear, 1 stored sRGB, 2 stored linear, 3 log
uniform sampler2DArray uLightCoeff; // RGBA32F, blocksX x (blocksY * groups), one layer per
                                    // component: lights 4q..4q+3 in rows q * blocksY + by
uniform int uLightGroups;       // ceil(lights / 4)
uniform int uBlocksY;
uniform vec4 uLightMean[kLightGroups]; // the mean's weight of each light
uniform vec4 uLightR[kLightGroups];    // intensity x colour of each light, per channel
uniform vec4 uLightG[kLightGroups];
uniform vec4 uLightB[kLightGroups];
// The specular highlight (uSpecLights 0: none): per light its unit direction, half vector and
// intensity x colour; the normal map holds the unit normal and 1 where it is valid.
uniform sampler2D uNormals;
uniform int uSpecLights;
uniform vec3 uSpecL[16];
uniform vec3 uSpecH[16];
uniform vec3 uSpecRgb[16];
uniform float uSpecStrength;
uniform float uSpecExponent;
// The deblocking filter in coded units (DeblockParams); uDbThreshold 0: off.
uniform float uDbThreshold;
uniform float uDbFlat;
uniform float uDbClip;
uniform float uDbStrength;

vec3 relitLinear(ivec2 p) {
    ivec2 b = p / uBlock;
    vec3 sum = uMeanWeight * texelFetch(uMean, p, 0).rgb;
    for (int j = 0; j < uComponents; ++j)
        sum += texelFetch(uCoeff, ivec3(b, j), 0).rgb * texelFetch(uEigen, ivec3(p, j), 0).rgb;
    return sum;
}

// Coded values to linear radiance, as domainToLinear: below 0 (a negative lobe) or NaN, no
// light; Stored sRGB clamps at 1; Log: 2^(16 v - 12) - 2^-12.
vec4 toLinear(vec4 v) {
    bvec4 lit = greaterThan(v, vec4(0.0));
    vec4 x = max(v, vec4(0.0));
    vec4 r = x;
    if (uDomain == 1) {
        x = min(x, vec4(1.0));
        r = mix(x / 12.92, pow((x + 0.055) / 1.055, vec4(2.4)), greaterThan(x, vec4(0.04045)));
    } else if (uDomain == 3) {
        r = exp2(x * 16.0 - 12.0) - 1.0 / 4096.0;
    }
    return mix(vec4(0.0), r, lit);
}

// The coded values of lights 4q .. 4q + 3 at pixel s, per channel.
void codedGroup(ivec2 s, int q, out vec4 r, out vec4 g, out vec4 b) {
    ivec2 blk = s / uBlock;
    vec3 mean = texelFetch(uMean, s, 0).rgb;
    r = uLightMean[q] * mean.r;
    g = uLightMean[q] * mean.g;
    b = uLightMean[q] * mean.b;
    for (int j = 0; j < uComponents; ++j) {
        vec3 e = texelFetch(uEigen, ivec3(s, j), 0).rgb;
        vec4 c = texelFetch(uLightCoeff, ivec3(blk.x, blk.y + q * uBlocksY, j), 0);
        r += c * e.r;
        g += c * e.g;
        b += c * e.b;
    }
}

// The move of p0 (q0 moves by minus it): deblockEdge's, on four values.
vec4 dbDelta(vec4 p1, vec4 p0, vec4 q0, vec4 q1) {
    vec4 d = q0 - p0;
    bvec4 on = bvec4(vec4(lessThan(abs(d), vec4(uDbThreshold))) *
                     vec4(lessThan(abs(p1 - p0), vec4(uDbFlat))) *
                     vec4(lessThan(abs(q1 - q0), vec4(uDbFlat))));
    vec4 v = clamp(uDbStrength * (1.0 / 16.0) * (9.0 * d - 3.0 * (q1 - p1)), -uDbClip, uDbClip);
    return mix(vec4(0.0), v, on);
}

vec3 relitPerLight(ivec2 p) {
    // Next to a vertical edge p is its p0 (sx 1: the edge reads x - 1 .. x + 2) or its q0 (sx
    // -1: x - 2 .. x + 1); likewise for a horizontal edge. A neighbour beyond the image reads
    // as the last pixel inside (q1 as q0).
    int sx = 0, sy = 0;
    if (uDbThreshold > 0.0) {
        if (p.x % uBlock == uBlock - 1 && p.x + 1 < uSize.x)
            sx = 1;
        else if (p.x % uBlock == 0 && p.x > 0)
            sx = -1;
        if (p.y % uBlock == uBlock - 1 && p.y + 1 < uSize.y)
            sy = 1;
        else if (p.y % uBlock == 0 && p.y > 0)
            sy = -1;
    }
    int nx = sx == 0 ? 1 : 4, cx = sx == 0 ? 0 : (sx == 1 ? -1 : -2), jx = sx == 1 ? 1 : 2;
    int ny = sy == 0 ? 1 : 4, cy = sy == 0 ? 0 : (sy == 1 ? -1 : -2), iy = sy == 1 ? 1 : 2;
    if (sx == 0)
        jx = 0;
    if (sy == 0)
        iy = 0;
    vec3 sum = vec3(0.0);
    for (int q = 0; q < uLightGroups; ++q) {
        // Per row of the horizontal edge: the value at p's column after the vertical edge.
        vec4 vr[4], vg[4], vb[4];
        for (int i = 0; i < ny; ++i) {
            int y = min(p.y + cy + i, uSize.y - 1);
            vec4 cr[4], cg[4], cb[4];
            for (int j = 0; j < nx; ++j)
                codedGroup(ivec2(min(p.x + cx + j, uSize.x - 1), y), q, cr[j], cg[j], cb[j]);
            vr[i] = cr[jx];
            vg[i] = cg[jx];
            vb[i] = cb[jx];
            if (sx != 0) {
                float s = float(sx);
                vr[i] += s * dbDelta(cr[0], cr[1], cr[2], cr[3]);
                vg[i] += s * dbDelta(cg[0], cg[1], cg[2], cg[3]);
                vb[i] += s * dbDelta(cb[0], cb[1], cb[2], cb[3]);
            }
        }
        vec4 r = vr[iy], g = vg[iy], b = vb[iy];
        if (sy != 0) {
            float s = float(sy);
            r += s * dbDelta(vr[0], vr[1], vr[2], vr[3]);
            g += s * dbDelta(vg[0], vg[1], vg[2], vg[3]);
            b += s * dbDelta(vb[0], vb[1], vb[2], vb[3]);
        }
        sum += vec3(dot(toLinear(r), uLightR[q]), dot(toLinear(g), uLightG[q]),
                    dot(toLinear(b), uLightB[q]));
    }
    return sum;
}

vec3 specular(ivec2 p) {
    vec3 s = vec3(0.0);
    if (uSpecLights == 0)
        return s;
    vec4 n = texelFetch(uNormals, p, 0);
    if (n.w < 0.5)
        return s;
    for (int i = 0; i < uSpecLights; ++i) {
        float nl = dot(n.xyz, uSpecL[i]), nh = dot(n.xyz, uSpecH[i]);
        if (nl > 0.0 && nh > 0.0)
            s += (uSpecStrength * pow(nh, uSpecExponent) * nl) * uSpecRgb[i];
    }
    return s;
}

vec3 relit(ivec2 p) {
    return (uDomain == 0 ? relitLinear(p) : relitPerLight(p)) + specular(p);
}

vec3 encodeDisplay(vec3 v) {
    v = clamp(v, 0.0, 1.0);
    return mix(12.92 * v, 1.055 * pow(v, vec3(1.0 / 2.4)) - 0.055, step(vec3(0.0031308), v));
}

vec3 decodeOriginal(vec3 v) {
    if (uOriginalSrgb == 1)
        return mix(v / 12.92, pow((v + 0.055) / 1.055, vec3(2.4)), step(vec3(0.04045), v));
    return v;
}

void main() {
    ivec2 p = clamp(ivec2(floor(vUv * vec2(uSize))), ivec2(0), uSize - 1);
    if (uMode == 3) {
        fragColor = vec4(relit(p), 1.0);
        return;
    }
    if (uMode == 4) {
        fragColor = vec4(clamp(texelFetch(uNormals, p, 0).xyz * 0.5 + 0.5, 0.0, 1.0), 1.0);
        return;
    }
    vec3 lit = encodeDisplay(relit(p) * uGain * uWhite);
    vec3 orig = vec3(0.0);
    if (uMode != 0)
        orig = encodeDisplay(decodeOriginal(texelFetch(uOriginal, p, 0).rgb) * uOriginalScale *
                             uGain * uWhite);
    if (uMode == 1)
        fragColor = vec4(orig, 1.0);
    else if (uMode == 2)
        fragColor = vec4(clamp(abs(lit - orig) * uDiffGain, 0.0, 1.0), 1.0);
    else
        fragColor = vec4(lit, 1.0);
}
