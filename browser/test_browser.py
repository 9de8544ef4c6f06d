"""A student moves a slider and the picture follows: JupyterLab in headless Chromium, every chapter notebook run
through the menu, each figure's main slider moved by mouse drag and by keyboard, the viewport compared with a
direct render of the final value (exact pixels: the resting frame is a lossless PNG on both routes).

Run with `make test-browser` (it is not part of `make test`: it needs Debian's chromium and takes minutes).
"""
import math
import time

import numpy as np
import psutil
import pytest

import lab
from conftest import notebooks

NAMES = [p.name for p in notebooks()]
FIXTURE = lab.FIXTURE.name
MEMORY_MB = 20.0
UNCHANGED = []  # moves after which a figure's own render gave the same picture (reported, see below)


def _shown(nb):
    """The figures shown in the page, not counting the twins and floor views a benchmark may have added."""
    return nb.own_figures()


def _fraction(fig, value):
    return (value - fig["min"]) / (fig["max"] - fig["min"])


def _assert_final(nb, fig, before=None, what=""):
    """The viewport, once still, is exactly a direct render of the kernel's value, and the readout shows it."""
    r = lab.final_check(nb, fig)
    name = f"{nb.name}: figure {fig['title']!r} ({fig['main']}) {what}"
    assert r["error"] is None, f"{name}: render error {r['error']}"
    assert r["frame"] == r["direct"], f"{name}: the kernel's frame is not a direct render of its values"
    assert r["shown"] == r["direct"], f"{name}: the viewport shows a stale frame, not the render of {r['value']}"
    if r["readout"] is not None:
        shown = float(r["readout"])
        assert math.isclose(shown, r["value"], rel_tol=1e-2, abs_tol=(fig["step"] or 0) / 2 + 1e-9), \
            f"{name}: the slider reads {shown}, the kernel has {r['value']}"
    if before is not None and r["shown"] == before:
        # the viewport is a fresh direct render (asserted above), so the render itself ignored the move
        # (e.g. a polygon-offset factor while the chosen fix is another one): worth knowing, not a stale frame
        UNCHANGED.append(f"{name}: {fig['main']} {r['value']!r} renders the same picture as before")
    return r


@pytest.mark.parametrize("name", NAMES)
def test_notebook_runs_without_errors(opened, name):
    nb = opened(name)
    errors = nb.errors()
    assert errors == [], f"{name}: cells show errors: {errors}"
    counts = nb.page.evaluate("() => glfx.counts()")
    assert all(c is not None for c in counts), f"{name}: some cells did not run: {counts}"
    assert _shown(nb), f"{name}: no glfx.viewer.Figure is shown after Run All Cells"


def _next_option(fig, value, sign=1):
    opts = fig["options"]
    k = opts.index(str(value)) if str(value) in opts else 0
    return opts[(k + sign) % len(opts)]


def _by_mouse(nb, fig, start):
    """Move the main control with the mouse as a student would; the value expected at the end (None: a drag)."""
    if fig["type"] == "toggle":
        nb.control(fig).click()
        return not start
    if fig["type"] == "choice":
        target = _next_option(fig, start)
        nb.control(fig).select_option(label=target)
        return target
    end = 0.25 if _fraction(fig, start) > 0.5 else 0.75
    path = np.concatenate([np.linspace(_fraction(fig, start), 0.9, 20), np.linspace(0.9, 0.1, 30),
                           np.linspace(0.1, end, 15)])
    nb.drag(fig, path, hz=60)
    return None


def _by_keys(nb, fig, start, n=3):
    """Move the main control with the keyboard; the value expected at the end."""
    if fig["type"] == "toggle":
        nb.keys(fig, "Space", 1)
        return not start
    if fig["type"] == "choice":
        return None  # arrow keys on a drop-down move JupyterLab's cell cursor in command mode, not the option
    key, sign = ("ArrowLeft", -1) if _fraction(fig, start) > 0.5 else ("ArrowRight", 1)
    nb.keys(fig, key, n)
    # a slider stops at its ends (07's pass slider has 4 positions: 3 steps from the 3rd go past the 1st)
    return min(max(start + sign * n * (fig["step"] or 1), fig["min"]), fig["max"])


