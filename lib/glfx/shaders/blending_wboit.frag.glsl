#version 330
// Weighted blended order-independent transparency (McGuire & Bavoil 2013), accumulation pass.
// The same Phong shading as scene.frag.glsl, then two outputs blended with
// glBlendFuncSeparate(ONE, ONE, ZERO, ONE_MINUS_SRC_ALPHA):
//   accum.rgb += c * a * w      accum.a *= (1 - a)   (the revealage, cleared to 1)
//   weight.r  += a * w
#include "fragment_inputs.glsl"
uniform int u_pass;              // 0: depth only (opaque objects), 1: accumulate

#include "phong.glsl"

layout(location = 0) out vec4 accum;
layout(location = 1) out vec4 weight;

float oit_weight(float z, float a) {   // the paper's equation (7), z the eye-space distance
    return a * clamp(10.0 / (1e-5 + pow(z / 5.0, 2.0) + pow(z / 200.0, 6.0)), 1e-2, 3e3);
}

void main() {
    if (u_pass == 0) { accum = vec4(0.0); weight = vec4(0.0); return; }
    vec4 base = u_color;
    vec3 c = clamp(phong(base.rgb, v_world, v_normal), 0.0, 1.0);
    float a = base.a;
    float w = oit_weight(abs(v_eye.z), a);
    accum = vec4(c * w, a);
    weight = vec4(w, 0.0, 0.0, 0.0);
}
