"""Shared helpers for the benchmarks: time a per-frame function, print a table. Nothing here asserts on time."""
from __future__ import annotations

import time

import numpy as np


def time_frames(fn, n: int = 200, warmup: int = 10) -> np.ndarray:
    """Call fn() warmup + n times; the n timings in milliseconds."""
    for _ in range(warmup):
        fn()
    out = np.empty(n)
    for i in range(n):
        t = time.perf_counter()
        fn()
        out[i] = (time.perf_counter() - t) * 1000
    return out


def stats(ms: np.ndarray) -> tuple[float, float]:
    """(median, p95) of timings in ms."""
    return float(np.median(ms)), float(np.percentile(ms, 95))


def table(title: str, rows: list[tuple], headers: tuple) -> None:
    """Print a fixed-width table."""
    cells = [tuple(str(c) for c in headers)] + [tuple(f"{c:.2f}" if isinstance(c, float) else str(c) for c in r)
                                                 for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    print(f"\n## {title}")
    for k, r in enumerate(cells):
        print("  ".join(c.ljust(w) for c, w in zip(r, widths)))
        if k == 0:
            print("  ".join("-" * w for w in widths))


def frame_row(name: str, ms: np.ndarray, target_ms: float) -> tuple:
    """A row (figure, median, p95, target, within target?) for a frame-cost table."""
    med, p95 = stats(ms)
    return (name, med, p95, target_ms, "yes" if med <= target_ms else "NO")


def figure(obj, *, dragged: bool = True):
    """A chapter's figure object shown as a notebook shows it, ``viewer.Figure(obj)``: benchmarks time
    ``fig.render_direct(**values)``, the figure's own render call (its camera included) without the widgets.

    dragged=True times the frames a drag shows: an antialiased figure drafts them single-sample (set_draft), as
    the viewer asks while a control moves; its antialiased frame at rest is timed in bench_core (antialiasing)."""
    from glfx import viewer

    fig = viewer.Figure(obj)
    if dragged and hasattr(obj, "set_draft"):
        obj.set_draft(True)
    return fig
