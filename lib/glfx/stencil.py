"""The stencil buffer: glEnable(GL_STENCIL_TEST), glStencilFunc, glStencilOp, glStencilMask, glClearStencil.

moderngl has no stencil API, so this module sets the state through PyOpenGL on moderngl's context.
``state(...)`` is a context manager: it applies a stencil configuration and, on exit, restores exactly what
it found, so a pass cannot leak its stencil settings into the next one.

The slides' two settings also exist as a numpy reference: ``stencil_test(func, ref, mask, value)`` and
``stencil_op(op, value, ref, bits=8, writemask=0xFF)``; ``simulate`` predicts a whole draw from coverage masks
and depth results. ``stencil_image`` shows the buffer as a picture; ``Scenario`` runs the slides' five steps
(floor, reflections, floor, shadows, objects) and ``Explorer`` is chapter 05's interactive figure.
"""
from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from . import enums, rawgl
from .figures import RendererFigure
from .switches import Switches

BITS = 8  # the depth-stencil attachment of glfx.target is DEPTH24_STENCIL8
FACES = ("FRONT_AND_BACK", "FRONT", "BACK")


def _check_int(name, v, lo, hi):
    if isinstance(v, bool) or not float(v).is_integer():
        raise ValueError(f"stencil {name} must be an integer in [{lo}, {hi}], got {v!r}")
    v = int(v)
    if not lo <= v <= hi:
        raise ValueError(f"stencil {name} must be in [{lo}, {hi}] for an {BITS}-bit stencil buffer, got {v}")
    return v


@dataclass(frozen=True)
class Face:
    """The stencil state of one face: glStencilFuncSeparate, glStencilOpSeparate, glStencilMaskSeparate."""

    func: str = "ALWAYS"
    ref: int = 0
    mask: int = 0xFF
    fail: str = "KEEP"
    zfail: str = "KEEP"
    zpass: str = "KEEP"
    writemask: int = 0xFF

    def __post_init__(self):
        object.__setattr__(self, "func", enums.canonical("compare function", self.func))
        for op in ("fail", "zfail", "zpass"):
            object.__setattr__(self, op, enums.canonical("stencil operation", getattr(self, op)))
        top = (1 << BITS) - 1
        object.__setattr__(self, "ref", _check_int("reference", self.ref, 0, top))
        object.__setattr__(self, "mask", _check_int("mask", self.mask, 0, 0xFFFFFFFF) & 0xFFFFFFFF)
        object.__setattr__(self, "writemask", _check_int("write mask", self.writemask, 0, 0xFFFFFFFF) & 0xFFFFFFFF)


_INT = None


def _get_int(gl, e) -> int:
    """glGetIntegerv through PyOpenGL's raw binding (no wrapper: state() is called several times a frame)."""
    global _INT
    if _INT is None:
        import ctypes

        from OpenGL.raw.GL.VERSION.GL_1_0 import glGetIntegerv as raw

        _INT = (raw, (ctypes.c_int * 16)())
    raw, buf = _INT
    raw(e, buf)
    return int(buf[0])


def _read_face(gl, back: bool) -> Face:
    g = lambda e: _get_int(gl, e)  # noqa: E731
    pre = "GL_STENCIL_BACK_" if back else "GL_STENCIL_"
    get = lambda name: g(getattr(gl, pre + name))  # noqa: E731
    names = {v: k for k, v in enums.COMPARE_FUNCS.items()}
    ops = {v: k for k, v in enums.STENCIL_OPS.items()}
    face = Face(
        func=names[get("FUNC")], ref=min(get("REF"), (1 << BITS) - 1), mask=get("VALUE_MASK") & 0xFFFFFFFF,
        fail=ops[get("FAIL")], zfail=ops[get("PASS_DEPTH_FAIL")], zpass=ops[get("PASS_DEPTH_PASS")],
        writemask=get("WRITEMASK") & 0xFFFFFFFF,
    )
    return face


def current() -> dict:
    """The stencil state OpenGL holds now: enabled, front and back faces, clear value."""
    gl = rawgl.GL()
    return {
        "enabled": bool(gl.glIsEnabled(gl.GL_STENCIL_TEST)),
        "front": _read_face(gl, back=False),
        "back": _read_face(gl, back=True),
        "clear": _get_int(gl, gl.GL_STENCIL_CLEAR_VALUE),
    }


