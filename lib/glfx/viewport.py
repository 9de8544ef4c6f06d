"""The figure's viewport in the browser: an anywidget that draws frames on a canvas and keeps the main control's frames.

The kernel sends frames as binary buffers (never base64): the frame on show as the ``frame`` trait (a JPEG while a
control moves, the lossless PNG once it rests), and the main control's whole range, pre-rendered on its grid of slider
steps, in ``frames`` messages. In the browser (``static/viewport.js``) the main control's slider drives the canvas
directly: a cached position paints in the input's own animation frame with no kernel message at all; the kernel still
learns the value through the slider, and sends the exact PNG once it rests.

Every frame carries its key ``[generation, index]``: the generation counts changes of anything but the main control
(other controls, the camera), which make the cached frames stale; the index is the main control's position on its grid.
"""
from __future__ import annotations

import math
from pathlib import Path

import anywidget
import traitlets as t
from ipywidgets import Widget, widget_serialization

ESM = Path(__file__).with_name("static") / "viewport.js"
MAX_GRID = 121                 # frames cached per main control at most (every slider step when the range has fewer)
CACHE_BUDGET = 4_000_000       # bytes of cached JPEG frames in the browser, per figure
WINDOW = 3                     # decoded frames kept on each side of the current position (ImageBitmaps)


class Viewport(anywidget.AnyWidget):
    """A canvas that shows the figure's frames, with the main control's frames kept in the browser."""

    _esm = ESM
    width = t.Int(0).tag(sync=True)
    height = t.Int(0).tag(sync=True)
    frame = t.Bytes(b"").tag(sync=True)
    frame_format = t.Unicode("png").tag(sync=True)
    frame_key = t.List([0, -1]).tag(sync=True)
    # counts every frame sent: the same bytes sent again (the exact frame at rest, after the browser painted cached
    # frames over it) still reach the browser, which traitlets would not sync for an unchanged `frame`
    frame_seq = t.Int(0).tag(sync=True)
    generation = t.Int(0).tag(sync=True)
    main = t.Instance(Widget, allow_none=True).tag(sync=True, **widget_serialization)
    grid = t.Dict({}).tag(sync=True)            # {"kind", "min", "step", "count"}: how a control value maps to an index
    orbit = t.Bool(False).tag(sync=True)        # drags on the canvas turn the camera
    window = t.Int(WINDOW).tag(sync=True)


def grid_for(spec: dict, widget) -> dict | None:
    """The main control's grid of reachable positions, or None when its values cannot be listed."""
    kind = spec["type"]
    if kind in ("float", "int"):
        step = float(widget.step)
        count = int(round((spec["max"] - spec["min"]) / step)) + 1
        every = max(1, math.ceil((count - 1) / (MAX_GRID - 1)))
        return {"kind": kind, "min": float(spec["min"]), "step": step, "count": count, "every": every}
    if kind == "choice":
        return {"kind": kind, "min": 0.0, "step": 1.0, "count": len(spec["options"]), "every": 1}
    if kind == "toggle":
        return {"kind": kind, "min": 0.0, "step": 1.0, "count": 2, "every": 1}
    return None


def grid_step(spec: dict, step: float) -> float:
    """A slider step that gives at most MAX_GRID positions: the slider's own when it does, else the smallest round
    step (1, 2, 2.5, 4 or 5 times a power of ten) that divides the range, so both ends stay reachable."""
    span = float(spec["max"] - spec["min"])
    if span / step <= MAX_GRID - 1 + 1e-9:
        return step
    least = span / (MAX_GRID - 1)
    exp = math.floor(math.log10(least))
    for k in range(exp, exp + 3):
        for m in (1, 2, 2.5, 4, 5):
            c = m * 10.0 ** k
            n = span / c
            if c >= least - 1e-12 and abs(n - round(n)) < 1e-6 and (spec["type"] != "int" or c == int(c)):
                return int(c) if spec["type"] == "int" else c
    n = math.ceil(span / least)
    return span / n if spec["type"] != "int" else math.ceil(span / n)


def index_of(grid: dict, spec: dict, value) -> int:
    """The grid index of a control value, or -1 when the value is off the grid (set from a cell, say)."""
    kind = grid["kind"]
    if kind == "choice":
        return spec["options"].index(value)
    if kind == "toggle":
        return int(bool(value))
    k = (float(value) - grid["min"]) / grid["step"]
    i = int(round(k))
    if abs(k - i) > 1e-6 or not 0 <= i < grid["count"]:
        return -1
    return i


def value_at(grid: dict, spec: dict, index: int):
    """The control value at a grid index (the slider's own arithmetic, rounded like the front end's)."""
    kind = grid["kind"]
    if kind == "choice":
        return spec["options"][index]
    if kind == "toggle":
        return bool(index)
    v = grid["min"] + index * grid["step"]
    if kind == "int":
        return int(round(v))
    return float(min(max(round(v, 12), spec["min"]), spec["max"]))


def fill_order(grid: dict, current: int) -> list:
    """The grid indexes to pre-render, nearest the current position first (every `every`-th past MAX_GRID)."""
    every = grid["every"]
    indexes = [i for i in range(grid["count"]) if i % every == 0 or i == grid["count"] - 1]
    anchor = current if current >= 0 else 0
    return sorted(indexes, key=lambda i: (abs(i - anchor), i))


def cache_quality(estimate: int, quality: int) -> int:
    """The JPEG quality that fits the main control's whole range (estimated at `quality`) in CACHE_BUDGET."""
    if estimate <= CACHE_BUDGET:
        return quality
    return 70 if estimate <= 1.5 * CACHE_BUDGET else 55
