"""Chapter 03's figure: the shadow's darkness from the lighting, ignored controls, the eye under the floor (a
caption), the light level with the floor (refused as shadow_matrix refuses it: no projection exists; issue 27.3)."""
import numpy as np
import pytest

from glfx import scene, shadows as S

SIZE = (160, 160)


@pytest.fixture(scope="module")
def fig(ctx):
    f = S.ShadowFigure(SIZE)
    yield f
    f.close()


def ambient_floor(fig, camera):
    """The floor drawn with no light at all: ambient * texture, what a shadowed floor point should look like."""
    r = fig.renderer
    r.clear((0.78, 0.82, 0.88, 1.0))
    r.draw([fig.scene.floor], camera, [])
    return r.read()[..., :3].astype(int)


def footprint(fig, light):
    sc = fig.scene
    plane = S.floor_plane(sc.floor)
    return (S.predict_footprint(sc.objects, plane, light, sc.camera, SIZE)
            & S.predict_coverage([sc.floor], sc.camera, SIZE))


@pytest.mark.parametrize("elevation", [10.0, 30.0, 55.0, 80.0])
def test_by_default_the_shadow_is_the_floor_lit_by_ambient_only(fig, elevation):
    shadowed = fig.render(elevation=elevation, objects=False)[..., :3].astype(int)
    mask = footprint(fig, S.steered_light("directional", -30.0, elevation))
    mask[1:-1, 1:-1] &= mask[:-2, 1:-1] & mask[2:, 1:-1] & mask[1:-1, :-2] & mask[1:-1, 2:]  # away from edges
    amb = ambient_floor(fig, fig.camera)
    assert mask.sum() > 100
    gap = shadowed[mask] - amb[mask]
    # never darker than the unlit floor (the slide's warning); lighter only by the floor's small specular term
    assert gap.min() >= -2, f"sun at {elevation} degrees: the shadow is {-gap.min()}/255 darker than the unlit floor"
    assert np.abs(gap).mean() <= 4, f"sun at {elevation} degrees: mean gap to the ambient-only floor {np.abs(gap).mean():.1f}"


def test_the_free_darkness_toggle_shows_the_slider_and_the_warning(fig):
    assert "darkness" in fig.disabled() and "darkness" not in fig.disabled(free_darkness=True)
    shadowed = fig.render(elevation=10.0, objects=False, free_darkness=True, darkness=0.9)[..., :3].astype(int)
    mask = footprint(fig, S.steered_light("directional", -30.0, 10.0))
    assert np.median((shadowed[mask] - ambient_floor(fig, fig.camera)[mask])) < -10, "too dark a shadow must show"


def test_ignored_controls_are_named_by_disabled_each_with_its_reason(fig):
    every = S.ShadowFigure(SIZE, renderer=fig.renderer, show=list(S.ShadowFigure.defaults()))
    off = every.disabled(light="directional", zfight="offset")
    assert set(off) == {"darkness", "distance", "lift", "style", "skip_behind", "cull_back"}
    assert all(isinstance(why, str) and why for why in off.values()), off
    assert "above the floor" in off["skip_behind"] and "opaque" in off["style"]
    off = every.disabled(light="point", zfight="raise", free_darkness=True, opacity=0.5, stencil_once=False,
                         elevation=-30.0)
    assert set(off) == {"factor", "units"}, "a light below, a darkness by hand: the guard matters"
    assert set(every.disabled(elevation=-30.0)) >= {"skip_behind"}, "below, with the lighting's darkness 0"
    assert set(fig.disabled()) == {"darkness", "distance", "skip_behind", "cull_back"}, "the main figure's own"
    pit = S.ShadowFigure(SIZE, renderer=fig.renderer, show=["zfight", "lift"])
    assert set(pit.disabled(zfight="none")) == {"lift"}, "only the figure's own controls are named"


@pytest.mark.parametrize("kind", S.LIGHT_KINDS)
def test_every_elevation_of_the_slider_renders_but_level_with_the_floor(fig, kind):
    """Every position of the elevation slider draws, but 0: a sun's rays parallel to the floor or a point light on
    it, which the figure refuses with shadow_matrix's message (the viewer keeps the last frame and shows it)."""
    spec = next(s for s in fig.controls() if s["name"] == "elevation")
    for el in np.arange(spec["min"], spec["max"] + 1e-9, spec["step"]):
        if abs(el) < 1e-9:
            continue
        fig.render(light=kind, elevation=float(el), objects=False)
        assert fig.last["why"] is None, el
    words = "parallel to the plane" if kind == "directional" else "lies on the plane"
    with pytest.raises(ValueError, match=words):
        fig.render(light=kind, elevation=0.0)
    fig.render(light=kind, elevation=40.0)
    assert fig.caption() == ""


def test_from_under_the_floor_no_shadow_and_the_underside_is_drawn(fig):
    below = scene.Camera.orbit(25, -20, 6.5)
    img = fig.render(camera=below, objects=False)[..., :3].astype(int)
    assert fig.last["shadows"] is False and fig.last["why"] == "the eye is below the floor"
    assert not any("shadow" in p for p in fig.last["passes"])
    cover = S.predict_coverage([fig.scene.floor], below, SIZE)
    assert cover.sum() > 1000
    # the sun is above: the underside gets the ambient term only
    np.testing.assert_allclose(img[cover], ambient_floor(fig, below)[cover], atol=2)
    # and from above, the same floor is lit
    assert fig.render(objects=False)[..., :3].mean() > img.mean()


def test_lighting_darkness_of_a_point_light_and_of_a_light_below():
    plane = (0.0, 1.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="at="):
        S.lighting_darkness(plane, scene.Light.point((0, 2, 0)))
    assert S.lighting_darkness(plane, scene.Light.point((0, 2, 0)), 0.2, at=(0, 0, 0)) == pytest.approx(1 / 1.2)
    assert S.lighting_darkness(plane, scene.Light.directional((0, 1, 0)), 0.25) == pytest.approx(0.8)
    assert S.lighting_darkness(plane, scene.Light.directional((0, -1, 0))) == 0.0, "a sun below lights nothing on top"


def test_the_main_control_changes_the_frame_over_its_whole_range(ctx):
    """The shared criterion: 50 evenly spaced positions of main, at least 44 of the 49 steps change the frame
    (more than 0.1 % of the pixels by more than 2/255 in some channel)."""
    f = S.ShadowFigure((128, 128))
    spec = next(s for s in f.controls() if s["name"] == f.main)
    frames = [f.render(**{f.main: float(v)}).astype(int) for v in np.linspace(spec["min"], spec["max"], 50)]
    f.close()
    changed = sum(np.mean(np.any(np.abs(a - b) > 2, axis=-1)) > 0.001 for a, b in zip(frames, frames[1:]))
    assert changed >= 44, f"only {changed} of 49 steps of {f.main} change the frame"
