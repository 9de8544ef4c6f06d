"""The final scene of chapter 06: the five-step scenario, its switches, and the artefacts they let through."""
import math

import numpy as np
import pytest

from glfx import result, scene, transforms as T

SIZE = (96, 96)


@pytest.fixture(scope="module")
def renderer():
    return scene.Renderer(SIZE)


@pytest.fixture(scope="module")
def final():
    return result.final_scene()


def frame(renderer, final, **switches):
    return result.final_frame(renderer, final, **switches)


# -- the tricks keep reflections and shadows on the floor ------------------------------------------------------
def test_with_the_tricks_on_nothing_leaves_the_floor_and_nothing_is_darkened_twice(renderer, final):
    f = frame(renderer, final)
    c = f.counts
    assert c["reflection"] > 50 and c["shadow"] > 50, f"the scene must show reflections and shadows: {c}"
    assert c["reflection_off_floor"] == 0
    assert c["shadow_off_floor"] == 0
    assert c["shadow_twice"] == 0


def test_without_the_stencil_reflections_and_shadows_spill_off_the_floor(renderer, final):
    c = frame(renderer, final, stencil=False).counts
    assert c["reflection_off_floor"] > 20, c
    assert c["shadow_off_floor"] > 20, c
    assert c["shadow_twice"] > 20, "no stencil, no guard: overlapping projected triangles darken twice"


def test_without_the_guard_shadows_are_darkened_twice_but_stay_on_the_floor(renderer, final):
    c = frame(renderer, final, stencil_once=False).counts
    assert c["shadow_twice"] > 20 and c["shadow_off_floor"] == 0, c


def test_shadow_pixels_obey_the_blend_equation(renderer, final):
    """dst SRC_ALPHA with src ZERO: a shadowed pixel is the unshadowed floor times alpha, alpha^2 when doubled."""
    a = 0.5
    lit = frame(renderer, final, shadows=False, shadow_alpha=a).image[..., :3].astype(float)
    once = frame(renderer, final, shadow_alpha=a)
    twice = frame(renderer, final, shadow_alpha=a, stencil_once=False)
    # pixels the real objects cover are not on the floor's top surface: leave them out
    floor_only = once.masks["floor"] & _floor_visible(renderer, final)
    for f, power, name in ((once, 1, "once"), (twice, 2, "twice")):
        m = f.masks["shadow"] & floor_only
        assert m.sum() > 50, name
        want = np.round(np.round(lit[m] * a) * (a if power == 2 else 1.0))
        got = f.image[..., :3][m].astype(float)
        assert np.abs(got - want).max() <= 2, f"shadowed {name}: off by {np.abs(got - want).max()} of 255"


def _floor_visible(renderer, final):
    """Pixels where the floor, not a real object, is the nearest surface (depth of floor alone == full depth)."""
    cam = final.camera
    renderer.clear()
    renderer.draw([final.floor], cam, state=scene.RenderState())
    floor_depth = renderer.target.read_depth()
    renderer.draw(final.objects, cam, state=scene.RenderState())
    return (renderer.target.read_depth() == floor_depth) & (floor_depth < 1)


def test_reflection_mask_is_the_mirrored_objects_coverage(renderer, final):
    """The stencil's reflection bit equals a plain render of the mirrored, clipped objects (stencil off)."""
    f = frame(renderer, final, stencil=False, shadows=False)
    m = T.scale(1, -1, 1)
    renderer.clear((0, 0, 0, 1))
    renderer.draw(final.objects, final.camera, state=scene.RenderState(
        cull="BACK", front_face="CW", clip_plane=(0, -1, 0, 0), color_override=(1, 1, 1, 1)), extra=m)
    drawn = renderer.read()[..., 0] == 255
    assert drawn.sum() > 50
    assert np.array_equal(drawn, f.masks["reflection"])


# -- the scenario ----------------------------------------------------------------------------------------------
def test_the_passes_follow_the_scenario_order(renderer, final):
    f = frame(renderer, final)
    assert [p.split()[0] for p in f.passes] == ["1", "2", "3", "4", "5"]
    assert renderer.log == f.passes
    assert "ALWAYS" in f.passes[0] and "REPLACE" in f.passes[0]
    assert "EQUAL 1" in f.passes[1] and "EQUAL 1" in f.passes[3] and "INCR" in f.passes[3]
    assert "ZERO, SRC_ALPHA" in f.passes[3]
    g = frame(renderer, final, reflections=False, shadows=False)
    assert [p.split()[0] for p in g.passes] == ["1", "3", "5"]
    assert [p.split()[0] for p in frame(renderer, final, upto=3).passes] == ["1", "2", "3"]


