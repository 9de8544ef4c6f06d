"""The orbit controller (glfx.orbit): one event vocabulary, pointer down / move / up, fed by every viewer route."""
import asyncio

import numpy as np
import pytest

from glfx import orbit, scene, viewer


def test_a_drag_turns_half_a_degree_a_pixel_and_stops_at_the_poles():
    o = orbit.Orbit(scene.Camera.orbit(30, 20, 5.0))
    assert o.move(10, 10) is False, "no button down: the pointer only passes over"
    o.down(100, 100)
    assert o.move(120, 90) is True and o.dragging
    assert o.azimuth == pytest.approx(20.0) and o.elevation == pytest.approx(15.0)
    o.move(120, 90 + 1000)                      # far down: the elevation stops short of the pole
    assert o.elevation == orbit.MAX_ELEVATION
    assert o.up() is True and o.up() is False and not o.dragging
    assert np.allclose(o.camera.eye, scene.Camera.orbit(o.azimuth, o.elevation, 5.0).eye)
    assert o.generation == 2, "each turn is a new view"


def test_reset_takes_a_camera_back_and_counts_as_a_change():
    cam = scene.Camera.orbit(-40, 35, 4.0, (0.0, 0.2, 0.0))
    o = orbit.Orbit(cam)
    assert (o.azimuth, o.elevation, o.distance) == pytest.approx((-40, 35, 4.0))
    o.turn(10, 0)
    o.reset(cam)
    assert o.camera is cam and o.generation == 2
    with pytest.raises(ValueError, match="d_azimuth"):
        o.turn(float("nan"), 0)


class Spin:
    title, main = "spin", "x"

    def __init__(self):
        self.camera = scene.Camera.orbit(0, 10, 5.0)

    def controls(self):
        return [viewer.slider("x", 0, 1, 0.5)]

    def render(self, x, camera):
        return np.full((8, 8, 4), int(abs(camera.eye[0]) * 40) % 256, np.uint8)


@pytest.mark.parametrize("route", ["viewport", "image", "rfb"])
def test_every_route_feeds_the_same_pointer_events(route):
    """The page's pointer messages (viewport), ipyevents' mouse events (image), jupyter_rfb's events (rfb)."""
    async def main():
        fig = viewer.Figure(Spin(), route=route)
        events = {
            "viewport": lambda kind, x, y: fig.view.receive({"kind": "pointer", "type": kind, "x": x, "y": y}),
            "image": lambda kind, x, y: fig.transport.on_mouse(
                {"type": {"down": "mousedown", "move": "mousemove", "up": "mouseup"}[kind], "clientX": x,
                 "clientY": y, "buttons": 1}),
            "rfb": lambda kind, x, y: fig.view.handle_event({"event_type": f"pointer_{kind}", "x": x, "y": y}),
        }[route]
        for kind, x, y in (("down", 50, 50), ("move", 90, 50), ("move", 90, 60), ("up", 90, 60)):
            events(kind, x, y)
        await asyncio.sleep(fig.settle + 0.1)
        return fig

    fig = asyncio.run(main())
    assert fig.orbit_control.azimuth == pytest.approx(340.0) and fig.orbit_control.elevation == pytest.approx(15.0)
    assert np.array_equal(fig.frame, fig.render_direct()), "at rest: the frame of the turned camera"
