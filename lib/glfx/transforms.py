"""4x4 matrices in float64, column vectors (M @ v): perspective, look_at, rotate, translate, scale, planes.

The matrix helpers check their vectors (translate, scale, look_at, plane, mirror: ValueError on NaN) but not every
number: rotate, orbit_eye, normal_matrix, apply and to_screen are pure numpy arithmetic, so a NaN angle or point
gives NaN out (NaN in, NaN out). The constructors that take values from people (scene, target, meshes) refuse them
with the checks below.
"""
from __future__ import annotations

import numpy as np
from .i18n import N_, _


# ---------------------------------------------------------------------------------------------------------------
# The shared value checks: every module refuses bad numbers, vectors, planes and lights with these
# ---------------------------------------------------------------------------------------------------------------
def vector(values, name: str, n: int | None = None) -> np.ndarray:
    """Finite numbers as a float64 vector (of n components when n is given), or ValueError naming the parameter."""
    try:
        a = np.asarray(values, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(_("{name} must be numbers, got {values!r}").format(name=name, values=values)) from None
    if n is not None and a.shape != (n,):
        raise ValueError(_("{name} must have {n} components, got {value}").format(
                             name=name, n=n, value=np.shape(values)))
    if not np.all(np.isfinite(a)):
        raise ValueError(_("{name} must be finite numbers (no NaN or inf), got {value}").format(
                             name=name, value=a.tolist()))
    return a


def _is_number(value) -> bool:
    """A real number of Python or numpy (not a bool, a string or an array)."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


def finite(value, name: str):
    """One finite number, returned as given (an int stays an int); refuses strings, bools, NaN and infinities."""
    if not _is_number(value):
        raise ValueError(_("{name} must be a number, got {value!r}").format(name=name, value=value))
    if not np.isfinite(float(value)):
        raise ValueError(_("{name} must be a finite number, got {value!r}").format(name=name, value=value))
    return value


def number(value, name: str, low=None, high=None) -> float:
    """One finite float, in [low, high] when they are given; ValueError naming the parameter and the valid range
    otherwise (a slider's NaN, a string, a bool, an infinity, a value out of range)."""
    if low is None and high is None:
        return float(finite(value, name))
    ok = _is_number(value) and np.isfinite(float(value)) and (low is None or value >= low) and \
        (high is None or value <= high)
    if ok:
        return float(value)
    if high is None:
        raise ValueError(_("{name} must be a finite number >= {low}, got {value!r}").format(
                             name=name, low=low, value=value))
    if low is None:
        raise ValueError(_("{name} must be a finite number <= {high}, got {value!r}").format(
                             name=name, high=high, value=value))
    raise ValueError(_("{name} must be a number from {low} to {high}, got {value!r}").format(
                         name=name, low=low, high=high, value=value))


def positive(value, name: str) -> float:
    """One finite float greater than 0 (a size, a radius), or ValueError naming the parameter."""
    if _is_number(value) and np.isfinite(float(value)) and value > 0:
        return float(value)
    raise ValueError(_("{name} must be a finite number greater than 0, got {value!r}").format(name=name, value=value))


def whole(value, name: str, low: int, high: int) -> int:
    """A whole number from low to high as an int (5 and 5.0 are, 5.5, '5' and True are not); ValueError otherwise."""
    if _is_number(value) and np.isfinite(float(value)) and float(value).is_integer() and low <= value <= high:
        return int(value)
    raise ValueError(_("{name} must be a whole number from {low} to {high}, got {value!r}").format(
                         name=name, low=low, high=high, value=value))


def boolean(value, name: str) -> bool:
    """An on/off switch: True or False (Python's or numpy's bool) as a bool; 0, 1, 'no' and None are refused."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise ValueError(_("{name} is an on/off switch: True or False, got {value!r}").format(name=name, value=value))


def choice(value, name: str, valid) -> str:
    """One of the valid names (strings, compared as given), or ValueError listing them."""
    if isinstance(value, str) and value in valid:
        return value
    raise ValueError(_("{name} must be one of {valid}, got {value!r}").format(
                         name=name, valid=", ".join(valid), value=value))


def check_plane(p, name: str = N_("plane")) -> np.ndarray:
    """A plane (a, b, c, d) of ax + by + cz + d = 0 as float64; refused unless 4 finite numbers with (a, b, c) != 0."""
    name = _(name)          # "plane" and the callers' names are catalogue messages
    try:
        a = np.asarray(p, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(_("a {name} is 4 numbers (a, b, c, d) for ax + by + cz + d = 0, got {p!r}").format(
                             name=name, p=p)) from None
    if a.shape != (4,):
        raise ValueError(_("a {name} is 4 numbers (a, b, c, d) for ax + by + cz + d = 0, got shape {shape}").format(
                             name=name, shape=a.shape))
    if not np.all(np.isfinite(a)):
        raise ValueError(_("the {name} (a, b, c, d) must be finite numbers (no NaN or inf), got {value}").format(
                             name=name, value=a.tolist()))
    if not np.linalg.norm(a[:3]) > 0:
        raise ValueError(_("the {name}'s normal (a, b, c) must not be the zero vector: {value} is no plane").format(
                             name=name, value=a.tolist()))
    return a


def check_light(light) -> np.ndarray:
    """A light as OpenGL's GL_POSITION (x, y, z, w) in float64: w = 1 a point, w = 0 the direction towards it (not 0).

    Anything with a ``vector`` attribute (a ``glfx.scene.Light``) is read through it.
    """
    light = getattr(light, "vector", light)
    try:
        v = np.asarray(light, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(_("a light is 4 numbers (x, y, z, w), w = 1 a point, w = 0 the direction towards the light; "
                           "got {light!r}").format(light=light)) from None
    if v.shape != (4,):
        raise ValueError(_("a light is 4 numbers (x, y, z, w) (w = 1 a point light, w = 0 a directional light), got "
                           "shape {value}").format(value=np.shape(light)))
    if not np.all(np.isfinite(v)):
        raise ValueError(_("the light (x, y, z, w) must be finite numbers (no NaN or inf), got {value}").format(
                             value=v.tolist()))
    if v[3] == 0 and np.linalg.norm(v[:3]) == 0:
        raise ValueError(_("a directional light (w = 0) needs a non-zero direction (x, y, z) towards the light"))
    return v


def identity() -> np.ndarray:
    """The 4x4 identity (glLoadIdentity)."""
    return np.eye(4)


def translate(x, y=None, z=None) -> np.ndarray:
    """glTranslate(x, y, z) as a matrix."""
    v = vector(x if y is None else (x, y, z), "translation", 3)
    m = np.eye(4)
    m[:3, 3] = v
    return m


def scale(x, y=None, z=None) -> np.ndarray:
    """glScale(x, y, z) as a matrix; scale(1, -1, 1) is the slides' horizontal mirror."""
    v = vector((x, x, x) if y is None and np.ndim(x) == 0 else (x if y is None else (x, y, z)), "scale", 3)
    return np.diag([*v, 1.0])


def rotate(angle_deg, axis=(0.0, 0.0, 1.0)) -> np.ndarray:
    """glRotate(angle, x, y, z): a rotation of angle degrees about an axis, counter-clockwise looking down it.

    The axis is checked; the angle is not: a NaN angle gives a NaN matrix (NaN in, NaN out)."""
    a = vector(axis, "axis", 3)
    n = np.linalg.norm(a)
    if n == 0:
        raise ValueError(_("rotation axis must not be the zero vector"))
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
        raise ValueError(_("need 0 < near < far, got near={near}, far={far}").format(near=near, far=far))
    if not (0 < fovy_deg < 180):
        raise ValueError(_("field of view must be in (0, 180) degrees, got {fovy_deg}").format(fovy_deg=fovy_deg))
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
    e, t, u = vector(eye, "eye", 3), vector(target, "target", 3), vector(up, "up", 3)
    f = t - e
    if np.linalg.norm(f) == 0:
        raise ValueError(_("eye and target must differ"))
    f /= np.linalg.norm(f)
    s = np.cross(f, u)
    if np.linalg.norm(s) < 1e-12:
        raise ValueError(_("up must not be parallel to the viewing direction"))
    s /= np.linalg.norm(s)
    u2 = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u2, -f
    m[:3, 3] = -m[:3, :3] @ e
    return m


def orbit_eye(azimuth_deg, elevation_deg, distance, target=(0.0, 0.0, 0.0)) -> np.ndarray:
    """The eye position on a sphere around target: azimuth about +y from +z, elevation above the xz plane.

    The target is checked; a NaN angle or distance gives a NaN eye (NaN in, NaN out)."""
    az, el = np.radians(float(azimuth_deg)), np.radians(float(elevation_deg))
    d = np.array([np.cos(el) * np.sin(az), np.sin(el), np.cos(el) * np.cos(az)])
    return vector(target, "target", 3) + float(distance) * d


def normal_matrix(m) -> np.ndarray:
    """The 3x3 matrix that carries normals: the inverse transpose of the upper-left 3x3 (NaN in, NaN out)."""
    return np.linalg.inv(np.asarray(m, np.float64)[:3, :3]).T


def apply(m, points) -> np.ndarray:
    """Transform (N, 3) points by a 4x4 matrix, with the division by w (NaN in, NaN out; w = 0 gives inf)."""
    p = np.asarray(points, np.float64)
    h = np.c_[p.reshape(-1, 3), np.ones(p.reshape(-1, 3).shape[0])] @ np.asarray(m, np.float64).T
    return (h[:, :3] / h[:, 3:4]).reshape(p.shape)


def plane(normal, point=(0.0, 0.0, 0.0)) -> np.ndarray:
    """The plane (a, b, c, d) through point with the given normal, normalised so that |(a, b, c)| = 1."""
    n = vector(normal, "normal", 3)
    length = np.linalg.norm(n)
    if length == 0:
        raise ValueError(_("a plane's normal must not be the zero vector"))
    n = n / length
    return np.array([*n, -float(n @ vector(point, "point", 3))])


def side_of(plane, point) -> float:
    """Which side of the plane a point is on: the signed a*x + b*y + c*z + d (> 0 the normal's side, 0 on it)."""
    p = check_plane(plane)
    x = vector(point, _("point (x, y, z)"), 3)
    return float(p[:3] @ x + p[3])


def mirror(plane) -> np.ndarray:
    """The 4x4 symmetry across the plane ax + by + cz + d = 0 (any plane, normalised or not)."""
    p = check_plane(plane, _("mirror plane"))
    n, d = p[:3], p[3]
    k = 2.0 / float(n @ n)
    m = np.eye(4)
    m[:3, :3] -= k * np.outer(n, n)  # p' = p - 2 (n.p + d) / |n|^2 n
    m[:3, 3] = -k * d * n
    return m


def planar_projection(plane, light) -> np.ndarray:
    """(n.L) I - L n^T: points projected onto the plane n from the light L (GL_POSITION), unscaled (w may be < 0)."""
    n, L = check_plane(plane), check_light(light)
    # the diagonal summed term by term, as the slide writes it (so w = 0 gives its matrix P to the last bit)
    m = -np.outer(L, n)
    for i in range(4):
        m[i, i] = sum(n[j] * L[j] for j in range(4) if j != i)
    return m


def to_screen(points, camera, size) -> tuple[np.ndarray, np.ndarray]:
    """(pixel coordinates (N, 2) top-down, x right and y down, pixel centres at .5; clip-space w (N,)) of world points.

    camera: anything with view() and projection(aspect) (a glfx.scene.Camera); size: (width, height) in pixels.
    A NaN point gives NaN pixel coordinates (NaN in, NaN out).
    """
    w_px, h_px = int(size[0]), int(size[1])
    m = camera.projection(w_px / h_px) @ camera.view()
    p = np.asarray(points, np.float64).reshape(-1, 3)
    c = np.c_[p, np.ones(len(p))] @ m.T
    with np.errstate(divide="ignore", invalid="ignore"):
        ndc = c[:, :2] / c[:, 3:4]
    px = np.c_[(ndc[:, 0] + 1) * 0.5 * w_px, (1 - ndc[:, 1]) * 0.5 * h_px]
    return px, c[:, 3]


def to_gl(m) -> bytes:
    """A matrix as float32 column-major bytes, the layout GLSL uniforms expect."""
    return np.ascontiguousarray(np.asarray(m, np.float64).T, dtype=np.float32).tobytes()



def infinite_perspective(fovy_deg, aspect, near, epsilon: float = 0.0) -> np.ndarray:
    """gluPerspective with the far plane at infinity (Everitt and Kilgard 2002): points at w = 0 are not clipped.

    The limit of perspective() as far grows without bound. epsilon > 0 (about 2**-22) maps the points at infinity
    to z_ndc = 1 - epsilon instead of exactly 1, so rounding never pushes them past the far plane.
    """
    if not near > 0:
        raise ValueError(_("need near > 0 for a projection, got near={near}").format(near=near))
    if not (0 < fovy_deg < 180):
        raise ValueError(_("field of view must be in (0, 180) degrees, got {fovy_deg}").format(fovy_deg=fovy_deg))
    if not 0 <= epsilon < 1:
        raise ValueError(_("epsilon must lie in [0, 1), got {epsilon}").format(epsilon=epsilon))
    f = 1.0 / np.tan(np.radians(fovy_deg) / 2)
    m = np.zeros((4, 4))
    m[0, 0] = f / aspect
    m[1, 1] = f
    m[2, 2] = epsilon - 1.0
    m[2, 3] = (epsilon - 2.0) * near
    m[3, 2] = -1.0
    return m


def orthographic(left, right, bottom, top, near, far) -> np.ndarray:
    """glOrtho: the box [left, right] x [bottom, top] x [-near, -far] of eye space onto the cube [-1, 1]^3."""
    box = vector((left, right, bottom, top, near, far), _("glOrtho's box (left, right, bottom, top, near, far)"), 6)
    l, r, b, t, n, f = box
    if not (l < r and b < t and n < f):
        raise ValueError(_("glOrtho needs left < right, bottom < top and near < far, got {box}").format(
            box=box.tolist()))
    m = np.eye(4)
    m[0, 0], m[1, 1], m[2, 2] = 2 / (r - l), 2 / (t - b), -2 / (f - n)
    m[:3, 3] = -(r + l) / (r - l), -(t + b) / (t - b), -(f + n) / (f - n)
    return m
