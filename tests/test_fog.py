"""Chapter 01, fog: the slide's three equations, the blend with the fog colour on the GPU, the distance used,
per-vertex fog, and the culling that fog allows."""
import math

import numpy as np
import pytest

from glfx import fog, meshes, scene, transforms as T

TOL = 2.0 / 255.0   # GPU against numpy: one rounding step of the 8-bit framebuffer, plus one for interpolation


# ---------------------------------------------------------------------------------------------------------------
# fog_factor: the slide's equations
# ---------------------------------------------------------------------------------------------------------------
def _slide(z, mode, density, start, end):
    """The slide's equations, one value at a time, then OpenGL's clamp to [0, 1]."""
    if mode == "linear":
        f = (end - z) / (end - start)
    elif mode == "exp":
        f = math.exp(-(density * z))
    else:
        f = math.exp(-((density * z) ** 2))
    return min(max(f, 0.0), 1.0)


@pytest.mark.parametrize("mode", ["linear", "exp", "exp2"])
def test_fog_factor_matches_the_slide_equations(mode, rng):
    for _ in range(20):
        density = rng.uniform(0.0, 2.0)
        start = rng.uniform(-5.0, 20.0)
        end = start + rng.choice([-1, 1]) * rng.uniform(0.1, 30.0)
        z = rng.uniform(-10.0, 60.0, size=200)
        got = fog.fog_factor(z, mode, density=density, start=start, end=end)
        want = np.array([_slide(v, mode, density, start, end) for v in z])
        assert got.dtype == np.float64 and got.shape == z.shape
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)


def test_fog_factor_is_clamped_to_0_1_as_opengl_does():
    z = np.linspace(-50, 200, 1001)
    for mode in fog.MODES:
        f = fog.fog_factor(z, mode, density=0.3, start=5.0, end=15.0)
        assert f.min() >= 0.0 and f.max() <= 1.0
    lin = fog.fog_factor([0.0, 5.0, 10.0, 15.0, 40.0], "linear", start=5.0, end=15.0)
    np.testing.assert_allclose(lin, [1.0, 1.0, 0.5, 0.0, 0.0])
    # distances before the eye would give f > 1 for EXP: clamped to 1
    assert fog.fog_factor(-3.0, "exp", density=1.0) == 1.0
    # and a reversed linear ramp (end < start) clamps too
    np.testing.assert_allclose(fog.fog_factor([0, 5, 10, 20], "linear", start=10, end=0), [0.0, 0.5, 1.0, 1.0])


def test_fog_factor_keeps_the_array_shape():
    z = np.arange(12.0).reshape(3, 4)
    assert fog.fog_factor(z, "exp2", density=0.1).shape == (3, 4)
    assert np.ndim(fog.fog_factor(2.0, "exp")) == 0
    assert float(fog.fog_factor(2.0, "exp", density=0.5)) == pytest.approx(math.exp(-1.0))
    assert fog.fog_factor([], "linear").shape == (0,)


@pytest.mark.parametrize("spelling,mode", [
    ("linear", "linear"), ("LINEAR", "linear"), ("Linear", "linear"), ("GL_LINEAR", "linear"),
    ("gl_linear", "linear"), (" GL_Linear ", "linear"),
    ("exp", "exp"), ("EXP", "exp"), ("GL_EXP", "exp"), ("gl_exp", "exp"), ("Gl_Exp", "exp"),
    ("exp2", "exp2"), ("EXP2", "exp2"), ("GL_EXP2", "exp2"), ("gl_exp2", "exp2"), ("Exp2", "exp2"),
])
def test_every_spelling_of_the_mode_names(spelling, mode):
    z = np.linspace(0, 20, 50)
    np.testing.assert_array_equal(fog.fog_factor(z, spelling, density=0.2, start=1, end=9),
                                  fog.fog_factor(z, mode, density=0.2, start=1, end=9))
    assert fog.mode_name(spelling) == mode
    assert scene.Fog(spelling).mode == mode