def _apply_face(gl, side, f: Face) -> None:
    gl.glStencilFuncSeparate(side, enums.value("compare function", f.func), f.ref, f.mask)
    gl.glStencilOpSeparate(side, enums.value("stencil operation", f.fail),
                           enums.value("stencil operation", f.zfail), enums.value("stencil operation", f.zpass))
    gl.glStencilMaskSeparate(side, f.writemask)


def apply(enabled: bool, front: Face, back: Face | None = None, clear: int | None = None) -> None:
    """Set the whole stencil state: on/off, front face, back face (default: as front), clear value."""
    gl = rawgl.GL()
    (gl.glEnable if enabled else gl.glDisable)(gl.GL_STENCIL_TEST)
    _apply_face(gl, gl.GL_FRONT, front)
    _apply_face(gl, gl.GL_BACK, back or front)
    if clear is not None:
        gl.glClearStencil(_check_int("clear value", clear, 0, (1 << BITS) - 1))


@contextmanager
def state(func="ALWAYS", ref=0, mask=0xFF, fail="KEEP", zfail="KEEP", zpass="KEEP", *, writemask=0xFF,
          enabled: bool = True, back: Face | None = None):
    """with stencil.state("EQUAL", 1, zpass="KEEP"): draw ...  -- glStencilFunc + glStencilOp, restored on exit."""
    front = Face(func, ref, mask, fail, zfail, zpass, writemask)
    saved = current()
    apply(enabled, front, back)
    try:
        yield front
    finally:
        apply(saved["enabled"], saved["front"], saved["back"], saved["clear"])


def disabled():
    """with stencil.disabled(): draw ...  -- glDisable(GL_STENCIL_TEST) for the block."""
    return state(enabled=False)


def clear(target, value: int = 0) -> None:
    """glClearStencil(value); glClear(GL_STENCIL_BUFFER_BIT) on a Target."""
    target.clear_stencil(_check_int("clear value", value, 0, (1 << BITS) - 1))


# ---------------------------------------------------------------------------------------------------------------
# The slide's two functions as a numpy reference: the stencil test and the stencil operation
# ---------------------------------------------------------------------------------------------------------------
FUNCTIONS = ("NEVER", "LESS", "LEQUAL", "GREATER", "GEQUAL", "EQUAL", "NOTEQUAL", "ALWAYS")
OPERATIONS = ("KEEP", "ZERO", "REPLACE", "INCR", "DECR", "INVERT", "INCR_WRAP", "DECR_WRAP")
MAX_BITS = 32

_COMPARE = {
    "NEVER": lambda r, v: np.zeros(np.broadcast(r, v).shape, bool),
    "LESS": np.less, "LEQUAL": np.less_equal, "GREATER": np.greater, "GEQUAL": np.greater_equal,
    "EQUAL": np.equal, "NOTEQUAL": np.not_equal,
    "ALWAYS": lambda r, v: np.ones(np.broadcast(r, v).shape, bool),
}


class _AllBits(int):
    """The default write mask: every bit of the buffer (0xFF for the 8-bit buffer; all ones as in OpenGL)."""

    def __repr__(self):
        return "0xFF"


ALL_BITS = _AllBits(0xFF)


def _check_bits(bits) -> int:
    if isinstance(bits, bool) or not isinstance(bits, (int, np.integer)) or not 1 <= int(bits) <= MAX_BITS:
        raise ValueError(f"stencil bits must be an integer from 1 to {MAX_BITS}, got {bits!r}")
    return int(bits)


def _ints(name, v, lo, hi, bits=None) -> np.ndarray:
    """v as an int64 array, refused unless every element is an integer in [lo, hi]."""
    a = np.asarray(v)
    if a.dtype == bool or a.dtype.kind not in "iuf":
        raise ValueError(f"stencil {name} must be integers in [{lo}, {hi}], got {v!r}")
    if a.dtype.kind == "f" and (not np.all(np.isfinite(a)) or not np.all(a == np.floor(a))):
        raise ValueError(f"stencil {name} must be whole numbers in [{lo}, {hi}], got {v!r}")
    if a.size and (np.min(a) < lo or np.max(a) > hi):
        where = f" for a stencil buffer of {bits} bits" if bits else ""
        bad = a[(a < lo) | (a > hi)].reshape(-1)[0]
        raise ValueError(f"stencil {name} must be in [{lo}, {hi}]{where}, got {bad!r}")
    return a.astype(np.int64)


def _dtype(bits: int):
    return np.uint8 if bits <= 8 else np.uint16 if bits <= 16 else np.uint32


