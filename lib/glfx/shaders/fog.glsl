// Fog, after lighting and texturing, as the fixed-function pipeline did it (glFog*).
uniform int u_fog_mode;         // 0 off, 1 GL_LINEAR, 2 GL_EXP, 3 GL_EXP2
uniform int u_fog_coord;        // 0 eye-plane depth |z_eye|, 1 radial distance |p_eye|, 2 height below u_fog_height
uniform int u_fog_per_vertex;   // 1: f computed per vertex and interpolated (GL_FOG_HINT GL_FASTEST)
uniform float u_fog_density;
uniform float u_fog_start;
uniform float u_fog_end;
uniform float u_fog_height;
uniform vec4 u_fog_color;

float fog_coordinate(vec3 eye, vec3 world) {
    if (u_fog_coord == 1) return length(eye);
    if (u_fog_coord == 2) return max(u_fog_height - world.y, 0.0);
    return abs(eye.z);
}

float fog_factor_at(vec3 eye, vec3 world) {
    float z = fog_coordinate(eye, world);
    float f = 1.0;
    if (u_fog_mode == 1) f = (u_fog_end - z) / (u_fog_end - u_fog_start);
    else if (u_fog_mode == 2) f = exp(-(u_fog_density * z));
    else if (u_fog_mode == 3) f = exp(-pow(u_fog_density * z, 2.0));
    return clamp(f, 0.0, 1.0);
}