@pytest.mark.parametrize("bad", ["exp3", "", "GL_FOG", "fog", "quadratic", None, 2, 0x0800])
def test_unknown_mode_is_refused_with_the_valid_names(bad):
    with pytest.raises(ValueError, match="GL_LINEAR, GL_EXP, GL_EXP2"):
        fog.fog_factor(1.0, bad)


@pytest.mark.parametrize("kwargs,message", [
    (dict(mode="linear", start=3.0, end=3.0), "end must differ from start"),
    (dict(mode="GL_LINEAR", start=0.0, end=0.0), "end must differ from start"),
    (dict(mode="exp", density=-0.1), "DENSITY must be >= 0"),
    (dict(mode="exp2", density=-1), "DENSITY must be >= 0"),
    (dict(mode="exp", density=float("nan")), "density must be a finite number"),
    (dict(mode="linear", start=float("nan"), end=1.0), "start must be a finite number"),
    (dict(mode="linear", start=0.0, end=float("inf")), "end must be a finite number"),
    (dict(mode="exp", density="thick"), "density must be a number"),
])
def test_bad_parameters_give_clear_errors(kwargs, message):
    mode = kwargs.pop("mode")
    with pytest.raises(ValueError, match=message):
        fog.fog_factor([1.0, 2.0], mode, **kwargs)


def test_nan_distances_are_refused():
    with pytest.raises(ValueError, match="NaN"):
        fog.fog_factor([1.0, float("nan")], "exp")
    with pytest.raises(ValueError, match="finite"):
        fog.fog_factor(float("inf"), "linear", start=0, end=1)
    with pytest.raises(ValueError, match="numbers"):
        fog.fog_factor("far", "exp")


def test_scene_fog_refuses_the_same_bad_input():
    with pytest.raises(ValueError):
        scene.Fog("exp3")
    with pytest.raises(ValueError):
        scene.Fog("linear", start=4.0, end=4.0)
    with pytest.raises(ValueError):
        scene.Fog("exp", density=-0.5)
    with pytest.raises(ValueError):
        scene.Fog("exp", density=float("nan"))
    with pytest.raises(ValueError, match="eye, radial, height"):
        scene.Fog("exp", coordinate="spherical")


# ---------------------------------------------------------------------------------------------------------------
# The blend, the coordinate, the cut-off: numpy references
# ---------------------------------------------------------------------------------------------------------------
def test_fogged_color_is_f_surface_plus_one_minus_f_fog_alpha_untouched(rng):
    cs, cf = rng.uniform(size=(50, 4)), rng.uniform(size=(50, 4))
    f = rng.uniform(size=50)
    out = fog.fogged_color(cs, cf, f)
    np.testing.assert_allclose(out[:, :3], f[:, None] * cs[:, :3] + (1 - f[:, None]) * cf[:, :3])
    np.testing.assert_array_equal(out[:, 3], cs[:, 3])
    np.testing.assert_allclose(fog.fogged_color((1, 0, 0), (0, 0, 1), 1.0), (1, 0, 0))
    np.testing.assert_allclose(fog.fogged_color((1, 0, 0), (0, 0, 1), 0.0), (0, 0, 1))
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        fog.fogged_color((1, 0, 0), (0, 0, 1), 1.5)


def test_fog_coordinate_from_eye_positions():
    eye = np.array([[0.0, 0.0, -5.0], [3.0, 4.0, -12.0], [-1.0, 0.0, 0.0]])
    np.testing.assert_allclose(fog.fog_coordinate(eye, "eye"), [5.0, 12.0, 0.0])
    np.testing.assert_allclose(fog.fog_coordinate(eye, "radial"), [5.0, 13.0, 1.0])
    world = np.array([[0, -1.0, 0], [0, 0.25, 0], [0, 3.0, 0]])
    np.testing.assert_allclose(fog.fog_coordinate(eye, "height", world=world, height=0.5), [1.5, 0.25, 0.0])
    with pytest.raises(ValueError, match="eye, radial, height"):
        fog.fog_coordinate(eye, "depth")
    with pytest.raises(ValueError, match="world"):
        fog.fog_coordinate(eye, "height")