def _same(fig, got, want):
    if fig["type"] in ("float", "int"):
        return math.isclose(got, want, rel_tol=1e-9, abs_tol=1e-9)
    return str(got) == str(want)


@pytest.mark.parametrize("name", NAMES)
def test_each_notebook_has_a_slider_figure(opened, name):
    nb = opened(name)
    figs = _shown(nb)
    assert any(f["type"] in ("float", "int") for f in figs), \
        f"{name}: no figure whose main control is a slider: {[(f['title'], f['main'], f['type']) for f in figs]}"


@pytest.mark.parametrize("name", NAMES)
def test_mouse_moves_the_picture(opened, name):
    """Each figure's main control moved by mouse: a slider dragged, a checkbox clicked, an option picked."""
    nb = opened(name)
    changed = 0
    for fig in _shown(nb):
        nb.scroll_to(fig)
        before = lab.rgb_hash(nb.wait_lossless(fig))
        start = lab.kernel_state(nb.kernel, fig["index"])["value"]
        nb.page.evaluate("(t) => glfx.watch(t)", fig["tag"])
        want = _by_mouse(nb, fig, start)
        time.sleep(0.5)
        painted = nb.page.evaluate("(t) => glfx.nFrames(t)", fig["tag"])
        nb.page.evaluate("(t) => glfx.watches[t].stop()", fig["tag"])
        r = _assert_final(nb, fig, before, "after a mouse " + ("drag" if want is None else "click"))
        if want is None:  # a slider drag: frames follow while dragging, and the value ends where the mouse left it
            assert painted >= 2, f"{name}: figure {fig['title']!r}: only {painted} frames painted during a drag"
            assert r["value"] != start, f"{name}: the drag did not change {fig['main']}"
            end = 0.25 if _fraction(fig, start) > 0.5 else 0.75
            tol = max(0.1, 0.6 * (fig["step"] or 1) / (fig["max"] - fig["min"]))  # an int slider has few values
            assert abs(_fraction(fig, r["value"]) - end) <= tol, \
                f"{name}: dragged to {end:.0%} of the track, the value is at {_fraction(fig, r['value']):.0%}"
        else:
            assert _same(fig, r["value"], want), f"{name}: {fig['main']} is {r['value']!r}, expected {want!r}"
        changed += r["shown"] != before
    assert changed, f"{name}: no figure's picture changed when its main control was moved"


@pytest.mark.parametrize("name", NAMES)
def test_keyboard_moves_the_picture(opened, name):
    nb = opened(name)
    for fig in [f for f in _shown(nb) if f["type"] != "choice"]:
        nb.scroll_to(fig)
        before = lab.rgb_hash(nb.wait_lossless(fig))
        start = lab.kernel_state(nb.kernel, fig["index"])["value"]
        want = _by_keys(nb, fig, start)
        r = _assert_final(nb, fig, before, "after keyboard moves")
        assert _same(fig, r["value"], want), \
            f"{name}: {fig['main']} went from {start!r} to {r['value']!r} by keyboard, expected {want!r}"


def test_the_other_route_follows_too(opened):
    """The fixture's figure rebuilt on jupyter_rfb (the route the benchmark compares): drag, keys, final frame."""
    nb = opened(FIXTURE)
    fig = next(f for f in _shown(nb) if f["shape"][0] == 512)
    other = "image" if fig["route"] == "viewport" else "viewport"
    twin = lab.twin(nb, fig, other)
    assert twin["route"] == other
    before = lab.rgb_hash(nb.wait_lossless(twin))
    start = twin["value"]
    end = 0.25 if _fraction(twin, start) > 0.5 else 0.75
    nb.drag(twin, np.linspace(_fraction(twin, start), end, 30), hz=60)
    r = _assert_final(nb, twin, before, f"on the {other} route after a drag")
    nb.keys(twin, "ArrowRight", 2)
    r2 = _assert_final(nb, twin, r["shown"], f"on the {other} route after 2 x ArrowRight")
    assert math.isclose(r2["value"], r["value"] + 2 * twin["step"], abs_tol=1e-9)
    nb.page.evaluate("() => { const nb = glfx.nb(); nb.model.sharedModel.deleteCell(nb.model.cells.length - 1); }")


