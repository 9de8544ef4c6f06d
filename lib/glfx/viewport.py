"""The figure's picture in the browser: a canvas widget, and the frame cache that fills the browser with frames.

- ``Viewport`` (an anywidget; its player is ``static/viewport.js``) draws the frames it gets from the kernel as binary
  buffers (never base64): the frame on show as the ``frame`` trait (a JPEG while a control moves, the lossless PNG
  once it rests), and cached frames in ``frames`` messages. It knows every control's grid and widget, so whichever
  control a student moves, the player computes the key of the new state and paints the cached frame of that key in
  the input's own animation frame, with no kernel message; the kernel still learns the value through the widget and
  sends the exact PNG once the controls rest.
- ``FrameCache`` decides what the browser holds. A frame's key is the whole state it shows: the camera's generation
  and every control's position on its grid (``state_key``). Once the figure rests, the cache plans the states one
  step away (``plan``): the main control's whole range, one and two steps either side of every other slider, the
  other options of each choice and toggle, nearest first across controls (main ±3, then every other control ±1,
  then the rest). It renders them one at a time on the OpenGL thread (draft frames, single-sample), letting any
  waiting control change go first between a frame's render and its encoding, and sends them in batches. A move of
  any control pauses the fill; the next rest plans again around the new state, keeps the frames of the old plan that
  the new one still wants, and tells the browser to drop the others.
- ``positions`` lists the values a control's slider can take (the live figure's sweep, the decks' flipbooks and the
  tests all use it); ``grid`` / ``index_of`` / ``value_at`` map values to grid positions and back.

Bounds: at most ``CACHE_BUDGET`` bytes of JPEG frames per figure in the browser, and a window of decoded frames around
the current state (the main control ±``WINDOW``, the control moved last ±``NEIGHBOURS``). When the plan would not fit
the budget, the JPEG setting drops (``ladder``: lower qualities, then the chroma subsampled), measured on the fill's
first frame; when it fits at none, the main control's whole range and one step of every other control are filled
first, the other controls' farther steps get what room is left, and the rest is left to the round trip. The kernel
keeps nothing but the keys and sizes of what it sent.
"""
from __future__ import annotations

import asyncio
import math
import time
from pathlib import Path

import anywidget
import traitlets as t
from ipywidgets import Widget, widget_serialization

from .controls import divides, round_steps, slider_step
from .encode import encode_jpeg

ESM = Path(__file__).with_name("static") / "viewport.js"
MAX_GRID = 121                 # positions of the main control at most (every slider step when the range has fewer)
CACHE_BUDGET = 4_000_000       # bytes of cached JPEG frames in the browser, per figure
WINDOW = 3                     # decoded frames kept on each side of the main control's position (ImageBitmaps)
DECODED = 24                   # decoded frames at most, for the figure a student works with (one per page)
NEIGHBOURS = 2                 # steps either side of every other slider that the cache holds
MAIN_FIRST = 3                 # the main control's nearest steps, filled before any other control's
# JPEG settings (quality, chroma subsampling) below the figure's own, tried in turn when the plan would not fit the
# budget: 02_blending's explorer (616 px of sharp saturated colour) needs 4:2:0 for its main range to fit
LOWER = ((70, "444"), (55, "444"), (55, "420"), (40, "420"))
FIRST_MARGIN = 0.9             # the share of the budget the first part's estimate (one frame's size) may take
FILL_GAP = 0.002               # seconds the fill leaves the event loop between its steps, for waiting messages
FILL_BATCH = 4                 # frames per message once the first ones are out


