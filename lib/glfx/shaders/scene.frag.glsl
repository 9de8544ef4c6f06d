#version 330
// Phong shading with up to 4 lights, an optional texture with alpha test, then fog.
#include "fragment_inputs.glsl"
uniform int u_lighting;          // 0: the flat material colour (shadows, stencil passes)
uniform int u_use_texture;
uniform float u_alpha_test;      // discard when alpha < this (0 disables)
uniform sampler2D u_texture;

out vec4 frag_color;

#include "fog.glsl"
#include "phong.glsl"

void main() {
    vec4 base = u_color;
    if (u_use_texture == 1) base *= texture(u_texture, v_uv);
    if (u_alpha_test > 0.0 && base.a < u_alpha_test) discard;
    vec3 rgb = base.rgb;
    if (u_lighting == 1) rgb = phong(base.rgb, v_world, v_normal);
    vec4 color = vec4(clamp(rgb, 0.0, 1.0), base.a);
    if (u_fog_mode != 0) {
        float f = u_fog_per_vertex == 1 ? v_fog : fog_factor_at(v_eye, v_world);
        color.rgb = mix(u_fog_color.rgb, color.rgb, f);   // C = f Cs + (1 - f) Cfog
    }
    frag_color = color;
}
