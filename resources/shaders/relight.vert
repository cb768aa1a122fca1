#version 330 core
// A unit quad placed at uRect (x0, y0, x1, y1 in normalised device coordinates). vUv runs over
// the image with (0, 0) at its top-left pixel.
layout(location = 0) in vec2 aCorner; // (0,0) (1,0) (0,1) (1,1)
uniform vec4 uRect;
out vec2 vUv;
void main() {
    vUv = vec2(aCorner.x, 1.0 - aCorner.y);
    gl_Position = vec4(mix(uRect.x, uRect.z, aCorner.x), mix(uRect.y, uRect.w, aCorner.y), 0.0, 1.0);
}