def test_the_stencil_after_step_one_is_the_floor_footprint(renderer, final):
    size = (128, 112)
    r = scene.Renderer(size)
    f = result.final_frame(r, final, upto=1)
    assert f.passes[0].startswith("1 ")
    assert np.all(r.read()[..., :3] == r.read()[0, 0, :3]), "step 1 must not touch the colour buffer"
    s = r.target.read_stencil()
    assert set(np.unique(s)) <= {0, 1}
    ref = result.floor_footprint(final, final.camera, size)
    gpu = s == 1
    assert ref.sum() > 1000
    wrong = gpu != ref
    # only pixels whose centre lies within a pixel of the floor's outline may disagree
    grown = ref.copy()
    shrunk = ref.copy()
    for dy, dx in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        grown |= np.roll(ref, (dy, dx), (0, 1))
        shrunk &= np.roll(ref, (dy, dx), (0, 1))
    assert not np.any(wrong & ~(grown & ~shrunk)), "stencil and footprint disagree inside the floor"
    assert wrong.sum() <= 0.02 * ref.sum()


# -- each reflection trick: switched off, its artefact stays inside the reflection -----------------------------
@pytest.mark.parametrize("switch", ["flip_culling", "mirror_lights", "clip"])
def test_reflection_tricks_change_the_reflection(renderer, final, switch):
    on = frame(renderer, final)
    off = frame(renderer, final, **{switch: False})
    changed = result.changed_pixels(on.image, off.image)
    assert changed.sum() > 10, f"switching {switch} off must show an artefact"


def test_fog_covers_the_reflections_by_their_whole_path(renderer, final):
    radial = frame(renderer, final, fog=True, shadows=False)
    none = frame(renderer, final, fog=True, shadows=False, reflection_fog="none")
    m = radial.masks["reflection"]
    fog = np.array(result.default_fog().color[:3]) * 255
    d_radial = np.abs(radial.image[..., :3][m] - fog).mean()
    d_none = np.abs(none.image[..., :3][m].astype(float) - fog).mean()
    assert d_radial < d_none - 1, "fogged reflections are closer to the fog colour"
    assert result.changed_pixels(radial.image, frame(renderer, final, fog=True, shadows=False,
                                                     reflection_fog="eye").image, 1).sum() > 0


def test_polygon_offset_or_raising_prevents_z_fighting(renderer, final):
    on = frame(renderer, final).counts["shadow"]
    off = frame(renderer, final, zfight="none").counts["shadow"]
    assert off < 0.9 * on, f"without offset, shadows fight the floor: {off} vs {on} shadow pixels"
    raised = frame(renderer, final, zfight="raise", lift=0.02)
    assert raised.counts["shadow"] > 0.9 * on, f"raised by 0.02: {raised.counts['shadow']} vs {on} shadow pixels"
    assert "raised by 0.02" in raised.passes[3]


def test_a_light_below_the_floor_casts_no_shadow_on_it(renderer, final):
    f = result.final_frame(renderer, final, light=(-0.2, -1.0, -0.1))   # towards the light: down
    assert f.counts["shadow"] == 0 and "skipped" in f.passes[3]
    assert [p.split()[0] for p in f.passes] == ["1", "2", "3", "4", "5"]
    assert result.final_frame(renderer, final, light=(0.5, 3.0, 0.2, 1.0)).counts["shadow"] > 50
    assert result.final_frame(renderer, final, light=(0.5, -3.0, 0.2, 1.0)).counts["shadow"] == 0


# -- bad input -------------------------------------------------------------------------------------------------
def test_unknown_switch_is_refused_with_the_valid_names(renderer, final):
    with pytest.raises(ValueError, match="unknown switch 'stencl'.*stencil"):
        frame(renderer, final, stencl=False)


@pytest.mark.parametrize("light", [(math.nan, -1, 0), (0, -1, 0, math.nan), (math.inf, 1, 1)])
def test_nan_light_is_refused(renderer, final, light):
    with pytest.raises(ValueError, match="finite"):
        result.final_frame(renderer, final, light=light)


@pytest.mark.parametrize("bad, match", [
    (dict(reflection_fog="fog"), "reflection_fog"), (dict(shadow_alpha=1.5), "shadow_alpha"),
    (dict(reflectivity=math.nan), "reflectivity"), (dict(stencil="yes"), "True or False"),
    (dict(upto=6), "upto"),
])
def test_bad_values_are_refused(renderer, final, bad, match):
    with pytest.raises(ValueError, match=match):
        frame(renderer, final, **bad)


def test_light_angles_are_checked():
    with pytest.raises(ValueError, match="elevation"):
        result.light_from_angles(0, -10)
    with pytest.raises(ValueError, match="finite"):
        result.light_from_angles(math.nan, 30)
    light = result.light_from_angles(0, 90)
    assert np.allclose(light.vector, (0, 1, 0, 0), atol=1e-12), "GL_POSITION w = 0: the direction towards the sun"


