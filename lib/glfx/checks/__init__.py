"""The exercises' checks, one module per chapter over a shared core (``glfx.checks.core``).

A notebook's check cell is one call, the same in both editions: ``checks.fog.exp2(my_exp2)``. The check tries
several cases, says what kind of mistake a failure looks like and gives a hint without showing the expected value,
runs a write-it-yourself answer with the library's function unavailable, and grades the parts of a many-part
exercise (nbgrader reads the cell's numeric result as partial credit). Its messages come from the library's
catalogue (glfx.po), in the edition's language. Submodules load on first use, like glfx's own.
"""
import importlib

from ..i18n import _

_SUBMODULES = ("core", "intro", "fog", "blending", "shadows", "reflections", "stencil", "result", "beyond")


def __getattr__(name):
    if name in _SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(_("module 'glfx.checks' has no attribute {name!r}").format(name=name))
