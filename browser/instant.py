"""Is every control instant? The measurements of issue 24's point 5, in a real JupyterLab page.

For one figure, each timed in the page from the input event to the animation frame after the picture that answers it
(the frame of the state the widgets show after that input, or of a later input's) was painted:

- the main control from the browser's cache: mouse moves of its slider, and a 5 s drag (frames a second);
- another control one step from the cache, per kind (another slider's arrow key, a checkbox's click, a drop-down's
  next option), each step taken once the figure rests with its cache filled;
- another slider missing the cache (PageUp / PageDown move it five steps, past the two the cache holds), at rest with
  the cache filled, and while the cache fills (the next miss, a moment after the last one's exact frame came);
- key steps of that slider at a human pace, one a second and one every 50 ms, beside the same key steps of the text
  floor in the same page (a plain slider whose kernel observer writes its value as text: the smallest round trip
  JupyterLab and ipywidgets allow);
- the same figure without its cache (every move a round trip): mouse moves and a drag.

Every row ends by checking that the picture at rest is exactly a direct render of the kernel's values.
"""
from __future__ import annotations

import time

import numpy as np

import lab

# targets of issue 24 (median ms, p95 ms, frames a second; None: no such target for the row)
CACHED_MAIN = (10.0, 25.0, 40.0)
CACHED_OTHER = (16.0, 40.0, None)
MISS = {False: (40.0, 70.0, 25.0), True: (50.0, 70.0, 25.0)}     # by "a figure with panels" (wider than 600 px)

CONTROLS = """
_f = _glfx_figs[{index}]
_out = [dict(name=_n, type=_s['type'], min=_s.get('min'), max=_s.get('max'), value=_f.values[_n],
             step=getattr(_f.controls[_n], 'step', None), options=[str(_o) for _o in _s.get('options', [])],
             disabled=_n in _f.disabled) for _n, _s in _f.specs.items()]
"""


def value_of(nb, fig, name):
    """The kernel's value of one control of the figure."""
    return nb.kernel.run(f"_out = _glfx_figs[{fig['index']}].values[{name!r}]")


def fraction_of(c, value) -> float:
    return (value - c["min"]) / (c["max"] - c["min"])


def controls_of(nb, fig) -> list:
    """Every control of the figure, as the kernel has it (name, type, range, step, value, options, disabled)."""
    return nb.kernel.run(CONTROLS.format(index=fig["index"]))


def pick_others(nb, fig) -> dict:
    """The first enabled control of each kind other than the main: {"slider": c, "toggle": c, "choice": c}."""
    out = {}
    for c in controls_of(nb, fig):
        if c["name"] == fig["main"] or c["disabled"] or c["type"] == "color":
            continue
        kind = "slider" if c["type"] in ("float", "int") else c["type"]
        if kind == "choice" and len(c["options"]) < 2:
            continue
        out.setdefault(kind, c)
    return out


def locator(nb, fig, c):
    """The input of control c in the figure: its slider handle, checkbox or <select>."""
    sel = {"toggle": "input[type=checkbox]", "choice": "select"}.get(c["type"], ".noUi-handle")
    el = nb.page.locator(f".{fig['tag']} .glfx-control-{c['name']} {sel}").first
    el.scroll_into_view_if_needed()
    return el


def summary(ms, missed=0) -> dict:
    ms = np.array([m for m in ms if m is not None], float)
    med, p95 = (float(np.median(ms)), float(np.percentile(ms, 95))) if len(ms) else (float("nan"),) * 2
    return dict(n=len(ms), missed=missed, median=med, p95=p95, fps=None, rate=None)


def answered(nb, tag, kinds, inputs) -> tuple:
    """(latencies, missed) of the last `inputs` inputs of these kinds in the watch of `tag`."""
    got = nb.page.evaluate("([t, k]) => glfx.answered(t, k)", [tag, kinds])[-inputs:]
    return [g for g in got if g is not None], sum(g is None for g in got)


def settle(nb, fig, full=True, timeout=30.0):
    """Wait until the figure rests: its exact frame shown and (full=True) its cache filled."""
    nb.wait_lossless(fig)
    if full:
        try:
            lab.wait_cache_full(nb, fig, timeout=timeout)
        except AssertionError as exc:
            print(f"    ({exc})")


