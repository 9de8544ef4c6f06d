"""One switches type for every chapter: the same names mean the same trick in shadows, reflections, the
scenario and the final scene, and a bad switch is refused with the valid ones listed."""
import math

import numpy as np
import pytest

from glfx import reflections, result, scene, shadows, stencil
from glfx.switches import Switches


def test_every_chapter_uses_the_one_type():
    assert shadows.Switches is reflections.Switches is result.Switches is stencil.Switches is Switches
    assert isinstance(shadows.NAIVE, Switches) and isinstance(reflections.MIRROR, Switches)
    assert isinstance(result.Frame(np.zeros((1, 1, 4), np.uint8), []).switches, Switches)


def test_but_changes_only_what_it_names_and_keeps_the_original():
    on = Switches()
    off = on.but(stencil=False, reflectivity=0.8)
    assert on.stencil and not off.stencil and off.reflectivity == 0.8 and on.reflectivity == 0.35
    assert {n for n in Switches.names() if getattr(on, n) != getattr(off, n)} == {"stencil", "reflectivity"}
    with pytest.raises(Exception):
        off.stencil = True          # frozen: a frame's switches cannot change behind its back


def test_an_old_or_unknown_name_is_refused_with_the_valid_ones():
    for old in ("stencil_floor", "use_stencil", "stencil_on", "flip_cull", "double_blend_guard", "shadow_incr",
                "polygon_offset", "enabled"):
        with pytest.raises(ValueError, match=rf"unknown switch '{old}'; valid switches: reflections, shadows"):
            Switches().but(**{old: False})


@pytest.mark.parametrize("bad, match", [
    (dict(stencil="yes"), "'stencil' needs True or False"),
    (dict(style="soft"), "opaque, translucent"), (dict(zfight="pray"), "none, raise, offset"),
    (dict(reflection_fog="fog"), "radial, eye, none"),
    (dict(darkness=1.5), r"'darkness' must be a finite number in \[0, 1\]"),
    (dict(reflectivity=math.nan), "'reflectivity'"), (dict(shadow_alpha=0.95), r"\[0.05, 0.9\]"),
    (dict(lift=math.inf), "'lift'"), (dict(offset=(1.0, math.nan)), "factor, units"),
])
def test_bad_values_are_refused(bad, match):
    with pytest.raises(ValueError, match=match):
        Switches(**bad)


def test_the_same_switch_spills_the_shadow_in_chapter_03_and_in_the_final_scene(ctx):
    r = scene.Renderer((96, 96))
    demo = scene.demo_scene(floor_size=2.0)
    low_sun = shadows.steered_light("directional", 60, 22)
    on = shadows.render_frame(r, demo.floor, demo.objects, demo.camera, low_sun, Switches()).copy()
    off = shadows.render_frame(r, demo.floor, demo.objects, demo.camera, low_sun, Switches(stencil=False))
    assert (np.abs(on.astype(int) - off.astype(int)).max(axis=-1) > 8).sum() > 20
    final = result.final_scene()
    assert result.final_frame(r, final, switches=Switches(stencil=False)).counts["shadow_off_floor"] > 0
    assert result.final_frame(r, final, switches=Switches()).counts["shadow_off_floor"] == 0
