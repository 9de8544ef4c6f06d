"""GL objects are released (Renderer and Target close(), `with`, garbage collection); the renderer's overrides."""
import gc

import numpy as np
import pytest

from glfx import blending, gpu, meshes, scene, target

SIZE = (48, 40)
KINDS = ("buffers", "textures", "renderbuffers", "framebuffers", "vertex arrays", "programs")


@pytest.fixture(scope="module")
def world():
    return scene.demo_scene()


def _frame(r, world):
    """A whole frame, so the renderer has made a program, buffers, vertex arrays and a texture."""
    return r.render(world.everything, world.camera, world.lights)


def test_live_objects_sees_a_real_leak(world):
    with scene.Renderer(SIZE) as r:
        _frame(r, world)                  # the shared program exists from now on
    before = gpu.live_objects()
    assert set(before) == set(KINDS)
    kept = [scene.Renderer(SIZE) for _ in range(5)]
    for r in kept:
        _frame(r, world)
    during = gpu.live_objects()
    # per renderer: 1 framebuffer, 2 renderbuffers (colour, depth-stencil), 1 texture (the floor's), 1 vertex
    # array and 2 buffers per mesh (4 meshes): unreleased objects are counted; the program is shared by all
    expect = {"programs": 0, "framebuffers": 1, "renderbuffers": 2, "textures": 1, "vertex arrays": 4, "buffers": 8}
    for kind, n in expect.items():
        assert during[kind] - before[kind] == 5 * n, (kind, before[kind], during[kind])
    for r in kept:
        r.close()
    assert gpu.live_objects() == before


def test_fifty_renderers_closed_leave_nothing_behind(world):
    _frame(scene.Renderer(SIZE), world)   # (a renderer collected by the gc: freed at the next frame or count)
    before = gpu.live_objects()
    for i in range(50):
        if i % 2:
            with scene.Renderer(SIZE) as r:
                _frame(r, world)
        else:
            r = scene.Renderer(SIZE)
            _frame(r, world)
            r.resize((SIZE[0] + 8, SIZE[1]))   # a resized target releases its old attachments
            _frame(r, world)
            r.close()
    assert gpu.live_objects() == before


def test_collected_renderers_release_their_objects(world):
    before = gpu.live_objects()
    for _ in range(10):
        _frame(scene.Renderer(SIZE), world)   # never closed, dropped at once
    gc.collect()
    assert gpu.live_objects() == before


def test_close_is_idempotent_and_a_closed_one_says_so(world):
    r = scene.Renderer(SIZE)
    _frame(r, world)
    r.close()
    r.close()
    assert r.closed and r.target.closed
    for use in (lambda: r.read(), lambda: r.clear(), lambda: _frame(r, world), lambda: r.resize((8, 8))):
        with pytest.raises(RuntimeError, match="Renderer was closed"):
            use()
    t = target.Target((8, 8))
    t.close()
    t.close()
    for use in (t.read, t.read_depth, t.read_stencil, t.use, lambda: t.resize((9, 9))):
        with pytest.raises(RuntimeError, match="Target was closed"):
            use()


def _oit_and_compositor():
    gs = blending.glass_scene(0.5)
    with scene.Renderer(SIZE) as r:
        oit = blending.WeightedOIT(r)
        oit.draw(gs)
        oit.close()
    comp = blending.Compositor()
    src = np.full((4, 4, 4), 0.5)
    comp.blend(src, src, "SRC_ALPHA", "ONE_MINUS_SRC_ALPHA")
    comp.close()


def test_oit_and_compositor_release_what_they_made():
    _oit_and_compositor()                 # their shared programs are compiled once, then kept
    before = gpu.live_objects()
    for _ in range(3):
        _oit_and_compositor()
    assert gpu.live_objects() == before


def test_programs_are_compiled_once_per_source_and_shared():
    a, b = scene.Renderer(SIZE), scene.Renderer(SIZE)
    assert a.program is b.program
    src = ("scene.vert.glsl", "scene.frag.glsl")
    assert a.make_program(*src) is b.make_program(*src) is a.program
    a.close()
    assert b.program.glo > 0 and np.any(b.render([], scene.demo_scene().camera) >= 0), "closing a keeps b's program"
    b.close()


def test_draw_into_another_framebuffer_gives_the_same_pixels(world):
    """framebuffer= draws the same pass into another Target; program= draws with another program."""
    with scene.Renderer(SIZE) as r, target.Target(SIZE) as other:
        own = _frame(r, world)
        other.clear((0.1, 0.1, 0.12, 1.0))
        r.draw(world.everything, world.camera, world.lights, framebuffer=other)
        assert np.array_equal(other.read(), own)
        flat = r.make_program("scene.vert.glsl", """
#version 330
uniform vec4 u_color;
out vec4 frag_color;
void main() { frag_color = vec4(u_color.rgb, 1.0); }
""")
        r.clear((0, 0, 0, 1))
        cube = scene.Object(meshes.cube(1.0), material=scene.Material((0.0, 1.0, 0.0, 1.0)))
        r.draw([cube], world.camera, state=scene.RenderState(lighting=False), program=flat)
        img = r.read()
        green = np.all(img[..., :3] == (0, 255, 0), axis=-1)
        assert green.sum() > 50 and np.all(img[~green][..., :3] == 0), "flat green where the cube is, black elsewhere"