def test_the_benchmark_floor_measures_real_frames(opened):
    """The benchmark's floor rows (lab.floor_views): the precomputed figure and the text round trip each paint a
    new frame for every mouse move, and the precomputed figure shows the real figure's pictures."""
    nb = opened(FIXTURE)
    fig = next(f for f in _shown(nb) if f["shape"][0] == 512)
    pre, text = lab.floor_views(nb, fig)
    for view in (pre, text):
        ms, missed = lab.step_latencies(nb, view, 6, "mouse")
        assert missed == 0 and len(ms) == 6, f"{view['title']}: {missed} of 6 mouse moves painted nothing"
    r = lab.final_check(nb, pre)
    assert r["shown"] == r["direct"] == r["frame"], "the precomputed floor figure shows a stale frame"
    same = nb.kernel.run("""
        _v = _glfx_floor.values[_fmain]
        _out = bool(_np.array_equal(_glfx_floor.frame, _fs.render_direct(**{_fmain: _v})))
    """)
    assert same, "the precomputed floor figure does not show the real figure's render of its value"
    shown = nb.page.evaluate("() => document.querySelector('.glfx-floor-text-view').textContent.trim()")
    assert float(shown) == pytest.approx(nb.kernel.run("_out = _ftext_s.value"), abs=1e-5)
    nb.page.evaluate("() => { const nb = glfx.nb(); nb.model.sharedModel.deleteCell(nb.model.cells.length - 1); }")


def _rss_and_alive(nb, pid):
    proc = psutil.Process(pid)
    assert proc.is_running() and proc.status() != psutil.STATUS_ZOMBIE, "the kernel died"
    assert nb.kernel.run("_out = 1 + 1") == 2, "the kernel does not answer"
    return proc.memory_info().rss / 2**20


@pytest.fixture(scope="module")
def flood(opened):
    """10 000 rapid value changes of the 128 px fixture figure from a cell; what the kernel and the page say after."""
    nb = opened(FIXTURE)
    fig = next(f for f in _shown(nb) if f["shape"][0] == 128)
    pid = lab.kernel_pid(nb.kernel)
    code = """
        _f = _glfx_figs[{i}]
        _w = _f.controls[_f.main]
        for _k in range({n}):
            _w.value = round(0.05 + 0.005 * (_k * 37 % 101), 3)
        _w.value = 0.375
    """
    nb.append_cell(code.format(i=fig["index"], n=300).replace("\n        ", "\n"), keep=False)  # warm-up
    nb.wait_lossless(fig)
    rss0 = _rss_and_alive(nb, pid)
    nb.append_cell(code.format(i=fig["index"], n=10_000).replace("\n        ", "\n"), keep=False)
    nb.wait_lossless(fig, timeout=180)
    time.sleep(2.0)
    rss1 = _rss_and_alive(nb, pid)
    final = lab.final_check(nb, fig)
    print(f"\n10 000 changes: kernel RSS {rss0:.1f} MB -> {rss1:.1f} MB; final value {final['value']}")
    return dict(nb=nb, fig=fig, rss0=rss0, rss1=rss1, final=final, errors=nb.errors())


def test_ten_thousand_rapid_changes_leave_the_kernel_alive_and_small(flood):
    assert flood["errors"] == []
    grew = flood["rss1"] - flood["rss0"]
    assert grew <= MEMORY_MB, f"the kernel grew by {grew:.1f} MB over 10 000 changes (limit {MEMORY_MB} MB)"


