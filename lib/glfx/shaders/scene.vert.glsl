#version 330
// One vertex shader for every pass: the object's model matrix already includes the pass's extra matrix
// (a shadow projection or a mirror), so lighting, fog and clipping all see the transformed geometry.
in vec3 in_position;
in vec3 in_normal;
in vec2 in_uv;

uniform mat4 u_model;
uniform mat4 u_view;
uniform mat4 u_proj;
uniform mat3 u_normal_matrix;
uniform vec4 u_clip_plane;     // world space; kept where dot(plane, p) >= 0 (used when clipping is on)

out vec3 v_world;
out vec3 v_normal;
out vec2 v_uv;
out vec3 v_eye;                 // eye-space position
out float v_fog;                // the fog factor, when fog is evaluated per vertex

#include "fog.glsl"

void main() {
    vec4 world = u_model * vec4(in_position, 1.0);
    vec4 eye = u_view * world;
    v_world = world.xyz / world.w;
    v_eye = eye.xyz / eye.w;
    v_normal = u_normal_matrix * in_normal;
    v_uv = in_uv;
    v_fog = fog_factor_at(v_eye, v_world);
    gl_ClipDistance[0] = dot(u_clip_plane, world);
    gl_Position = u_proj * eye;
}
