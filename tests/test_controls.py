"""Controls that matter (issue 14, point 4; issue 26, point 1).

The criterion every chapter figure's main control meets: rendered at up to 50 evenly spread positions of its slider's
own steps (viewport.positions; every option of a choice; every value of a slider with fewer than 50), the other controls at their
defaults and the camera at the figure's own, at least 90 % of the consecutive steps change the frame (44 of 49). A step
changes the frame when more than 0.1 % of its pixels differ by more than 2/255 in some channel. Figures are rendered
small (96 px) so the whole table stays quick.

Every control of every chapter figure, as its notebook opens it, changes the picture there, or is greyed with its
reason: moved from the opening state (all the others as the figure opens), some other position of it (12 positions
of a slider, every option, the other state of a toggle, black and white for a colour) changes a visible number of
pixels: at least 0.1 % of them by more than 24/255 (about a tenth of a channel's range) in some channel, or 1 % of
them by more than 8/255 (a faint change over a wide area: a haze); a slider shows at least three visibly different
pictures over its range (not a switch in disguise). A control the opening values make irrelevant is named by the
figure's disabled(**values) with the reason, a sentence for the student (translated), and moving it leaves the frame
exactly as it is. The sweep renders at 96 px; `--controls --size 512` prints the table at the notebooks' size.

Check one figure by hand:   .venv/bin/python tests/test_controls.py fog.FogFigure
Every control, every figure: .venv/bin/python tests/test_controls.py --controls [--size 512] [figure ...]
"""
import importlib
import sys
from pathlib import Path

import numpy as np
import pytest

from glfx import beyond, blending, fog, i18n, intro, reflections, result, shadows, stencil, viewer, viewport as vp

ROOT = Path(__file__).resolve().parents[1]
SIZE = (96, 96)
POSITIONS = 50
NEEDED = 0.9            # 44 of 49 steps (rounded: 5 of 6, 2 of 2)
PIXEL_TOL = 2           # a channel differs by more than 2/255 ...
AREA = 0.001            # ... on more than 0.1 % of the pixels

# (module.Class, constructor keywords): every chapter figure, small. The fog figure is judged without its f(z)
# panel: the panel's curves move with every control, the fogged picture is what must change.
FIGURES = [
    ("intro.IntroFigure", {"size": SIZE}),
    ("fog.FogFigure", {"size": SIZE, "panel": 0}),
    ("fog.HeatFigure", {"size": SIZE}),
    ("blending.ExplorerFigure", {}),
    ("blending.BillboardFigure", {"size": SIZE}),
    ("blending.GlassFigure", {"size": SIZE}),
    ("shadows.ShadowFigure", {"size": SIZE}),
    ("shadows.LightDragFigure", {"size": SIZE}),
    ("reflections.FloorFigure", {"size": SIZE}),
    ("reflections.TiltedFigure", {"size": SIZE}),
    ("reflections.FacingFigure", {"size": SIZE}),
    ("stencil.ExplorerFigure", {"size": SIZE}),
    ("stencil.ScenarioFigure", {"size": SIZE}),
    ("result.ResultFigure", {"size": SIZE}),
    ("beyond.PassesFigure", {"size": SIZE}),
    ("beyond.InsideFigure", {"size": SIZE}),
    ("beyond.FarPlaneFigure", {"size": SIZE}),
    ("beyond.GlassFigure", {"size": SIZE}),
    ("beyond.MapFigure", {"size": SIZE}),
    ("beyond.CompareFigure", {"size": (3 * SIZE[0] + 8, SIZE[1])}),
]


def _shadow_figure(name):
    return lambda size: shadows.figure(name, size)


