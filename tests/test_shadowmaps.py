"""Shadow maps (chapter 07): the light-space matrix, the depth map against numpy, the comparison with its bias and PCF.

Tolerances: the depth map agrees with glfx.raster's from the light to 1e-6 plus the triangle's depth slope over
1/128 texel (float32 and the GPU's 1/256-texel snapping) on every texel the reference decides; the comparison
(visibility 0, 1/k^2, ..., 1 per pixel, drawn as grey) agrees exactly (to half a grey level) on every pixel whose
samples are all more than 1e-5 from their threshold and not on a texel's border.
"""
import numpy as np
import pytest

from glfx import scene, shadowmaps as SM, transforms as T
from test_volumes import SUN, small_scene

SIZE = (160, 120)
LAMP = scene.Light.point((1.5, 3.5, 2.0))


@pytest.fixture(scope="module")
def world():
    r = scene.Renderer(SIZE)
    smap = SM.ShadowMap(256)
    yield r, smap, small_scene()
    smap.close()
    r.close()


def test_the_light_space_matrix_is_projection_after_view():
    sc = small_scene()
    centre, radius = SM.bounds(sc.everything)
    for light in (SUN, LAMP):
        v = SM.light_view(light.vector, centre, radius)
        assert np.allclose(SM.light_space_matrix(light.vector, centre, radius), v.proj_matrix @ v.view_matrix)
        assert not np.allclose(v.view_matrix @ v.proj_matrix, v.matrix), "the other order is another matrix"
        pts = np.concatenate([T.apply(o.model, o.mesh.positions.astype(float)) for o in sc.everything])
        uvz = SM.map_coordinates(pts, v.matrix)
        assert np.all((uvz >= 0) & (uvz <= 1)), "every point of the scene falls inside the map and its depth range"
        corners = SM.map_coordinates(v.frustum_corners(), v.matrix)
        assert np.allclose(np.sort(np.unique(np.round(corners, 9))), [0, 1])
    sun = SM.light_view(SUN.vector, centre, radius)
    towards = np.asarray(SUN.vector[:3]) / np.linalg.norm(SUN.vector[:3])
    a, b = SM.map_coordinates([centre, centre + towards], sun.matrix)
    assert np.allclose(a[:2], b[:2]) and b[2] < a[2], "along the sun's direction: same texel, nearer the light"


@pytest.mark.parametrize("light", [SUN, LAMP], ids=["sun", "lamp"])
@pytest.mark.parametrize("res", [64, 256])
def test_the_depth_map_matches_numpy_within_its_tolerance(world, light, res):
    r, smap, sc = world
    fr = SM.draw_frame(r, smap, sc.everything, sc.everything, sc.camera, light, SM.Settings(resolution=res))
    got = smap.read()
    ref = SM.depth_map_reference(sc.everything, fr.view, res)
    ok = ~ref.unsure
    assert ok.mean() > 0.97, f"{(~ok).sum()} texels undecided"
    off = (np.abs(got - ref.depth) > ref.tolerance()) & ok
    assert not off.any(), f"{off.sum()} texels off, worst {np.abs(got - ref.depth)[ok].max():.3g}"
    assert 0.1 < (got < 1).mean() < 0.95, "the scene fills part of the map"


def test_the_map_read_right_after_its_pass_is_that_pass(world):
    """ShadowMap.read() with no glFinish: after each of a sweep of sun positions the map read back is the one just
    drawn (numpy's, within its tolerance), never the previous position's; the texture read the same way agrees."""
    r, smap, sc = world
    res = 64
    for azimuth in range(-180, 180, 45):
        sun = scene.Light.directional(T.orbit_eye(azimuth, 40.0, 1.0))
        fr = SM.draw_frame(r, smap, sc.everything, sc.everything, sc.camera, sun, SM.Settings(resolution=res))
        got = smap.read()
        ref = SM.depth_map_reference(sc.everything, fr.view, res)
        ok = ~ref.unsure
        assert not ((np.abs(got - ref.depth) > ref.tolerance()) & ok).any(), f"the map at azimuth {azimuth}"
        texture = np.frombuffer(smap.texture.read(), np.float32).reshape(res, res)[::-1]
        assert np.array_equal(got, texture)


