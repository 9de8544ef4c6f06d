"""The viewport route: frames as binary buffers, the main control's range pre-rendered into the browser's cache,
invalidated when anything else changes, and the exact frame at rest."""
import asyncio
import io

import numpy as np
import pytest
from PIL import Image

from glfx import viewer, viewport as vp


class Bars:
    """A cheap figure: the main control moves a bar, `tint` is another control."""

    title, main, camera = "bars", "x", None

    def __init__(self):
        self.renders = 0

    def controls(self):
        return [viewer.slider("x", 0.0, 1.0, 0.5, 0.05), viewer.slider("tint", 0.0, 1.0, 0.0, 0.1)]

    def render(self, x, tint):
        self.renders += 1
        img = np.zeros((48, 64, 4), np.uint8)
        img[..., 3] = 90                                   # translucent alpha: the viewport must not show it
        img[..., 2] = int(tint * 255)
        img[:, : int(round(x * 63)) + 1, 0] = 255
        return img


def decode(data) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(bytes(data))).convert("RGB")).astype(int)


def test_grid_index_and_value_follow_the_slider_steps():
    spec = viewer.check_spec(viewer.slider("x", 0.0, 1.0, 0.5, 0.05))
    g = {"kind": "float", "min": 0.0, "step": 0.05, "count": 21, "every": 1}
    assert vp.index_of(g, spec, 0.35000000000000003) == 7      # the front end's float arithmetic
    assert vp.index_of(g, spec, 0.333) == -1                   # off the grid: a round trip
    assert vp.value_at(g, spec, 7) == 0.35
    assert vp.fill_order(g, 10)[:3] == [10, 9, 11]
    wide = {"kind": "float", "min": 0.0, "step": 0.001, "count": 1001, "every": 9}
    order = vp.fill_order(wide, 500)
    assert len(order) <= vp.MAX_GRID + 1 and 1000 in order


def run_with_front_end(steps):
    """Make the figure under a running loop, say 'ready' as the browser does, run `steps(fig, sent)`."""
    async def main():
        fig = viewer.Figure(Bars())
        sent = []
        fig.view.send = lambda content, buffers=None: sent.append((content, list(buffers or [])))
        fig._on_view_msg(fig.view, {"kind": "ready"}, [])
        return await steps(fig, sent)

    return asyncio.run(main())


async def until(cond, seconds=10.0):
    for _ in range(int(seconds / 0.01)):
        if cond():
            return True
        await asyncio.sleep(0.01)
    return False


def test_the_fill_sends_every_step_nearest_first_each_the_render_of_its_value():
    async def steps(fig, sent):
        assert await until(lambda: len(fig._sent) == 21)
        return fig, sent

    fig, sent = run_with_front_end(steps)
    indexes = [i for content, _ in sent for i in content["indexes"]]
    assert sorted(indexes) == list(range(21)) and indexes[0] == 10, "nearest the current value first"
    assert all(content["gen"] == 0 for content, _ in sent)
    for content, buffers in sent:
        for i, data in zip(content["indexes"], buffers):
            want = fig.render_direct(x=0.05 * i)[..., :3].astype(int)
            assert np.abs(decode(data) - want).mean() < 4, f"step {i}: the cached JPEG is not the render of x={0.05 * i}"
    assert fig._sent_bytes <= vp.CACHE_BUDGET
    st = fig.cache_stats
    assert st["frames"] == 21 and st["bytes"] == fig._sent_bytes and 0 <= st["first_s"] <= st["full_s"]


def test_a_cached_step_paints_from_the_cache_then_the_exact_png_comes_at_rest():
    async def steps(fig, sent):
        await until(lambda: len(fig._sent) == 21)
        n = fig.source.renders
        fig.controls["x"].value = 0.8                     # as the browser's slider sends it
        assert fig.source.renders == n, "a cached step must not render during the drag"
        await asyncio.sleep(fig.settle + 0.2)
        return fig

    fig = run_with_front_end(steps)
    shown = decode(fig.view.frame)
    assert fig.view.frame_format == "png" and fig.view.frame_key == [0, 16]
    assert np.array_equal(shown, fig.render_direct(x=0.8)[..., :3]), "at rest: the exact frame, opaque"