@pytest.mark.parametrize("mode,params", [("linear", dict(start=2.0, end=30.0)), ("exp", dict(density=0.2)),
                                         ("exp2", dict(density=0.07)), ("gl_exp2", dict(density=1.5))])
def test_cutoff_distance_is_where_f_falls_under_1_over_255(mode, params):
    d = fog.cutoff_distance(mode, **params)
    assert fog.fog_factor(d, mode, **params) == pytest.approx(1 / 255, abs=1e-12)
    assert np.all(fog.fog_factor(d + np.linspace(1e-6, 100, 50), mode, **params) < 1 / 255)
    assert fog.fog_factor(d * 0.999, mode, **params) > 1 / 255


def test_cutoff_distance_is_infinite_when_fog_never_hides():
    assert math.isinf(fog.cutoff_distance("exp", density=0.0))
    assert math.isinf(fog.cutoff_distance("exp2", density=0.0))
    assert math.isinf(fog.cutoff_distance("linear", start=10.0, end=2.0))
    with pytest.raises(ValueError, match="threshold"):
        fog.cutoff_distance("exp", density=1.0, threshold=0.0)
    with pytest.raises(ValueError):
        fog.cutoff_distance("linear", start=1.0, end=1.0)


def test_bounding_sphere_holds_every_vertex():
    obj = scene.Object(meshes.torus(0.5, 0.2), T.translate(3, 1, -2) @ T.rotate(40, (1, 1, 0)) @ T.scale(2, 1, 1))
    c, r = fog.bounding_sphere(obj)
    world = T.apply(obj.model, obj.mesh.positions)
    assert np.linalg.norm(world - c, axis=1).max() <= r + 1e-9
    assert r < 2.5   # and it is not absurdly large (the torus spans 1.4 x 2 = 2.8 across)


# ---------------------------------------------------------------------------------------------------------------
# On the GPU: the fogged colour at known distances
# ---------------------------------------------------------------------------------------------------------------
SURFACE = (0.9, 0.35, 0.1, 1.0)
FOG_RGB = (0.2, 0.45, 0.85, 1.0)
SIZE = (96, 80)


@pytest.fixture(scope="module")
def renderer():
    return scene.Renderer(SIZE)


def _floor_and_wall():
    floor = scene.Object(meshes.floor(80.0, 40), T.translate(0, 0, -30), name="floor")
    wall = scene.Object(meshes.quad(200, 40), T.translate(0, 0, -38), name="wall")
    return [floor, wall]


def _camera():
    return scene.Camera(eye=(0.0, 1.5, 3.0), target=(3.0, 0.3, -10.0), fovy=60.0, near=0.1, far=100.0)


def _gpu_vs_numpy(renderer, fg, camera, objects):
    state = scene.RenderState(lighting=False, color_override=SURFACE, fog=fg)
    renderer.clear((0, 0, 0, 1))
    renderer.draw(objects, camera, (), state=state)
    img = renderer.read()[..., :3] / 255.0
    depth = renderer.target.read_depth()
    f = fog.fog_image(depth, camera, fg)
    covered = np.isfinite(f)
    want = fog.fogged_color(np.broadcast_to(SURFACE, f.shape + (4,)), FOG_RGB, np.where(covered, f, 0))[..., :3]
    return img, want, covered, f


@pytest.mark.parametrize("coordinate", ["eye", "radial"])
@pytest.mark.parametrize("mode,params", [("linear", dict(start=2.0, end=35.0)),
                                         ("exp", dict(density=0.09)),
                                         ("exp2", dict(density=0.06))])
def test_gpu_fog_equals_the_blend_at_every_pixel(renderer, mode, params, coordinate):
    fg = scene.Fog(mode, color=FOG_RGB, coordinate=coordinate, **params)
    camera = _camera()
    img, want, covered, f = _gpu_vs_numpy(renderer, fg, camera, _floor_and_wall())
    assert covered.mean() > 0.9
    assert f[covered].max() - f[covered].min() > 0.5          # a real range of distances is on screen
    err = np.abs(img - want)[covered].max()
    assert err <= TOL, f"max error {err * 255:.2f}/255"


