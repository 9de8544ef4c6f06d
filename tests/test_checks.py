"""The shared checks and plane math of glfx.transforms, which scene, the chapters and the viewer all use."""
import numpy as np
import pytest

from glfx import reflections, scene, shadows, stencil, transforms as T


@pytest.mark.parametrize("bad, words", [
    ("1.5", "must be a number"), (True, "must be a number"), (None, "must be a number"),
    (float("nan"), "must be a finite number"), (float("inf"), "must be a finite number"),
    (np.float64("-inf"), "must be a finite number"),
])
def test_finite_refuses_what_is_not_a_finite_number(bad, words):
    with pytest.raises(ValueError, match=f"density {words}"):
        T.finite(bad, "density")


def test_finite_keeps_the_type_and_number_gives_a_float():
    assert type(T.finite(3, "n")) is int and type(T.finite(np.int64(3), "n")) is np.int64
    assert T.number(3, "n") == 3.0 and type(T.number(3, "n")) is float


@pytest.mark.parametrize("plane, words", [
    ((0, 1, 0), "4 numbers"), ("floor", "4 numbers"), ((0, np.nan, 0, 0), "finite"), ((0, 0, 0, 2), "zero vector"),
])
def test_one_plane_check_for_every_module(plane, words):
    for check in (T.check_plane, reflections.reflection_matrix, lambda p: shadows.shadow_matrix(p, (0, -1, 0, 0)),
                  lambda p: scene.RenderState(clip_plane=p)):
        with pytest.raises(ValueError, match=words):
            check(plane)


@pytest.mark.parametrize("light, words", [
    ((0, -1, 0), "4 numbers"), ((0, 0, 0, 0), "non-zero direction"), ((0, np.inf, 0, 1), "finite"),
])
def test_one_light_check_for_every_module(light, words):
    for check in (T.check_light, scene.Light, lambda v: shadows.shadow_matrix((0, 1, 0, 0), v)):
        with pytest.raises(ValueError, match=words):
            check(light)
    assert np.array_equal(T.check_light(scene.Light((1, 2, 3, 1))), [1, 2, 3, 1]), "a Light is read by its vector"


def test_mirror_and_planar_projection_are_the_pinned_matrices():
    rng = np.random.default_rng(5)
    for _ in range(20):
        plane = np.r_[rng.normal(size=3), rng.normal()]
        light = np.r_[rng.normal(size=3), rng.integers(0, 2)]
        m = T.mirror(plane)
        assert np.array_equal(m, reflections.reflection_matrix(plane))
        p = rng.normal(size=(5, 3))
        q = T.apply(m, p)
        n = plane[:3] / np.linalg.norm(plane[:3])
        assert np.allclose((p + q) / 2 @ plane[:3] + plane[3], 0), "the midpoint lies on the mirror"
        assert np.allclose(np.cross(q - p, n), 0), "along the normal"
        raw = T.planar_projection(plane, light)
        assert np.array_equal(raw, shadows.raw_shadow_matrix(plane, light))
        assert np.array_equal(np.abs(shadows.shadow_matrix(plane, light)), np.abs(raw))
    assert np.array_equal(stencil.mirror_y(), T.scale(1, -1, 1))
    d = np.array([0.6, 1.0, 0.4])                          # towards the sun
    assert np.allclose(stencil.planar_shadow_y(d), shadows.shadow_matrix((0, 1, 0, 0), (*d, 0)) / d[1])


def test_to_screen_puts_the_look_at_point_in_the_middle():
    cam = scene.Camera(eye=(1.0, 2.0, 5.0), target=(0.2, 0.3, 0.0))
    px, w = T.to_screen([cam.target, cam.eye + (cam.eye - np.asarray(cam.target))], cam, (200, 100))
    assert np.allclose(px[0], (100, 50)) and w[0] > 0
    assert w[1] < 0, "a point behind the eye has w < 0"
