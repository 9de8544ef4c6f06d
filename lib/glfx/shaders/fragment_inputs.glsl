// What scene.vert.glsl hands every fragment shader of the scene, and the material colour.
in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
in vec3 v_eye;
in float v_fog;

uniform vec4 u_color;            // material colour, alpha = opacity