class Viewport(anywidget.AnyWidget):
    """A canvas that shows the figure's frames, with the frames of the states one step away kept in the browser."""

    # the player's text, not its path: anywidget connects every widget made from a path to the file's change
    # signal (for hot reloading), which then holds each canvas, and the frames in it, for good
    _esm = ESM.read_text(encoding="utf-8")
    width = t.Int(0).tag(sync=True)
    height = t.Int(0).tag(sync=True)
    frame = t.Bytes(b"").tag(sync=True)
    frame_format = t.Unicode("png").tag(sync=True)
    frame_key = t.Unicode("").tag(sync=True)    # the state the frame shows (state_key); "" when it has none
    # counts every frame sent: the same bytes sent again (the exact frame at rest, after the browser painted cached
    # frames over it) still reach the browser, which traitlets would not sync for an unchanged `frame`
    frame_seq = t.Int(0).tag(sync=True)
    generation = t.Int(0).tag(sync=True)        # the camera's generation, the first part of every key
    grids = t.List([]).tag(sync=True)           # every control's grid (see grid()), in the order of `models`
    models = t.List(t.Instance(Widget), []).tag(sync=True, **widget_serialization)
    main = t.Unicode("").tag(sync=True)
    orbit = t.Bool(False).tag(sync=True)        # drags on the canvas turn the camera
    window = t.Int(WINDOW).tag(sync=True)
    neighbours = t.Int(NEIGHBOURS).tag(sync=True)
    decoded = t.Int(DECODED).tag(sync=True)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.on_receive = None
        self.on_msg(lambda _widget, content, buffers: self.receive(content, buffers))

    def receive(self, content: dict, buffers=()) -> None:
        """A message from the browser's player ("ready", pointer events): handed to ``on_receive(content)``. The
        comm calls it; a test calls it to stand in for the browser."""
        if self.on_receive is not None:
            self.on_receive(dict(content))


# ---------------------------------------------------------------------------------------------------------------
# Grids and positions
# ---------------------------------------------------------------------------------------------------------------
def grid(spec: dict, step=None) -> dict:
    """How a control's values map to positions: {"name", "kind", "min", "step", "count"} (count 0: a colour,
    which has no positions)."""
    kind, name = spec["type"], spec["name"]
    if kind in ("float", "int"):
        step = float(step or slider_step(spec))
        count = int(math.floor((spec["max"] - spec["min"]) / step + 1e-9)) + 1
        return {"name": name, "kind": kind, "min": float(spec["min"]), "step": step, "count": count}
    count = len(spec["options"]) if kind == "choice" else 2 if kind == "toggle" else 0
    return {"name": name, "kind": kind, "min": 0.0, "step": 1.0, "count": count}


def grid_step(spec: dict, step: float) -> float:
    """A main slider's step that gives at most MAX_GRID positions: the slider's own when it does, else the smallest
    round step (1, 2, 2.5, 4 or 5 times a power of ten) that reaches the spec's value and both ends, else one that
    reaches the value (the slider's last step, to its maximum, is then shorter), else one that reaches both ends:
    the figure opens on a position the cache can hold."""
    span, offset = float(spec["max"] - spec["min"]), float(spec["value"] - spec["min"])
    if span / step <= MAX_GRID - 1 + 1e-9:
        return step
    least = span / (MAX_GRID - 1)
    steps = [c for c in round_steps(least, 100 * least) if spec["type"] != "int" or c == int(c)]
    for ok in (lambda c: divides(c, span) and divides(c, offset), lambda c: divides(c, offset),
               lambda c: divides(c, span)):
        for c in steps:
            if ok(c):
                return int(c) if spec["type"] == "int" else c
    n = math.ceil(span / least)
    return span / n if spec["type"] != "int" else math.ceil(span / n)


def index_of(g: dict, spec: dict, value):
    """The grid position of a control value, or None when the value is off the grid (set from a cell, say)."""
    kind = g["kind"]
    if kind == "choice":
        hits = [i for i, o in enumerate(spec["options"]) if type(o) is type(value) and o == value]
        return hits[0] if hits else None
    if kind == "toggle":
        return int(bool(value))
    if kind == "color":
        return None
    k = (float(value) - g["min"]) / g["step"]
    i = int(round(k))
    if abs(k - i) > 1e-6 or not 0 <= i < g["count"]:
        return None
    return i


