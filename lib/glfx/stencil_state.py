"""The stencil state and its numpy twin: glEnable(GL_STENCIL_TEST), glStencilFunc, glStencilOp, glStencilMask.

moderngl has no stencil API, so this module sets the state through PyOpenGL on moderngl's context.
``state(...)`` is a context manager: it applies a stencil configuration and, on exit, restores exactly what
it found, so a pass cannot leak its stencil settings into the next one.

The slides' two settings also exist as a numpy reference: ``stencil_test(func, ref, mask, value)`` and
``stencil_op(op, value, ref, bits=8, writemask=0xFF)``; ``simulate`` predicts a whole draw from coverage masks
and depth results. This is the primitive the chapters import (shadows, reflections, result, the scene);
chapter 05's figures live in ``glfx.stencil``, which re-exports these names.
"""
from __future__ import annotations

import ctypes
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from . import enums, rawgl
from .i18n import _

BITS = 8  # the depth-stencil attachment of glfx.target is DEPTH24_STENCIL8
FACES = ("FRONT_AND_BACK", "FRONT", "BACK")


def _check_int(name, v, lo, hi):
    if isinstance(v, bool) or not float(v).is_integer():
        raise ValueError(_("stencil {name} must be an integer in [{lo}, {hi}], got {v!r}").format(
                             name=name, lo=lo, hi=hi, v=v))
    v = int(v)
    if not lo <= v <= hi:
        raise ValueError(_("stencil {name} must be in [{lo}, {hi}] for an {BITS}-bit stencil buffer, got "
                           "{v}").format(
                                         name=name, lo=lo, hi=hi, BITS=BITS, v=v))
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
        object.__setattr__(self, "ref", _check_int(_("reference"), self.ref, 0, top))
        object.__setattr__(self, "mask", _check_int("mask", self.mask, 0, 0xFFFFFFFF) & 0xFFFFFFFF)
        object.__setattr__(self, "writemask", _check_int(_("write mask"), self.writemask, 0, 0xFFFFFFFF) & 0xFFFFFFFF)


_INT = None


def _get_int(gl, e) -> int:
    """glGetIntegerv through PyOpenGL's raw binding (no wrapper: state() is called several times a frame)."""
    global _INT
    if _INT is None:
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
        gl.glClearStencil(_check_int(_("clear value"), clear, 0, (1 << BITS) - 1))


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
    target.clear_stencil(_check_int(_("clear value"), value, 0, (1 << BITS) - 1))


def clear_columns(target, values) -> None:
    """Column x of the target's stencil buffer cleared to values[x]: glScissor round each run of equal values, then
    glClearStencil + glClear(GL_STENCIL_BUFFER_BIT) (a clear obeys the scissor box; the write mask is set to all)."""
    w, h = target.size
    v = _ints(_("column values"), values, 0, (1 << BITS) - 1, BITS).ravel()
    if v.shape != (w,):
        raise ValueError(_("clear_columns needs one value per column ({w}), got {size}").format(w=w, size=v.size))
    gl = rawgl.GL()
    target.use()
    old_mask = int(gl.glGetIntegerv(gl.GL_STENCIL_WRITEMASK))
    was_on = bool(gl.glIsEnabled(gl.GL_SCISSOR_TEST))
    gl.glStencilMask(0xFF)
    gl.glEnable(gl.GL_SCISSOR_TEST)
    starts = np.flatnonzero(np.r_[True, v[1:] != v[:-1]])
    for a, b in zip(starts, np.r_[starts[1:], w]):
        gl.glScissor(int(a), 0, int(b - a), h)
        gl.glClearStencil(int(v[a]))
        gl.glClear(gl.GL_STENCIL_BUFFER_BIT)
    (gl.glEnable if was_on else gl.glDisable)(gl.GL_SCISSOR_TEST)
    gl.glStencilMask(old_mask)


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
        raise ValueError(_("stencil bits must be an integer from 1 to {MAX_BITS}, got {bits!r}").format(
                             MAX_BITS=MAX_BITS, bits=bits))
    return int(bits)


def _ints(name, v, lo, hi, bits=None) -> np.ndarray:
    """v as an int64 array, refused unless every element is an integer in [lo, hi]."""
    a = np.asarray(v)
    if a.dtype == bool or a.dtype.kind not in "iuf":
        raise ValueError(_("stencil {name} must be integers in [{lo}, {hi}], got {v!r}").format(
                             name=name, lo=lo, hi=hi, v=v))
    if a.dtype.kind == "f" and (not np.all(np.isfinite(a)) or not np.all(a == np.floor(a))):
        raise ValueError(_("stencil {name} must be whole numbers in [{lo}, {hi}], got {v!r}").format(
                             name=name, lo=lo, hi=hi, v=v))
    if a.size and (np.min(a) < lo or np.max(a) > hi):
        where = _(" for a stencil buffer of {bits} bits").format(bits=bits) if bits else ""
        bad = a[(a < lo) | (a > hi)].reshape(-1)[0]
        raise ValueError(_("stencil {name} must be in [{lo}, {hi}]{where}, got {bad!r}").format(
                             name=name, lo=lo, hi=hi, where=where, bad=bad))
    return a.astype(np.int64)


def _dtype(bits: int):
    return np.uint8 if bits <= 8 else np.uint16 if bits <= 16 else np.uint32


def stencil_test(func, ref, mask, value, *, bits: int = BITS) -> np.ndarray:
    """glStencilFunc(func, ref, mask): does (ref & mask) func (value & mask) pass? A bool array per value."""
    func = enums.canonical("compare function", func)
    bits = _check_bits(bits)
    top = (1 << bits) - 1
    r = _ints(_("reference"), ref, 0, top, bits)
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
    r = _ints(_("reference"), ref, 0, top, bits)
    wm = top if writemask is ALL_BITS else _ints(_("write mask"), writemask, 0, 0xFFFFFFFF)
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
        raise ValueError(_("two_sided needs two stencil.Face objects (front, back)"))
    saved = current()
    apply(enabled, front, back)
    try:
        yield front, back
    finally:
        apply(saved["enabled"], saved["front"], saved["back"], saved["clear"])
