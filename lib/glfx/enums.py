"""GL enums as the slides spell them: "SRC_ALPHA", "GL_EQUAL", "exp2"; any case, with or without GL_."""
from __future__ import annotations
from .i18n import N_, _

BLEND_FACTORS = {
    "ZERO": 0x0000, "ONE": 0x0001,
    "SRC_COLOR": 0x0300, "ONE_MINUS_SRC_COLOR": 0x0301,
    "SRC_ALPHA": 0x0302, "ONE_MINUS_SRC_ALPHA": 0x0303,
    "DST_ALPHA": 0x0304, "ONE_MINUS_DST_ALPHA": 0x0305,
    "DST_COLOR": 0x0306, "ONE_MINUS_DST_COLOR": 0x0307,
    "SRC_ALPHA_SATURATE": 0x0308,
    "CONSTANT_COLOR": 0x8001, "ONE_MINUS_CONSTANT_COLOR": 0x8002,
    "CONSTANT_ALPHA": 0x8003, "ONE_MINUS_CONSTANT_ALPHA": 0x8004,
}
# OpenGL 3.3 (ARB_blend_func_extended, core since 3.3) adds four dual-source factors: they weigh by a second colour
# output of the fragment shader (layout(location = 0, index = 1)). glfx names them but draws nothing with them.
DUAL_SOURCE_FACTORS = {
    "SRC1_COLOR": 0x88F9, "ONE_MINUS_SRC1_COLOR": 0x88FA, "SRC1_ALPHA": 0x8589, "ONE_MINUS_SRC1_ALPHA": 0x88FB,
}
BLEND_EQUATIONS = {
    "ADD": 0x8006, "SUBTRACT": 0x800A, "REVERSE_SUBTRACT": 0x800B, "MIN": 0x8007, "MAX": 0x8008,
}
COMPARE_FUNCS = {  # depth and stencil functions
    "NEVER": 0x0200, "LESS": 0x0201, "EQUAL": 0x0202, "LEQUAL": 0x0203,
    "GREATER": 0x0204, "NOTEQUAL": 0x0205, "GEQUAL": 0x0206, "ALWAYS": 0x0207,
}
STENCIL_OPS = {
    "KEEP": 0x1E00, "ZERO": 0x0000, "REPLACE": 0x1E01, "INCR": 0x1E02, "DECR": 0x1E03,
    "INVERT": 0x150A, "INCR_WRAP": 0x8507, "DECR_WRAP": 0x8508,
}
CULL_FACES = {"FRONT": 0x0404, "BACK": 0x0405, "FRONT_AND_BACK": 0x0408}
FRONT_FACES = {"CCW": 0x0901, "CW": 0x0900}
FOG_MODES = {"LINEAR": 0x2601, "EXP": 0x0800, "EXP2": 0x0801}

TABLES = {
    N_("blend factor"): BLEND_FACTORS,
    N_("blend equation"): BLEND_EQUATIONS,
    N_("compare function"): COMPARE_FUNCS,
    N_("stencil operation"): STENCIL_OPS,
    N_("cull face"): CULL_FACES,
    N_("front face"): FRONT_FACES,
    N_("fog mode"): FOG_MODES,
}


def canonical(kind: str, name) -> str:
    """The canonical upper-case name of a GL enum of the given kind; ValueError listing the valid names."""
    table = TABLES[kind]
    if isinstance(name, str):
        key = name.strip().upper()
        if key.startswith("GL_"):
            key = key[3:]
        key = key.replace("FUNC_", "", 1) if kind == "blend equation" else key
        if key in table:
            return key
        if kind == "blend factor" and key in DUAL_SOURCE_FACTORS:
            raise ValueError(_("{name!r} is one of OpenGL 3.3's dual-source blend factors: it needs a second colour "
                               "output of the fragment shader, which glfx does not draw; valid names: {value}")
                             .format(name=name, value=', '.join(table)))
    raise ValueError(_("unknown {kind} {name!r}; valid names: {value}").format(
                         kind=_(kind), name=name, value=', '.join(table)))


def value(kind: str, name) -> int:
    """The OpenGL integer of a named enum (for moderngl and PyOpenGL calls)."""
    return TABLES[kind][canonical(kind, name)]
