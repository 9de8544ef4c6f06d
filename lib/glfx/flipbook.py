"""Flipbooks: an interactive figure as a precomputed sweep of its main control, for slide decks without a kernel.

``make slides`` runs every notebook with ``GLFX_FLIPBOOK=1``; ``viewer.Figure`` then shows ``html(fig)``: the
frames of ``fig.sweep(n)`` as base64 JPEG data URIs, a range slider and a few lines of plain JavaScript that swap
the image. No kernel, no network, nothing loaded from anywhere: the fragment is the whole figure.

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
        raise ValueError(f"{name} must be an integer, got {raw!r}") from None
    if v < lo:
        raise ValueError(f"{name} must be at least {lo}, got {v}")
    return v


def _label(value) -> str:
    if isinstance(value, bool) or value is None:
        return {True: "on", False: "off", None: ""}[value]
    if isinstance(value, float):
        return f"{value:.3g}"
    return str(value)


def html(fig, n: int | None = None, *, budget: int | None = None, quality: int | None = None) -> str:
    """A self-contained HTML flipbook of the figure: its main control swept, a slider flips the frames."""
    n = _env_int("GLFX_FLIPBOOK_FRAMES", DEFAULT_FRAMES, 2) if n is None else int(n)
    if n < 2:
        raise ValueError(f"a flipbook needs at least 2 frames, got n={n}")
    budget = _env_int("GLFX_FLIPBOOK_BUDGET", DEFAULT_BUDGET, 10_000) if budget is None else int(budget)
    sweep = fig.sweep(n)
    values = [v for v, _ in sweep]
    blobs, q, (h, w) = encode_frames([f for _, f in sweep], budget, quality)
    current = fig.values.get(fig.main) if fig.main is not None else None
    start = _nearest(values, current)
    uid = f"{CLASS}-{next(_ids)}"
    name = fig.main or ""
    spec = fig.specs.get(fig.main, {}) if fig.main else {}
    label = spec.get("label") or name.replace("_", " ")
    data = {"control": name, "values": [_jsonable(v) for v in values], "labels": [_label(v) for v in values],
            "frames": [data_uri(b) for b in blobs], "quality": q}
    payload = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    title = f'<div class="{CLASS}-title"><b>{_html.escape(fig.title)}</b></div>' if fig.title else ""
    others = ", ".join(f"{k} = {_label(v)}" for k, v in fig.values.items() if k != fig.main)
    caption = f'<div class="{CLASS}-others" style="font-size:60%;color:#666">{_html.escape(others)}</div>' if others else ""
    alt = _html.escape(fig.title or f"glfx figure, {label} swept")
    slider = (f'<input type="range" min="0" max="{len(blobs) - 1}" step="1" value="{start}" '
              f'aria-label="{_html.escape(label)}" style="width:{min(w, 420)}px;vertical-align:middle">')
    return (
        f'<div class="{CLASS}" id="{uid}" data-frames="{len(blobs)}" data-control="{_html.escape(name)}">'
        f"{title}"
        f'<img class="{CLASS}-view" src="{data["frames"][start]}" width="{w}" height="{h}" alt="{alt}" '
        f'style="margin:0;max-height:70vh;width:auto">'
        f'<div class="{CLASS}-controls" style="font-size:70%">'
        f"<label>{_html.escape(label)} {slider}</label> "
        f'<output>{_html.escape(data["labels"][start])}</output></div>'
        f"{caption}"
        f'<script type="application/json" class="{CLASS}-data">{payload}</script>'
        "<script>(function () {"
        f'var root = document.getElementById("{uid}");'
        f'var data = JSON.parse(root.querySelector(".{CLASS}-data").textContent);'
        f'var img = root.querySelector("img"), range = root.querySelector("input"), out = root.querySelector("output");'
        "function show(i) { img.src = data.frames[i]; out.textContent = data.labels[i]; }"
        'range.addEventListener("input", function () { show(+range.value); });'
        "})();</script>"
        "</div>"
    )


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
