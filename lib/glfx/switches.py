"""The switches of every chapter's tricks, one type for all: each trick on or off (dinoshade-style), and the few
amounts they use. ``Switches().but(stencil=False)`` is the same frame with one trick switched off.

One name per idea, in every chapter:

- ``stencil``: keep what is drawn through a matrix (reflections, shadows) on the floor's or the mirror's pixels;
- ``stencil_once``: the stencil guard against double blending (zpass INCR: each pixel darkened once);
- ``flip_culling``: glFrontFace(GL_CW) through a mirror matrix, whose determinant is negative;
- ``shadows`` / ``reflections`` / ``real``: draw that pass (the real objects, for ``real``) at all.

A chapter reads the switches it has and leaves the others: shadows (03) the shadow ones, reflections (04) the
mirror ones, the scenario (05) and the final scene (06) both.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np
from .i18n import _

STYLES = ("opaque", "translucent")
ZFIGHT_FIXES = ("none", "raise", "offset")
REFLECTION_FOG = ("radial", "eye", "none")
_CHOICES = {"style": STYLES, "zfight": ZFIGHT_FIXES, "reflection_fog": REFLECTION_FOG}
_RANGES = {"darkness": (0.0, 1.0), "reflectivity": (0.0, 1.0), "shadow_alpha": (0.05, 0.9)}


@dataclass(frozen=True)
class Switches:
    """Every trick of the course's frames, on by default; switch one off to see the artefact it prevents."""

    # which passes are drawn
    reflections: bool = True        # the reflection pass (04, 05 step 2, 06 step 2)
    shadows: bool = True            # the shadow pass (03, 05 step 4, 06 step 4)
    real: bool = True               # the real objects, last
    show_mirror: bool = True        # the mirror's surface, blended over its reflection (04)
    # the stencil
    stencil: bool = True            # reflections and shadows only where the floor or the mirror is
    stencil_once: bool = True       # darken each pixel once (zpass INCR), not once per overlapping triangle
    color_mask: bool = True         # no colour writes in the pass that writes the stencil (glDrawBuffer(GL_NONE))
    plain_stencil_pass: bool = True  # that pass without depth test, depth writes or lighting (05)
    # through the mirror
    flip_culling: bool = True       # glFrontFace(GL_CW) through the mirror, else the front faces are culled
    mirror_lights: bool = True      # the lights through the mirror matrix too, else lit from the wrong side
    clip: bool = True               # cut the mirrored objects at the mirror (gl_ClipDistance)
    reflectivity: float = 0.35      # the mirror's blend: 0 a plain floor, 1 a perfect mirror
    # the shadow matrix and pass (03; 06 reads fix_w, zfight, lift and offset too)
    style: str = "opaque"           # "opaque": ZERO, SRC_ALPHA; "translucent": a darkened, tinted blend
    darkness: float = 0.5           # the share of the floor's light the shadow takes away, in [0, 1]
    fix_w: bool = True              # scale the matrix so w > 0 (off: the slide's P, w = n.D < 0 for sunlight)
    zfight: str = "offset"          # against z-fighting: "none", "raise" the shadow, or polygon "offset" (03, 06)
    lift: float = 0.01              # "raise": the height of the shadow above the plane, world units
    offset: tuple = (-1.0, -2.0)    # "offset": glPolygonOffset(factor, units); negative pulls it forward
    skip_behind: bool = True        # no shadow when the light is behind the plane (anti-shadows)
    cull_back: bool = True          # draw only the light-facing half: same silhouette, half the triangles
    # the final scene (05, 06)
    shadow_alpha: float = 0.45      # the fraction of the floor's colour a shadow keeps (dst SRC_ALPHA)
    fog: bool = False               # fog over everything
    reflection_fog: str = "radial"  # fog on reflections: "radial" (the light's whole path), "eye", "none"
    fog_shadows: bool = True        # shadows darken the lit surface, not the fog in front of it

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if f.type == "bool" and not isinstance(v, (bool, np.bool_)):
                raise ValueError(_("switch {name!r} needs True or False, got {v!r}").format(name=f.name, v=v))
            if f.type == "bool":
                object.__setattr__(self, f.name, bool(v))
        for name, valid in _CHOICES.items():
            if getattr(self, name) not in valid:
                raise ValueError(_("switch {name!r} must be one of {value}, got {value2!r}").format(
                                     name=name, value=', '.join(valid), value2=getattr(self, name)))
        for name, (lo, hi) in _RANGES.items():
            object.__setattr__(self, name, _number(name, getattr(self, name), lo, hi))
        object.__setattr__(self, "lift", _number("lift", self.lift))
        off = np.asarray(self.offset, np.float64).reshape(-1) if _numbers(self.offset) else None
        if off is None or off.shape != (2,) or not np.all(np.isfinite(off)):
            raise ValueError(_("switch 'offset' is glPolygonOffset's two finite numbers (factor, units), got "
                               "{offset!r}").format(offset=self.offset))
        object.__setattr__(self, "offset", (float(off[0]), float(off[1])))

    @classmethod
    def names(cls) -> tuple:
        """The valid switch names."""
        return tuple(f.name for f in fields(cls))

    def but(self, **changes) -> "Switches":
        """A copy with some switches changed; ValueError naming an unknown switch and listing the valid ones."""
        unknown = [k for k in changes if k not in self.names()]
        if unknown:
            raise ValueError(_("unknown switch {name!r}; valid switches: {valid}").format(
                                 name=unknown[0], valid=', '.join(self.names())))
        return replace(self, **changes)


def _numbers(v) -> bool:
    try:
        np.asarray(v, np.float64)
    except (TypeError, ValueError):
        return False
    return True


def _number(name, v, lo=-math.inf, hi=math.inf) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) \
            or not math.isfinite(float(v)) or not lo <= float(v) <= hi:
        where = f" in [{lo:g}, {hi:g}]" if math.isfinite(lo) else ""
        raise ValueError(_("switch {name!r} must be a finite number{where}, got {v!r}").format(
                             name=name, where=where, v=v))
    return float(v)
