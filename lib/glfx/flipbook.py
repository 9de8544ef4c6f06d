"""Flipbooks: an interactive figure as a precomputed sweep of its main control, for slide decks without a kernel.

``make slides`` runs every notebook with ``GLFX_FLIPBOOK=1``; ``viewer.Figure`` then shows ``html(fig)``: one
frame for each value of ``sweep_values(fig, n)`` as base64 JPEG data URIs, a range slider and a few lines of plain
JavaScript that swap the image. No kernel, no network, nothing loaded from anywhere: the fragment is the whole
figure. The values are positions the notebook's own slider can take (its min plus a whole number of steps), the
notebook's value among them, and the flipbook opens on that value, as the live figure does.

Size: every frame of one flipbook together stays under a byte budget (``GLFX_FLIPBOOK_BUDGET``, 1.5 MB by
default) by lowering the JPEG quality, then the frame size; the frame count never drops, so the slider always
reaches every value of the sweep.
"""
from __future__ import annotations

import html as _html
import itertools
import json
import os

import numpy as np

from .encode import DEFAULT_BUDGET, data_uri, encode_frames
from .viewport import ESM, positions
from .i18n import N_, _

N_("on"), N_("off")    # a toggle's value in the decks

DEFAULT_FRAMES = 24
DEFAULT_QUALITY = 80
CLASS = "glfx-flipbook"

_ids = itertools.count(1)


def _env_int(name, default, lo):
    raw = os.environ.get(name)
    if raw in (None, ""):
        return default
    try:
        v = int(raw)
    except ValueError:
        raise ValueError(_("{name} must be an integer, got {raw!r}").format(name=name, raw=raw)) from None
    if v < lo:
        raise ValueError(_("{name} must be at least {lo}, got {v}").format(name=name, lo=lo, v=v))
    return v


def _label(value) -> str:
    """A control's value as the deck shows it, in the course's language (a choice's option as its label)."""
    if isinstance(value, bool) or value is None:
        return {True: _("on"), False: _("off"), None: ""}[value]
    if isinstance(value, float):
        return f"{value:.3g}"
    return _(str(value))


def _name(fig, key) -> str:
    """A control's label as the live figure shows it, in the course's language."""
    spec = fig.specs.get(key, {})
    return _(spec.get("label") or key.replace("_", " "))


def sweep_values(fig, n: int = DEFAULT_FRAMES) -> list:
    """The values of the figure's main control a flipbook shows (viewport.positions): on the slider's own step, the
    notebook's value among them; every option of a choice; off and on for a toggle."""
    if fig.main is None:
        return [None]
    widget = fig.controls.get(fig.main)
    step = getattr(widget, "step", None)    # the live figure's (the viewport may have set it to its grid)
    return positions(fig.specs[fig.main], step, n=max(2, int(n)), at=fig.values[fig.main])


