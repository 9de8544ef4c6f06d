import math

import numpy as np
import pytest
from traitlets import TraitError

from glfx import scene, viewer


@pytest.fixture(scope="module")
def world():
    return scene.demo_scene(detail=1), scene.Renderer((96, 96))


def _fig(world, **kw):
    s, r = world

    def render(density, mode, fog, fog_color, camera):
        st = scene.RenderState(fog=scene.Fog(mode, color=fog_color, density=density) if fog else None)
        return r.render(s.everything, camera, s.lights, background=(*fog_color, 1), state=st)

    controls = [viewer.slider("density", 0.0, 1.0, 0.2), viewer.choice("mode", ["linear", "exp", "exp2"], "exp"),
                viewer.toggle("fog", True), viewer.color("fog_color", "#a0b0c0")]
    return viewer.Figure(render, controls, camera=s.camera, **kw)


def test_value_change_rerenders_and_matches_direct_render(world):
    fig = _fig(world)
    first, n = fig.frame.copy(), fig.frames_rendered
    fig.controls["density"].value = 0.8
    assert fig.frames_rendered == n + 1
    assert not np.array_equal(fig.frame, first)
    assert np.array_equal(fig.frame, fig.render_direct())
    fig.controls["mode"].value = "exp2"
    fig.controls["fog_color"].value = "#204060"
    assert np.array_equal(fig.frame, fig.render_direct(density=0.8, mode="exp2", fog_color="#204060"))
    # the image widget holds exactly this frame once still (lossless PNG outside a running event loop)
    from PIL import Image
    import io

    shown = np.asarray(Image.open(io.BytesIO(fig.view.frame)))
    assert fig.view.frame_format == "png" and shown.shape[2] == 3, "an opaque RGB PNG: what the framebuffer holds"
    assert np.array_equal(shown, fig.frame[..., :3])
    image_route = _fig(world, route="image")
    image_route.controls["density"].value = 0.8
    shown = np.asarray(Image.open(io.BytesIO(image_route.view.value)))
    assert image_route.view.format == "png" and np.array_equal(shown, image_route.frame[..., :3])


def test_set_and_orbit(world):
    fig = _fig(world)
    frame = fig.set(density=0.5, fog=False)
    assert np.array_equal(frame, fig.render_direct()) and fig.values["fog"] is False
    before = fig.frame.copy()
    fig.orbit(40, 10)
    assert not np.array_equal(fig.frame, before)
    assert np.array_equal(fig.frame, fig.render_direct())


def test_nan_and_inf_are_refused_and_the_frame_stays(world):
    fig = _fig(world)
    frame = fig.frame.copy()
    for bad in (math.nan, math.inf):
        with pytest.raises(ValueError, match="finite"):
            fig.set(density=bad)
        with pytest.raises(TraitError, match="finite"):
            fig.controls["density"].value = bad
        assert "finite" in fig.error and "finite" in fig.status.value
        assert fig.controls["density"].value == 0.2 and fig.values["density"] == 0.2
        assert np.array_equal(fig.frame, frame)
    with pytest.raises(ValueError, match="valid options"):
        fig.set(mode="cubic")
    with pytest.raises(ValueError, match="no control named"):
        fig.set(densty=0.1)


def test_render_errors_keep_the_previous_frame(world):
    calls = []

    def render(x):
        calls.append(x)
        if x > 0.5:
            raise ValueError("x too large for this demo")
        return np.full((8, 8, 4), int(x * 255), np.uint8)

    fig = viewer.Figure(render, [viewer.slider("x", 0, 1, 0.1)])
    good = fig.frame.copy()
    fig.controls["x"].value = 0.9
    assert "too large" in fig.status.value and np.array_equal(fig.frame, good)
    fig.controls["x"].value = 0.3
    assert fig.error is None and fig.frame[0, 0, 0] == int(0.3 * 255)


