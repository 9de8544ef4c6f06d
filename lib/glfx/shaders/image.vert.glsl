#version 330
// A full-screen quad with no vertex buffer: corners (-1, -1) .. (1, 1) from gl_VertexID (a triangle strip of 4).
void main() {
    vec2 p = vec2(float((gl_VertexID & 1) * 2 - 1), float((gl_VertexID >> 1) * 2 - 1));
    gl_Position = vec4(p, 0.0, 1.0);
}
