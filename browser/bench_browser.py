"""Latency benchmark in a real browser: from a control's input event to the picture painted in the figure's viewport.

    make bench-browser                       # every chapter's first slider figure: the whole table (issue 24)
    python browser/bench_browser.py 01_fog   # notebooks whose name contains 01_fog
    python browser/bench_browser.py --all    # every slider figure of each notebook (the text floor once)
    python browser/bench_browser.py --no-floor   # without the text floor rows
    python browser/bench_browser.py --costs [--rounds 30] [01_fog]   # one drag frame's costs, step by step
    python browser/bench_browser.py --settings [--rounds 2] [01_fog]   # the Jupyter set-up, one setting at a time
    python browser/bench_browser.py --settings --only shipped,indicator   # variants whose name contains these

The table (instant.py says how each row is measured), per figure: the main control from the browser's cache
(mouse moves of its slider, and a 5-second drag paced in the page at 60 events a second); another control one step
from the cache, per kind (another slider's arrow key, a checkbox's click, a drop-down's next option); another slider
missing the cache, at rest and while the cache fills; that slider's key steps at a human pace (one a second, one
every 50 ms) beside the same key steps of the text floor in the same page (a plain slider whose kernel observer only
writes its value as text: the smallest round trip JupyterLab and ipywidgets allow); and the same figure without its
cache, where every move is a round trip. Latencies are timed in the page, from the input event to the animation
frame after the picture of the state it asked for was painted; every row ends on the check that the picture at rest
is exactly a direct render of the kernel's values ("final fresh").

--costs (frame_costs.py): what one drag frame costs, step by step (render, encode, transfer, decode, paint), for JPEG
and raw RGBA frames, at full and half resolution.

--settings: the text round trip and one figure (the largest slider figure of the first notebook picked, the
fixture's 512 px figure by default) in a new server and page for each variant of the course's Jupyter set-up: as
shipped, then each setting undone alone (TCP_NODELAY, comms on the main shell), each of JupyterLab's two busy
indicators turned off (the notebook toolbar's execution indicator, the busy favicon), and stock Jupyter (both course
settings undone). Rounds go through every variant in turn, every other round backwards, so that a change in the
machine's load spreads over all of them.

Prints tables, with the machine's load; asserts nothing about time. Targets (issue 24): the main control from the
cache median <= 10 ms, p95 <= 25 ms, drags >= 40 frames/s; one step of another control from the cache median
<= 16 ms, p95 <= 40 ms; a miss median <= 40 ms (512 px figures) or <= 50 ms (wider figures with panels), p95 <= 70 ms,
drags >= 25 frames/s; never a stale frame at rest.
"""
from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "bench"))

import lab  # noqa: E402
from common import table  # noqa: E402

def measure(nb, fig, moves, final=True):
    ms, missed = lab.step_latencies(nb, fig, moves, "mouse")
    fps, rate = lab.drag_fps(nb, fig, seconds=5.0, hz=60.0)
    fresh = lab.final_check(nb, fig)["equal"] if final else None
    med, p95 = (float(np.median(ms)), float(np.percentile(ms, 95))) if len(ms) else (float("nan"),) * 2
    return dict(n=len(ms), missed=missed, median=med, p95=p95, fps=fps, rate=rate, fresh=fresh)


def _print(row):
    print("  " + "  ".join(str(c) if not isinstance(c, float) else f"{c:.1f}" for c in row), flush=True)


def _size(fig):
    return f"{fig['shape'][1]}x{fig['shape'][0]}"


def _short(title, n=34):
    title = title or "figure"
    return title if len(title) <= n else title[:n - 1] + "…"


# What each variant changes against the set-up as shipped (LabServer arguments).
KERNELS = "@jupyterlab/apputils-extension:kernels-settings"
VARIANTS = {
    "as shipped": {},
    "TCP_NODELAY off": {"args": ["--GlfxServer.nodelay=False"]},
    "comms over subshells (JupyterLab's default)": {"settings": {KERNELS: {"commsOverSubshells": "perCommTarget"}}},
    "stock Jupyter (both of the above)": {"args": ["--GlfxServer.nodelay=False"],
                                          "settings": {KERNELS: {"commsOverSubshells": "perCommTarget"}}},
    "toolbar execution indicator off": {"settings": {"@jupyterlab/notebook-extension:panel": {
        "toolbar": [{"name": "executionProgress", "disabled": True}]}}},
    "busy favicon off": {"disabled": ["@jupyterlab/application-extension:faviconbusy"]},
}
SETTINGS_COLUMNS = ("round", "variant", "text median ms", "text p95 ms", "text drag fps", "figure", "size",
                    "figure median ms", "figure p95 ms", "figure drag fps", "final fresh", "changes on GL thread")

# Kernel side: on which thread each change of the figure's main control arrives (an observer runs on the thread
# that handles the widget message); the viewer renders at once on the GL thread, or hands over from any other
COUNT_THREADS = """
import collections as _co, threading as _th
_glfx_threads = _co.Counter()
_glfx_gl = _glfx_figs[{index}].gl.thread
def _glfx_count(change):
    _glfx_threads['gl' if _th.current_thread() is _glfx_gl else 'other'] += 1
_glfx_figs[{index}].controls[_glfx_figs[{index}].main].observe(_glfx_count, names='value')
_out = True
"""


