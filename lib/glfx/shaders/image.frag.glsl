#version 330
// An image put back into the colour buffer pixel for pixel: one texel per pixel, read with texelFetch (no filter).
uniform sampler2D u_image;
out vec4 frag_color;

void main() {
    frag_color = texelFetch(u_image, ivec2(gl_FragCoord.xy), 0);
}