def test_gpu_height_fog_is_a_fog_coordinate_other_than_depth(renderer):
    fg = scene.Fog("exp", color=FOG_RGB, density=1.2, coordinate="height", height=1.0)
    camera = scene.Camera(eye=(0.0, 1.5, 3.0), target=(0.0, 0.5, -10.0), fovy=60.0, near=0.1, far=100.0)
    steps = scene.Object(meshes.floor(2.0, 4), name="step")
    objects = [scene.Object(steps.mesh, T.translate(x, y, -4), name=f"step {i}")
               for i, (x, y) in enumerate([(-2.0, -0.6), (0.0, 0.2), (2.0, 0.9)])]
    objects.append(scene.Object(meshes.floor(80.0, 8), T.translate(0, -1.0, -30), name="ground"))
    img, want, covered, f = _gpu_vs_numpy(renderer, fg, camera, objects)
    assert np.abs(img - want)[covered].max() <= TOL
    # the ground (height 2 below the fog top) is far more fogged than the highest step, whatever the depth
    assert f[covered].min() < 0.1 and f[covered].max() > 0.8


def test_no_fog_leaves_the_surface_colour(renderer):
    renderer.clear((0, 0, 0, 1))
    renderer.draw(_floor_and_wall(), _camera(), (), state=scene.RenderState(lighting=False, color_override=SURFACE))
    img = renderer.read()[..., :3] / 255.0
    covered = renderer.target.read_depth() < 1
    assert covered.mean() > 0.9
    assert np.abs(img - np.array(SURFACE[:3]))[covered].max() <= 1 / 255


def _f_image(renderer, fg, camera, objects):
    """The GPU's fog factor as an image: a white unlit surface under black fog gives 255 * f."""
    fg = scene.Fog(fg.mode, color=(0, 0, 0, 1), density=fg.density, start=fg.start, end=fg.end,
                   coordinate=fg.coordinate, per_vertex=fg.per_vertex, height=fg.height)
    renderer.clear((0, 0, 0, 1))
    renderer.draw(objects, camera, (), state=scene.RenderState(lighting=False, color_override=(1, 1, 1, 1), fog=fg))
    return renderer.read()[..., 0] / 255.0