def settings_bench(argv):
    """The text round trip and one figure, for each variant of the Jupyter set-up (see the module docstring)."""
    rounds = int(argv[argv.index("--rounds") + 1]) if "--rounds" in argv else 1
    only = argv[argv.index("--only") + 1].split(",") if "--only" in argv else None
    variants = {v: how for v, how in VARIANTS.items() if only is None or any(o in v for o in only)}
    if not variants:
        raise SystemExit(f"--only {','.join(only)} matches no variant; variants: {', '.join(VARIANTS)}")
    pick = [a for a in argv if not a.startswith("--") and not a.isdigit() and a not in (only or [])
            and a != ",".join(only or [])]
    books = [b for b in lab.chapter_notebooks() if any(p in b.name for p in pick)][:1] if pick else [lab.FIXTURE]
    if not books:
        raise SystemExit(f"no chapter notebook matches {pick}")
    book, moves, rows = books[0], 100, []
    t_start = time.time()
    for k in range(rounds):
        # every other round in reverse order, so that a load that rises or falls over the run favours no variant
        for variant, how in list(variants.items())[::1 if k % 2 == 0 else -1]:
            srv = lab.LabServer([book], **how)
            try:
                with lab.chromium() as ctx:
                    nb = lab.Notebook(srv, ctx, book.name)
                    try:
                        nb.run_all()
                        fig = max((f for f in nb.own_figures() if f["type"] in ("float", "int")),
                                  key=lambda f: f["shape"][0] * f["shape"][1])
                        nb.kernel.run(COUNT_THREADS.format(index=fig["index"]))
                        _pre, text = lab.floor_views(nb, fig)
                        t = measure(nb, text, moves, final=False)
                        m = measure(nb, fig, moves)
                        threads = nb.kernel.run("_out = dict(_glfx_threads)")
                    finally:
                        nb.close()
            finally:
                srv.close()
            on_gl = f"{threads.get('gl', 0)}/{sum(threads.values())}"
            rows.append((k + 1, variant, t["median"], t["p95"], t["fps"], _short(fig["title"], 24), _size(fig),
                         m["median"], m["p95"], m["fps"], "yes" if m["fresh"] else "STALE", on_gl))
            _print(rows[-1])
    load = os.getloadavg()
    table(f"The Jupyter set-up, one setting at a time ({book.stem}; {os.cpu_count()} CPUs, load {load[0]:.1f} "
          f"{load[1]:.1f} {load[2]:.1f}): slider input -> painted frame, a new server and page per row",
          rows, SETTINGS_COLUMNS)
    if rounds > 1:
        summary = []
        for variant in variants:
            rs = [r for r in rows if r[1] == variant]
            summary.append((variant, len(rs), *(float(np.median([r[i] for r in rs])) for i in (2, 4, 7, 8, 9))))
        table("Medians over the rounds", summary, ("variant", "rounds", "text median ms", "text drag fps",
                                                    "figure median ms", "figure p95 ms", "figure drag fps"))
    print(f"\n{time.time() - t_start:.0f} s in all. 'changes on GL thread': changes of the figure's main control that "
          f"reached the kernel on its main (OpenGL) thread, of all; the viewer hands the others over to it.")


def each_notebook(books, measure_book):
    """One server and one browser for all: each notebook opened in its page, run from the menu, then measured."""
    srv = lab.LabServer(books)
    try:
        with lab.chromium() as ctx:
            for book in books:
                nb = lab.Notebook(srv, ctx, book.name)
                try:
                    t = time.time()
                    nb.run_all()
                    errors = nb.errors()
                    if errors:
                        print(f"{book.name}: cells show errors {errors}; measuring anyway")
                    print(f"{book.name}: ran in {time.time() - t:.0f} s ({_load()})", flush=True)
                    measure_book(book, nb)
                finally:
                    nb.close()
    finally:
        srv.close()


def sliders(nb) -> list:
    """The notebook's own figures whose main control is a slider, in page order."""
    return [f for f in nb.own_figures() if f["type"] in ("float", "int")]


def costs_bench(argv):
    """Per-frame costs of a drag's frame, step by step and option by option (frame_costs.py), for the first slider
    figure of each notebook picked (00_introduction and 01_fog by default)."""
    import frame_costs

    rounds = int(argv[argv.index("--rounds") + 1]) if "--rounds" in argv else 30
    pick = [a for a in argv if not a.startswith("--") and not a.isdigit()] or ["00_introduction", "01_fog"]
    books = [b for b in lab.chapter_notebooks() if any(p in b.name for p in pick)]
    rows, t_start = [], time.time()

    def measure_book(book, nb):
        for row in frame_costs.measure(nb, sliders(nb)[0], rounds):
            rows.append((book.stem, *row))
            _print(rows[-1])

    each_notebook(books, measure_book)
    table(f"One drag frame, step by step ({_load()}; medians of {rounds} frames each, options interleaved)", rows,
          ("notebook", *frame_costs.COLUMNS))
    print(f"\n{time.time() - t_start:.0f} s in all")


