"""4x4 matrices in float64, column vectors (M @ v): perspective, look_at, rotate, translate, scale, planes."""
from __future__ import annotations

import numpy as np


def _vec(v, n, name):
    a = np.asarray(v, dtype=np.float64).reshape(-1)
    if a.shape != (n,):
        raise ValueError(f"{name} must have {n} components, got {np.shape(v)}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {a.tolist()}")
    return a


def number(value, name: str) -> float:
    """One finite float, or ValueError naming the parameter (a slider's NaN, a string, an infinity)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not np.isfinite(v):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return v


def identity() -> np.ndarray:
    """The 4x4 identity (glLoadIdentity)."""
    return np.eye(4)


def translate(x, y=None, z=None) -> np.ndarray:
    """glTranslate(x, y, z) as a matrix."""
    v = _vec(x if y is None else (x, y, z), 3, "translation")
    m = np.eye(4)
    m[:3, 3] = v
    return m


def scale(x, y=None, z=None) -> np.ndarray:
    """glScale(x, y, z) as a matrix; scale(1, -1, 1) is the slides' horizontal mirror."""
    v = _vec((x, x, x) if y is None and np.ndim(x) == 0 else (x if y is None else (x, y, z)), 3, "scale")
    return np.diag([*v, 1.0])


def rotate(angle_deg, axis=(0.0, 0.0, 1.0)) -> np.ndarray:
    """glRotate(angle, x, y, z): a rotation of angle degrees about an axis, counter-clockwise looking down it."""
    a = _vec(axis, 3, "axis")
    n = np.linalg.norm(a)
    if n == 0:
        raise ValueError("rotation axis must not be the zero vector")
    x, y, z = a / n
    t = np.radians(float(angle_deg))
    c, s, k = np.cos(t), np.sin(t), 1 - np.cos(t)
    m = np.eye(4)
    m[:3, :3] = [
        [x * x * k + c, x * y * k - z * s, x * z * k + y * s],
        [y * x * k + z * s, y * y * k + c, y * z * k - x * s],
        [z * x * k - y * s, z * y * k + x * s, z * z * k + c],
    ]
    return m


def perspective(fovy_deg, aspect, near, far) -> np.ndarray:
    """gluPerspective: vertical field of view in degrees, aspect = width / height, near and far > 0."""
    if not (0 < near < far):
        raise ValueError(f"need 0 < near < far, got near={near}, far={far}")
    if not (0 < fovy_deg < 180):
        raise ValueError(f"field of view must be in (0, 180) degrees, got {fovy_deg}")
    f = 1.0 / np.tan(np.radians(fovy_deg) / 2)
    m = np.zeros((4, 4))
    m[0, 0] = f / aspect
    m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def look_at(eye, target, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    """gluLookAt: the view matrix of a camera at eye looking at target."""
    e, t, u = _vec(eye, 3, "eye"), _vec(target, 3, "target"), _vec(up, 3, "up")
    f = t - e
    if np.linalg.norm(f) == 0:
        raise ValueError("eye and target must differ")
    f /= np.linalg.norm(f)
    s = np.cross(f, u)
    if np.linalg.norm(s) < 1e-12:
        raise ValueError("up must not be parallel to the viewing direction")
    s /= np.linalg.norm(s)
    u2 = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u2, -f
    m[:3, 3] = -m[:3, :3] @ e
    return m


def orbit_eye(azimuth_deg, elevation_deg, distance, target=(0.0, 0.0, 0.0)) -> np.ndarray:
    """The eye position on a sphere around target: azimuth about +y from +z, elevation above the xz plane."""
    az, el = np.radians(float(azimuth_deg)), np.radians(float(elevation_deg))
    d = np.array([np.cos(el) * np.sin(az), np.sin(el), np.cos(el) * np.cos(az)])
    return _vec(target, 3, "target") + float(distance) * d


def normal_matrix(m) -> np.ndarray:
    """The 3x3 matrix that carries normals: the inverse transpose of the upper-left 3x3."""
    return np.linalg.inv(np.asarray(m, np.float64)[:3, :3]).T


def apply(m, points) -> np.ndarray:
    """Transform (N, 3) points by a 4x4 matrix, with the division by w."""
    p = np.asarray(points, np.float64)
    h = np.c_[p.reshape(-1, 3), np.ones(p.reshape(-1, 3).shape[0])] @ np.asarray(m, np.float64).T
    return (h[:, :3] / h[:, 3:4]).reshape(p.shape)


def plane(normal, point=(0.0, 0.0, 0.0)) -> np.ndarray:
    """The plane (a, b, c, d) through point with the given normal, normalised so that |(a, b, c)| = 1."""
    n = _vec(normal, 3, "normal")
    length = np.linalg.norm(n)
    if length == 0:
        raise ValueError("a plane's normal must not be the zero vector")
    n = n / length
    return np.array([*n, -float(n @ _vec(point, 3, "point"))])


def check_plane(p) -> np.ndarray:
    """A plane (a, b, c, d) as float64, refused if not finite or if its normal (a, b, c) is zero."""
    p = _vec(p, 4, "plane (a, b, c, d)")
    if np.linalg.norm(p[:3]) == 0:
        raise ValueError("the plane's normal (a, b, c) must not be the zero vector")
    return p


def to_gl(m) -> bytes:
    """A matrix as float32 column-major bytes, the layout GLSL uniforms expect."""
    return np.ascontiguousarray(np.asarray(m, np.float64).T, dtype=np.float32).tobytes()
