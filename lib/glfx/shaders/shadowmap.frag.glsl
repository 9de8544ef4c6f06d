#version 330
// The shadow map's comparison (Williams 1978), per fragment: where is this point in the light's depth map, and is
// it farther from the light than what the light saw there? Light 0 is the one the map was rendered from; its
// diffuse and specular share is scaled by the visibility, the ambient share stays.
//   uvz  = (light_matrix * world) / w * 0.5 + 0.5      the point in the map: texel coordinates and its depth
//   bias = (constant + slope * tan(angle between the normal and the light)) / map size, tan at most 10: in texels,
//          one texel being 1 / size of the map's depth range (exactly so for a sun's box, which is as deep as wide)
//   lit  = uvz.z - bias <= map[texel]                   one sample; PCF averages k x k neighbouring texels
#include "fragment_inputs.glsl"
uniform int u_use_texture;
uniform float u_alpha_test;
uniform sampler2D u_texture;

uniform sampler2D u_shadow_map;     // the light's depth map (a depth texture, read with texelFetch)
uniform mat4 u_light_matrix;        // light projection @ light view: world -> the light's clip space
uniform int u_map_size;             // its width and height in texels
uniform float u_bias;               // constant bias, in texels
uniform float u_slope;              // slope-scaled bias, in texels: times tan(theta)
uniform int u_pcf;                  // k: k x k samples (1: a single comparison)
uniform int u_output;               // 0: the lit colour; 1: the visibility itself, as grey

out vec4 frag_color;

#include "phong.glsl"

float visibility(vec3 world, vec3 normal) {
    vec4 p = u_light_matrix * vec4(world, 1.0);
    vec3 uvz = p.xyz / p.w * 0.5 + 0.5;
    if (p.w <= 0.0 || any(lessThan(uvz.xy, vec2(0.0))) || any(greaterThan(uvz.xy, vec2(1.0))) || uvz.z > 1.0)
        return 1.0;                                  // outside the light's frustum: nothing recorded, lit
    vec4 L = u_light_vec[0];
    vec3 l = L.w == 0.0 ? normalize(L.xyz) : normalize(L.xyz / L.w - world);
    float c = clamp(dot(normalize(normal), l), 0.0, 1.0);
    float tan_theta = min(sqrt(1.0 - c * c) / max(c, 1e-6), 10.0);
    float bias = (u_bias + u_slope * tan_theta) / float(u_map_size);
    ivec2 texel = ivec2(floor(uvz.xy * float(u_map_size)));
    int r = (u_pcf - 1) / 2;
    float lit = 0.0;
    for (int j = -r; j <= r; ++j)
        for (int i = -r; i <= r; ++i) {
            ivec2 t = clamp(texel + ivec2(i, j), ivec2(0), ivec2(u_map_size - 1));
            lit += (uvz.z - bias <= texelFetch(u_shadow_map, t, 0).r) ? 1.0 : 0.0;
        }
    return lit / float(u_pcf * u_pcf);
}

void main() {
    vec4 base = u_color;
    if (u_use_texture == 1) base *= texture(u_texture, v_uv);
    if (u_alpha_test > 0.0 && base.a < u_alpha_test) discard;
    float vis = visibility(v_world, v_normal);
    if (u_output == 1) { frag_color = vec4(vec3(vis), 1.0); return; }
    vec3 ambient = u_ambient * base.rgb;
    vec3 full = phong(base.rgb, v_world, v_normal);
    frag_color = vec4(clamp(ambient + vis * (full - ambient), 0.0, 1.0), base.a);
}