def _load() -> str:
    load = os.getloadavg()
    return f"{os.cpu_count()} CPUs, load {load[0]:.1f} {load[1]:.1f} {load[2]:.1f}"


INSTANT_COLUMNS = ("notebook", "figure", "size", "control", "how", "n", "median ms", "p95 ms", "drag fps",
                   "events/s", "final fresh", "target (median/p95/fps)", "met", "load")


def instant_rows(book, nb, fig, with_floor=True) -> list:
    """Issue 24's table for one figure: every kind of control, from the cache, missing it, and at a human pace."""
    import instant

    size, panels = _size(fig), fig["shape"][1] > 600
    miss = instant.MISS[panels]
    rows = []

    def row(control, how, m, target, check=True):
        fresh = instant.fresh(nb, fig) if check else None
        ok = None
        if target is not None:
            med, p95, fps = target
            ok = (m["median"] <= med and m["p95"] <= p95 and (fps is None or m["fps"] is None or m["fps"] >= fps)
                  and fresh is not False and m["n"] > 0)
        shown = "-" if fresh is None else "yes" if fresh else "STALE"
        goal = "-" if target is None else "/".join("-" if v is None else f"{v:g}" for v in target)
        n = f"{m['n']}" + (f" ({m['missed']} unanswered)" if m.get("missed") else "")
        rows.append((book.stem, _short(fig["title"], 28), size, control, how, n, m["median"], m["p95"],
                     "-" if m.get("fps") is None else m["fps"], "-" if m.get("rate") is None else m["rate"], shown,
                     goal, "-" if ok is None else "yes" if ok else "NO", f"{os.getloadavg()[0]:.1f}"))
        _print(rows[-1])

    main = f"{fig['main']} (main)"
    row(main, "mouse moves from the cache; drag 5 s at 60/s", instant.main_from_cache(nb, fig), instant.CACHED_MAIN)
    others = instant.pick_others(nb, fig)
    for kind in ("slider", "toggle", "choice"):
        c = others.get(kind)
        if c is not None:
            how = {"slider": "arrow key", "toggle": "click", "choice": "next option"}[kind]
            row(f"{c['name']} ({kind})", f"one step from the cache ({how})", instant.one_step(nb, fig, c),
                instant.CACHED_OTHER)
    s = others.get("slider")
    if s is not None:
        rest, filling = instant.misses(nb, fig, s)
        row(f"{s['name']} (slider)", "a miss at rest (PageUp/PageDown: 5 steps)", rest, miss, check=False)
        row(f"{s['name']} (slider)", f"a miss while the cache fills (filling {filling['filling']})", filling, miss)
        el = instant.locator(nb, fig, s)
        for period, n, target in ((1.0, 10, instant.CACHED_OTHER), (0.05, 40, miss)):
            instant.settle(nb, fig)
            m = instant.paced_keys(nb, fig["tag"], el, period, n)
            row(f"{s['name']} (slider)", f"key steps every {period * 1000:g} ms", m, target)
    if with_floor:
        text, el = instant.text_floor(nb, fig)
        for period, n in ((1.0, 10), (0.05, 40)):
            m = instant.paced_keys(nb, text["tag"], el, period, n)
            row("floor (text)", f"key steps every {period * 1000:g} ms, text round trip", m, None, check=False)
    rt = lab.twin(nb, fig, "viewport", cache=False)
    row(main, "round trip, no cache: mouse moves; drag", measure(nb, rt, 100, final=False), miss, check=False)
    rows[-1] = rows[-1][:10] + ("yes" if instant.fresh(nb, rt) else "STALE",) + rows[-1][11:]
    return rows


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--settings" in argv:
        return settings_bench(argv)
    if "--costs" in argv:
        return costs_bench(argv)
    every = "--all" in argv
    with_floor = "--no-floor" not in argv
    pick = [a for a in argv if not a.startswith("--")]
    books = lab.chapter_notebooks()
    if pick:
        books = [b for b in books if any(p in b.name for p in pick)]
    if not books:
        books = [lab.FIXTURE]
        print("no chapter notebook found: measuring the fixture figure only")
    rows, t_start = [], time.time()

    def measure_book(book, nb):
        for k, fig in enumerate(sliders(nb) if every else sliders(nb)[:1]):
            rows.extend(instant_rows(book, nb, fig, with_floor=with_floor and k == 0))

    each_notebook(books, measure_book)
    table(f"Input -> painted picture in headless Chromium, every kind of control ({_load()}); each chapter's "
          f"{'slider figures' if every else 'first slider figure'}", rows, INSTANT_COLUMNS)
    print(f"\n{time.time() - t_start:.0f} s in all. Timed in the page, from the input event (mousemove, keydown, "
          "click, change) to the animation frame after the picture of the state it asked for was painted; "
          "targets from issue 24 (a miss: 40 ms median for 512 px figures, 50 ms with panels).")


if __name__ == "__main__":
    main()