def value_at(g: dict, spec: dict, index: int):
    """The control value at a grid position (the slider's own arithmetic, rounded like the front end's)."""
    kind = g["kind"]
    if kind == "choice":
        return spec["options"][index]
    if kind == "toggle":
        return bool(index)
    v = g["min"] + index * g["step"]
    if kind == "int":
        return int(round(v))
    return float(min(max(round(v, 12), spec["min"]), spec["max"]))


def _spread(last: int, at: int, n: int) -> list:
    """At most n of the positions 0..last, evenly spaced where possible, always holding 0, last and at."""
    if last + 1 <= n:
        return list(range(last + 1))
    for stride in range(2, last + 1):  # a grid from the minimum that passes through `at`
        count = last // stride + 1 + (last % stride != 0)
        if count > n:
            continue
        if count < n // 2:
            break
        if at % stride == 0:
            return sorted(set(range(0, last + 1, stride)) | {last})
    for stride in range(2, last + 1):  # else a grid through `at`, and the two ends
        spread = set(range(at % stride, last + 1, stride)) | {0, last}
        if len(spread) <= n:
            return sorted(spread)
    return sorted({0, at, last})


def positions(spec: dict, step=None, *, n: int | None = None, at=None) -> list:
    """The values a control can take: on a slider, its min plus whole steps (``step``: the widget's, else the
    spec's), at most n of them evenly spread with both ends, and ``at`` (a value kept exactly as given, the
    notebook's own) among them; every option of a choice; False and True for a toggle."""
    kind = spec["type"]
    if kind == "choice":
        return list(spec["options"])
    if kind == "toggle":
        return [False, True]
    if kind == "color":
        return [spec["value"] if at is None else at]
    g = grid(spec, step)
    last = g["count"] - 1
    k_at = None if at is None else min(last, max(0, int(round((float(at) - g["min"]) / g["step"]))))
    ks = _spread(last, k_at or 0, last + 1 if n is None else max(2, int(n)))
    return [at if k == k_at else value_at(g, spec, k) for k in ks]


def state_key(grids: list, specs: dict, values: dict, generation: int = 0) -> str | None:
    """The key of the frame of this state: the camera's generation and each control's grid position (a colour as
    its '#rrggbb'), as the browser's player computes it; None when a value is off its grid (never cached)."""
    parts = []
    for g in grids:
        v = values[g["name"]]
        if g["kind"] == "color":
            parts.append(str(v).lower())
            continue
        i = index_of(g, specs[g["name"]], v)
        if i is None:
            return None
        parts.append(str(i))
    return f"{generation}|" + ",".join(parts)


def plan(grids: list, specs: dict, values: dict, main: str | None, moved: str | None = None) -> list:
    """The states one control away from these values, in fill order: [(control, value)]. Nearest first across
    controls: the main control ±1, ±2, ±3; then every other control ±1 (the control moved last first); then the
    rest, nearest first: the main control's whole range, other sliders ±2, the other options of every choice."""
    items = []
    for order, g in enumerate(grids):
        name = g["name"]
        if g["kind"] == "color":
            continue
        at = index_of(g, specs[name], values[name])
        if at is None:
            return []          # a value off its grid: no key for these states, nothing can be cached
        reach = g["count"] - 1 if (name == main or g["kind"] in ("choice", "toggle")) else NEIGHBOURS
        for d in range(1, reach + 1):
            for sign in (1, -1):
                i = at + sign * d
                if not 0 <= i < g["count"]:
                    continue
                tier = 0 if name == main and d <= MAIN_FIRST else 1 if d == 1 and name != main else 2
                items.append(((tier, d, name != moved, order, -sign), name, value_at(g, specs[name], i)))
    return [(name, v) for _, name, v in sorted(items, key=lambda item: item[0])]


def ladder(quality: int) -> list:
    """The JPEG settings the cache tries, best first: (quality, chroma subsampling), the figure's quality, then
    LOWER's settings below it."""
    return [(int(quality), "444")] + [(q, sub) for q, sub in LOWER if q < quality or (q == quality and sub != "444")]