def one_step(nb, fig, c, n=8) -> dict:
    """n single steps of another control, each from a rested figure with its cache filled: {"median", "p95", ...}."""
    tag, el = fig["tag"], locator(nb, fig, c)
    kinds = {"toggle": ["click"], "choice": ["change"]}.get(c["type"], ["keydown"])
    nb.page.evaluate("(t) => glfx.watch(t)", tag)
    opts, done = c["options"], 0
    try:
        for i in range(n):
            settle(nb, fig)
            if c["type"] == "toggle":
                el.click()
            elif c["type"] == "choice":
                # the next option, then back, as the slider's keys bounce: the figure ends where it began (a drop-down
                # walked on would leave 02_blending's equation on MIN, which greys out the slider the misses move)
                now = value_of(nb, fig, c["name"])
                k = opts.index(str(now)) if str(now) in opts else 0
                el.select_option(index=(k + (1 if i % 2 == 0 else -1)) % len(opts))
            else:
                el.focus()
                nb.page.keyboard.press("ArrowRight" if i % 2 == 0 else "ArrowLeft")
            done += 1
            time.sleep(0.3)
        ms, missed = answered(nb, tag, kinds, done)
    finally:
        nb.page.evaluate("(t) => glfx.watches[t].stop()", tag)
    return summary(ms, missed)


def enabled(nb, fig, c) -> bool:
    """Whether control c takes input now (the figure greys out a control that its other values make irrelevant)."""
    return not nb.kernel.run(f"_out = {c['name']!r} in _glfx_figs[{fig['index']}].disabled")


def misses(nb, fig, c, n=6) -> tuple:
    """n misses of another slider at rest (cache full) and n while the cache fills: two summaries."""
    tag, el = fig["tag"], locator(nb, fig, c)
    if not enabled(nb, fig, c):
        raise AssertionError(f"{c['name']} is greyed out ({fig['title']!r}): its keys would change nothing")
    rest, filling, fill_seen = [], [], 0
    for i in range(n):
        settle(nb, fig)
        nb.page.evaluate("(t) => glfx.watch(t)", tag)
        try:
            el.focus()
            up = fraction_of(c, value_of(nb, fig, c["name"])) < 0.5
            nb.page.keyboard.press("PageUp" if up else "PageDown")       # five steps: past the cache's two
            nb.wait_lossless(fig)                                        # its exact frame: the fill starts now
            time.sleep(0.1)
            fill_seen += bool(lab.cache_state(nb, fig)["filling"])
            nb.page.keyboard.press("PageDown" if up else "PageUp")
            time.sleep(0.5)
            ms, missed = answered(nb, tag, ["keydown"], 2)
        finally:
            nb.page.evaluate("(t) => glfx.watches[t].stop()", tag)
        if len(ms) == 2:
            rest.append(ms[0])
            filling.append(ms[1])
    s_rest, s_fill = summary(rest, n - len(rest)), summary(filling, n - len(filling))
    s_fill["filling"] = f"{fill_seen}/{n}"
    return s_rest, s_fill


def paced_keys(nb, tag, el, period: float, n: int) -> dict:
    """n arrow-key steps of a slider (its handle `el`, in the view of `tag`), one every `period` seconds, bouncing."""
    nb.page.evaluate("(t) => glfx.watch(t)", tag)
    try:
        el.focus()
        t_next = time.perf_counter()
        for i in range(n):
            nb.page.keyboard.press("ArrowRight" if (i // 4) % 2 == 0 else "ArrowLeft")
            t_next += period
            time.sleep(max(0.0, t_next - time.perf_counter()))
        time.sleep(0.6)
        ms, missed = answered(nb, tag, ["keydown"], n)
    finally:
        nb.page.evaluate("(t) => glfx.watches[t].stop()", tag)
    return summary(ms, missed)


def text_floor(nb, fig):
    """The text floor beside the figure (lab.floor_views' plain slider): (its view dict, its handle)."""
    _pre, text = lab.floor_views(nb, fig, precomputed=False)
    el = nb.page.locator(".glfx-floor-text-main .noUi-handle").first
    el.scroll_into_view_if_needed()
    return text, el


def main_from_cache(nb, fig, moves=100) -> dict:
    """The main slider's mouse moves and a 5-second drag, the cache filled."""
    settle(nb, fig)
    ms, missed = lab.step_latencies(nb, fig, moves, "mouse")
    fps, rate = lab.drag_fps(nb, fig, seconds=5.0, hz=60.0)
    return dict(summary(ms, missed), fps=fps, rate=rate)


def fresh(nb, fig) -> bool:
    return bool(lab.final_check(nb, fig)["equal"])
