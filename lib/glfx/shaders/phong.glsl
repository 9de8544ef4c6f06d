// Phong lighting with up to 4 lights: ambient + diffuse + specular, world space.
#define MAX_LIGHTS 4
uniform float u_specular;
uniform float u_shininess;
uniform float u_ambient;
uniform int u_nlights;
uniform vec4 u_light_vec[MAX_LIGHTS];    // as GL_POSITION: w = 1 a position; w = 0 the direction towards the light
uniform vec3 u_light_color[MAX_LIGHTS];
uniform vec3 u_eye_world;

vec3 phong(vec3 base, vec3 world, vec3 normal) {
    vec3 n = normalize(normal);
    vec3 v = normalize(u_eye_world - world);
    vec3 acc = u_ambient * base;
    for (int i = 0; i < u_nlights; ++i) {
        vec4 L = u_light_vec[i];
        vec3 l = L.w == 0.0 ? normalize(L.xyz) : normalize(L.xyz / L.w - world);   // l: towards the light
        float diff = max(dot(n, l), 0.0);
        float spec = diff > 0.0 ? pow(max(dot(reflect(-l, n), v), 0.0), u_shininess) : 0.0;
        acc += u_light_color[i] * (diff * base + u_specular * spec);
    }
    return acc;
}
