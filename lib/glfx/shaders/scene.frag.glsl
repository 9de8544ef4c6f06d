#version 330
// Phong shading with up to 4 lights, an optional texture with alpha test, then fog.
#define MAX_LIGHTS 4
in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
in vec3 v_eye;
in float v_fog;

uniform vec4 u_color;            // material colour, alpha = opacity
uniform float u_specular;
uniform float u_shininess;
uniform float u_ambient;
uniform int u_lighting;          // 0: the flat material colour (shadows, stencil passes)
uniform int u_nlights;
uniform vec4 u_light_vec[MAX_LIGHTS];    // w = 1: position; w = 0: direction the rays travel
uniform vec3 u_light_color[MAX_LIGHTS];
uniform vec3 u_eye_world;
uniform int u_use_texture;
uniform float u_alpha_test;      // discard when alpha < this (0 disables)
uniform sampler2D u_texture;

out vec4 frag_color;

#include "fog.glsl"

void main() {
    vec4 base = u_color;
    if (u_use_texture == 1) base *= texture(u_texture, v_uv);
    if (u_alpha_test > 0.0 && base.a < u_alpha_test) discard;
    vec3 rgb = base.rgb;
    if (u_lighting == 1) {
        vec3 n = normalize(v_normal);
        vec3 v = normalize(u_eye_world - v_world);
        vec3 acc = u_ambient * base.rgb;
        for (int i = 0; i < u_nlights; ++i) {
            vec4 L = u_light_vec[i];
            vec3 l = L.w == 0.0 ? normalize(-L.xyz) : normalize(L.xyz / L.w - v_world);
            float diff = max(dot(n, l), 0.0);
            float spec = diff > 0.0 ? pow(max(dot(reflect(-l, n), v), 0.0), u_shininess) : 0.0;
            acc += u_light_color[i] * (diff * base.rgb + u_specular * spec);
        }
        rgb = acc;
    }
    vec4 color = vec4(clamp(rgb, 0.0, 1.0), base.a);
    if (u_fog_mode != 0) {
        float f = u_fog_per_vertex == 1 ? v_fog : fog_factor_at(v_eye, v_world);
        color.rgb = mix(u_fog_color.rgb, color.rgb, f);   // C = f Cs + (1 - f) Cfog
    }
    frag_color = color;
}
