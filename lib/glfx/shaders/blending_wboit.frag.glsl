#version 330
// Weighted blended order-independent transparency (McGuire & Bavoil 2013), accumulation pass.
// The same Phong shading as scene.frag.glsl, then two outputs blended with
// glBlendFuncSeparate(ONE, ONE, ZERO, ONE_MINUS_SRC_ALPHA):
//   accum.rgb += c * a * w      accum.a *= (1 - a)   (the revealage, cleared to 1)
//   weight.r  += a * w
#define MAX_LIGHTS 4
in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
in vec3 v_eye;
in float v_fog;

uniform vec4 u_color;
uniform float u_specular;
uniform float u_shininess;
uniform float u_ambient;
uniform int u_nlights;
uniform vec4 u_light_vec[MAX_LIGHTS];
uniform vec3 u_light_color[MAX_LIGHTS];
uniform vec3 u_eye_world;
uniform int u_pass;              // 0: depth only (opaque objects), 1: accumulate

layout(location = 0) out vec4 accum;
layout(location = 1) out vec4 weight;

float oit_weight(float z, float a) {   // the paper's equation (7), z the eye-space distance
    return a * clamp(10.0 / (1e-5 + pow(z / 5.0, 2.0) + pow(z / 200.0, 6.0)), 1e-2, 3e3);
}

void main() {
    if (u_pass == 0) { accum = vec4(0.0); weight = vec4(0.0); return; }
    vec4 base = u_color;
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
    vec3 c = clamp(acc, 0.0, 1.0);
    float a = base.a;
    float w = oit_weight(abs(v_eye.z), a);
    accum = vec4(c * w, a);
    weight = vec4(w, 0.0, 0.0, 0.0);
}