def test_a_map_resized_after_drawing_leaves_no_gl_error():
    """Resizing releases the framebuffer the map was drawn through: moderngl must not bind it again (which left
    GL_INVALID_OPERATION for the next raw GL call, the texture unit's unbinding, to raise)."""
    r = scene.Renderer((32, 32))
    smap = SM.ShadowMap(64)
    try:
        sc = small_scene()
        view = SM.light_view(SUN.vector, *SM.bounds(sc.everything))
        for res in (64, 128, 32):
            smap.resize(res)
            smap.render(r, sc.everything, view)
            assert smap.read().shape == (res, res)
    finally:
        smap.close()
        r.close()


COMPARE = [dict(bias=0.0, slope=0.0), dict(), dict(pcf=3), dict(pcf=5, resolution=64), dict(bias=-1.0),
           dict(bias=30.0, slope=0.0)]


@pytest.mark.parametrize("light", [SUN, LAMP], ids=["sun", "lamp"])
@pytest.mark.parametrize("case", COMPARE, ids=[str(c) for c in COMPARE])
def test_the_comparison_matches_numpy_exactly(world, light, case):
    r, smap, sc = world
    s = SM.Settings(**{"resolution": 256, **case})
    fr = SM.draw_frame(r, smap, sc.everything, sc.everything, sc.camera, light, s, output=1)
    gpu = r.read()[..., 0] / 255.0
    surf = SM.visible_surfaces(sc.everything, sc.camera, SIZE)
    seen = surf.covered & ~surf.unsure
    vis, undecided = SM.compare_reference(smap.read(), surf.world[seen], surf.normal[seen], light.vector, fr.view, s)
    assert undecided.mean() < 0.05
    wrong = (np.abs(gpu[seen] - vis) > 0.5 / 255) & ~undecided
    assert not wrong.any(), f"{wrong.sum()} pixels differ: GPU {gpu[seen][wrong][:4]}, numpy {vis[wrong][:4]}"
    levels = np.unique(np.round(vis * s.pcf ** 2))
    assert set(levels) <= set(range(s.pcf ** 2 + 1))


def _shadowed_share(world, light, **settings):
    r, smap, sc = world
    SM.draw_frame(r, smap, sc.everything, sc.everything, sc.camera, light, SM.Settings(resolution=256, **settings),
                  output=1)
    vis = r.read()[..., 0] / 255.0
    return np.mean(vis[r.target.read_depth() < 1] < 0.5)


def test_bias_goes_from_acne_to_peter_panning():
    """No bias: lit surfaces shadow themselves (acne); a negative bias, more; a moderate one, clean; a huge one, the
    shadows come off their casters (less shadow than the clean frame)."""
    w = (scene.Renderer(SIZE), SM.ShadowMap(256), small_scene())
    zero = _shadowed_share(w, SUN, bias=0.0, slope=0.0)
    wrong_sign = _shadowed_share(w, SUN, bias=-2.0, slope=0.0)
    clean = _shadowed_share(w, SUN, bias=1.0, slope=1.0)
    huge = _shadowed_share(w, SUN, bias=300.0, slope=0.0)
    assert wrong_sign > zero > clean + 0.1, (wrong_sign, zero, clean)
    assert huge < clean, (huge, clean)
    w[1].close(), w[0].close()


def test_pcf_softens_a_coarse_maps_edges():
    r, smap, sc = scene.Renderer(SIZE), SM.ShadowMap(64), small_scene()
    SM.draw_frame(r, smap, sc.everything, sc.everything, sc.camera, SUN, SM.Settings(resolution=64), output=1)
    seen = r.target.read_depth() < 1
    hard = r.read()[..., 0][seen]
    SM.draw_frame(r, smap, sc.everything, sc.everything, sc.camera, SUN, SM.Settings(resolution=64, pcf=5), output=1)
    soft = r.read()[..., 0][seen]
    assert len(np.unique(hard)) == 2 and len(np.unique(soft)) > 10
    smap.close(), r.close()


def test_settings_and_the_map_refuse_bad_values():
    with pytest.raises(ValueError, match="1, 3, 5, 7"):
        SM.Settings(pcf=2)
    with pytest.raises(ValueError, match="resolution"):
        SM.Settings(resolution=0)
    with pytest.raises(ValueError, match="radius"):
        SM.light_view(SUN.vector, (0, 0, 0), 0.0)
    m = SM.ShadowMap(32)
    m.resize(48)
    assert m.read().shape == (48, 48)
    m.close()
    with pytest.raises(RuntimeError, match="closed"):
        m.read()
