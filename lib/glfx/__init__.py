"""glfx: OpenGL special effects (fog, blending, projected shadows, planar reflections, stencil) for teaching.

Submodules load on first use: ``glfx.gpu.info()``, ``glfx.fog.fog_factor(...)``, ``glfx.scene.Renderer(...)``.
``glfx.set_language("fr")`` (or ``GLFX_LANG=fr`` in the environment) puts labels, titles and errors in French.
"""
import importlib

from .i18n import _, language, set_language  # noqa: F401 (glfx.set_language is the notebooks' language cell)

__version__ = "0.1.0"

_SUBMODULES = ("gpu", "rawgl", "target", "transforms", "meshes", "enums", "stencil_state", "images", "encode",
               "scene", "switches", "figures", "flipbook", "controls", "viewport", "orbit", "viewer", "intro", "fog",
               "blending", "shadows", "reflections", "stencil", "result", "jupyter", "i18n", "raster", "volumes",
               "shadowmaps", "beyond",
               "checks")


def __getattr__(name):
    if name in _SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(_("module 'glfx' has no attribute {name!r}").format(name=name))