def stencil_test(func, ref, mask, value, *, bits: int = BITS) -> np.ndarray:
    """glStencilFunc(func, ref, mask): does (ref & mask) func (value & mask) pass? A bool array per value."""
    func = enums.canonical("compare function", func)
    bits = _check_bits(bits)
    top = (1 << bits) - 1
    r = _ints("reference", ref, 0, top, bits)
    m = _ints("mask", mask, 0, 0xFFFFFFFF)
    v = _ints("value", value, 0, top, bits)
    return np.asarray(_COMPARE[func](r & m, v & m), dtype=bool)


def stencil_op(op, value, ref, *, bits: int = BITS, writemask=ALL_BITS) -> np.ndarray:
    """glStencilOp's action on a stencil value, through glStencilMask: (old & ~writemask) | (result & writemask).

    INCR/DECR saturate at 0 and 2**bits - 1, the _WRAP forms wrap around, INVERT flips every bit. The default
    write mask is every bit of the buffer (0xFF for the 8-bit buffer, as OpenGL's all-ones default); an explicit
    writemask is used as given. The result has the smallest unsigned dtype holding `bits` bits.
    """
    op = enums.canonical("stencil operation", op)
    bits = _check_bits(bits)
    top = (1 << bits) - 1
    v = _ints("value", value, 0, top, bits)
    r = _ints("reference", ref, 0, top, bits)
    wm = top if writemask is ALL_BITS else _ints("write mask", writemask, 0, 0xFFFFFFFF)
    if op == "KEEP":
        res = v
    elif op == "ZERO":
        res = np.zeros_like(v)
    elif op == "REPLACE":
        res = np.broadcast_to(r, np.broadcast(v, r).shape)
    elif op == "INCR":
        res = np.minimum(v + 1, top)
    elif op == "DECR":
        res = np.maximum(v - 1, 0)
    elif op == "INVERT":
        res = ~v & top
    elif op == "INCR_WRAP":
        res = (v + 1) & top
    else:  # DECR_WRAP
        res = (v - 1) & top
    new = ((v & ~wm) | (res & wm)) & top
    return np.asarray(new, dtype=_dtype(bits))


