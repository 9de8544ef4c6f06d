#version 330
// One flat colour per draw (volumes counted into the stencil draw nothing; drawn as glass, a translucent tint),
// another for the back faces, so the two faces of a volume can be told apart.
uniform vec4 u_color;
uniform vec4 u_back_color;

out vec4 frag_color;

void main() {
    frag_color = gl_FrontFacing ? u_color : u_back_color;
}