@pytest.mark.parametrize("spec, word", [
    ({"type": "knob", "name": "x"}, "valid types: float, int, choice, toggle, color"),
    ({"type": "float", "name": "x", "min": 1, "max": 0, "value": 0.5}, "min < max"),
    ({"type": "float", "name": "x", "min": 0, "max": 1, "value": 2}, "outside"),
    ({"type": "float", "name": "x", "min": 0, "max": math.nan, "value": 0}, "finite"),
    ({"type": "choice", "name": "m", "options": ["a"], "value": "b"}, "not one of"),
    ({"type": "color", "name": "c", "value": "blue"}, "#rrggbb"),
    ({"type": "toggle", "name": "not an identifier"}, "identifier"),
    ("slider", "dict"),
])
def test_bad_control_specs(spec, word):
    with pytest.raises(ValueError) as err:
        viewer.Figure(lambda **kw: np.zeros((4, 4, 4), np.uint8), [spec])
    assert word in str(err.value)


def test_bad_route_and_bad_frame():
    with pytest.raises(ValueError, match="valid routes: viewport, image, rfb"):
        viewer.Figure(lambda: np.zeros((4, 4, 4), np.uint8), [], route="canvas")
    with pytest.raises(ValueError, match="uint8"):
        viewer.Figure(lambda: np.zeros((4, 4)), [])


def test_static_png_in_the_output_and_sweep(world):
    fig = _fig(world, main="density")
    bundle = fig._repr_mimebundle_()
    assert bundle["image/png"][:8] == b"\x89PNG\r\n\x1a\n"
    assert "application/vnd.jupyter.widget-view+json" in bundle
    frames = fig.sweep(5)
    assert [v for v, _ in frames] == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert np.array_equal(frames[-1][1], fig.render_direct(density=1.0))
    assert fig.values["density"] == 0.2


def test_rfb_route_renders_the_same_frame(world):
    fig = _fig(world, route="rfb")
    fig.controls["density"].value = 0.6
    assert np.array_equal(fig.view.get_frame(), fig.render_direct()[..., :3])


def test_a_late_browser_echo_of_an_old_kernel_value_does_not_undo_the_last_one(world):
    fig = _fig(world)
    slider = fig.controls["density"]
    for v in (0.455, 0.61, 0.375):                      # values set from a cell, quickly
        slider.value = v
    slider.set_state({"value": 0.45500000000000007})    # the browser's re-snapped echo of 0.455, arriving late
    assert slider.value == 0.375 and fig.values["density"] == 0.375
    assert np.array_equal(fig.frame, fig.render_direct(density=0.375))
    slider.set_state({"value": 0.37500000000000006})    # an echo of the current value changes nothing
    assert slider.value == 0.375
    slider.set_state({"value": 0.6})                    # a real move in the browser is taken
    assert slider.value == 0.6 and np.array_equal(fig.frame, fig.render_direct(density=0.6))
    slider.set_state({"value": 0.455})                  # exactly an old value is a real move too
    assert slider.value == 0.455


def test_figure_takes_a_figure_object_with_its_title_main_camera_and_caption():
    class Ramp:
        title, main, camera = "ramp", "b", None

        def __init__(self):
            self.drawn = []

        def controls(self):
            return [viewer.slider("a", 0, 1, 0.5), viewer.int_slider("b", 0, 255, 10)]

        def render(self, a, b):
            self.drawn.append((a, b))
            return np.full((4, 4, 4), b, np.uint8)

        def caption(self):
            return f"last b = {self.drawn[-1][1]}"

    obj = Ramp()
    fig = viewer.Figure(obj)
    assert fig.source is obj and fig.main == "b" and fig.title == "ramp"
    fig.set(b=77)
    assert fig.frame[0, 0, 0] == 77 and fig.caption.value == "last b = 77"
    with pytest.raises(ValueError, match="controls"):
        viewer.Figure(lambda: np.zeros((4, 4, 4), np.uint8))
    with pytest.raises(ValueError, match="figure object"):
        viewer.Figure(42)