def test_rgb_target_is_refused(final):
    with pytest.raises(ValueError, match="RGBA"):
        result.final_frame(scene.Renderer((32, 32), alpha=False), final)


def test_chapter_06_exports_under_the_repository_build_folder():
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    assert result.export_dir() == root / "build" / "06_result"
    assert result.export_dir().is_dir()
    assert "notebooks/build" in (root / "Makefile").read_text().split("clean:")[1].split("\n\n")[0]


# -- the camera under the floor ----------------------------------------------------------------------------------
def _inner(mask):
    """The mask without its 1-px rim (pixels whose 4 neighbours are inside too)."""
    m = mask.copy()
    m[1:-1, 1:-1] &= mask[:-2, 1:-1] & mask[2:, 1:-1] & mask[1:-1, :-2] & mask[1:-1, 2:]
    m[[0, -1], :] = False
    m[:, [0, -1]] = False
    return m


@pytest.mark.parametrize("tricks", [{}, {"stencil": False}, {"fog": True}])
def test_from_under_the_floor_no_reflection_no_shadow_and_the_underside_is_drawn(tricks):
    """Orbit elevation -20: the floor's pixels (numpy footprint, rim left out) show its flat underside colour,
    no pixel was drawn by a reflection or darkened by a shadow, and the pass list says why they were skipped."""
    size = (128, 128)
    r = scene.Renderer(size)
    sc = result.final_scene(sinking=False)            # every object above the floor: none in front of it
    below = scene.Camera.orbit(30, -20, 5.6, target=(0.0, 0.3, 0.0))
    f = result.final_frame(r, sc, camera=below, **tricks)
    inner = _inner(result.floor_footprint(sc, below, size))
    assert inner.sum() > 2000
    want = np.round(np.array(scene.UNDERSIDE[:3]) * 255)
    if tricks.get("fog"):   # the underside is fogged like every surface: C = f C_s + (1 - f) C_fog
        assert np.ptp(f.image[inner][:, :3].astype(int), axis=0).max() < 60
    else:
        off = np.abs(f.image[inner][:, :3] - want).max(-1) > 1
        assert off.sum() == 0, f"{off.sum()} floor pixels seen from below are not the underside colour {want}"
    assert f.counts["reflection"] == 0 and f.counts["shadow"] == 0, f.counts
    assert any("2 reflections skipped" in p for p in f.passes) and any("4 shadows skipped" in p for p in f.passes)
    over = result.final_frame(r, sc, camera=scene.Camera.orbit(30, 20, 5.6, target=(0.0, 0.3, 0.0)), **tricks)
    assert over.counts["reflection"] > 50 and over.counts["shadow"] > 50, "from above both are seen (a real test)"


# -- the pass log says what each pass really does ------------------------------------------------------------------
@pytest.mark.parametrize("tricks", [{}, {"stencil": False}, {"stencil_once": False}, {"flip_culling": False},
                                    {"clip": False, "mirror_lights": False}, {"fog": True, "zfight": "none"}])
def test_each_log_line_agrees_with_the_state_the_pass_was_drawn_with(tricks, monkeypatch):
    """Every draw is caught with its RenderState, extra matrix, lights and the stencil state OpenGL holds then;
    its log line must state exactly those (a fixed string that forgets a switch fails here)."""
    from glfx import stencil_state
    r = scene.Renderer((64, 64))
    seen = []
    real_draw = r.draw

    def spy(objects, camera, lights=(), *, state=None, label="", extra=None, **kw):
        seen.append((label, state, stencil_state.current(), extra, list(lights)))
        return real_draw(objects, camera, lights, state=state, label=label, extra=extra, **kw)

    monkeypatch.setattr(r, "draw", spy)
    sc = result.final_scene()
    f = result.final_frame(r, sc, **tricks)
    assert [s[0] for s in seen] == f.passes and len(seen) == 5
    for label, st, sten, extra, lights in seen:
        front = sten["front"]
        assert ("stencil test off" in label) == (not sten["enabled"]), label
        if sten["enabled"]:
            assert f"stencil {front.func}" in label and (f"zpass {front.zpass}" in label) == (front.zpass != "KEEP")
        assert ("no depth test" in label) == (not st.depth_test), label
        assert ("no culling" in label) == (st.cull is None), label
        if st.cull is not None:
            assert f"front face {st.front_face}" in label, label
        assert ("blend " in label) == (st.blend is not None), label
        if st.blend is not None:
            assert f"blend {st.blend.src}, {st.blend.dst}" in label
        assert ("clipped at the floor" in label) == (st.clip_plane is not None), label
        assert ("polygon offset" in label) == (st.polygon_offset != (0.0, 0.0)), label
        assert ("fog EXP" in label or "fog LINEAR" in label) == (st.fog is not None), label
        assert ("mirror matrix" in label) == (extra is not None and np.linalg.det(extra) < -0.5), label
        if extra is not None and np.linalg.det(extra) < -0.5 and lights:
            mirrored = [L.transformed(extra).vector for L in sc.lights]
            same = np.allclose([L.vector for L in lights], mirrored)
            assert ("lights mirrored" in label) == same and ("lights NOT mirrored" in label) == (not same), label