def test_radial_minus_eye_plane_is_zero_at_the_centre_and_grows_to_the_sides(renderer):
    camera = scene.Camera(eye=(0, 0, 0), target=(0, 0, -1), fovy=70.0, near=0.1, far=100.0)
    wall = [scene.Object(meshes.quad(100, 100), T.translate(0, 0, -6), name="wall")]
    base = dict(color=(0, 0, 0, 1), density=0.15)
    eye = _f_image(renderer, scene.Fog("exp", coordinate="eye", **base), camera, wall)
    rad = _f_image(renderer, scene.Fog("exp", coordinate="radial", **base), camera, wall)
    diff = eye - rad                      # eye-plane depth <= radial distance, so f_eye >= f_radial
    h, w = diff.shape
    assert diff.min() >= -1 / 255
    assert abs(diff[h // 2, w // 2]) <= 1 / 255
    row = diff[h // 2, w // 2:]          # centre to the right edge
    smooth = np.convolve(row, np.ones(5) / 5, mode="valid")
    assert np.all(np.diff(smooth) >= -1 / 255) and row[-1] > 0.05
    corner = diff[0, 0]
    assert corner > row[-1]              # the corner is the farthest from the axis of view
    # and it is the numpy reference: f(|z|) - f(|p|) on the wall
    x = ((np.arange(w) + 0.5) / w * 2 - 1) * math.tan(math.radians(35)) * (w / h) * 6
    y = (1 - (np.arange(h) + 0.5) / h * 2) * math.tan(math.radians(35)) * 6
    r = np.sqrt(x[None, :] ** 2 + y[:, None] ** 2 + 36)
    want = fog.fog_factor(6.0, "exp", density=0.15) - fog.fog_factor(r, "exp", density=0.15)
    assert np.abs(diff - want).max() <= TOL


def test_eye_plane_fog_of_an_object_changes_as_the_camera_turns(renderer):
    """The artefact: turning the head (not moving) changes |z_eye| of an object, so its fog; radial does not."""
    ball = [scene.Object(meshes.sphere(0.4, 12, 24), T.translate(0, 1.6, -10), name="ball")]
    out = {}
    for coordinate in ("eye", "radial"):
        fg = scene.Fog("exp", color=(0, 0, 0, 1), density=0.2, coordinate=coordinate)
        vals = []
        for turn in (0.0, 25.0):
            img = _f_image(renderer, fg, fog.turned_camera(turn, eye=(0, 1.6, 0), pitch=0.0, fovy=70), ball)
            vals.append(img.max())  # the nearest point of the ball
        out[coordinate] = vals
    assert out["eye"][1] - out["eye"][0] > 0.02          # looking away makes the ball clearer: wrong
    assert abs(out["radial"][1] - out["radial"][0]) <= 1.5 / 255


def test_per_vertex_fog_on_big_triangles_is_the_fog_hint_artefact(renderer):
    camera = _camera()
    fg = scene.Fog("exp2", color=(0, 0, 0, 1), density=0.06, per_vertex=True)
    errs = {}
    for divisions in (1, 80):
        floor = [scene.Object(meshes.floor(80.0, divisions), T.translate(0, 0, -30), name="floor")]
        per_vertex = _f_image(renderer, fg, camera, floor)
        per_pixel = _f_image(renderer, scene.Fog("exp2", color=(0, 0, 0, 1), density=0.06), camera, floor)
        covered = renderer.target.read_depth() < 1
        errs[divisions] = np.abs(per_vertex - per_pixel)[covered].max()
    assert errs[1] > 0.3          # two triangles: f interpolated between far-apart corners is badly wrong
    assert errs[80] < 0.05        # small cells: per-vertex is close to per-pixel
    assert errs[80] < errs[1] / 6


# ---------------------------------------------------------------------------------------------------------------
# The optimisation: skip what the fog hides
# ---------------------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def row():
    return fog.fog_row(9, detail=8)


def test_culling_really_skips_draws_and_changes_no_pixel(renderer, row):
    cam = fog.turned_camera(0)
    floor = scene.Object(meshes.floor(80.0, 4), T.translate(0, 0, -30), name="floor")
    lights = [scene.Light.directional((0.5, 1.0, 0.6))]
    state = scene.RenderState(fog=scene.Fog("exp2", color=(0.7, 0.75, 0.8, 1), density=0.09))
    full, rep_full = fog.render_culled(renderer, row, cam, lights, state=state, always=[floor], cull_enabled=False,
                                       count_pixels=False)
    assert renderer.stats["draws"] == 1 + len(row) and rep_full.skipped == []
    culled, rep = fog.render_culled(renderer, row, cam, lights, state=state, always=[floor], count_pixels=False)
    assert 0 < rep.draws_skipped < len(row)
    assert renderer.stats["draws"] == 1 + len(row) - rep.draws_skipped
    assert rep.cutoff == pytest.approx(fog.cutoff_distance("exp2", density=0.09))
    for obj in rep.skipped:
        assert rep.nearest[obj.name] > rep.cutoff
    # the background is the fog colour, so skipping what f < 1/255 hides changes nothing visible
    assert np.abs(full.astype(int) - culled.astype(int)).max() <= 1
    # without culling the far objects really were drawn (they did cover pixels)
    assert rep_full.nearest == rep.nearest


def test_pixels_saved_are_the_fragments_the_skipped_objects_would_shade(renderer):
    """Flat one-sided cards: each covered pixel is one fragment, so the query must equal a pixel count."""
    cam = scene.Camera(eye=(0, 1, 0), target=(0, 1, -1), fovy=60.0, near=0.1, far=100.0)
    cards = [scene.Object(meshes.quad(1.2 + 0.3 * i, 1.5), T.translate((-1) ** i * 0.8 * i, 1, -3 - 3 * i),
                          name=f"card {i}") for i in range(8)]
    floor = scene.Object(meshes.floor(80.0, 4), T.translate(0, 0, -30), name="floor")
    state = scene.RenderState(fog=scene.Fog("exp", color=(0.7, 0.75, 0.8, 1), density=0.35))
    _, rep = fog.render_culled(renderer, cards, cam, (), state=state, always=[floor])
    assert rep.draws_skipped >= 2 and rep.pixels_saved > 0
    # independent count: the kept objects black, the skipped ones white, drawn in the same order; count white
    renderer.clear((0, 0, 0, 1))
    flat = scene.RenderState(lighting=False)
    renderer.draw([floor, *rep.kept], cam, (), state=flat.but(color_override=(0, 0, 0, 1)))
    renderer.draw(rep.skipped, cam, (), state=flat.but(color_override=(1, 1, 1, 1)))
    assert rep.pixels_saved == int((renderer.read()[..., 0] == 255).sum())
    assert "skipped" in str(rep) and "pixels not shaded" in str(rep)


def test_pixels_saved_on_closed_meshes_count_their_fragments(renderer, row):
    cam = fog.turned_camera(0)
    floor = scene.Object(meshes.floor(80.0, 4), T.translate(0, 0, -30), name="floor")
    state = scene.RenderState(fog=scene.Fog("exp", color=(0.7, 0.75, 0.8, 1), density=0.2))
    _, rep = fog.render_culled(renderer, row, cam, (), state=state, always=[floor])
    renderer.clear((0, 0, 0, 1))
    flat = scene.RenderState(lighting=False)
    renderer.draw([floor, *rep.kept], cam, (), state=flat.but(color_override=(0, 0, 0, 1)))
    renderer.draw(rep.skipped, cam, (), state=flat.but(color_override=(1, 1, 1, 1)))
    visible = int((renderer.read()[..., 0] == 255).sum())
    # every visible pixel is at least one fragment; unculled back faces may add at most one more each
    assert visible > 0 and visible <= rep.pixels_saved <= 2 * visible


def test_culling_by_height_and_radial_coordinates(row):
    cam = fog.turned_camera(0)
    rad = fog.cull(row, cam, scene.Fog("exp", density=0.2, coordinate="radial"))
    eye = fog.cull(row, cam, scene.Fog("exp", density=0.2, coordinate="eye"))
    for obj in row:
        assert rad.nearest[obj.name] >= eye.nearest[obj.name] - 1e-9   # radial distance >= eye-plane depth
    # height fog hides what is deep below its top; objects standing above it are never skipped
    high = fog.cull(row, cam, scene.Fog("exp", density=5.0, coordinate="height", height=0.0))
    assert high.skipped == []
    low = fog.cull(row, cam, scene.Fog("exp", density=5.0, coordinate="height", height=5.0))
    assert len(low.skipped) == len(row)
    assert fog.cull(row, cam, None).skipped == []


# ---------------------------------------------------------------------------------------------------------------
# The chapter's figure
# ---------------------------------------------------------------------------------------------------------------
def test_gl_calls_spell_the_slides_glfog():
    text = fog.gl_calls(scene.Fog("GL_EXP2", density=0.25))
    assert "glEnable(GL_FOG);" in text and "glFogi(GL_FOG_MODE, GL_EXP2);" in text
    assert "glFogf(GL_FOG_DENSITY, 0.25);" in text and "GL_FOG_COLOR" in text
    lin = fog.gl_calls(scene.Fog("linear", start=1, end=9))
    assert "glFogf(GL_FOG_START, 1);" in lin and "glFogf(GL_FOG_END, 9);" in lin
    assert fog.gl_calls(None) == "glDisable(GL_FOG);"


def test_fog_demo_figure_renders_and_reacts_to_its_controls():
    from glfx import viewer

    demo = fog.FogFigure(size=(96, 96), panel=160, count=4)
    fig = viewer.Figure(demo)
    assert fig.frame.shape == (96, 96 + 160, 4)
    a = fig.frame.copy()
    b = fig.set(mode="GL_LINEAR", start=0.0, end=8.0)
    assert np.abs(a.astype(int) - b.astype(int)).max() > 20
    red = fig.set(fog_color="#ff0000")                    # GL_FOG_COLOR, and the clear colour that follows it
    assert red[2, 2, :3].tolist() == [255, 0, 0]
    off = fig.set(fog=False, clear_is_fog=False)
    assert off[2, 2, :3].tolist() == [round(c * 255) for c in fog.DARK]   # sky is the clear colour
    fig.set(fog=True, clear_is_fog=True, cull=True, mode="GL_EXP2", density=0.2)   # the top of the range
    assert demo.last_report.draws_skipped >= 1 and demo.last_report.pixels_saved is not None
    with pytest.raises(ValueError):
        fig.set(mode="GL_LINEAR", start=5.0, end=5.0)   # the render refuses end == start: the error is shown


def test_huge_arguments_clamp_without_warnings():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        np.testing.assert_array_equal(fog.fog_factor([1e300, -1e300], "exp2", density=10.0), [0.0, 0.0])
        np.testing.assert_array_equal(fog.fog_factor([-1e300, 1e300], "exp", density=10.0), [1.0, 0.0])


def test_radial_fog_coordinate_is_the_euclidean_length():
    eye = np.random.default_rng(3).normal(size=(64, 48, 3)) * 10
    np.testing.assert_allclose(fog.fog_coordinate(eye, "radial"), np.linalg.norm(eye, axis=-1), rtol=1e-12)


def test_heat_image_maps_values_to_the_colour_map_with_a_kept_legend():
    from matplotlib import colormaps

    lut = (colormaps["magma"](np.linspace(0, 1, 256)) * 255).round().astype(np.uint8)
    v = np.array([[0.0, 0.05, 0.1, np.nan], [0.2, -1.0, np.inf, 0.025]])
    img = fog.heat_image(v, 0.1, legend=False)
    assert img.shape == (2, 4, 4) and img.dtype == np.uint8
    np.testing.assert_array_equal(img[0, 0], lut[0])
    np.testing.assert_array_equal(img[0, 1], lut[127])            # 0.05 / 0.1 * 255 = 127.5, truncated
    np.testing.assert_array_equal(img[0, 2], lut[255])
    np.testing.assert_array_equal(img[1, 0], lut[255])            # above the range: clamped to the top
    np.testing.assert_array_equal(img[1, 1], lut[0])              # below: the bottom
    np.testing.assert_array_equal(img[0, 3], (60, 60, 64, 255))   # nothing drawn there: grey
    np.testing.assert_array_equal(img[1, 2], (60, 60, 64, 255))
    full = fog.heat_image(np.zeros((40, 30)), 0.1)
    again = fog.heat_image(np.ones((40, 30)), 0.1)
    assert full.shape == (40, 140, 4)
    np.testing.assert_array_equal(full[:, 30:], again[:, 30:])    # the same legend for the same range
    assert not np.array_equal(fog.heat_image(np.zeros((40, 30)), 0.2)[:, 30:], full[:, 30:])
    full[0, 0] = 0                                                 # the returned image is the caller's to change
    with pytest.raises(ValueError, match="vmax"):
        fog.heat_image(v, float("nan"))


# ---------------------------------------------------------------------------------------------------------------
# The chapter's figure: controls that matter, controls greyed when ignored, legible panel (issue 14, points 4 and 6)
# ---------------------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def small_figure():
    fig = fog.FogFigure(size=(96, 96), panel=0)
    yield fig
    fig.close()


def test_start_and_end_are_greyed_under_exp_and_density_under_linear():
    """The names; that greyed controls leave the frame as it is, tests/test_controls.py checks for every figure."""
    def off(figure=fog.FogFigure, **values):
        return set(figure.disabled(**values))

    for mode in ("GL_EXP", "GL_EXP2"):
        assert {"start", "end"} <= off(mode=mode) and "density" not in off(mode=mode)
    linear = off(mode="GL_LINEAR")
    assert {"density", "mist_density"} <= linear and not {"start", "end"} & linear
    assert "density" in off(mode="GL_EXP", distance="height")
    assert {"fog_height", "mist_density"} <= off(mode="GL_EXP", distance="eye")
    assert off(fog.HeatFigure, mode="GL_LINEAR") == {"density"} and not off(fog.HeatFigure, mode="GL_EXP2")
    assert "fine_floor" in off() and "fine_floor" not in off(per_vertex=True), "the cells matter to per-vertex fog"


def test_the_density_slider_spans_clear_air_to_thick_fog(small_figure):
    """At the slider's far end the fog has swallowed most of the row; one step below, the frame still changes."""
    spec = next(s for s in small_figure.controls() if s["name"] == "density")
    assert fog.cutoff_distance("exp2", density=spec["max"]) < 15, "the top of the range leaves the row visible"
    assert fog.cutoff_distance("exp2", density=spec["max"] * 0.98) < fog.cutoff_distance("exp2", density=0.08)
    top = small_figure.render(panel=False, density=spec["max"])
    below = small_figure.render(panel=False, density=spec["max"] * 0.98)
    assert (np.abs(top.astype(int) - below.astype(int)).max(-1) > 2).mean() > 0.001, \
        "the last 2 % of the density range changes nothing: the range is too wide"


def test_height_fog_is_mist_low_surfaces_drowned_high_ones_clear(small_figure):
    """With the figure's own height-fog defaults the floor sinks in the mist and the tops of the objects stay clear."""
    small_figure.render(panel=False, distance="height")
    fg = small_figure.fog_of(distance="height")
    f = fog.fog_image(small_figure.renderer.target.read_depth(), fog.turned_camera(0.0), fg)
    drawn = np.isfinite(f)
    assert (f[drawn] < 0.1).mean() > 0.3, f"only {(f[drawn] < 0.1).mean():.0%} of the picture is under thick mist"
    assert (f[drawn] > 0.9).mean() > 0.02, f"only {(f[drawn] > 0.9).mean():.1%} of the picture is clear of the mist"


@pytest.mark.parametrize("coordinate", ["eye", "radial", "height"])
@pytest.mark.parametrize("width", [300, 384])
def test_the_curve_panel_cuts_no_label(coordinate, width):
    """Axis labels, tick labels and legend of the f(z) panel lie inside the panel, for every fog coordinate."""
    plot = fog.CurvePlot((width, 512))
    plot.image(scene.Fog("exp", coordinate=coordinate), mode="exp", density=0.1)
    r = plot.canvas.get_renderer()
    box = plot.fig.bbox
    texts = [plot.ax.xaxis.label, plot.ax.yaxis.label, plot.ax.get_legend()]
    (x0, x1), (y0, y1) = plot.ax.get_xlim(), plot.ax.get_ylim()          # ticks past the limits are not drawn
    texts += [t for t in plot.ax.get_xticklabels() if t.get_text() and x0 <= t.get_position()[0] <= x1]
    texts += [t for t in plot.ax.get_yticklabels() if t.get_text() and y0 <= t.get_position()[1] <= y1]
    for t in texts:
        e = t.get_window_extent(r)
        assert e.x0 >= box.x0 and e.x1 <= box.x1 and e.y0 >= box.y0 and e.y1 <= box.y1, \
            f"{coordinate}: {getattr(t, 'get_text', lambda: 'legend')()!r} at {e.bounds} leaves the panel {box.bounds}"


def test_the_heat_map_legend_is_not_cut():
    """The colour bar's label ends before the picture's right edge: the last columns are the strip's white."""
    values = np.linspace(0, 0.05, 128 * 128).reshape(128, 128)
    img = fog.heat_image(values, 0.05)
    edge = img[:, -4:, :3]
    assert (edge == 255).all(), f"{int((edge < 255).any(-1).sum())} pixels of text touch the legend's right edge"