def test_ten_thousand_rapid_changes_end_on_a_fresh_frame(flood):
    """Whatever value the slider ends on, the viewport shows exactly its direct render."""
    r = flood["final"]
    assert r["error"] is None
    assert r["frame"] == r["direct"] == r["shown"], f"stale frame after 10 000 changes: {r}"


def test_ten_thousand_rapid_changes_end_on_the_cells_last_value(flood):
    assert math.isclose(flood["final"]["value"], 0.375, abs_tol=1e-9), \
        f"the slider ended on {flood['final']['value']}, not the cell's last value 0.375"


@pytest.mark.slow
def test_two_minute_drag(opened):
    nb = opened(FIXTURE)
    fig = next(f for f in _shown(nb) if f["shape"][0] == 512)
    pid = lab.kernel_pid(nb.kernel)
    lab.drag_fps(nb, fig, seconds=5)  # warm-up
    nb.wait_lossless(fig)
    rss0 = _rss_and_alive(nb, pid)
    fps, rate = lab.drag_fps(nb, fig, seconds=120, hz=60)
    nb.wait_lossless(fig, timeout=60)
    rss1 = _rss_and_alive(nb, pid)
    _assert_final(nb, fig, None, "after a 2-minute drag")
    print(f"\n2-minute drag: {fps:.1f} frames/s at {rate:.1f} events/s; kernel RSS {rss0:.1f} MB -> {rss1:.1f} MB")
    assert rss1 - rss0 <= MEMORY_MB, f"the kernel grew by {rss1 - rss0:.1f} MB over a 2-minute drag"


@pytest.mark.parametrize("name", NAMES)
def test_restart_kernel_and_run_all_again(opened, name):
    nb = opened(name)
    old, new = nb.restart_and_run_all()
    assert old != new, f"{name}: the kernel process did not change on restart"
    errors = nb.errors()
    assert errors == [], f"{name}: after a restart, cells show errors: {errors}"
    figs = _shown(nb)
    assert figs, f"{name}: no figure shown after restart and run all"
    sliders = [f for f in figs if f["type"] in ("float", "int")]
    for fig in (sliders or figs)[:1]:  # the chapter's main figure follows its slider again (the rest: above)
        nb.scroll_to(fig)
        before = lab.rgb_hash(nb.wait_lossless(fig))
        start = lab.kernel_state(nb.kernel, fig["index"])["value"]
        want = _by_keys(nb, fig, start, 2)
        r = _assert_final(nb, fig, before, "after a restart")
        assert _same(fig, r["value"], want)



def test_cached_positions_paint_in_the_browser_without_the_kernel(opened):
    """Once the cache is full, a drag of the main slider paints the browser's own frames: the kernel renders only
    the exact frame at rest (and maybe one when the drag pauses), and that frame ends on a direct render."""
    nb = opened(FIXTURE)
    fig = next(f for f in _shown(nb) if f["shape"][0] == 512)
    nb.scroll_to(fig)
    full = lab.wait_cache_full(nb, fig)
    assert full["bytes"] <= 4_000_000, f"the browser holds {full['bytes']} bytes of frames (budget 4 MB)"
    before = lab.rgb_hash(nb.wait_lossless(fig))
    n0 = lab.cache_state(nb, fig)["frames"]
    nb.page.evaluate("(t) => glfx.watch(t)", fig["tag"])
    start = _fraction(fig, fig["value"])
    nb.drag(fig, np.concatenate([np.linspace(start, 0.9, 40), np.linspace(0.9, 0.2, 60)]), hz=60)
    time.sleep(0.8)
    formats = lab.painted_formats(nb, fig)
    nb.page.evaluate("(t) => glfx.watches[t].stop()", fig["tag"])
    r = _assert_final(nb, fig, before, "after a drag over cached steps")
    renders = lab.cache_state(nb, fig)["frames"] - n0
    assert formats.get("cache", 0) >= 30, f"a 100-event drag painted only {formats} from the browser's cache"
    assert renders <= 3, f"the kernel rendered {renders} frames during a drag over cached steps (expected: at rest)"
    assert r["shown"] != before