# -- one scenario, three chapters ----------------------------------------------------------------------------------
@pytest.mark.parametrize("tricks", [{}, {"reflectivity": 0.8, "shadow_alpha": 0.3}, {"stencil": False},
                                    {"stencil_once": False}, {"camera": "below"}])
def test_chapters_04_05_and_06_draw_the_scenario_to_the_same_pixels(tricks):
    """05's Scenario (shadows with no depth test), 06's final_frame (depth test and polygon offset, alpha and a
    stencil bit spent on counting) and 04's reflected frame (no shadow step) keep different books but must give
    the same colours: in the slides' order nothing stands in front of the floor when the shadows are drawn."""
    from glfx import reflections, stencil

    size = (128, 128)
    sc = stencil.chapter_scene()
    fig = stencil.ScenarioFigure(size, scene=sc)
    fig.BACKGROUND = result.BACKGROUND            # the floor is blended over whatever is behind it
    tricks = dict(tricks)
    cam = scene.Camera.orbit(20, -20, 5.6, target=(0.0, 0.3, 0.0)) if tricks.pop("camera", None) else fig.camera
    sw = result.Switches().but(**tricks)
    r = scene.Renderer(size)
    six = result.final_frame(r, sc, switches=sw, camera=cam).image
    fig.draw(5, switches=sw, camera=cam)
    five = fig.renderer.read()
    d = np.abs(five[..., :3].astype(int) - six[..., :3]).max(-1)
    assert d.max() <= 1, f"05 and 06 differ by up to {d.max()}/255 on {(d > 1).sum()} pixels with {tricks}"
    six_no_shadow = result.final_frame(r, sc, switches=sw.but(shadows=False), camera=cam).image
    four = reflections.draw_reflected_frame(fig.renderer, sc.everything, reflections.Mirror.of(sc.floor), cam,
                                            sc.lights, sw, background=result.BACKGROUND)
    d = np.abs(four[..., :3].astype(int) - six_no_shadow[..., :3]).max(-1)
    assert d.max() <= 1, f"04 and 06 differ by up to {d.max()}/255 on {(d > 1).sum()} pixels with {tricks}"
    fig.close()


# -- ignored controls are disabled, and only those -------------------------------------------------------------------
def _flip(spec):
    if spec["type"] == "toggle":
        return not spec["value"]
    if spec["type"] == "choice":
        return next(o for o in spec["options"] if o != spec["value"])
    return spec["max"] if spec["value"] != spec["max"] else spec["min"]


@pytest.mark.parametrize("make, cases", [
    ("result.ResultFigure", [{"fog": False}, {"fog": True, "stencil": False}, {"fog": True}]),
    ("reflections.FloorFigure", [{"fog": "off"}, {"fog": "eye-plane"}]),
    ("reflections.FacingFigure", [{"depth": 0}, {"depth": 2, "fog": "radial (path length)"}]),
    ("stencil.ScenarioFigure", [{"step": 1}, {"step": 3}, {"step": 5, "stencil": False}, {"step": 5}]),
])
def test_disabled_controls_change_nothing_and_the_others_change_something(make, cases):
    """Under each value set, a control disabled() names leaves the frame unchanged whatever its value; each such
    control changes the frame under some other case (so disabled() is not just naming everything)."""
    from glfx import reflections, stencil
    module, name = make.split(".")
    fig = getattr({"result": result, "reflections": reflections, "stencil": stencil}[module], name)((64, 64))
    specs = {c["name"]: c for c in fig.controls()}
    ever_disabled, moved = set(), set()
    for case in cases:
        values = {**{n: c["value"] for n, c in specs.items()}, **case}
        off = set(fig.disabled(**values))
        assert off <= set(specs), f"disabled() names unknown controls {off - set(specs)}"
        base = fig.render(**values)
        for name in off:
            other = fig.render(**{**values, name: _flip({**specs[name], "value": values[name]})})
            assert np.array_equal(base, other), f"{name} is disabled under {case} but changes the frame"
        ever_disabled |= off
        for name in ever_disabled - off:
            other = fig.render(**{**values, name: _flip({**specs[name], "value": values[name]})})
            moved |= {name} if not np.array_equal(base, other) else set()
    assert ever_disabled and moved == ever_disabled, f"enabled somewhere but never mattered: {ever_disabled - moved}"
    fig.close()
