"""The viewport route: frames as binary buffers, the frame cache (the states one step away from any control, keyed by
the whole state, nearest first, pre-rendered into the browser), a miss rendered before the next fill frame, and the
exact frame at rest. Through public API only: fig.cache.stats / state(), fig.view.receive() for the browser's words."""
import asyncio
import io

import numpy as np
import pytest
import simplejpeg
from PIL import Image

from glfx import controls, viewer, viewport as vp


class Bars:
    """A cheap figure: the main control moves a bar, `tint` is another slider, `mode` a choice, `flip` a toggle."""

    title, main, camera = "bars", "x", None
    delay = 0.0

    def __init__(self):
        self.renders = []           # (values, draft) of every render, in order
        self.draft = False

    def controls(self):
        return [controls.slider("x", 0.0, 1.0, 0.5, 0.05), controls.slider("tint", 0.0, 1.0, 0.0, 0.1),
                controls.choice("mode", ["a", "b", "c"], "a"), controls.toggle("flip", False)]

    def set_draft(self, on):
        self.draft = on

    def render(self, x, tint, mode="a", flip=False):
        import time

        time.sleep(self.delay)
        self.renders.append((dict(x=x, tint=tint, mode=mode, flip=flip), self.draft))
        img = np.zeros((48, 64, 4), np.uint8)
        img[..., 3] = 90                                   # translucent alpha: the viewport must not show it
        img[..., 2] = int(tint * 255)
        img[..., 1] = 60 * "abc".index(mode) + (100 if flip else 0)
        img[:, : int(round(x * 63)) + 1, 0] = 255
        return img


def decode(data) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(bytes(data))).convert("RGB")).astype(int)


def test_grid_index_and_value_follow_the_slider_steps():
    spec = controls.check_spec(controls.slider("x", 0.0, 1.0, 0.5, 0.05))
    g = vp.grid(spec)
    assert g["count"] == 21 and g["step"] == 0.05
    assert vp.index_of(g, spec, 0.35000000000000003) == 7      # the front end's float arithmetic
    assert vp.index_of(g, spec, 0.333) is None                 # off the grid: a round trip
    assert vp.value_at(g, spec, 7) == 0.35
    choice = controls.check_spec(controls.choice("m", ["a", "b"]))
    assert vp.index_of(vp.grid(choice), choice, "b") == 1 and vp.index_of(vp.grid(choice), choice, "z") is None


def test_positions_are_the_sliders_own_steps_for_the_figure_the_flipbook_and_the_tests():
    spec = controls.check_spec(controls.slider("d", 0.0, 1.0, 0.37, 0.01))
    assert vp.positions(spec, n=5) == [0.0, 0.25, 0.5, 0.75, 1.0]
    held = vp.positions(spec, n=24, at=0.37)
    assert 0.37 in held and held[0] == 0.0 and held[-1] == 1.0 and len(held) <= 24
    assert vp.positions(spec, 0.25) == [0.0, 0.25, 0.5, 0.75, 1.0], "the widget's step when given"
    assert vp.positions(controls.check_spec(controls.int_slider("k", 0, 5, 2))) == [0, 1, 2, 3, 4, 5]
    assert vp.positions(controls.check_spec(controls.toggle("t"))) == [False, True]


def test_the_plan_is_nearest_first_across_controls():
    """Main ±1, ±2, ±3; then every other control ±1 (the control moved last first); then the rest, nearest first."""
    specs = controls.check_specs(Bars().controls())
    grids = [vp.grid(s) for s in specs.values()]
    values = {"x": 0.5, "tint": 0.5, "mode": "b", "flip": False}
    order = vp.plan(grids, specs, values, "x", moved="flip")
    assert order[:6] == [("x", 0.55), ("x", 0.45), ("x", 0.6), ("x", 0.4), ("x", 0.65), ("x", 0.35)]
    assert order[6:11] == [("flip", True), ("tint", 0.6), ("tint", 0.4), ("mode", "c"), ("mode", "a")]
    rest = order[11:]
    assert ("tint", 0.7) in rest and ("tint", 0.3) in rest and ("tint", 0.8) not in rest, "other sliders: ±2"
    assert {v for n, v in order if n == "x"} == {round(0.05 * i, 10) for i in range(21)} - {0.5}, "the whole range"
    distances = [round(abs(v - 0.5) / (0.05 if n == "x" else 0.1)) for n, v in rest]
    assert distances == sorted(distances), "the rest nearest first"
    assert vp.plan(grids, specs, {**values, "tint": 0.55}, "x") == [], "a value off its grid: nothing to key"


