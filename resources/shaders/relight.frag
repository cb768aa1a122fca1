#version 330 core
// Relighting in float precision. A model coded in linear radiance (uDomain 0): out =
// meanWeight * mean + sum_j coeff_j(block) * eigen_j, with the lights already summed in
// coefficient space (RelightEngine::combine). Any other coded domain: light adds in linear
// light only, so each light (up to 16, four to an RGBA texel of uLightCoeff) is rebuilt in the
// coded domain, clamped at 0, taken to linear (the curve of domainToLinear, core/src/color.cpp)
// and weighted by its intensity x colour; the weighted lights are summed.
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
uniform int uSrgb;              // output transfer: 1 sRGB, 0 linear
uniform int uMode;              // 0 relit, 1 original, 2 difference, 3 raw linear (readback)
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

vec3 relitPerLight(ivec2 p) {
    ivec2 b = p / uBlock;
    vec3 mean = texelFetch(uMean, p, 0).rgb;
    // Per channel, four lights to a vec4: every eigenimage texel is read once for all lights.
    vec4 accR[kLightGroups], accG[kLightGroups], accB[kLightGroups];
    for (int q = 0; q < uLightGroups; ++q) {
        accR[q] = uLightMean[q] * mean.r;
        accG[q] = uLightMean[q] * mean.g;
        accB[q] = uLightMean[q] * mean.b;
    }
    for (int j = 0; j < uComponents; ++j) {
        vec3 e = texelFetch(uEigen, ivec3(p, j), 0).rgb;
        for (int q = 0; q < uLightGroups; ++q) {
            vec4 c = texelFetch(uLightCoeff, ivec3(b.x, b.y + q * uBlocksY, j), 0);
            accR[q] += c * e.r;
            accG[q] += c * e.g;
            accB[q] += c * e.b;
        }
    }
    vec3 sum = vec3(0.0);
    for (int q = 0; q < uLightGroups; ++q)
        sum += vec3(dot(toLinear(accR[q]), uLightR[q]), dot(toLinear(accG[q]), uLightG[q]),
                    dot(toLinear(accB[q]), uLightB[q]));
    return sum;
}

vec3 relit(ivec2 p) {
    return uDomain == 0 ? relitLinear(p) : relitPerLight(p);
}

vec3 encodeDisplay(vec3 v) {
    v = clamp(v, 0.0, 1.0);
    if (uSrgb == 1)
        return mix(12.92 * v, 1.055 * pow(v, vec3(1.0 / 2.4)) - 0.055, step(vec3(0.0031308), v));
    return v;
}

vec3 decodeDisplay(vec3 v) {
    if (uSrgb == 1)
        return mix(v / 12.92, pow((v + 0.055) / 1.055, vec3(2.4)), step(vec3(0.04045), v));
    return v;
}

void main() {
    ivec2 p = clamp(ivec2(floor(vUv * vec2(uSize))), ivec2(0), uSize - 1);
    if (uMode == 3) {
        fragColor = vec4(relit(p), 1.0);
        return;
    }
    vec3 lit = encodeDisplay(relit(p) * uGain);
    vec3 orig = vec3(0.0);
    if (uMode != 0)
        orig = encodeDisplay(decodeDisplay(texelFetch(uOriginal, p, 0).rgb) * uOriginalScale * uGain);
    if (uMode == 1)
        fragColor = vec4(orig, 1.0);
    else if (uMode == 2)
        fragColor = vec4(clamp(abs(lit - orig) * uDiffGain, 0.0, 1.0), 1.0);
    else
        fragColor = vec4(lit, 1.0);
}
