"""The figure protocol: every chapter figure is an object with controls(), render(**values), title, main, camera,
and viewer.Figure shows it as it is. Small sizes: these check the protocol, the chapters' tests check the pixels."""
import numpy as np
import pytest

from glfx import beyond, blending, figures, fog, intro, reflections, result, scene, shadows, stencil, viewer, viewport

SIZE = (64, 64)

FIGURES = {
    "intro.IntroFigure": lambda: intro.IntroFigure(SIZE),
    "fog.FogFigure": lambda: fog.FogFigure(size=SIZE, panel=96, count=3),
    "fog.HeatFigure": lambda: fog.HeatFigure(SIZE),
    "blending.GlassFigure": lambda: blending.GlassFigure(SIZE),
    "blending.ExplorerFigure": lambda: blending.ExplorerFigure(cell=4, gap=1),
    "blending.BillboardFigure": lambda: blending.BillboardFigure(SIZE, n=3),
    "shadows.ShadowFigure": lambda: shadows.ShadowFigure(SIZE),
    "shadows.LightDragFigure": lambda: shadows.LightDragFigure(SIZE),
    "reflections.FloorFigure": lambda: reflections.FloorFigure(SIZE),
    "reflections.TiltedFigure": lambda: reflections.TiltedFigure(SIZE),
    "reflections.FacingFigure": lambda: reflections.FacingFigure(SIZE),
    "stencil.ExplorerFigure": lambda: stencil.ExplorerFigure(size=SIZE),
    "stencil.ScenarioFigure": lambda: stencil.ScenarioFigure(size=SIZE),
    "result.ResultFigure": lambda: result.ResultFigure(SIZE),
    "beyond.PassesFigure": lambda: beyond.PassesFigure(SIZE),
    "beyond.InsideFigure": lambda: beyond.InsideFigure(SIZE),
    "beyond.FarPlaneFigure": lambda: beyond.FarPlaneFigure(SIZE),
    "beyond.GlassFigure": lambda: beyond.GlassFigure(SIZE),
    "beyond.MapFigure": lambda: beyond.MapFigure(SIZE, values={"log_bias": 0.0, "slope": 1.0}),
    "beyond.CompareFigure": lambda: beyond.CompareFigure((3 * SIZE[0] + 8, SIZE[1])),
}


def _defaults(obj):
    return {sp["name"]: (viewer.hex_to_rgb(sp["value"]) if sp["type"] == "color" else sp["value"])
            for sp in obj.controls()}


@pytest.mark.parametrize("name", list(FIGURES))
def test_every_chapter_figure_follows_the_protocol(ctx, name):
    obj = FIGURES[name]()
    specs = [viewer.check_spec(sp) for sp in obj.controls()]
    names = [sp["name"] for sp in specs]
    assert len(set(names)) == len(names), f"{name}: two controls share a name: {names}"
    assert isinstance(obj.title, str) and obj.title, f"{name} has no title"
    assert obj.main is None or obj.main in names, f"{name}: main {obj.main!r} is not one of {names}"
    camera = getattr(obj, "camera", None)
    assert camera is None or isinstance(camera, scene.Camera), f"{name}: camera is {camera!r}"
    extra = {"camera": camera} if camera is not None else {}
    frame = obj.render(**_defaults(obj), **extra)
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 4, (name, frame.dtype, frame.shape)
    assert isinstance(obj, figures.FigureObject)
    fig = viewer.Figure(obj)
    assert fig.source is obj and fig.title == obj.title and fig.camera is camera
    assert fig.main == (obj.main or fig.main)
    assert np.array_equal(fig.frame, frame), f"{name}: the viewer's first frame is not render(**defaults)"
    off = [n for n, g in zip(fig.specs, fig.cache.grids) if g["count"] and fig.cache.key({**fig.values}) is None
           and viewport.index_of(g, fig.specs[n], fig.values[n]) is None]
    assert not off, f"{name}: defaults off their slider's steps ({off}): the browser could cache nothing at opening"


def test_a_pitfall_figure_shows_its_fix_and_keeps_every_other_value(ctx):
    r, demo = scene.Renderer(SIZE), scene.demo_scene()
    full = shadows.ShadowFigure(renderer=r, demo=demo)
    pit = shadows.ShadowFigure(renderer=r, demo=demo, show=["stencil"], values={"stencil": False},
                               fixed={"elevation": 22.0, "azimuth": 60.0}, title="Spill")
    assert [sp["name"] for sp in pit.controls()] == ["stencil"]
    assert pit.controls()[0]["value"] is False and pit.title == "Spill" and pit.main is None
    assert full.main == "azimuth" and full.title == shadows.ShadowFigure.title
    spilled = pit.render(stencil=False).copy()
    expected = full.render(**{**shadows.ShadowFigure.defaults(), "elevation": 22.0, "azimuth": 60.0,
                              "stencil": False})
    assert np.array_equal(spilled, expected)
    held = pit.render(stencil=True)
    assert not np.array_equal(held, spilled), "the stencil switch must change the low sun's shadow"
    two = shadows.ShadowFigure(renderer=r, demo=demo, show=["skip_behind", "elevation"],
                               labels={"skip_behind": "skip when below", "elevation": None})
    assert [(sp["name"], sp["label"]) for sp in two.controls()] == [("skip_behind", "skip when below"),
                                                                    ("elevation", None)], "the order asked for"


def test_a_pitfall_figure_refuses_an_unknown_control():
    with pytest.raises(ValueError, match="no shadow figure control named 'stencil_floor'.*controls: light, azimuth"):
        shadows.ShadowFigure(SIZE, show=["stencil_floor"])
    with pytest.raises(ValueError, match="'height'"):
        shadows.ShadowFigure(SIZE, fixed={"height": 2.0})


def test_the_result_figure_caption_reports_the_last_frame(ctx):
    obj = result.ResultFigure(SIZE)
    assert obj.caption() == ""
    obj.render(stencil=False)
    text = obj.caption()
    assert all(p.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;") in text.replace("&#x27;", "'")
               for p in obj.last.passes)
    assert f"shadow off floor: <b>{obj.last.counts['shadow_off_floor']}</b>" in text
    assert obj.last.counts["shadow_off_floor"] > 0


def test_the_heat_figure_is_the_fog_frame_beside_eye_minus_radial(ctx):
    obj = fog.HeatFigure(SIZE)
    img = obj.render(turn=0.0, mode="GL_EXP", density=0.1, scale=0.05)
    left = fog.FogFigure(size=SIZE, panel=0).render(panel=False, turn=0.0, mode="GL_EXP", density=0.1)
    assert np.array_equal(img[:, :SIZE[0]], left)
    heat = img[:, SIZE[0]:2 * SIZE[0], :3].astype(int)
    zero = fog.heat_image(np.zeros((1, 1)), 0.05, legend=False)[0, 0, :3].astype(int)
    # at the centre of the view eye-plane depth is the radial distance: the heat-map's zero colour there;
    # the bottom corners see the floor close and at a wide angle: eye-plane fog much weaker, bright on magma
    centre = heat[SIZE[1] // 2, SIZE[0] // 2]
    assert np.abs(centre - zero).max() <= 12, (centre, zero)
    for corner in (heat[-1, 0], heat[-1, -1]):
        assert corner.sum() > zero.sum() + 150, (corner, zero)