def _swept():
    """(id, factory(size)): every chapter figure as its notebook builds it (03's smaller ones by name)."""
    return [
        ("intro.IntroFigure", lambda size: intro.IntroFigure(size=size)),
        ("fog.FogFigure", lambda size: fog.FogFigure(size=size, panel=size[0])),
        ("fog.HeatFigure", lambda size: fog.HeatFigure(size=size)),
        ("blending.ExplorerFigure", lambda size: blending.ExplorerFigure(cell=min(32, max(12, size[0] // 8)), gap=2)),
        ("blending.BillboardFigure", lambda size: blending.BillboardFigure(size)),
        ("blending.GlassFigure", lambda size: blending.GlassFigure(size)),
        ("shadows.ShadowFigure", lambda size: shadows.ShadowFigure(size)),
        ("shadows.LightDragFigure", lambda size: shadows.LightDragFigure(size)),
        *[(f"shadows.figure({name!r})", _shadow_figure(name)) for name in shadows.FIGURES],
        ("reflections.FloorFigure", lambda size: reflections.FloorFigure(size)),
        ("reflections.TiltedFigure", lambda size: reflections.TiltedFigure(size)),
        ("reflections.FacingFigure", lambda size: reflections.FacingFigure(size)),
        ("stencil.ExplorerFigure", lambda size: stencil.ExplorerFigure(size=size)),
        ("stencil.ScenarioFigure", lambda size: stencil.ScenarioFigure(size=size)),
        ("result.ResultFigure", lambda size: result.ResultFigure(size, scene=result.final_scene())),
        ("beyond.PassesFigure", lambda size: beyond.PassesFigure(size)),
        ("beyond.InsideFigure", lambda size: beyond.InsideFigure(size)),
        ("beyond.FarPlaneFigure", lambda size: beyond.FarPlaneFigure(size)),
        ("beyond.GlassFigure", lambda size: beyond.GlassFigure(size)),
        ("beyond.MapFigure", lambda size: beyond.MapFigure(size, values={"log_bias": -1.0, "slope": 1.0})),
        ("beyond.MapFigure(bias)", lambda size: beyond.MapFigure(size, show=["log_bias", "slope"],
                                                                 values={"log_bias": -2.0}, main="log_bias")),
        ("beyond.MapFigure(pcf)", lambda size: beyond.MapFigure(size, show=["resolution", "pcf", "log_bias"],
                                                                values={"resolution": 64, "log_bias": 0.0},
                                                                fixed={"slope": 1.0}, main="resolution")),
        ("beyond.MapFigure(frustum)", lambda size: beyond.MapFigure(size, values={"frustum": True},
                                                                    fixed={"log_bias": 0.0, "slope": 1.0},
                                                                    show=["frustum", "light", "azimuth",
                                                                          "elevation"])),
        ("beyond.CompareFigure", lambda size: beyond.CompareFigure((3 * size[0] + 8, size[1]))),
    ]


SWEPT = _swept()
SWEEP_SIZE = (96, 96)


def make(name, kwargs):
    module, cls = name.split(".")
    return getattr(importlib.import_module(f"glfx.{module}"), cls)(**kwargs)


def main_of(obj, specs) -> str:
    """The main control as the viewer picks it: obj.main, else the first slider (what a deck's flipbook sweeps)."""
    if getattr(obj, "main", None):
        return obj.main
    sliders = [n for n, s in specs.items() if s["type"] in ("float", "int")]
    return (sliders or list(specs))[0]


def positions(spec, n=POSITIONS) -> list:
    """The main control's positions: at most n of its slider's own steps, evenly spread (viewport.positions, as the
    live figure and the decks' flipbooks take them); every option of a choice."""
    if spec["type"] == "color":
        raise AssertionError(f"a colour as the main control cannot be swept: {spec['name']}")
    return vp.positions(spec, n=n)


def defaults(obj, specs) -> dict:
    """The controls' default values as render() receives them (colours as RGB), with the figure's camera."""
    kw = {n: viewer.hex_to_rgb(s["value"]) if s["type"] == "color" else s["value"] for n, s in specs.items()}
    if getattr(obj, "camera", None) is not None:
        kw["camera"] = obj.camera
    return kw


def changed(a, b) -> bool:
    """True when more than AREA of the pixels differ by more than PIXEL_TOL in some channel."""
    if a.shape != b.shape:
        return True
    diff = np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=-1) > PIXEL_TOL
    return diff.mean() > AREA


def sweep(obj):
    """(main, positions, flags): flags[i] tells whether the step from position i to i + 1 changes the frame."""
    specs = {s["name"]: viewer.check_spec(s) for s in obj.controls()}
    main = main_of(obj, specs)
    values = positions(specs[main])
    base = defaults(obj, specs)
    frames = [np.asarray(obj.render(**{**base, main: v})) for v in values]
    return main, values, [changed(frames[i], frames[i + 1]) for i in range(len(frames) - 1)]


def needed(steps: int) -> int:
    """How many of the consecutive steps must change the frame."""
    return max(1, round(NEEDED * steps))


def verdict(main, values, flags) -> str:
    still = [f"{values[i]!r}->{values[i + 1]!r}" for i, c in enumerate(flags) if not c]
    return (f"main control {main!r}: {sum(flags)} of {len(flags)} steps change the frame, "
            f"{needed(len(flags))} needed; unchanged steps: {', '.join(still[:12])}"
            f"{' ...' if len(still) > 12 else ''}")


def _built(request):
    """The figure of a (module.Class, keywords) parameter, closed after its test."""
    name, kwargs = request.param
    obj = make(name, kwargs)
    yield obj
    obj.close()


@pytest.fixture(params=FIGURES, ids=[n for n, _ in FIGURES])
def figure(request):
    yield from _built(request)


def test_the_main_control_changes_the_frame_over_its_whole_range(figure):
    main, values, flags = sweep(figure)
    assert len(flags) >= 1, f"main control {main!r} has a single position"
    assert sum(flags) >= needed(len(flags)), verdict(main, values, flags)


def test_the_criterion_fails_a_control_that_is_flat_over_part_of_its_range():
    """The measure itself: a control that saturates over its last fifth fails, one that matters everywhere passes."""
    class Ramp:
        main, camera = "level", None

        def __init__(self, knee):
            self.knee = knee

        def controls(self):
            return [viewer.slider("level", 0.0, 1.0, 0.5, 0.02)]

        def render(self, level):
            v = np.uint8(round(250 * min(level, self.knee) / self.knee))
            img = np.zeros((50, 50, 4), np.uint8)
            img[:, :10] = v                       # 20 % of the pixels, well over the area threshold
            return img

    m, vals, flags = sweep(Ramp(1.0))
    assert sum(flags) == len(flags) >= 25, verdict(m, vals, flags)
    m, vals, flags = sweep(Ramp(0.8))
    assert sum(flags) < needed(len(flags)), verdict(m, vals, flags)


def variants(specs) -> list:
    """The defaults, then each choice option and each toggle flipped, one control at a time."""
    out = [{}]
    for name, s in specs.items():
        if s["type"] == "choice":
            out += [{name: o} for o in s["options"] if o != s["value"]]
        elif s["type"] == "toggle":
            out.append({name: not s["value"]})
    return out


# The figures with a disabled(), as their notebooks build them. The fog figure is judged without its f(z) panel: the
# panel draws the other modes' curves thin, so GL_FOG_START still moves the GL_LINEAR curve under GL_EXP (a greyed
# slider cannot be dragged; what it must not change is the fog).
GREYING = [(n, (lambda size: fog.FogFigure(size=size, panel=0)) if n == "fog.FogFigure" else f) for n, f in SWEPT
           if n.startswith("shadows.figure") or
           callable(getattr(getattr(globals()[n.split(".")[0]], n.split(".")[1].split("(")[0]), "disabled", None))]


def _opened(request, size):
    """The figure of an (id, factory) parameter at this size, closed after its test."""
    obj = request.param[1](size)
    yield obj
    obj.close()


@pytest.fixture(params=GREYING, ids=[n for n, _ in GREYING])
def greying(request):
    """A figure with a disabled(), as its notebook builds it, small."""
    yield from _opened(request, SIZE)


def test_disabled_names_controls_each_with_a_reason_in_the_students_language(greying):
    figure = greying
    specs = {s["name"]: viewer.check_spec(s) for s in figure.controls()}
    base = {k: v for k, v in defaults(figure, specs).items() if k != "camera"}
    for change in variants(specs):
        reasons = figure.disabled(**{**base, **change})
        assert isinstance(reasons, dict), f"disabled({change}) returned {reasons!r}, not {{control: reason}}"
        assert set(reasons) <= set(specs), f"disabled({change}) named {sorted(set(reasons) - set(specs))}, not controls"
        for name, why in reasons.items():
            assert isinstance(why, str) and len(why) > 10, f"disabled({change}): {name!r} greyed without a reason"
        before = i18n.language()
        i18n.set_language("fr")
        try:
            french = figure.disabled(**{**base, **change})
        finally:
            i18n.set_language(before)
        for name, why in reasons.items():
            assert french[name] != why, f"disabled({change}): the reason for {name!r} is not translated: {why!r}"


def other_values(spec) -> list:
    """Values of a control away from its default: both ends of a slider, the other options, the other state."""
    if spec["type"] in ("float", "int"):
        return [v for v in (spec["min"], spec["max"]) if v != spec["value"]]
    if spec["type"] == "choice":
        return [o for o in spec["options"] if o != spec["value"]]
    if spec["type"] == "toggle":
        return [not spec["value"]]
    return [viewer.hex_to_rgb(c) for c in ("#000000", "#ffffff")]


def test_a_greyed_control_leaves_the_frame_as_it_is(greying):
    """Whatever disabled() names for the defaults and each choice or toggle flipped does not change the frame."""
    figure = greying
    specs = {s["name"]: viewer.check_spec(s) for s in figure.controls()}
    base = defaults(figure, specs)
    for change in variants(specs):
        values = {**base, **change}
        greyed = set(figure.disabled(**{k: v for k, v in values.items() if k != "camera"})) - set(change)
        frame = np.asarray(figure.render(**values))
        for name in sorted(greyed):
            for v in other_values(specs[name]):
                moved = np.asarray(figure.render(**{**values, name: v}))
                assert np.array_equal(frame, moved), f"{name} is greyed under {change or 'the defaults'}, " \
                                                     f"but {name}={v!r} changes the frame"


# ---------------------------------------------------------------------------------------------------------------
# Every control of every chapter figure, where the figure opens (issue 26, point 1)
# ---------------------------------------------------------------------------------------------------------------
VISIBLE_TOL = 24        # a channel moves by more than 24/255 (about a tenth of its range) on at least 0.1 % of
VISIBLE_AREA = 0.001    # the pixels, or ...
FAINT_TOL = 8           # ... by more than 8/255 on at least 1 % of them (a faint change over a wide area:
FAINT_AREA = 0.01       # fog, a haze): a change a student sees
SLIDER_POSITIONS = 12
SLIDER_PICTURES = 3     # a slider shows at least three visibly different pictures over its range




def sweep_values(spec) -> list:
    """The positions a control is moved to: 12 of a slider (and its opening value), every option, both states of a
    toggle, black and white for a colour."""
    if spec["type"] in ("float", "int"):
        vals = np.linspace(spec["min"], spec["max"], SLIDER_POSITIONS)
        vals = sorted({*(int(round(v)) if spec["type"] == "int" else float(v) for v in vals), spec["value"]})
        return vals
    if spec["type"] == "choice":
        return list(spec["options"])
    if spec["type"] == "toggle":
        return [False, True]
    return [viewer.hex_to_rgb(c) for c in ("#000000", "#ffffff")]


def changed_px(a, b, tol) -> int:
    """How many pixels differ by more than tol in some channel (every pixel if the sizes differ)."""
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        return max(a.shape[0] * a.shape[1], b.shape[0] * b.shape[1])
    return int((np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=-1) > tol).sum())


def visibly(a, b) -> float:
    """How visibly b differs from a: the larger of the two shares over their thresholds (>= 1 is visible)."""
    total = np.asarray(a).shape[0] * np.asarray(a).shape[1]
    return max(changed_px(a, b, VISIBLE_TOL) / (VISIBLE_AREA * total), changed_px(a, b, FAINT_TOL) / (FAINT_AREA * total))


def pictures(frames) -> int:
    """The visibly different pictures along a sweep: the first, then each frame that differs visibly from the last
    one counted (so small steps add up, and a flat stretch counts once)."""
    kept, n = frames[0], 1
    for f in frames[1:]:
        if visibly(kept, f) >= 1:
            kept, n = f, n + 1
    return n


def control_table(obj) -> list:
    """For each control of the figure, as it opens: (name, the reason it is greyed or None, the pixels it changes
    by more than 24/255 and by more than 8/255 at its most visible position, that position, the pixels of the
    frame, the visibly different pictures over its sweep, its type)."""
    specs = {s["name"]: viewer.check_spec(s) for s in obj.controls()}
    base = defaults(obj, specs)
    greyed = obj.disabled(**{k: v for k, v in base.items() if k != "camera"}) if hasattr(obj, "disabled") else {}
    opening = np.asarray(obj.render(**base))
    total = opening.shape[0] * opening.shape[1]
    rows = []
    for name, spec in specs.items():
        frames, best = [], (0.0, None, None)
        for v in sweep_values(spec):
            f = np.asarray(obj.render(**{**base, name: v}))
            frames.append(f)
            if visibly(opening, f) > best[0]:
                best = (visibly(opening, f), v, f)
        px = (changed_px(opening, best[2], VISIBLE_TOL), changed_px(opening, best[2], FAINT_TOL)) \
            if best[2] is not None else (0, 0)
        why = greyed.get(name) if isinstance(greyed, dict) else ("" if name in greyed else None)
        rows.append((name, why, px, best[1], total, pictures(frames), spec["type"]))
    return rows


def control_verdicts(rows) -> list:
    """What is wrong with each row of control_table: nothing for a control that changes the picture visibly
    (a slider: in three pictures at least) or is greyed with a reason."""
    bad = []
    for name, why, (strong, faint), at, total, n, kind in rows:
        if why is not None:
            if not why:
                bad.append(f"{name}: greyed without a reason")
            continue
        if strong < VISIBLE_AREA * total and faint < FAINT_AREA * total:
            bad.append(f"{name}: changes {strong} of {total} px by more than {VISIBLE_TOL}/255 and {faint} by more "
                       f"than {FAINT_TOL}/255 (at most, at {at!r}); {int(np.ceil(VISIBLE_AREA * total))} or "
                       f"{int(np.ceil(FAINT_AREA * total))} needed, or grey it with its reason")
        elif kind in ("float", "int") and n < SLIDER_PICTURES:
            bad.append(f"{name}: {n} visibly different pictures over its range, {SLIDER_PICTURES} needed")
    return bad


@pytest.fixture(params=SWEPT, ids=[n for n, _ in SWEPT])
def opened(request):
    yield from _opened(request, SWEEP_SIZE)


def test_every_control_changes_the_picture_where_the_figure_opens_or_is_greyed_with_its_reason(opened):
    bad = control_verdicts(control_table(opened))
    assert not bad, "; ".join(bad)


def test_the_sweep_fails_a_dead_control_a_switch_in_disguise_and_a_reasonless_grey():
    class Panel:
        title, main, camera = "panel", "level", None

        def controls(self):
            return [viewer.slider("level", 0.0, 1.0, 0.5), viewer.slider("cliff", 0.0, 1.0, 0.2),
                    viewer.toggle("dead", False), viewer.toggle("faint", False), viewer.toggle("why", False)]

        def disabled(self, **_):
            return {"why": ""}

        def render(self, level, cliff, dead, faint, why):
            img = np.zeros((100, 100, 4), np.uint8)
            img[:20, :20] = round(250 * level)                # 4 % of the pixels, moved by level
            img[50:60, 50:60] = 250 if cliff > 0.5 else 0     # 1 %, two pictures only
            img[90, 90:95] = 250 if faint else 0              # five pixels: 0.05 %
            return img

    bad = control_verdicts(control_table(Panel()))
    assert [b.split(":")[0] for b in bad] == ["cliff", "dead", "faint", "why"], bad
    assert "2 visibly different pictures" in bad[0] and "greyed without a reason" in bad[3]


def _notebook_figures() -> set:
    """Every chapter figure the notebooks build: "module.Class" and shadows.figure('name')."""
    import re

    import nbformat

    found = set()
    for path in sorted((ROOT / "notebooks").glob("*.ipynb")):
        for cell in nbformat.read(path, as_version=4).cells:
            if cell.cell_type == "code":
                found |= {f"{m}.{c}" for m, c in re.findall(r"\b(intro|fog|blending|shadows|reflections|stencil|"
                                                           r"result|beyond)\.(\w+Figure)\(", cell.source)}
                found |= {f"shadows.figure({n!r})" for n in re.findall(r"shadows\.figure\(\"(\w+)\"", cell.source)}
    return found


def test_the_sweep_covers_every_figure_the_notebooks_build():
    from glfx import shadows

    built = _notebook_figures()
    assert {f"shadows.figure({n!r})" for n in shadows.FIGURES} <= built, "every smaller figure of 03 is shown"
    missing = built - {n for n, _ in SWEPT}
    assert not missing, f"figures the notebooks build that the sweep does not: {sorted(missing)}"


def print_controls(names, size) -> None:
    """The per-control table: what each control changes where its figure opens, or why it is greyed."""
    chosen = [(n, f) for n, f in SWEPT if not names or n in names]
    for fig_name, factory in chosen:
        obj = factory(size)
        try:
            rows = control_table(obj)
        finally:
            obj.close()
        print(f"{fig_name}  ({size[0]} px)")
        for name, why, (strong, faint), at, total, n, kind in rows:
            if why is not None:
                print(f"  {name:18s} greyed: {why}")
            else:
                pics = f"; {n} pictures over its range" if kind in ("float", "int") else ""
                print(f"  {name:18s} {strong:6d} px > 24/255 ({100 * strong / total:5.2f} %), {faint:6d} px > 8/255 "
                      f"({100 * faint / total:5.2f} %) at {at!r}{pics}")
        for b in control_verdicts(rows):
            print(f"  ! {b}")


if __name__ == "__main__":
    args = sys.argv[1:]
    if args and args[0] == "--controls":
        args = args[1:]
        size = SWEEP_SIZE
        if args[:1] == ["--size"]:
            size, args = (int(args[1]),) * 2, args[2:]
        print_controls(args, size)
        sys.exit(0)
    for arg in args or [n for n, _ in FIGURES]:
        kw = dict(FIGURES)[arg]
        obj = make(arg, kw)
        try:
            print(arg, verdict(*sweep(obj)))
        finally:
            obj.close()
