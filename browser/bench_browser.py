"""Latency benchmark in a real browser: from the slider's input event to the new frame painted in the viewport.

For every figure shown by every chapter notebook, on the viewer's route and on the other one (ipywidgets.Image
vs jupyter_rfb, the same figure rebuilt in a new cell): 100 single mouse moves of the main slider, each timed
in the page with performance.now() from the mousemove that noUiSlider acts on to the animation frame after the
new image has decoded (a MutationObserver on the <img> src); then a 5-second continuous drag paced in the page
at 60 mouse events per second, counting frames painted; then the final frame compared with a direct render.

    make bench-browser                       # every figure of every notebook, both routes
    python browser/bench_browser.py --first  # the first figure of each notebook only
    python browser/bench_browser.py 01_fog   # notebooks whose name contains 01_fog
    python browser/bench_browser.py --no-floor   # without the floor rows (see below)
    python browser/bench_browser.py --settings [--rounds 2] [01_fog]   # the Jupyter set-up, one setting at a time
    python browser/bench_browser.py --settings --only shipped,indicator   # variants whose name contains these
    python browser/bench_browser.py --image      # also the Image route (the viewer's before the viewport)

Viewport figures (the default route) get two rows: the main control painted from the browser's cache (once the
kernel has filled it: "fill first s" / "fill all s" are the seconds to the first frames and to the whole range,
"cache MB" what the browser holds), and the same figure without its cache, where every move is a round trip.

After each notebook's figures, two floor rows for its first slider figure, in the same page: the figure with its
render function replaced by a lookup in frames rendered beforehand, and a plain slider whose kernel observer only
writes its value into an HTML widget. They show how much of the latency is JupyterLab, ipywidgets and Chromium's
software compositing rather than glfx's rendering ("kernel render ms": one direct render in the kernel, at rest).

--settings: the text round trip and one figure (the largest slider figure of the first notebook picked, the
fixture's 512 px figure by default) in a new server and page for each variant of the course's Jupyter set-up: as shipped, then each
setting undone alone (TCP_NODELAY, comms on the main shell), each of JupyterLab's two busy indicators turned off
(the notebook toolbar's execution indicator, the busy favicon), and stock Jupyter (both course settings undone).
Rounds go through every variant in turn, every other round backwards, so that a change in the machine's load
spreads over all of them.

Prints tables; asserts nothing about time. Targets: median <= 30 ms, p95 <= 60 ms, >= 25 frames/s, never stale.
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

TARGET_MEDIAN, TARGET_P95, TARGET_FPS = 30.0, 60.0, 25.0
# issue 19's targets: the main control from the browser's cache, and the round trip of an uncached move
TARGETS = {"cached": (10.0, 34.0, 40.0), "round trip": (40.0, 60.0, 25.0), "round trip, panels": (50.0, 60.0, 25.0)}
OTHER = {"image": "rfb", "rfb": "image", "viewport": "image"}
COLUMNS = ("notebook", "figure", "size", "route", "kernel render ms", "moves", "median ms", "p95 ms", "drag fps",
           "events/s", "final fresh", "target", "fill first s", "fill all s", "cache MB")


def measure(nb, fig, moves, final=True):
    ms, missed = lab.step_latencies(nb, fig, moves, "mouse")
    fps, rate = lab.drag_fps(nb, fig, seconds=5.0, hz=60.0)
    fresh = lab.final_check(nb, fig)["equal"] if final else None
    med, p95 = (float(np.median(ms)), float(np.percentile(ms, 95))) if len(ms) else (float("nan"),) * 2
    return dict(n=len(ms), missed=missed, median=med, p95=p95, fps=fps, rate=rate, fresh=fresh)


def _row(book, fig, size, route, render_ms, m, target=True, fill=None):
    median, p95, fps = target if isinstance(target, tuple) else (TARGET_MEDIAN, TARGET_P95, TARGET_FPS)
    ok = m["median"] <= median and m["p95"] <= p95 and m["fps"] >= fps and m["fresh"] is not False
    fresh = "-" if m["fresh"] is None else "yes" if m["fresh"] else "STALE"
    fill = fill or {}
    cache = (fill.get("first_s") or "-", fill.get("full_s") or "-",
             fill["bytes"] / 1e6 if fill.get("bytes") else "-")
    return (book.stem, _short(fig["title"]), size, route, render_ms, m["n"], m["median"], m["p95"], m["fps"], m["rate"],
            fresh, ("yes" if ok else "NO") if target else "-") + cache


def measure_viewport(book, fig, nb, moves, render_ms, with_image):
    """The viewport route: the main control from the browser's cache (once full), then the same figure without the
    cache (every move a round trip), and optionally the Image route, all in the same page."""
    size = _size(fig)
    try:
        fill = lab.wait_cache_full(nb, fig, timeout=60)
    except AssertionError as exc:
        print(f"  {exc}")
        fill = lab.cache_state(nb, fig)
    rows = [_row(book, fig, size, "viewport, cached (viewer's)", render_ms, measure(nb, fig, moves),
                 TARGETS["cached"], fill)]
    panels = fig["shape"][1] > 600
    rt = lab.twin(nb, fig, "viewport", cache=False)
    rows.append(_row(book, fig, size, "viewport, round trip", render_ms, measure(nb, rt, moves),
                     TARGETS["round trip, panels" if panels else "round trip"]))
    if with_image:
        rows.append(_row(book, fig, size, "image", render_ms, measure(nb, lab.twin(nb, fig, "image"), moves)))
    return rows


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


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--settings" in argv:
        return settings_bench(argv)
    first_only = "--first" in argv
    with_floor = "--no-floor" not in argv
    moves = 100
    pick = [a for a in argv if not a.startswith("--")]
    books = lab.chapter_notebooks()
    if pick:
        books = [b for b in books if any(p in b.name for p in pick)]
    if not books:
        books = [lab.FIXTURE]
        print("no chapter notebook found: measuring the fixture figure only")
    rows, floors = [], []
    t_start = time.time()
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
                    figs = nb.own_figures()
                    print(f"{book.name}: ran in {time.time() - t:.0f} s, {len(figs)} figure(s)", flush=True)
                    sliders = [f for f in figs if f["type"] in ("float", "int")]
                    for fig in figs[:1] if first_only else figs:
                        if fig["type"] not in ("float", "int"):
                            print(f"  {fig['title']!r}: main control {fig['main']!r} is not a slider, skipped")
                            continue
                        size = _size(fig)
                        render_ms = lab.kernel_render_ms(nb, fig)
                        if fig["route"] == "viewport":
                            for row in measure_viewport(book, fig, nb, moves, render_ms, "--image" in argv):
                                rows.append(row)
                                _print(row)
                            continue
                        own = measure(nb, fig, moves)
                        other = measure(nb, lab.twin(nb, fig, OTHER[fig["route"]]), moves)
                        for route, m in ((fig["route"], own), (OTHER[fig["route"]], other)):
                            rows.append(_row(book, fig, size, route + (" (viewer's)" if route == fig["route"] else ""),
                                             render_ms, m))
                            _print(rows[-1])
                    if with_floor and sliders:
                        # the same notebook, the same page: what is left when glfx renders nothing
                        fig = sliders[0]
                        pre, text = lab.floor_views(nb, fig)
                        floors.append(_row(book, fig, _size(fig), f"{fig['route']}, precomputed frames",
                                           lab.kernel_render_ms(nb, pre), measure(nb, pre, moves), target=False))
                        _print(floors[-1])
                        floors.append(_row(book, fig, "-", "text round trip, no image", "-",
                                           measure(nb, text, moves, final=False), target=False))
                        _print(floors[-1])
                finally:
                    nb.close()
    finally:
        srv.close()
    load = os.getloadavg()
    table(f"Slider input -> painted frame in headless Chromium ({os.cpu_count()} CPUs, load {load[0]:.1f} "
          f"{load[1]:.1f} {load[2]:.1f}; targets: median <= {TARGET_MEDIAN:.0f} ms, p95 <= {TARGET_P95:.0f} ms, "
          f">= {TARGET_FPS:.0f} frames/s, final frame fresh)", rows, COLUMNS)
    if floors:
        table("The platform's floor in the same pages: the first figure's slider with glfx's rendering taken out "
              "(precomputed frames), and a slider whose kernel observer only writes text", floors, COLUMNS)
    by_route = {}
    for r in rows + floors:
        by_route.setdefault(r[3].split(" (")[0], []).append(r)

    def _med(values):
        values = [v for v in values if isinstance(v, float)]
        return float(np.median(values)) if values else "-"

    summary = [(route, len(rs), _med([r[4] for r in rs]), float(np.median([r[6] for r in rs])),
                float(np.median([r[7] for r in rs])), float(np.median([r[8] for r in rs])),
                "-" if rs[0][10] == "-" else f"{sum(r[10] == 'yes' for r in rs)}/{len(rs)}")
               for route, rs in sorted(by_route.items())]
    table("By route (medians over the figures)", summary,
          ("route", "figures", "kernel render ms", "median ms", "p95 ms", "drag fps", "fresh"))
    print(f"\n{time.time() - t_start:.0f} s in all; drag events are paced in the page (60 a second); latencies "
          f"are timed in the page, from the mousemove to the animation frame after the new image decoded.")


if __name__ == "__main__":
    main()