def test_another_control_invalidates_the_cache_and_it_refills_around_the_value():
    async def steps(fig, sent):
        await until(lambda: len(fig._sent) == 21)
        fig.controls["tint"].value = 0.5
        assert fig._gen == 1 and not fig._sent
        assert await until(lambda: len(fig._sent) == 21)
        return fig, sent

    fig, sent = run_with_front_end(steps)
    new = [(c, b) for c, b in sent if c["gen"] == 1]
    assert new and new[0][0]["indexes"][0] == 10
    i, data = new[-1][0]["indexes"][-1], new[-1][1][-1]
    want = fig.render_direct(x=0.05 * i, tint=0.5)[..., :3].astype(int)
    assert np.abs(decode(data) - want).mean() < 4
    assert fig.view.frame_key[0] == 1


def test_closing_a_figure_stops_its_fill():
    async def steps(fig, sent):
        await until(lambda: len(fig._sent) >= 2)
        fig.close()
        before = len(sent)
        await asyncio.sleep(0.3)
        return before, len(sent)

    before, after = run_with_front_end(steps)
    assert before == after


@pytest.mark.parametrize("route", ["viewport", "image"])
def test_shown_frames_are_opaque_rgb_of_a_translucent_framebuffer(route):
    fig = viewer.Figure(Bars(), route=route)
    data = fig.view.frame if route == "viewport" else fig.view.value
    img = Image.open(io.BytesIO(bytes(data)))
    assert img.mode == "RGB"
    assert np.array_equal(np.asarray(img), fig.frame[..., :3])
    assert Image.open(io.BytesIO(fig._repr_mimebundle_()["image/png"])).mode == "RGB"


def test_without_the_cache_the_viewport_takes_the_round_trip():
    async def main():
        fig = viewer.Figure(Bars(), cache=False)
        sent = []
        fig.view.send = lambda content, buffers=None: sent.append(content)
        fig._on_view_msg(fig.view, {"kind": "ready"}, [])
        await asyncio.sleep(0.3)
        n = fig.source.renders
        fig.controls["x"].value = 0.8
        return fig, sent, fig.source.renders - n

    fig, sent, renders = asyncio.run(main())
    assert sent == [] and renders == 1


def test_a_fine_main_slider_gets_the_grid_as_its_step():
    class Fine(Bars):
        def controls(self):
            return [viewer.slider("x", 0.0, 1.0, 0.5, 0.001), viewer.slider("tint", 0.0, 1.0, 0.0, 0.1)]

    fig = viewer.Figure(Fine())
    g = fig._grid
    assert g["count"] <= vp.MAX_GRID and g["every"] == 1
    assert fig.controls["x"].step == pytest.approx(g["step"]) and g["step"] >= 0.001
    assert len(vp.fill_order(g, 0)) == g["count"], "every reachable position is a cached frame"
    assert g["step"] == 0.01 and vp.index_of(g, fig.specs["x"], 1.0) == g["count"] - 1, "both ends on the grid"
    spec = viewer.check_spec(viewer.int_slider("az", 0, 360, 0, 1))
    assert vp.grid_step(spec, 1) == 4 and vp.grid_step(viewer.check_spec(viewer.slider("d", 0, 1.5, 0, 0.001)), 0.001) == 0.02
    assert viewer.Figure(Fine(), cache=False).controls["x"].step == 0.001


def test_the_exact_frame_sent_again_still_reaches_the_browser():
    """The browser may have painted cached frames over the last PNG: sending the same PNG again must still sync."""
    fig = viewer.Figure(Bars())
    seq = fig.view.frame_seq
    fig.set(x=0.8)
    fig.set(x=0.5)
    png = bytes(fig.view.frame)
    fig.refresh()
    assert bytes(fig.view.frame) == png and fig.view.frame_seq == seq + 3
