#version 330
// Homogeneous corners (x, y, z, w) made on the CPU each frame: w = 1 a point of the mesh, w = 0 a point at infinity
// (a shadow volume's far end, extruded away from the light). The same three products as scene.vert.glsl, in the
// same order, so a cap drawn over its own mesh triangle lands on exactly the same depth.
in vec4 in_corner;

uniform mat4 u_model;
uniform mat4 u_view;
uniform mat4 u_proj;

void main() {
    vec4 world = u_model * in_corner;
    vec4 eye = u_view * world;
    gl_Position = u_proj * eye;
}
