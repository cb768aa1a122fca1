#version 330 core
// Relighting in float precision: out = meanWeight * mean + sum_j coeff_j(block) * eigen_j,
// with the lights already summed in coefficient space (RelightEngine::combine).
in vec2 vUv;
out vec4 fragColor;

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

vec3 relit(ivec2 p) {
    ivec2 b = p / uBlock;
    vec3 sum = uMeanWeight * texelFetch(uMean, p, 0).rgb;
    for (int j = 0; j < uComponents; ++j)
        sum += texelFetch(uCoeff, ivec3(b, j), 0).rgb * texelFetch(uEigen, ivec3(p, j), 0).rgb;
    return sum;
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