def test_a_state_key_is_the_whole_state():
    specs = controls.check_specs(Bars().controls())
    grids = [vp.grid(s) for s in specs.values()]
    a = vp.state_key(grids, specs, {"x": 0.5, "tint": 0.2, "mode": "c", "flip": True}, 3)
    assert a == "3|10,2,2,1"
    assert vp.state_key(grids, specs, {"x": 0.5, "tint": 0.25, "mode": "c", "flip": True}) is None


def run_with_front_end(steps, obj=None, **kw):
    """Make the figure under a running loop, say 'ready' as the browser does, run `steps(fig, sent)`."""
    async def main():
        fig = viewer.Figure(obj or Bars(), **kw)
        sent = []
        fig.view.send = lambda content, buffers=None: sent.append((content, list(buffers or [])))
        fig.view.receive({"kind": "ready"})
        return await steps(fig, sent)

    return asyncio.run(main())


async def until(cond, seconds=10.0):
    for _ in range(int(seconds / 0.01)):
        if cond():
            return True
        await asyncio.sleep(0.01)
    return False


def full(fig):
    return lambda: not fig.cache.state()["filling"] and fig.cache.stats["full_s"] is not None


def from_browser(fig, name, value):
    """Change a control as the browser's widget does (a comm message's state), not as code would."""
    w = fig.controls[name]
    if fig.specs[name]["type"] == "choice":
        w.set_state({"index": fig.specs[name]["options"].index(value)})
    else:
        w.set_state({"value": value})


def frames_sent(sent):
    return [(k, data) for content, buffers in sent if content["kind"] == "frames"
            for k, data in zip(content["keys"], buffers)]


def test_at_rest_the_browser_holds_every_state_one_step_away_each_the_render_of_its_state():
    async def steps(fig, sent):
        assert await until(full(fig))
        return fig, sent

    fig, sent = run_with_front_end(steps)
    state = fig.cache.state()
    planned = [(name, v) for _, name, v in state["plan"]]
    # main: the 20 other positions; tint 0.0: +1, +2; mode: b, c; flip: on
    assert len(planned) == 20 + 2 + 2 + 1 and state["held"] == sorted(k for k, _, _ in state["plan"])
    keys = [k for k, _ in frames_sent(sent)]
    assert keys == [k for k, _, _ in state["plan"]], "sent in fill order"
    assert planned[:6] == [("x", 0.55), ("x", 0.45), ("x", 0.6), ("x", 0.4), ("x", 0.65), ("x", 0.35)]
    assert planned[6:9] == [("tint", 0.1), ("mode", "b"), ("flip", True)], "then every other control ±1"
    for (key, data), (_, name, v) in zip(frames_sent(sent), state["plan"]):
        want = fig.render_direct(**{name: v})[..., :3].astype(int)
        assert np.abs(decode(data) - want).mean() < 4, f"{key}: the cached JPEG is not the render of {name}={v}"
    st = fig.cache.stats
    assert st["sent"] == 25 and st["bytes"] == state["bytes"] <= vp.CACHE_BUDGET and 0 <= st["first_s"] <= st["full_s"]


class Middle(Bars):
    """Bars opening mid-range on every other control, so each has neighbours on both sides."""

    def controls(self):
        return [controls.slider("x", 0.0, 1.0, 0.5, 0.05), controls.slider("tint", 0.0, 1.0, 0.5, 0.1),
                controls.choice("mode", ["a", "b", "c"], "b"), controls.toggle("flip", True)]


