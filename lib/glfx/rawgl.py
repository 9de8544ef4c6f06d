"""The few OpenGL calls moderngl 5.x lacks, through PyOpenGL on moderngl's own context.

Stencil state and readback, the depth-stencil attachment, the blend colour and clip distances.
moderngl has no stencil API (moderngl issue 676); everything else in glfx goes through moderngl.
"""
from __future__ import annotations

from . import gpu

_GL = None


def GL():
    """PyOpenGL's GL module, imported once the context exists (so it binds to the same EGL context)."""
    global _GL
    if _GL is None:
        gpu.context()
        from OpenGL import GL as _module
        import OpenGL

        OpenGL.ERROR_CHECKING = True
        _GL = _module
    return _GL


def set_blend_color(rgba) -> None:
    """glBlendColor: the constant colour of the CONSTANT_* blend factors."""
    GL().glBlendColor(*[float(c) for c in rgba])


def set_clip_distance(index: int, enabled: bool) -> None:
    """glEnable/glDisable(GL_CLIP_DISTANCEi): lets the shader's gl_ClipDistance[i] cut geometry."""
    gl = GL()
    (gl.glEnable if enabled else gl.glDisable)(gl.GL_CLIP_DISTANCE0 + index)
