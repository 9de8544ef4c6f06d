"""Controls that matter over their whole range (issue 14, point 4).

The criterion every chapter figure's main control meets: rendered at up to 50 evenly spread positions of its slider's
own steps (viewport.positions; every option of a choice; every value of a slider with fewer than 50), the other controls at their
defaults and the camera at the figure's own, at least 90 % of the consecutive steps change the frame (44 of 49). A step
changes the frame when more than 0.1 % of its pixels differ by more than 2/255 in some channel. Figures are rendered
small (96 px) so the whole table stays quick.

Check one figure by hand:  .venv/bin/python tests/test_controls.py fog.FogFigure
"""
import importlib
import sys

import numpy as np
import pytest

from glfx import viewer, viewport as vp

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
]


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


def _greys(name) -> bool:
    module, cls = name.split(".")
    return callable(getattr(getattr(importlib.import_module(f"glfx.{module}"), cls), "disabled", None))


GREYING = [(n, kw) for n, kw in FIGURES if _greys(n)]     # the figures with a disabled() (not a skip for the rest)


@pytest.fixture(params=GREYING, ids=[n for n, _ in GREYING])
def greying(request):
    yield from _built(request)


def test_every_name_disabled_returns_is_a_control(greying):
    figure = greying
    specs = {s["name"]: viewer.check_spec(s) for s in figure.controls()}
    base = {k: v for k, v in defaults(figure, specs).items() if k != "camera"}
    for change in variants(specs):
        names = figure.disabled(**{**base, **change})
        assert isinstance(names, (set, frozenset)), f"disabled({change}) returned {names!r}, not a set"
        assert names <= set(specs), f"disabled({change}) named {sorted(names - set(specs))}, not controls"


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
        greyed = figure.disabled(**{k: v for k, v in values.items() if k != "camera"}) - set(change)
        frame = np.asarray(figure.render(**values))
        for name in sorted(greyed):
            for v in other_values(specs[name]):
                moved = np.asarray(figure.render(**{**values, name: v}))
                assert np.array_equal(frame, moved), f"{name} is greyed under {change or 'the defaults'}, " \
                                                     f"but {name}={v!r} changes the frame"


if __name__ == "__main__":
    for arg in sys.argv[1:] or [n for n, _ in FIGURES]:
        kw = dict(FIGURES)[arg]
        obj = make(arg, kw)
        try:
            print(arg, verdict(*sweep(obj)))
        finally:
            obj.close()