def test_at_rest_the_cache_holds_the_main_range_two_steps_of_each_slider_and_every_other_option_in_fill_order():
    """Issue 24, point 2, from a state where every control can move both ways: once the figure rests the browser
    holds the main control's range, one and two steps either side of every other slider, the other options of each
    choice and toggle, nothing else; sent main ±3 first, then every other control ±1, then the rest nearest first."""
    async def steps(fig, sent):
        assert await until(full(fig))
        return fig, sent

    fig, sent = run_with_front_end(steps, Middle())
    state = fig.cache.state()
    planned = [(name, v) for _, name, v in state["plan"]]
    x_range = {round(0.05 * i, 10) for i in range(21)} - {0.5}
    want = ({("x", v) for v in x_range} | {("tint", 0.3), ("tint", 0.4), ("tint", 0.6), ("tint", 0.7)}
            | {("mode", "a"), ("mode", "c"), ("flip", False)})
    assert {(n, round(v, 10) if isinstance(v, float) else v) for n, v in planned} == want
    assert len(planned) == len(want) == 27, "each state once"
    assert sorted(state["held"]) == sorted(k for k, _, _ in state["plan"]), "the browser holds the whole plan"
    assert [k for k, _ in frames_sent(sent)] == [k for k, _, _ in state["plan"]], "sent in fill order"
    assert planned[:6] == [("x", 0.55), ("x", 0.45), ("x", 0.6), ("x", 0.4), ("x", 0.65), ("x", 0.35)]
    assert set(planned[6:11]) == {("tint", 0.6), ("tint", 0.4), ("mode", "c"), ("mode", "a"), ("flip", False)}
    rest = planned[11:]
    assert {("tint", 0.7), ("tint", 0.3)} <= set(rest)
    steps_away = [round(abs(v - 0.5) / (0.05 if n == "x" else 0.1)) for n, v in rest]
    assert steps_away == sorted(steps_away) and min(steps_away) == 2, "then the rest, nearest first"
    for (key, data), (_, name, v) in zip(frames_sent(sent), state["plan"]):
        want_px = fig.render_direct(**{name: v})[..., :3].astype(int)
        assert np.abs(decode(data) - want_px).mean() < 4, f"{key}: the cached JPEG is not the render of {name}={v}"


def test_fill_frames_are_drafts():
    async def steps(fig, sent):
        n = len(fig.source.renders)
        assert await until(full(fig))
        return fig.source.renders[n:]

    fills = run_with_front_end(steps)
    assert len(fills) == 25 and all(draft for _, draft in fills), "a fill frame costs one draft render at most"


def test_one_step_of_any_control_paints_from_the_cache_then_the_exact_png_comes_at_rest():
    async def steps(fig, sent):
        assert await until(full(fig))
        seen = []
        for name, v in (("x", 0.8), ("tint", 0.1), ("mode", "b"), ("flip", True)):
            n = len(fig.source.renders)
            from_browser(fig, name, v)
            assert len(fig.source.renders) == n, f"one step of {name} must not render while it moves"
            await asyncio.sleep(fig.settle + 0.1)
            seen.append((name, fig.view.frame_format, decode(fig.view.frame), fig.render_direct()[..., :3]))
            assert await until(full(fig))
        return seen

    for name, fmt, shown, want in run_with_front_end(steps):
        assert fmt == "png" and np.array_equal(shown, want), f"after {name}: at rest, the exact frame, opaque"


