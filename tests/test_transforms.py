import numpy as np
import pytest

from glfx import transforms as T


def test_translate_scale_known():
    assert np.array_equal(T.translate(1, 2, 3) @ [0, 0, 0, 1], [1, 2, 3, 1])
    assert np.array_equal(T.scale(1, -1, 1), np.diag([1, -1, 1, 1]))
    assert np.array_equal(T.scale(2), np.diag([2, 2, 2, 1]))


def test_rotate_quarter_turns():
    assert np.allclose(T.rotate(90, (0, 0, 1)) @ [1, 0, 0, 1], [0, 1, 0, 1])
    assert np.allclose(T.rotate(90, (1, 0, 0)) @ [0, 1, 0, 1], [0, 0, 1, 1])
    assert np.allclose(T.rotate(90, (0, 1, 0)) @ [0, 0, 1, 1], [1, 0, 0, 1])
    r = T.rotate(37, (1, 2, 3))
    assert np.allclose(r[:3, :3] @ r[:3, :3].T, np.eye(3)) and np.isclose(np.linalg.det(r), 1)


def test_perspective_matches_glu():
    m = T.perspective(90, 2.0, 1.0, 3.0)
    expected = np.array([[0.5, 0, 0, 0], [0, 1, 0, 0], [0, 0, -2, -3], [0, 0, -1, 0]])
    assert np.allclose(m, expected)
    near = m @ [0, 0, -1, 1]
    far = m @ [0, 0, -3, 1]
    assert np.isclose(near[2] / near[3], -1) and np.isclose(far[2] / far[3], 1)


def test_look_at_puts_target_on_minus_z():
    v = T.look_at((1, 2, 3), (1, 2, -2))
    assert np.allclose(v @ [1, 2, 3, 1], [0, 0, 0, 1])
    assert np.allclose(v @ [1, 2, -2, 1], [0, 0, -5, 1])
    v = T.look_at((0, 5, 0.0), (0, 0, 0), up=(0, 0, -1))
    assert np.allclose(v @ [0, 0, 0, 1], [0, 0, -5, 1])


def test_orbit_eye_and_normal_matrix():
    assert np.allclose(T.orbit_eye(0, 0, 2), [0, 0, 2])
    assert np.allclose(T.orbit_eye(90, 0, 2), [2, 0, 0])
    assert np.allclose(T.orbit_eye(0, 90, 2), [0, 2, 0])
    n = T.normal_matrix(T.scale(2, 1, 1))
    assert np.allclose(n, np.diag([0.5, 1, 1]))


def test_plane_and_apply():
    p = T.plane((0, 2, 0), (0, 3, 0))
    assert np.allclose(p, [0, 1, 0, -3])
    pts = T.apply(T.translate(1, 0, 0), [[0, 0, 0], [1, 1, 1]])
    assert np.allclose(pts, [[1, 0, 0], [2, 1, 1]])


def test_to_gl_is_column_major():
    m = T.translate(1, 2, 3)
    floats = np.frombuffer(T.to_gl(m), np.float32)
    assert np.allclose(floats[12:15], [1, 2, 3])


@pytest.mark.parametrize("call", [
    lambda: T.rotate(10, (0, 0, 0)),
    lambda: T.perspective(45, 1, 0, 10),
    lambda: T.look_at((0, 0, 0), (0, 0, 0)),
    lambda: T.look_at((0, 0, 0), (0, 1, 0), up=(0, 1, 0)),
    lambda: T.plane((0, 0, 0)),
    lambda: T.check_plane((0, 0, 0, 1)),
    lambda: T.translate(np.nan, 0, 0),
    lambda: T.side_of((0, 1, 0), (0, 0, 0)),
    lambda: T.side_of((0, 1, 0, 0), (0, 0)),
    lambda: T.side_of((0, 1, 0, 0), (0, np.inf, 0)),
])
def test_bad_input_raises(call):
    with pytest.raises(ValueError):
        call()


def test_side_of_signs_and_scale():
    floor = (0, 1, 0, 0)
    assert T.side_of(floor, (3, 2, -1)) == 2.0              # above the floor: the normal's side
    assert T.side_of(floor, (3, -0.5, -1)) == -0.5          # below it
    assert T.side_of(floor, (7, 0, 7)) == 0.0               # on it
    wall = (0, 0, 2, 2.8)                                   # 2z + 2.8 = 0: the wall z = -1.4, not normalised
    assert T.side_of(wall, (0, 0, 0)) == 2.8
    assert np.isclose(T.side_of(wall, (0, 5, -2)), -1.2)
    for _ in range(20):                                     # against the formula, written out
        rng = np.random.default_rng(_)
        p, x = rng.normal(size=4), rng.normal(size=3)
        assert np.isclose(T.side_of(p, x), p[0] * x[0] + p[1] * x[1] + p[2] * x[2] + p[3])
