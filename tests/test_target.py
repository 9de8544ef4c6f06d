import moderngl
import numpy as np
import pytest

from glfx import stencil, target

VS = """#version 330
in vec3 p; void main() { gl_Position = vec4(p, 1.0); }"""
FS = """#version 330
uniform vec4 c; out vec4 o; void main() { o = c; }"""


@pytest.fixture(scope="module")
def draw(ctx):
    prog = ctx.program(vertex_shader=VS, fragment_shader=FS)

    def _draw(tgt, tris, color=(1, 1, 1, 1), depth_test=False):
        tgt.use()
        vbo = ctx.buffer(np.asarray(tris, "f4").tobytes())
        vao = ctx.vertex_array(prog, [(vbo, "3f", "p")])
        prog["c"].value = tuple(color)
        ctx.enable_only(moderngl.DEPTH_TEST if depth_test else moderngl.NOTHING)
        vao.render()
        vao.release()
        vbo.release()

    return _draw


def test_triangle_top_left_is_top_left(draw):
    t = target.Target((40, 20))
    t.clear((0, 0, 0, 1))
    draw(t, [[-1, 1, 0], [0, 1, 0], [-1, 0, 0]], (1, 0, 0, 1))
    img = t.read()
    assert img.shape == (20, 40, 4) and img.dtype == np.uint8
    assert tuple(img[1, 1]) == (255, 0, 0, 255)          # top-left corner is red
    assert tuple(img[-2, 1]) == (0, 0, 0, 255)           # bottom-left is not
    assert tuple(img[1, -2]) == (0, 0, 0, 255)           # top-right is not


def test_depth_readback_window_depth(draw):
    t = target.Target((16, 16))
    t.clear((0, 0, 0, 1), depth=1.0)
    quad = [[-1, -1, 0.5], [1, -1, 0.5], [1, 1, 0.5], [-1, -1, 0.5], [1, 1, 0.5], [-1, 1, 0.5]]
    draw(t, quad, depth_test=True)
    d = t.read_depth()
    assert d.shape == (16, 16) and d.dtype == np.float32
    assert np.allclose(d, 0.75, atol=1e-6)                # NDC z 0.5 -> window depth (z + 1) / 2
    t.clear(depth=0.25)
    assert np.allclose(t.read_depth(), 0.25, atol=1e-6)


def test_stencil_readback_and_region(draw):
    t = target.Target((20, 10))
    t.clear((0, 0, 0, 1), stencil=0)
    with stencil.state("ALWAYS", 7, zpass="REPLACE"):
        draw(t, [[-1, -1, 0], [0, -1, 0], [0, 1, 0], [-1, -1, 0], [0, 1, 0], [-1, 1, 0]])
    s = t.read_stencil()
    assert s.dtype == np.uint8 and s.shape == (10, 20)
    assert np.all(s[:, :10] == 7) and np.all(s[:, 10:] == 0)
    t.clear(stencil=3)
    assert np.all(t.read_stencil() == 3)


def test_rgb_target_has_opaque_alpha_and_resize():
    t = target.Target((8, 8), alpha=False)
    t.clear((0, 0, 1, 0.25))
    assert tuple(t.read()[0, 0]) == (0, 0, 255, 255)
    t.resize((12, 6))
    t.clear((0, 1, 0, 1))
    assert t.read().shape == (6, 12, 4)
    with pytest.raises(ValueError):
        t.resize((0, 5))


def test_closing_a_bound_target_leaves_no_gl_error_behind(ctx):
    """moderngl binds its last framebuffer again after making a new one: a Target closed while bound must not leave
    moderngl a deleted name to bind (GL_INVALID_OPERATION, which the next PyOpenGL call would raise)."""
    from OpenGL.raw.GL.VERSION.GL_1_0 import glGetError

    assert glGetError() == 0
    t = target.Target((8, 8))
    t.clear()
    t.close()
    tex = ctx.depth_texture((8, 8))
    fbo = ctx.framebuffer(depth_attachment=tex)
    try:
        assert glGetError() == 0
    finally:
        fbo.release()
        tex.release()


def test_a_renderer_draws_into_a_framebuffer_with_depth_only(ctx):
    """A depth map's framebuffer has no colour attachment at all: the renderer's state (colour mask included) is
    set on it without complaint, the depth lands in the texture, and a Target's colour mask is still applied."""
    from glfx import meshes, scene

    r = scene.Renderer((16, 16))
    tex = ctx.depth_texture((16, 16))
    fbo = ctx.framebuffer(depth_attachment=tex)
    try:
        cam = scene.Camera(eye=(0, 0, 3), target=(0, 0, 0))
        quad = scene.Object(meshes.quad(4.0, 4.0), np.eye(4), name="quad")     # facing the camera, filling the view
        r.clear(framebuffer=fbo, depth=1.0)
        r.draw([quad], cam, (), state=scene.RenderState(color_mask=(False,) * 4, lighting=False, cull=None),
               framebuffer=fbo)
        depth = np.frombuffer(fbo.read(attachment=-1, components=1, dtype="f4"), np.float32)
        assert depth.min() < 1.0, "the quad's depth reached the depth-only framebuffer"
        r.clear((0, 0, 0, 1))
        r.draw([quad], cam, (), state=scene.RenderState(color_mask=(True, False, False, False), lighting=False,
                                                        cull=None, color_override=(1, 1, 1, 1)))
        centre = r.read()[8, 8]
        assert centre[0] == 255 and centre[1] == 0, "the Target's colour mask still holds"
    finally:
        fbo.release()
        tex.release()
        r.close()