def test_a_rest_keeps_what_the_new_plan_wants_and_the_browser_drops_the_rest():
    async def steps(fig, sent):
        assert await until(full(fig))
        before = set(fig.cache.state()["held"])
        n = len(sent)
        from_browser(fig, "tint", 0.1)
        await asyncio.sleep(fig.settle + 0.05)
        keep = [c for c, _ in sent[n:] if c["kind"] == "keep"]
        assert await until(full(fig))
        return fig, before, keep, frames_sent(sent[n:])

    fig, before, keep, new = run_with_front_end(steps)
    after = set(fig.cache.state()["held"])
    assert keep and set(keep[0]["keys"]) == before & after, "the browser keeps what both plans want, drops the rest"
    assert "0|10,2,0,0" in before & after, "tint 0.2 was ±2 of the old state and is ±1 of the new one"
    assert not {k for k, _ in new} & before, "nothing the browser held is rendered again"
    assert "0|10,0,0,0" in {k for k, _ in new}, "the old state is a neighbour now (the exact PNG was not cached)"


def test_a_miss_is_rendered_before_the_next_fill_frame():
    """A change the browser cannot paint (an option not filled yet) arrives while the cache fills: the next render
    is that change's, then the fill waits until the controls rest again."""
    obj = Bars()
    obj.delay = 0.01

    async def steps(fig, sent):
        assert await until(lambda: fig.cache.stats["rendered"] >= 3)      # the fill is running
        assert fig.cache.state()["filling"]
        n = len(obj.renders)
        from_browser(fig, "mode", "c")                                     # not filled yet: a miss
        miss = obj.renders[n:]
        await asyncio.sleep(fig.settle / 2)
        during = obj.renders[n + 1:]
        assert await until(full(fig))
        return miss, during, fig

    miss, during, fig = run_with_front_end(steps, obj)
    assert miss and miss[0][0]["mode"] == "c", "the miss renders at once, before any further fill frame"
    assert miss[0][1] is True, "a student's miss is a draft (the exact frame comes at rest)"
    assert during == [], "no fill frame while the controls move"
    assert fig.values["mode"] == "c" and fig.cache.state()["held"], "the fill resumed at rest"


def test_closing_a_figure_stops_its_fill():
    async def steps(fig, sent):
        await until(lambda: len(frames_sent(sent)) >= 2)
        fig.close()
        before = len(sent)
        await asyncio.sleep(0.3)
        return before, len(sent)

    before, after = run_with_front_end(steps)
    assert before == after


def test_the_byte_budget_bounds_what_the_browser_holds():
    async def steps(fig, sent):
        fig.cache.budget = 5_000
        assert await until(lambda: fig.cache.stats["rendered"] > 0 and not fig.cache.state()["filling"])
        return fig

    fig = run_with_front_end(steps)
    st = fig.cache.stats
    assert st["bytes"] <= 5_000 and st["over_budget"] > 0 and fig.cache.state()["held"]


@pytest.mark.parametrize("route", ["viewport", "image"])
def test_shown_frames_are_opaque_rgb_of_a_translucent_framebuffer(route):
    fig = viewer.Figure(Bars(), route=route)
    data = fig.view.frame if route == "viewport" else fig.view.value
    img = Image.open(io.BytesIO(bytes(data)))
    assert img.mode == "RGB"
    assert np.array_equal(np.asarray(img), fig.frame[..., :3])
    assert Image.open(io.BytesIO(fig._repr_mimebundle_()["image/png"])).mode == "RGB"


def test_without_the_cache_the_viewport_takes_the_round_trip():
    async def steps(fig, sent):
        await asyncio.sleep(0.3)
        n = len(fig.source.renders)
        from_browser(fig, "x", 0.8)
        return fig, sent, len(fig.source.renders) - n

    fig, sent, renders = run_with_front_end(steps, cache=False)
    assert fig.cache is None and sent == [] and renders == 1