def _step_from_the_cache(nb, fig, name, act, wait=0.15):
    """Act on another control once the figure rests with its cache filled: what the canvas painted within `wait`
    seconds (less than the settle time: no exact frame yet), and the kernel's renders meanwhile."""
    nb.scroll_to(fig)
    lab.wait_cache_full(nb, fig)
    nb.wait_lossless(fig)
    n0 = lab.cache_state(nb, fig)["frames"]
    nb.page.evaluate("(t) => glfx.watch(t)", fig["tag"])
    act(nb.page.locator(f".{fig['tag']} .glfx-control-{name}").first)
    time.sleep(wait)
    formats = lab.painted_formats(nb, fig)
    renders = lab.cache_state(nb, fig)["frames"] - n0
    nb.page.evaluate("(t) => glfx.watches[t].stop()", fig["tag"])
    return formats, renders


@pytest.mark.parametrize("name", ["haze", "mode"])
def test_one_step_of_another_control_paints_from_the_cache_and_ends_exact(opened, name):
    """Once the figure rests, the browser holds one step of every other control: an arrow key on another slider, the
    next option of a drop-down, paint the browser's own frame (the key the page computes from its widgets is the one
    the kernel's cache wrote), with no render in the kernel until the exact frame at rest."""
    nb = opened(FIXTURE)
    fig = next(f for f in _shown(nb) if f["shape"][0] == 512)
    before = lab.rgb_hash(nb.wait_lossless(fig))

    def act(box):
        if name == "mode":
            sel = box.locator("select")
            sel.select_option(index=(sel.evaluate("(s) => s.selectedIndex") + 1) % 3)
        else:
            box.locator(".noUi-handle").focus()
            nb.page.keyboard.press("ArrowLeft")

    formats, renders = _step_from_the_cache(nb, fig, name, act)
    assert formats.get("cache", 0) >= 1 and not formats.get("jpeg"), f"{name}: painted {formats}, not from the cache"
    assert renders == 0, f"{name}: the kernel rendered {renders} frame(s) for a step the browser holds"
    r = _assert_final(nb, fig, before, f"after one step of {name}")
    assert r["shown"] != before
    assert nb.page.evaluate("(t) => glfx.shown(t).key", fig["tag"]) == nb.kernel.run(
        f"_f = _glfx_figs[{fig['index']}]\n_out = _f.cache.key(_f.values, _f.generation)"), "the page's key is the kernel's"


def test_a_miss_of_another_control_renders_a_draft_then_the_exact_frame(opened):
    """PageUp moves the second slider five steps, past the two the cache holds: the kernel draws it (a JPEG draft),
    then the exact PNG at rest."""
    nb = opened(FIXTURE)
    fig = next(f for f in _shown(nb) if f["shape"][0] == 512)
    before = lab.rgb_hash(nb.wait_lossless(fig))

    high = nb.kernel.run(f"_out = _glfx_figs[{fig['index']}].values['haze']") > 0.75

    def act(box):
        box.locator(".noUi-handle").focus()
        nb.page.keyboard.press("PageDown" if high else "PageUp")

    formats, renders = _step_from_the_cache(nb, fig, "haze", act, wait=1.5)
    assert formats.get("jpeg", 0) >= 1 and renders >= 1, f"a miss painted {formats} with {renders} render(s)"
    r = _assert_final(nb, fig, before, "after a miss of haze")
    assert r["shown"] != before


