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


def _shown(nb):
    """The figures shown in the page, not counting the twins a benchmark may have added."""
    return [f for f in nb.figures() if "route]" not in (f["title"] or "")]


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
    if before is not None:
        assert r["shown"] != before, f"{name}: the picture did not change"
    return r


@pytest.mark.parametrize("name", NAMES)
def test_notebook_runs_without_errors(opened, name):
    nb = opened(name)
    errors = nb.errors()
    assert errors == [], f"{name}: cells show errors: {errors}"
    counts = nb.page.evaluate("() => glfx.counts()")
    assert all(c is not None for c in counts), f"{name}: some cells did not run: {counts}"
    assert _shown(nb), f"{name}: no glfx.viewer.Figure is shown after Run All Cells"


@pytest.mark.parametrize("name", NAMES)
def test_mouse_drag_moves_the_picture(opened, name):
    nb = opened(name)
    for fig in _shown(nb):
        assert fig["type"] in ("float", "int"), \
            f"{name}: figure {fig['title']!r}: its main control {fig['main']!r} is a {fig['type']}, not a slider"
        nb.scroll_to(fig)
        before = lab.rgb_hash(nb.wait_lossless(fig))
        start = lab.kernel_state(nb.kernel, fig["index"])["value"]
        end = 0.25 if _fraction(fig, start) > 0.5 else 0.75
        path = np.concatenate([np.linspace(_fraction(fig, start), 0.9, 20), np.linspace(0.9, 0.1, 30),
                               np.linspace(0.1, end, 15)])
        nb.page.evaluate("(t) => glfx.watch(t)", fig["tag"])
        nb.drag(fig, path, hz=60)
        time.sleep(0.5)
        painted = nb.page.evaluate("(t) => glfx.nFrames(t)", fig["tag"])
        nb.page.evaluate("(t) => glfx.watches[t].stop()", fig["tag"])
        assert painted >= 2, f"{name}: figure {fig['title']!r}: only {painted} frames painted during a drag"
        r = _assert_final(nb, fig, before, "after a mouse drag")
        assert r["value"] != start, f"{name}: the drag did not change {fig['main']}"
        assert abs(_fraction(fig, r["value"]) - end) < 0.1, \
            f"{name}: dragged to {end:.0%} of the track, the value is at {_fraction(fig, r['value']):.0%}"


@pytest.mark.parametrize("name", NAMES)
def test_keyboard_moves_the_picture(opened, name):
    nb = opened(name)
    for fig in _shown(nb):
        nb.scroll_to(fig)
        before = lab.rgb_hash(nb.wait_lossless(fig))
        start = lab.kernel_state(nb.kernel, fig["index"])["value"]
        key, sign = ("ArrowLeft", -1) if _fraction(fig, start) > 0.5 else ("ArrowRight", 1)
        nb.keys(fig, key, 3)
        r = _assert_final(nb, fig, before, f"after 3 x {key}")
        step = fig["step"] or 1
        assert math.isclose(r["value"], start + sign * 3 * step, rel_tol=1e-9, abs_tol=1e-9), \
            f"{name}: 3 x {key} from {start} gave {r['value']}, expected {start + sign * 3 * step}"


def _rss_and_alive(nb, pid):
    proc = psutil.Process(pid)
    assert proc.is_running() and proc.status() != psutil.STATUS_ZOMBIE, "the kernel died"
    assert nb.kernel.run("_out = 1 + 1") == 2, "the kernel does not answer"
    return proc.memory_info().rss / 2**20


def test_ten_thousand_rapid_changes_from_a_cell(opened):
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
    nb.wait_lossless(fig, timeout=120)
    rss1 = _rss_and_alive(nb, pid)
    r = _assert_final(nb, fig, None, "after 10 000 changes from a cell")
    assert r["value"] == 0.375
    assert nb.errors() == []
    print(f"\n10 000 changes: kernel RSS {rss0:.1f} MB -> {rss1:.1f} MB")
    assert rss1 - rss0 <= MEMORY_MB, f"the kernel grew by {rss1 - rss0:.1f} MB over 10 000 changes"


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
    for fig in figs:
        nb.scroll_to(fig)
        before = lab.rgb_hash(nb.wait_lossless(fig))
        start = lab.kernel_state(nb.kernel, fig["index"])["value"]
        nb.keys(fig, "ArrowLeft" if _fraction(fig, start) > 0.5 else "ArrowRight", 2)
        _assert_final(nb, fig, before, "after a restart")