def fit_setting(sizes: list, planned: int, first: int, budget: int = CACHE_BUDGET):
    """The JPEG setting of a fill: ``sizes`` [(setting, bytes of one frame)] best first; the best setting at which
    the whole plan (``planned`` frames) fits the budget, else the best at which its first part (``first`` frames:
    the main control's range and one step of every other control) fits FIRST_MARGIN of it, else the last one."""
    for setting, size in sizes:
        if size * planned <= budget:
            return setting
    for setting, size in sizes:     # room to spare: the first part must fit, and its other frames may be larger
        if size * first <= FIRST_MARGIN * budget:
            return setting
    return sizes[-1][0]


# ---------------------------------------------------------------------------------------------------------------
# The frame cache
# ---------------------------------------------------------------------------------------------------------------
class FrameCache:
    """What the browser holds of one figure: its frames keyed by state, the plan of the next ones, the byte budget.

    ``render(values)`` draws a fill frame (on the OpenGL thread, a draft), ``send(content, buffers)`` sends a message
    to the browser's player, ``loop`` is the OpenGL thread's event loop. The viewer calls ``ready()`` once the player
    is up, ``pause()`` whenever a control or the camera moves, ``rest(values, generation, moved)`` once they rest, and
    ``holds(key)`` to know whether the browser can paint a state by itself. ``stats`` and ``state()`` say what it did.
    """

    def __init__(self, grids: list, specs: dict, main: str | None, *, render, send, loop, quality: int = 85,
                 budget: int = CACHE_BUDGET):
        self.grids, self.specs, self.main = grids, specs, main
        self.quality, self.budget = int(quality), int(budget)
        self._render, self._send, self._loop = render, send, loop
        self._held: dict = {}          # key -> bytes, every frame the browser holds
        self._plan: list = []          # [(key, values)] of the last rest
        self._plans = 0                # counts plans: a fill of an older plan stops
        self._ready = self._closed = False
        self._paused = True
        self._task = None
        self.stats: dict = {"plan": 0, "planned": 0, "sent": 0, "bytes": 0, "rendered": 0, "first_s": None,
                            "full_s": None, "quality": None, "subsampling": None, "over_budget": 0, "refused": 0}

    def key(self, values: dict, generation: int = 0) -> str | None:
        """The key of the frame that shows these values under this camera generation (None: off the grid)."""
        return state_key(self.grids, self.specs, values, generation)

    def holds(self, key: str | None) -> bool:
        """True when the browser holds the frame of this key (and paints it by itself)."""
        return key is not None and key in self._held

    def ready(self) -> None:
        """A player is up (a view shown, or shown again after a reload): it holds nothing yet, so the next rest
        fills from scratch (frames go to every view of the figure)."""
        self._ready = True
        self._held.clear()

    def pause(self) -> None:
        """A control or the camera moved: the fill stops before its next frame; the next rest plans again."""
        self._paused = True

    def rest(self, values: dict, generation: int = 0, moved: str | None = None) -> None:
        """The figure rests on these values: plan the states one step away, drop what the plan no longer wants from
        the browser, and fill the rest in the background."""
        if self._closed:
            return
        self._paused = False
        self._plans += 1
        base = dict(values)
        wanted = []
        for name, v in plan(self.grids, self.specs, base, self.main, moved):
            state = {**base, name: v}
            wanted.append((self.key(state, generation), name, v, state, self._first(name, base[name], v)))
        self._plan = wanted
        keep = {w[0] for w in wanted} | {self.key(base, generation)}
        dropped = [k for k in self._held if k not in keep]
        for k in dropped:
            del self._held[k]
        if dropped and self._ready:
            self._send({"kind": "keep", "keys": sorted(self._held)}, [])
        if self._ready and self._loop is not None and not self._loop.is_closed():
            self._task = self._loop.create_task(self._fill(self._plans))

    def _first(self, name: str, at, value) -> bool:
        """Whether a planned state belongs to the plan's first part, kept whatever the budget: a state of the main
        control, or one step of another control."""
        if name == self.main:
            return True
        g = next(g for g in self.grids if g["name"] == name)
        return abs(index_of(g, self.specs[name], value) - index_of(g, self.specs[name], at)) == 1

    def close(self) -> None:
        """Stop filling for good (the figure closed)."""
        self._closed = True
        if self._task is not None:
            self._task.cancel()
        self._task = None

    def _stopped(self, plan_id: int) -> bool:
        return self._closed or self._paused or plan_id != self._plans

    async def _fill(self, plan_id: int) -> None:
        todo = [(w[0], w[3], w[4]) for w in self._plan if w[0] not in self._held]
        t0 = time.perf_counter()
        st = self.stats = {"plan": plan_id, "planned": len(self._plan), "sent": len(self._held),
                           "bytes": sum(self._held.values()), "rendered": 0, "first_s": None, "full_s": None,
                           "quality": self.stats.get("quality"), "subsampling": self.stats.get("subsampling"),
                           "over_budget": 0, "refused": 0}
        setting, batch, size, n = None, [], 2, 0
        while n < len(todo):             # `todo` may be reordered once, after its first frame (_fit)
            key, values = todo[n][:2]
            n += 1
            if self._stopped(plan_id):
                break
            try:
                frame = self._render(values)
            except Exception:  # a refused combination: that state stays a round trip
                st["refused"] += 1
                continue
            st["rendered"] += 1
            await asyncio.sleep(FILL_GAP)   # a waiting control change goes before this frame's encoding
            if setting is None:             # fit the whole plan in the browser's budget, else its first part
                setting, data, todo = self._fit(frame, todo, n - 1)
                st["quality"], st["subsampling"] = setting
            else:
                data = encode_jpeg(frame, *setting)
            if st["bytes"] + len(data) > self.budget:
                st["over_budget"] = len(todo) - n + 1
                break
            st["bytes"] += len(data)
            batch.append((key, data))
            if len(batch) >= size:
                self._deliver(batch, t0)
                batch, size = [], FILL_BATCH
            await asyncio.sleep(FILL_GAP)   # widget messages and interactive renders go first
        self._deliver(batch, t0)
        if not self._stopped(plan_id) and st["plan"] == plan_id:
            st["full_s"] = time.perf_counter() - t0

    def _fit(self, frame, todo: list, n: int) -> tuple:
        """The fill's JPEG setting, measured on its first frame: (setting, that frame's bytes, the states to fill,
        the first part before the others' farther steps when the whole plan does not fit at that setting)."""
        planned, first = len(self._plan), sum(w[4] for w in self._plan)
        sizes = []
        for setting in ladder(self.quality):
            data = encode_jpeg(frame, *setting)
            sizes.append((setting, len(data)))
            if len(data) * planned <= self.budget:
                return setting, data, todo
        setting = fit_setting(sizes, planned, first, self.budget)
        data = encode_jpeg(frame, *setting)
        later = todo[n + 1:]
        return setting, data, todo[:n + 1] + [t for t in later if t[2]] + [t for t in later if not t[2]]

    def _deliver(self, batch: list, t0: float) -> None:
        """Send rendered frames: valid whatever moved since (a key is a whole state), unless the figure closed."""
        if not batch or self._closed:
            return
        self._send({"kind": "frames", "keys": [k for k, _ in batch]}, [d for _, d in batch])
        self._held.update((k, len(d)) for k, d in batch)
        st = self.stats
        t = time.perf_counter() - t0
        st["first_s"] = t if st["first_s"] is None else st["first_s"]
        st.update(sent=len(self._held), bytes=sum(self._held.values()), last_s=t)

    def state(self) -> dict:
        """What the cache holds and plans, for tests and the benchmark: {"held": keys the browser holds, "plan":
        [(key, control moved, its value)] in fill order, "filling": bool, "bytes": int, "ready": bool}."""
        return {"held": sorted(self._held), "bytes": sum(self._held.values()),
                "plan": [(key, name, v) for key, name, v, _, _ in self._plan],
                "filling": self._task is not None and not self._task.done(), "ready": self._ready,
                "paused": self._paused}
