"""A figure frees what it holds, refuses bad values without poisoning its state, and never shows a stale frame
when called from another thread (issue: figures that free what they hold and never break)."""
import asyncio
import math
import threading
import time

from ipywidgets.widgets.widget import _instances
import numpy as np
import pytest

from glfx import scene, viewer


class Gradient:
    """A figure object that counts its close() calls; refuses level == cut in 'linear' mode (like LINEAR start == end)."""

    title, main, camera = "gradient", "level", None
    delay = 0.0            # seconds each render takes (a slow figure makes a stale frame visible)

    def __init__(self, orbit=False):
        self.closed = 0
        if orbit:
            self.camera = scene.Camera.orbit(30, 20, 5.0)

    def controls(self):
        return [viewer.int_slider("level", 0, 255, 10), viewer.int_slider("cut", 0, 255, 200),
                viewer.choice("mode", ["flat", "linear"], "flat")]

    def render(self, level, cut, mode, camera=None):
        if mode == "linear" and level == cut:
            raise ValueError("linear needs level != cut")
        time.sleep(self.delay)
        tint = 0 if camera is None else int(abs(camera.eye[0]) * 10) % 256
        return np.full((8, 8, 4), (level, cut, tint, 255), np.uint8)

    def close(self):
        self.closed += 1


def live_widgets() -> int:
    return len(_instances)


def test_close_releases_every_widget_and_the_figure_object_once():
    before = live_widgets()
    obj = Gradient(orbit=True)
    fig = viewer.Figure(obj)
    assert live_widgets() > before
    fig.close()
    fig.close()
    assert live_widgets() == before, "widgets (controls, layouts, styles, view, mouse events) left open"
    assert obj.closed == 1
    with pytest.raises(ValueError, match="closed"):
        fig.set(level=3)
    with viewer.Figure(Gradient()) as fig2:
        fig2.set(level=5)
    assert fig2.closed and live_widgets() == before


def test_a_new_figure_of_the_same_object_closes_the_old_figure_but_not_the_object():
    obj = Gradient()
    old = viewer.Figure(obj)
    new = viewer.Figure(obj)
    assert old.closed and not new.closed and obj.closed == 0
    assert new.set(level=40)[0, 0, 0] == 40


def test_a_cell_run_again_closes_the_figure_it_made_before(monkeypatch):
    runs = iter(range(100))
    monkeypatch.setattr(viewer, "cell_key", lambda: ("cell-abc", 1))
    first_obj = Gradient()
    first = viewer.Figure(first_obj)
    second = viewer.Figure(Gradient())
    assert first.closed and first_obj.closed == 1 and not second.closed
    monkeypatch.setattr(viewer, "cell_key", lambda: ("another cell", next(runs)))
    third = viewer.Figure(Gradient())
    assert not second.closed and not third.closed


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, "10"])
def test_orbit_refuses_non_finite_angles_and_keeps_the_camera(bad):
    fig = viewer.Figure(Gradient(orbit=True))
    eye = fig.camera.eye
    with pytest.raises(ValueError, match="d_azimuth"):
        fig.orbit(bad, 0)
    with pytest.raises(ValueError, match="d_elevation"):
        fig.orbit(0, bad)
    assert fig.camera.eye == eye and np.all(np.isfinite(fig.camera.eye))
    frame = fig.orbit(20, 5)
    assert np.array_equal(frame, fig.render_direct())


def test_a_refused_combination_rolls_back_to_the_last_frame_with_one_message():
    fig = viewer.Figure(Gradient())
    fig.set(mode="linear", level=50)
    good = fig.frame.copy()
    with pytest.raises(ValueError) as err:
        fig.set(level=200)                       # == cut in linear mode: refused by the render
    assert str(err.value) == "linear needs level != cut", "one message, not 'ValueError: ValueError: ...'"
    assert fig.values["level"] == 50 and fig.controls["level"].value == 50, "values rolled back"
    assert np.array_equal(fig.frame, good)
    assert np.array_equal(fig.set(cut=90), fig.render_direct(level=50, cut=90)), "unrelated change keeps working"
    fig.controls["level"].value = 90             # the same refusal from the widget: rolled back, status says why
    assert fig.values["level"] == 50 and fig.controls["level"].value == 50
    assert "level != cut" in fig.status.value


@pytest.mark.parametrize("bad", [2.7, "3", True])
def test_integer_controls_refuse_non_integers(bad):
    fig = viewer.Figure(Gradient())
    with pytest.raises(ValueError):
        fig.set(level=bad)
    assert fig.values["level"] == 10
    assert fig.set(level=3.0)[0, 0, 0] == 3            # a whole float is a whole number


def test_set_and_orbit_from_a_worker_return_the_new_frame_inside_a_running_loop():
    seen = []

    async def main():
        obj = Gradient(orbit=True)
        obj.delay = 0.05
        fig = viewer.Figure(obj)
        loop = asyncio.get_running_loop()

        def worker():
            seen.append(fig.set(level=123)[0, 0, 0])
            frame = fig.orbit(45, 0)
            seen.append(np.array_equal(frame, fig.frame))
            seen.append(threading.current_thread().name)

        await loop.run_in_executor(None, worker)
        return fig

    fig = asyncio.run(main())
    assert seen[0] == 123 and seen[1] is True
    assert fig.frame[0, 0, 0] == 123 and np.array_equal(fig.frame, fig.render_direct())


def refusal_on_a_thread(fn, error, name="worker") -> str:
    """Run fn() on a new thread (joined); the message of the `error` it raised there."""
    box = {}

    def worker():
        try:
            fn()
        except error as exc:
            box["msg"] = str(exc)

    t = threading.Thread(target=worker, name=name)
    t.start()
    t.join()
    return box.get("msg", f"no {error.__name__} raised")


def test_without_a_running_loop_a_worker_gets_the_thread_rule_not_an_old_frame():
    fig = viewer.Figure(Gradient())
    msg = refusal_on_a_thread(lambda: fig.set(level=99), RuntimeError, "student-thread")
    assert "student-thread" in msg and "owns the OpenGL context" in msg
    assert fig.values["level"] == 10


def test_a_busy_gl_thread_times_out_with_a_clear_error():
    async def main():
        fig = viewer.Figure(Gradient())
        fig.timeout = 0.2
        # joined at once: the GL thread is busy waiting for the worker, so it cannot render for it
        msg = refusal_on_a_thread(lambda: fig.set(level=77), TimeoutError)
        await asyncio.sleep(0.05)
        return msg

    assert "did not render within 0.2 s" in asyncio.run(main())


def test_a_figure_made_off_the_gl_thread_names_the_thread_rule():
    scene.Renderer((8, 8))                        # the context exists, owned by this (main) thread
    msg = refusal_on_a_thread(lambda: viewer.Figure(Gradient()), RuntimeError, "maker")
    assert "maker" in msg and "thread that owns the OpenGL context" in msg


@pytest.mark.parametrize("spec", [viewer.slider("a", 0, 1), viewer.int_slider("n", 0, 9), viewer.color("c"),
                                  viewer.toggle("t"), viewer.choice("m", ["a", "b"])])
@pytest.mark.parametrize("route", ["viewport", "image"])
def test_no_widget_outlives_its_figure_whatever_the_control(spec, route):
    before = live_widgets()
    viewer.Figure(lambda **kw: np.zeros((8, 8, 4), np.uint8), [spec], route=route, title="t").close()
    assert live_widgets() == before