def simulate(stencil, coverage, front: Face, *, depth_pass=True, back: Face | None = None, front_facing=True,
             enabled: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """One draw predicted in numpy: (stencil buffer after it, pixels whose colour is written).

    stencil: the buffer before (H, W); coverage: bool (H, W), the pixels the primitive covers; depth_pass:
    the depth test's verdict (bool or (H, W)); front_facing: bool or (H, W), which Face applies. For
    overlapping primitives of one draw, call once per layer in drawing order.
    """
    s = _ints("buffer", stencil, 0, (1 << BITS) - 1, BITS)
    cov = np.asarray(coverage, bool)
    dp = np.broadcast_to(np.asarray(depth_pass, bool), cov.shape)
    if not enabled:  # no test, no update
        return s.astype(np.uint8), cov & dp
    ff = np.broadcast_to(np.asarray(front_facing, bool), cov.shape)
    back = back or front
    out = s.copy()
    drawn = np.zeros(cov.shape, bool)
    for face, sel in ((front, ff), (back, ~ff)):
        passed = stencil_test(face.func, face.ref, face.mask, s)
        new = s.copy()
        for op, where in ((face.fail, ~passed), (face.zfail, passed & ~dp), (face.zpass, passed & dp)):
            new = np.where(where, stencil_op(op, s, face.ref, writemask=face.writemask), new)
        here = cov & sel
        out = np.where(here, new, out)
        drawn |= here & passed & dp
    return out.astype(np.uint8), drawn


# ---------------------------------------------------------------------------------------------------------------
# The GL side: bit count, two-sided state
# ---------------------------------------------------------------------------------------------------------------
def stencil_bits(target=None) -> int:
    """How many stencil bits the framebuffer has (what GLX_STENCIL_SIZE / GLUT_STENCIL asked for)."""
    gl = rawgl.GL()
    if target is not None:
        target.use()
    return int(gl.glGetFramebufferAttachmentParameteriv(gl.GL_FRAMEBUFFER, gl.GL_DEPTH_STENCIL_ATTACHMENT,
                                                        gl.GL_FRAMEBUFFER_ATTACHMENT_STENCIL_SIZE))


@contextmanager
def two_sided(front: Face, back: Face, *, enabled: bool = True):
    """with stencil.two_sided(Face(...), Face(...)): separate state for front and back faces, restored on exit."""
    if not isinstance(front, Face) or not isinstance(back, Face):
        raise ValueError("two_sided needs two stencil.Face objects (front, back)")
    saved = current()
    apply(enabled, front, back)
    try:
        yield front, back
    finally:
        apply(saved["enabled"], saved["front"], saved["back"], saved["clear"])


# ---------------------------------------------------------------------------------------------------------------
# The stencil buffer as an image
# ---------------------------------------------------------------------------------------------------------------
EMPTY_RGB = (38, 38, 46)  # value 0: "nothing written here"


_PALETTES: dict = {}


def palette(vmax: int, cmap: str = "viridis") -> np.ndarray:
    """(vmax + 1, 4) uint8 colours: 0 a dark grey, 1 .. vmax along a matplotlib colour map."""
    vmax = int(_ints("vmax", vmax, 1, 0xFFFFFFFF)[()])
    key = (vmax, cmap)
    if key not in _PALETTES:
        from matplotlib import colormaps

        try:
            cm = colormaps[cmap]
        except KeyError:
            raise ValueError(f"unknown colour map {cmap!r}; try viridis, magma, plasma, turbo") from None
        t = np.linspace(0.25, 1.0, vmax) if vmax > 1 else np.array([1.0])
        rgba = np.vstack([[*(np.array(EMPTY_RGB) / 255), 1.0], cm(t)])
        if len(_PALETTES) > 64:
            _PALETTES.clear()
        _PALETTES[key] = (rgba * 255).round().astype(np.uint8)
    return _PALETTES[key].copy()


def stencil_image(values, *, vmax: int | None = None, cmap: str = "viridis") -> np.ndarray:
    """The stencil buffer (H, W) as an (H, W, 4) uint8 image: one colour per integer, 0 dark, vmax brightest."""
    v = np.asarray(values)
    if v.ndim != 2:
        raise ValueError(f"a stencil buffer is a 2-D array (H, W), got shape {v.shape}")
    if v.dtype != np.uint8:
        v = _ints("buffer", v, 0, 0xFFFFFFFF)
    if vmax is None:
        vmax = max(int(v.max(initial=0)), 1)
    pal = palette(vmax, cmap)
    if v.dtype == np.uint8:  # a 256-entry table looked up as one 32-bit word a pixel
        table = np.empty((256, 4), np.uint8)
        table[: vmax + 1] = pal[:256]
        table[vmax + 1:] = pal[-1]
        return np.ascontiguousarray(table).view(np.uint32).reshape(256)[v].view(np.uint8).reshape(*v.shape, 4)
    return pal[np.minimum(v, vmax)]


def stencil_legend(ax, vmax: int, *, cmap: str = "viridis", label: str = "stencil value", ticks=None):
    """A matplotlib colour bar beside ax with one step per stencil value 0 .. vmax (matches stencil_image)."""
    import matplotlib.pyplot as plt
    from matplotlib.colors import BoundaryNorm, ListedColormap

    pal = palette(vmax, cmap) / 255
    norm = BoundaryNorm(np.arange(-0.5, vmax + 1.5), vmax + 1)
    sm = plt.cm.ScalarMappable(norm=norm, cmap=ListedColormap(pal))
    if ticks is None:
        ticks = range(vmax + 1) if vmax <= 16 else np.linspace(0, vmax, 9).round().astype(int)
    bar = ax.figure.colorbar(sm, ax=ax, ticks=list(ticks), fraction=0.046, pad=0.04)
    bar.set_label(label)
    return bar


def depth_image(depth) -> np.ndarray:
    """The depth buffer (H, W) in [0, 1] as an (H, W, 4) grey image: near bright, far dark, cleared (1.0) black."""
    d = np.asarray(depth, np.float64)
    if d.ndim != 2:
        raise ValueError(f"a depth buffer is a 2-D array (H, W), got shape {d.shape}")
    drawn = d < 1.0
    g = np.zeros(d.shape)
    if drawn.any():
        lo, hi = d[drawn].min(), d[drawn].max()
        g[drawn] = 1.0 - 0.8 * (d[drawn] - lo) / max(hi - lo, 1e-12)
    g8 = (g * 255).round().astype(np.uint8)
    return np.dstack([g8, g8, g8, np.full(d.shape, 255, np.uint8)])


def side_by_side(*images, gap: int = 4) -> np.ndarray:
    """Images of one height joined left to right with a gap, as one (H, W, 4) uint8 frame."""
    h = images[0].shape[0]
    if any(im.shape[0] != h for im in images):
        raise ValueError(f"side_by_side needs images of one height, got {[im.shape for im in images]}")
    sep = np.full((h, gap, 4), 255, np.uint8)
    parts = []
    for i, im in enumerate(images):
        parts += ([sep] if i else []) + [np.asarray(im, np.uint8)]
    return np.hstack(parts)


def snapshot(renderer) -> dict:
    """The three buffers now: colour (H, W, 4), depth (H, W) and stencil (H, W)."""
    t = renderer.target
    return {"color": t.read(), "depth": t.read_depth(), "stencil": t.read_stencil()}


def show_buffers(color, depth, stencil, *, title: str | None = None, vmax: int | None = None, axes=None):
    """Colour, depth and stencil buffers side by side with matplotlib (the stencil with its legend)."""
    import matplotlib.pyplot as plt

    if axes is None:
        fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    else:
        fig = axes[0].figure
    s = np.asarray(stencil)
    vmax = vmax or max(int(s.max(initial=0)), 1)
    shown = np.array(color, np.uint8, copy=True)
    shown[..., 3] = 255  # the screen shows colour, not the buffer's alpha
    for ax, img, name in zip(axes, (shown, depth_image(depth), stencil_image(s, vmax=vmax)),
                             ("colour", "depth", "stencil")):
        ax.imshow(img)
        ax.set_title(name)
        ax.set_xticks([])
        ax.set_yticks([])
    stencil_legend(axes[2], vmax)
    if title:
        fig.suptitle(title)
    return fig


# ---------------------------------------------------------------------------------------------------------------
# Drawing helpers: objects placed in window pixels, the slides' scenario, the explorer figure
# ---------------------------------------------------------------------------------------------------------------
def screen_rect(x0, y0, x1, y1, size, camera, *, z: float = 0.0, back_facing: bool = False, material=None,
                texture=None, alpha_test: float = 0.0, name: str = "rect"):
    """A quad covering the window pixels [x0, x1) x [y0, y1) (top-down rows) at depth z in [-1, 1] (NDC).

    Its model matrix undoes the camera (inverse of projection @ view), so coverage is exact and known in
    advance: with edges on pixel boundaries, a pixel is covered when its centre is inside the rectangle.
    back_facing mirrors the quad so it is wound clockwise on screen (the back face).
    """
    from . import meshes, scene as S, transforms as T

    w, h = size
    if not (0 <= x0 < x1 <= w and 0 <= y0 < y1 <= h):
        raise ValueError(f"rectangle ({x0}, {y0}, {x1}, {y1}) must lie inside the {w}x{h} window, x0 < x1, y0 < y1")
    if not -1 < z < 1:
        raise ValueError(f"z must lie inside the depth range (-1, 1), got {z}")
    nx0, nx1 = 2 * x0 / w - 1, 2 * x1 / w - 1
    ny0, ny1 = 1 - 2 * y1 / h, 1 - 2 * y0 / h
    ndc = T.translate((nx0 + nx1) / 2, (ny0 + ny1) / 2, z) @ T.scale((nx1 - nx0) / 2 * (-1 if back_facing else 1),
                                                                      (ny1 - ny0) / 2, 1)
    clip_from_world = camera.projection(w / h) @ camera.view()
    model = np.linalg.inv(clip_from_world) @ ndc
    global _QUAD
    if _QUAD is None:
        _QUAD = meshes.quad(2.0, 2.0)
    return S.Object(_QUAD, model, material or S.Material((1, 1, 1, 1)), name=name, texture=texture,
                    alpha_test=alpha_test)


_QUAD = None


def rect_coverage(x0, y0, x1, y1, size) -> np.ndarray:
    """The CPU rasterisation of screen_rect: a bool (H, W) mask of the pixels whose centres it covers."""
    w, h = size
    cx, cy = np.arange(w) + 0.5, np.arange(h) + 0.5
    return ((cy >= y0) & (cy < y1))[:, None] & ((cx >= x0) & (cx < x1))[None, :]


def mirror_y():
    """The slides' horizontal mirror glScalef(1, -1, 1) (a reflection in the floor y = 0)."""
    from . import transforms as T

    return T.scale(1.0, -1.0, 1.0)


def planar_shadow_y(direction, y: float = 0.0):
    """Squash points onto the plane y = const along parallel light rays travelling along direction."""
    dx, dy, dz = np.asarray(direction, np.float64).reshape(3)
    if dy >= 0:
        raise ValueError(f"the light's rays must travel downwards (negative y) to cast onto the floor, got {direction}")
    return np.array([[1.0, -dx / dy, 0.0, dx / dy * y],
                     [0.0, 0.0, 0.0, y],
                     [0.0, -dz / dy, 1.0, dz / dy * y],
                     [0.0, 0.0, 0.0, 1.0]])


def chapter_scene(floor_size: float = 3.0):
    """The demo scene on a smaller floor (so reflections and shadows would spill), lighter meshes, a closer camera."""
    from . import meshes, scene as S

    sc = S.demo_scene(floor_size=floor_size)
    lighter = {"sphere": meshes.sphere(0.5, 24, 48), "torus": meshes.torus(0.45, 0.16, 48, 24)}
    for obj in sc.objects:
        obj.mesh = lighter.get(obj.name, obj.mesh)
    sc.camera = S.Camera.orbit(20, 28, 5.6, target=(0.0, 0.3, 0.0))
    return sc


STEPS = (
    "1. the floor into the stencil: ALWAYS, ref 1, REPLACE (colour masked off, no depth, no lighting)",
    "2. the reflections, where the stencil is EQUAL to 1, KEEP",
    "3. the floor itself, blended over its reflections",
    "4. the shadows, where the stencil is EQUAL to 1 (INCR on pass: each pixel darkened once)",
    "5. the real objects",
)


class ScenarioFigure(RendererFigure):
    """The slides' five-step scenario on the demo scene, with a switch for every precaution."""

    BACKGROUND = (0.10, 0.10, 0.13, 1.0)
    title = "The five-step scenario: colour | stencil over depth"
    main = "step"

    def __init__(self, size=(512, 512), scene=None, renderer=None):
        from . import scene as S

        self.S = S
        super().__init__(size, renderer)
        self.scene = scene or chapter_scene()
        self.camera = self.scene.camera
        self.light = self.scene.lights[0]
        f = self.scene.floor
        self._floor_tex = f.texture
        self._mirror_lights = [light.transformed(mirror_y()) for light in self.scene.lights]

    def _floor(self, alpha):
        S, f = self.S, self.scene.floor
        return S.Object(f.mesh, f.model, S.Material((1, 1, 1, alpha), specular=f.material.specular),
                        name="floor", texture=f.texture)

    def draw(self, upto: int = 5, *, camera=None, switches: Switches | None = None, snapshots: bool = False,
             **changes) -> list:
        """Clear, then draw steps 1 .. upto; with snapshots=True, the buffers after each step.

        The precautions are ``switches`` (glfx.switches, every one on by default) with ``changes`` by name:
        stencil=False draws steps 2 and 4 without the stencil test (they spill past the floor);
        color_mask=False lets step 1 write the floor into the colour buffer (glDrawBuffer(GL_NONE) forgotten);
        plain_stencil_pass=False draws step 1 with depth test, depth writes and lighting, as a normal pass;
        stencil_once=False keeps the stencil in step 4, so overlapping shadow triangles darken twice;
        reflectivity and shadow_alpha are step 3's and step 4's blends.
        """
        if isinstance(upto, bool) or upto not in (0, 1, 2, 3, 4, 5):
            raise ValueError(f"upto must be a step number from 0 to 5, got {upto!r}")
        sw = (switches or Switches()).but(**changes)
        S, r, sc = self.S, self.renderer, self.scene
        cam = camera or self.camera
        shots = []
        r.clear(self.BACKGROUND, stencil=0)
        steps = [None,
                 lambda: self._step1(cam, sw.color_mask, sw.plain_stencil_pass),
                 lambda: self._step2(cam, sw.stencil),
                 lambda: r.draw([self._floor(1 - sw.reflectivity)], cam, sc.lights, label="3 floor",
                                state=S.RenderState(cull="BACK", blend=S.Blend("SRC_ALPHA", "ONE_MINUS_SRC_ALPHA",
                                                                                     src_alpha="ONE"))),
                 lambda: self._step4(cam, sw.stencil, sw.stencil_once, sw.shadow_alpha),
                 lambda: r.draw(sc.objects, cam, sc.lights, state=S.RenderState(cull="BACK"), label="5 objects")]
        for i in range(1, upto + 1):
            steps[i]()
            if snapshots:
                shots.append({"step": i, "label": STEPS[i - 1], **snapshot(r), "log": list(r.log)})
        return shots

    def _step1(self, cam, color_mask, plain):
        S = self.S
        st = (S.RenderState(depth_test=False, depth_write=False, lighting=False, color_override=(1, 1, 1, 1))
              if plain else S.RenderState())
        if color_mask:
            st = st.but(color_mask=(False, False, False, False))
        with state("ALWAYS", 1, 0xFF, "KEEP", "KEEP", "REPLACE"):
            self.renderer.draw([self.scene.floor], cam, self.scene.lights, state=st, label="1 floor -> stencil")

    def _step2(self, cam, stencil_on):
        S = self.S
        st = S.RenderState(cull="BACK", front_face="CW", clip_plane=(0.0, -1.0, 0.0, 0.0))
        with state("EQUAL", 1, 0xFF, "KEEP", "KEEP", "KEEP", enabled=stencil_on):
            self.renderer.draw(self.scene.objects, cam, self._mirror_lights, extra=mirror_y(), state=st,
                               label="2 reflections")

    def _step4(self, cam, stencil_on, once, alpha):
        S = self.S
        d = np.asarray(self.light.vector[:3])
        st = S.RenderState(depth_test=False, depth_write=False, lighting=False, color_override=(0, 0, 0, alpha),
                           blend=S.Blend("ZERO", "SRC_ALPHA", src_alpha="ZERO", dst_alpha="ONE"))
        with state("EQUAL", 1, 0xFF, "KEEP", "KEEP", "INCR" if once else "KEEP", enabled=stencil_on):
            self.renderer.draw(self.scene.objects, cam, (), extra=planar_shadow_y(d, 0.0), state=st,
                               label="4 shadows")

    def floor_coverage(self, camera=None) -> np.ndarray:
        """The floor's footprint on screen, from its colour alone (drawn white on black, no stencil)."""
        S, r = self.S, self.renderer
        r.clear((0, 0, 0, 1))
        with disabled():
            r.draw([self.scene.floor], camera or self.camera, (),
                   state=S.RenderState(depth_test=False, lighting=False, color_override=(1, 1, 1, 1)))
        return r.read()[..., 0] > 127

    def render(self, step: int = 5, camera=None, **switches) -> np.ndarray:
        """The figure's frame after the chosen step: colour, and beside it stencil (top) over depth (bottom)."""
        self.draw(int(step), camera=camera, **switches)
        t = self.renderer.target
        color = t.read()
        color[..., 3] = 255
        h = color.shape[0]
        small = (slice(None, None, 2), slice(None, None, 2))
        column = np.vstack([stencil_image(t.read_stencil()[small], vmax=2), depth_image(t.read_depth()[small])])[:h]
        return side_by_side(color, column)

    def controls(self) -> list:
        """The figure's controls: the step, and one switch per precaution."""
        from . import viewer as V

        return [V.int_slider("step", 1, 5, 5, label="step (colour | stencil over depth)"),
                V.toggle("stencil", True, "stencil test in steps 2 and 4"),
                V.toggle("color_mask", True, "colour mask in step 1 (glDrawBuffer(GL_NONE))"),
                V.toggle("plain_stencil_pass", True, "step 1 without depth test or lighting"),
                V.toggle("stencil_once", True, "INCR in step 4 (no double blending)")]


def binoculars(size: int = 256) -> np.ndarray:
    """An (size, size, 4) RGBA texture whose alpha is two overlapping discs: an irregular stencil mask."""
    t = (np.arange(size) + 0.5) / size
    x, y = np.meshgrid(t, t)
    inside = ((x - 0.34) ** 2 + (y - 0.5) ** 2 < 0.27 ** 2) | ((x - 0.66) ** 2 + (y - 0.5) ** 2 < 0.27 ** 2)
    img = np.zeros((size, size, 4), np.uint8)
    img[..., :3] = 255
    img[..., 3] = np.where(inside, 255, 0)
    return img


PATTERNS = ("bars", "binoculars", "floor", "overdraw")


class ExplorerFigure(RendererFigure):
    """The stencil explorer: write a pattern into the stencil, then draw the scene under any func, ref, mask, ops."""

    BACKGROUND = (0.10, 0.10, 0.13, 1.0)
    title = "glStencilFunc(func, ref, mask) + glStencilOp(fail, zfail, zpass) + glStencilMask"
    main = "func"

    def __init__(self, size=(512, 512), renderer=None, scene=None):
        from . import scene as S

        self.S = S
        super().__init__(size, renderer)
        self.scene = scene or chapter_scene()
        self.camera = self.scene.camera
        self._mask_tex = binoculars()
        self._objects_cache = {}

    def _pattern_objects(self, pattern, cam):
        w, h = self.renderer.size
        key = (pattern, w, h, cam.eye, cam.target)
        if key not in self._objects_cache:
            if pattern == "bars":  # three overlapping bars drawn with INCR: values 0 .. 3
                objs = [screen_rect(int(w * a), int(h * b), int(w * c), int(h * d), (w, h), cam)
                        for a, b, c, d in ((0.05, 0.10, 0.55, 0.90), (0.30, 0.20, 0.80, 0.80),
                                           (0.45, 0.30, 0.95, 0.70))]
            else:  # binoculars: one full-window quad, its texture's alpha discards the rest
                objs = [screen_rect(0, 0, w, h, (w, h), cam, texture=self._mask_tex, alpha_test=0.5)]
            self._objects_cache = {key: objs}
        return self._objects_cache[key]

    def write_pattern(self, pattern: str = "bars", clear_value: int = 0, camera=None) -> None:
        """Clear (glClearStencil(clear_value)) and write a pattern into the stencil buffer only."""
        if pattern not in PATTERNS:
            raise ValueError(f"unknown stencil pattern {pattern!r}; valid patterns: {', '.join(PATTERNS)}")
        S, r, cam = self.S, self.renderer, camera or self.camera
        r.clear(self.BACKGROUND, stencil=_check_int("clear value", clear_value, 0, (1 << BITS) - 1))
        mask_only = S.RenderState(depth_test=False, depth_write=False, lighting=False, color_mask=(False,) * 4)
        if pattern == "floor":
            with state("ALWAYS", 1, zpass="REPLACE"):
                r.draw([self.scene.floor], cam, (), state=mask_only, label="floor -> stencil")
        elif pattern == "overdraw":
            with state("ALWAYS", 0, zpass="INCR"):
                r.draw(self.scene.everything, cam, (), state=mask_only, label="overdraw count")
        elif pattern == "bars":
            with state("ALWAYS", 0, zpass="INCR"):
                r.draw(self._pattern_objects(pattern, cam), cam, (), state=mask_only, label="bars")
        else:
            with state("ALWAYS", 1, zpass="REPLACE"):
                r.draw(self._pattern_objects(pattern, cam), cam, (), state=mask_only, label="binoculars")

    def draw(self, func="EQUAL", ref=1, mask=0xFF, fail="KEEP", zfail="KEEP", zpass="KEEP", writemask=0xFF,
             pattern="bars", enabled=True, clear_value=0, camera=None, before: list | None = None) -> None:
        """The pattern, then the whole scene drawn with this stencil state (glStencilFunc, glStencilOp, glStencilMask).

        With a list as `before`, the stencil buffer between the two is read back and appended to it.
        """
        cam = camera or self.camera
        face = Face(func, ref, mask, fail, zfail, zpass, writemask)  # refuse bad values before drawing anything
        self.write_pattern(pattern, clear_value, cam)
        if before is not None:
            before.append(self.renderer.target.read_stencil())
        with state(face.func, face.ref, face.mask, face.fail, face.zfail, face.zpass, writemask=face.writemask,
                   enabled=enabled):
            self.renderer.draw(self.scene.everything, cam, self.scene.lights, state=self.S.RenderState(cull="BACK"),
                               label=f"scene, {face.func} {face.ref} {face.mask:#x}")

    def render(self, func="EQUAL", ref=1, mask=255, fail="KEEP", zfail="KEEP", zpass="KEEP", writemask=255,
               pattern="bars", enabled=True, camera=None) -> np.ndarray:
        """The figure's frame: the colour buffer, and beside it the stencil after the pass (top) and before (bottom)."""
        before = []
        self.draw(func, ref, mask, fail, zfail, zpass, writemask, pattern, enabled, camera=camera, before=before)
        t = self.renderer.target
        color = t.read()
        color[..., 3] = 255
        after = t.read_stencil()
        vmax = max(4, int(after.max()), int(before[0].max()))
        small = (slice(None, None, 2), slice(None, None, 2))
        column = np.vstack([stencil_image(after[small], vmax=vmax), stencil_image(before[0][small], vmax=vmax)])
        return side_by_side(color, column[: color.shape[0]])

    def controls(self) -> list:
        """The figure's controls: glStencilFunc's three arguments, glStencilOp's three, glStencilMask, the pattern."""
        from . import viewer as V

        return [V.choice("func", FUNCTIONS, "EQUAL"), V.int_slider("ref", 0, 255, 1), V.int_slider("mask", 0, 255, 255),
                V.choice("fail", OPERATIONS, "KEEP"), V.choice("zfail", OPERATIONS, "KEEP"),
                V.choice("zpass", OPERATIONS, "KEEP"), V.int_slider("writemask", 0, 255, 255),
                V.choice("pattern", PATTERNS, "bars"), V.toggle("enabled", True, "glEnable(GL_STENCIL_TEST)")]