def test_a_fine_main_slider_gets_the_grid_as_its_step():
    class Fine(Bars):
        def controls(self):
            return [controls.slider("x", 0.0, 1.0, 0.5, 0.001), controls.slider("tint", 0.0, 1.0, 0.0, 0.1)]

    fig = viewer.Figure(Fine())
    g = fig.cache.grids[0]
    assert g["count"] <= vp.MAX_GRID and fig.controls["x"].step == pytest.approx(g["step"]) and g["step"] >= 0.001
    assert g["step"] == 0.01 and vp.index_of(g, fig.specs["x"], 1.0) == g["count"] - 1, "both ends on the grid"
    spec = controls.check_spec(controls.int_slider("az", 0, 360, 0, 1))
    assert vp.grid_step(spec, 1) == 4
    assert vp.grid_step(controls.check_spec(controls.slider("d", 0, 1.5, 0, 0.001)), 0.001) == 0.02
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
    assert fig.view.frame_key == fig.cache.key(fig.values), "each frame names the state it shows"


def test_a_change_from_code_renders_in_full_even_when_the_browser_holds_it():
    """A cell that sets a widget's value gets fig.frame == render_direct() at once (chapter 00 checks it)."""
    async def steps(fig, sent):
        assert await until(full(fig))
        n = len(fig.source.renders)
        fig.controls["x"].value = 0.55                     # held by the browser, but set from code
        return fig, fig.source.renders[n:]

    fig, renders = run_with_front_end(steps)
    assert len(renders) == 1 and renders[0][1] is False and np.array_equal(fig.frame, fig.render_direct())


def test_a_view_shown_again_is_filled_again():
    """A page reloaded (or the figure shown twice) has a player that holds nothing: its 'ready' starts over."""
    async def steps(fig, sent):
        assert await until(full(fig))
        first = len(frames_sent(sent))
        fig.view.receive({"kind": "ready"})
        assert await until(lambda: len(frames_sent(sent)) >= 2 * first and full(fig)())
        return first, frames_sent(sent)

    first, frames = run_with_front_end(steps)
    assert [k for k, _ in frames[first:]] == [k for k, _ in frames[:first]]


class Noise(Middle):
    """Middle with frames of noise (seeded by the state): every frame's JPEG is about the same size, and large."""

    def render(self, x, tint, mode="a", flip=False):
        self.renders.append((dict(x=x, tint=tint, mode=mode, flip=flip), self.draft))
        seed = (round(x * 20), round(tint * 10), "abc".index(mode), int(flip))
        return np.random.default_rng(seed).integers(0, 256, (64, 64, 4), dtype=np.uint8)


def test_when_the_plan_outgrows_the_budget_the_main_range_and_one_step_of_each_control_go_first():
    """02_blending's explorer (616 px frames of sharp colour, 86 states planned) cannot hold its whole plan in the
    budget at any quality: the main control's whole range and one step of every other control must be held, and the
    other controls' far steps get what room is left, not the other way round (the main slider's drag then missed its
    far end: 149 ms a move in the browser instead of 17)."""
    frame = Noise().render(0.5, 0.5, "b", True)
    # the smallest one frame gets at any JPEG setting down to quality 40: the main range (20 frames) and one step of
    # the other controls (5) fit in the budget at that setting, the whole plan (27) at none
    one = min(len(simplejpeg.encode_jpeg(frame, quality=q, colorspace="RGBX", colorsubsampling=s))
              for q in range(40, 86, 5) for s in ("444", "422", "420"))
    budget = int(25.5 * one)

    async def steps(fig, sent):
        fig.cache.budget = budget
        fig.cache.rest(fig.values)        # plan again under the new budget
        assert await until(full(fig))
        return fig

    fig = run_with_front_end(steps, Noise())
    state, st = fig.cache.state(), fig.cache.stats
    held = set(state["held"])
    by_name = {}
    for key, name, v in state["plan"]:
        by_name.setdefault(name, []).append((key, v))
    assert all(k in held for k, _ in by_name["x"]), "the main control's whole range is in the browser"
    first = [k for name in ("tint", "mode", "flip") for k, v in by_name[name]
             if name != "tint" or round(abs(v - 0.5) / 0.1) == 1]
    assert all(k in held for k in first), "one step of every other control"
    assert st["bytes"] <= budget and st["over_budget"] > 0 and len(held) < len(state["plan"])
