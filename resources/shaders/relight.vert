#version 330 core
// A unit quad placed at uRect (x0, y0, x1, y1 in normalised device coordinates). vUv runs over
// the part uUv (u0, v0, u1, v1) of the image, (0, 0) at its top-left pixel: all of it, or a
// tile's own pixels of the tile and its margins.
layout(location = 0) in vec2 aCorner; // (0,0) (1,0) (0,1) (1,1)
uniform vec4 uRect;
uniform vec4 uUv;
out vec2 vUv;
void main() {
    vUv = mix(uUv.xy, uUv.zw, vec2(aCorner.x, 1.0 - aCorner.y));
    gl_Position = vec4(mix(uRect.x, uRect.z, aCorner.x), mix(uRect.y, uRect.w, aCorner.y), 0.0, 1.0);
}