def html(fig, n: int | None = None, *, budget: int | None = None, quality: int | None = None) -> str:
    """A self-contained HTML flipbook of the figure: its main control swept, a slider flips the frames."""
    n = _env_int("GLFX_FLIPBOOK_FRAMES", DEFAULT_FRAMES, 2) if n is None else int(n)
    if n < 2:
        raise ValueError(_("a flipbook needs at least 2 frames, got n={n}").format(n=n))
    budget = _env_int("GLFX_FLIPBOOK_BUDGET", DEFAULT_BUDGET, 10_000) if budget is None else int(budget)
    values, frames = _render_all(fig, sweep_values(fig, n))
    blobs, q, (h, w) = encode_frames(frames, budget, quality)
    current = fig.values.get(fig.main) if fig.main is not None else None
    start = _nearest(values, current)
    uid = f"{CLASS}-{next(_ids)}"
    name = fig.main or ""
    label = _name(fig, name)
    data = {"control": name, "values": [_jsonable(v) for v in values], "labels": [_label(v) for v in values],
            "frames": [data_uri(b) for b in blobs], "quality": q}
    payload = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    title = f'<div class="{CLASS}-title"><b>{_html.escape(_(fig.title))}</b></div>' if fig.title else ""
    others = " · ".join(f"{_name(fig, k)} = {_label(v)}" for k, v in fig.values.items() if k != fig.main)
    caption = (f'<div class="{CLASS}-others" style="font-size:15px;line-height:1.3;color:#555">{_html.escape(others)}</div>'
               if others else "")
    alt = _html.escape(_(fig.title) if fig.title else _("glfx figure, {label} swept").format(label=label))
    slider = (f'<input type="range" min="0" max="{len(blobs) - 1}" step="1" value="{start}" '
              f'aria-label="{_html.escape(label)}" style="width:{min(w, 420)}px;vertical-align:middle">')
    return (
        f'<div class="{CLASS}" id="{uid}" data-frames="{len(blobs)}" data-control="{_html.escape(name)}">'
        f"{title}"
        f'<img class="{CLASS}-view" src="{data["frames"][start]}" width="{w}" height="{h}" alt="{alt}" '
        f'style="margin:0;max-height:70vh;width:auto">'
        f'<div class="{CLASS}-controls" style="font-size:16px;line-height:1.6">'
        f"<label>{_html.escape(label)} {slider}</label> "
        f'<output>{_html.escape(data["labels"][start])}</output></div>'
        f"{caption}"
        f'<script type="application/json" class="{CLASS}-data">{payload}</script>'
        f'<script type="module">{_player_js()}\n{_WIRING % {"uid": uid, "w": w, "h": h, "start": start}}</script>'
        "</div>"
    )


# The deck's flipbook is the live figure's front end (static/viewport.js, the same player), fed from the frames
# embedded in the page instead of the kernel: the still <img> shows until the module runs (and for tools that
# read the page), then the player's canvas takes its place and the slider flips its frames.
_WIRING = """
const root = document.getElementById("%(uid)s");
const data = JSON.parse(root.querySelector(".glfx-flipbook-data").textContent);
const img = root.querySelector("img.glfx-flipbook-view"), range = root.querySelector("input"),
      out = root.querySelector("output");
const holder = document.createElement("div");
img.after(holder);
const near = (k) => [1, -1, 2, -2, 3, -3].map((d) => k + d);
const player = createPlayer(holder, { width: %(w)d, height: %(h)d, near });
player.canvas.classList.add("glfx-flipbook-view");
player.canvas.style.width = ""; player.canvas.style.height = "";
const jpeg = (uri) => {
  const bin = atob(uri.slice(uri.indexOf(",") + 1)), bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  return bytes.buffer;
};
player.addFrames(data.frames.map((_, i) => i), data.frames.map(jpeg));
player.show(%(start)d);
img.style.display = "none";
range.addEventListener("input", () => { player.show(+range.value); out.textContent = data.labels[+range.value]; });
root.glfxPlayer = player;
"""
_PLAYER: list = []


def _player_js() -> str:
    """The viewport's player (static/viewport.js), as it is, for an inline module script."""
    if not _PLAYER:
        _PLAYER.append(ESM.read_text().replace("</script", "<\\/script"))
    return _PLAYER[0]


def _render_all(fig, values) -> tuple:
    """(values, frames): a frame for each value; a value whose render fails is left out (the live figure shows
    the error there, a deck has no room for it), the notebook's own value never."""
    if values == [None]:
        return values, [fig.frame]
    current = fig.values[fig.main]
    kept, frames = [], []
    for v in values:
        try:
            frame = fig.render_direct(**{fig.main: v})
        except Exception:
            if v == current:
                raise
            continue
        kept.append(v)
        frames.append(frame)
    return kept, frames


def _nearest(values, current) -> int:
    if current in values:
        return values.index(current)
    try:
        return int(np.argmin([abs(float(v) - float(current)) for v in values]))
    except (TypeError, ValueError):
        return 0


def _jsonable(v):
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (np.floating,)):
        return float(v)
    if isinstance(v, (bool, int, float, str)) or v is None:
        return v
    return str(v)