def test_a_cache_invalidated_mid_drag_ends_on_the_new_values(opened):
    """Another control changes while the main slider is dragged: the cached frames are stale, the drag goes on by
    round trips, the cache refills, and the final frame is a direct render of the new values."""
    nb = opened(FIXTURE)
    fig = next(f for f in _shown(nb) if f["shape"][0] == 512)
    nb.scroll_to(fig)
    lab.wait_cache_full(nb, fig)
    plan0 = lab.cache_state(nb, fig)["plan"]
    start = _fraction(fig, lab.kernel_state(nb.kernel, fig["index"])["value"])
    nb.drag(fig, np.linspace(start, 0.7, 20), hz=60, hold_end=True)
    nb.kernel.run(f"_glfx_figs[{fig['index']}].set(mode='exp2' if _glfx_figs[{fig['index']}].values['mode'] != 'exp2' "
                  "else 'exp')\n_out = 0")
    nb.drag(fig, np.linspace(0.7, 0.3, 20), hz=60)
    r = _assert_final(nb, fig, None, "after a drag with the fog mode changed mid-drag")
    assert lab.cache_state(nb, fig)["plan"] > plan0
    full = lab.wait_cache_full(nb, fig)
    assert full["missing"] == full["over_budget"] + full["refused"], \
        "every planned state is in the browser, but for the budget and the combinations the figure refuses"
    assert r["error"] is None


def test_a_figure_run_again_while_its_cache_fills_shows_the_new_figure_exactly(opened):
    """Re-running the figure's cell while the cache fills closes the old figure (its fill stops) and the new one
    ends on a direct render."""
    nb = opened(FIXTURE)
    nb.append_cell("fig2 = viewer.Figure(render, [viewer.slider('density', 0.0, 0.6, 0.3, step=0.005), "
                   "viewer.choice('mode', ['exp', 'exp2', 'linear'])], camera=world.camera, "
                   "title='Fog density again', main='density')\nfig2")
    first = [f for f in nb.figures() if f["title"] == "Fog density again"]
    assert len(first) == 1
    nb.kernel.run(f"_glfx_figs[{first[0]['index']}].set(density=0.4)\n_out = 0")
    nb.rerun_last_cell()                     # at once: the first figure's cache is still filling
    figs = [f for f in nb.figures() if f["title"] == "Fog density again"]
    assert len(figs) == 1, f"the first figure of the re-run cell should be closed and hidden: {figs}"
    closed = nb.kernel.run("_out = [g.closed for g in _glfx_figs if g.title == 'Fog density again']")
    assert closed[0] is True and closed[-1] is False
    fig = figs[0]
    assert fig["index"] != first[0]["index"]
    r = _assert_final(nb, fig, None, "after its cell ran again during the fill")
    assert math.isclose(r["value"], 0.3)
    lab.wait_cache_full(nb, fig)


FRENCH_CHAPTER = lab.ROOT / "notebooks" / "fr" / "01_fog.ipynb"


def test_a_french_chapter_shows_french_labels(server, opened):
    """notebooks/fr/01_fog.ipynb run in the shared server: its fog figure's title and control labels are French
    (the viewer translates them through glfx's catalogue after the notebook's glfx.set_language("fr"))."""
    if not FRENCH_CHAPTER.exists():
        pytest.fail(f"{FRENCH_CHAPTER.relative_to(lab.ROOT)} is missing: the French edition is part of the course")
    (server.root / "fr").mkdir(exist_ok=True)
    (server.root / "fr" / FRENCH_CHAPTER.name).write_bytes(FRENCH_CHAPTER.read_bytes())
    nb = opened(f"fr/{FRENCH_CHAPTER.name}")
    assert nb.errors() == [], f"fr/{FRENCH_CHAPTER.name}: cells show errors: {nb.errors()}"
    text = nb.page.evaluate("() => Array.from(document.querySelectorAll('.glfx-figure'))"
                            ".map(f => f.innerText).join('\\n')")
    for french in ("Brouillard : paramètres de glFog et courbes f(z)", "coordonnée de brouillard",
                   "brouillard de hauteur : sommet"):
        assert french in text, f"{french!r} is not on the French chapter's figure:\n{text[:2000]}"
    for english in ("fog coordinate", "height fog: top", "Fog: glFog parameters"):
        assert english not in text, f"{english!r} (English) is on the French chapter's figure"
