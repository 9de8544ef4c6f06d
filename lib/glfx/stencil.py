"""The stencil buffer: glEnable(GL_STENCIL_TEST), glStencilFunc, glStencilOp, glStencilMask, glClearStencil.

moderngl has no stencil API, so this module sets the state through PyOpenGL on moderngl's context.
``state(...)`` is a context manager: it applies a stencil configuration and, on exit, restores exactly what
it found, so a pass cannot leak its stencil settings into the next one.
"""
from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass

from . import enums, rawgl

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


def _read_face(gl, back: bool) -> Face:
    g = lambda e: int(gl.glGetIntegerv(e))  # noqa: E731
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
        "clear": int(gl.glGetIntegerv(gl.GL_STENCIL_CLEAR_VALUE)),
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
