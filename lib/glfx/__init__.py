"""glfx: OpenGL special effects (fog, blending, projected shadows, planar reflections, stencil) for teaching.

Submodules load on first use: ``glfx.gpu.info()``, ``glfx.fog.fog_factor(...)``, ``glfx.scene.Renderer(...)``.
"""
import importlib

__version__ = "0.1.0"

_SUBMODULES = ("gpu", "rawgl", "target", "transforms", "meshes", "enums", "stencil_state", "images", "encode",
               "scene", "switches", "figures", "flipbook", "viewport", "viewer", "intro", "fog", "blending", "shadows",
               "reflections", "stencil", "result", "jupyter")


def __getattr__(name):
    if name in _SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module 'glfx' has no attribute {name!r}")
