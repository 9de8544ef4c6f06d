"""Every chapter figure's render() and a live figure's render_direct() refuse what set() refuses (issue 27.3):
the one validator (glfx.controls.check_value) checks each value of a control before anything is drawn, with a
ValueError that names the control and says what is valid; good values of every kind are still taken.

Also a probe: `python tests/test_render_values.py` counts, over every chapter figure, how many of the bad calls
below are refused with a ValueError, taken silently, or fail with another exception, through render() and through
render_direct() (run it against another checkout's lib/ with PYTHONPATH=<checkout>/lib to compare). It uses only
names the old viewer had too (viewer.check_spec, viewer.Figure).
"""
from __future__ import annotations

import math
import sys

import numpy as np
import pytest

from glfx import scene, shadows, viewer
from test_controls import SWEPT

SIZE = (24, 24)
NAN, INF = math.nan, math.inf


# every chapter figure as its notebook builds it (test_controls' table), small
FIGURES = {name: (lambda make=make: make(SIZE)) for name, make in SWEPT}


def bad_values(spec) -> dict:
    """{what: value}: the mistakes a student makes with a control of this kind."""
    kind = spec["type"]
    if kind in ("float", "int"):
        lo, hi, v = spec["min"], spec["max"], spec["value"]
        out = {"a string": str(v), "None": None, "True": True, "NaN": NAN, "inf": INF, "-inf": -INF,
               "below the range": lo - (hi - lo), "above the range": hi + (hi - lo),
               "an array": np.array([v]), "a list": [v], "a complex number": complex(v, 1)}
        if kind == "int":
            out["half a step"] = v + 0.5
        return out
    if kind == "toggle":
        return {"'False'": "False", "'True'": "True", "1": 1, "0": 0, "None": None, "'no'": "no", "1.0": 1.0,
                "an array": np.array([True]), "a list": [True]}
    if kind == "choice":
        o = spec["options"][0]
        out = {"no such option": "no such option", "None": None, "3": 3, "True": True,
               "an array of an option": np.array([o]), "a list of an option": [o],
               "an array of two": np.array([o, o])}
        if any(type(p) in (int, float) and p == 3 for p in spec["options"]):
            del out["3"]               # a choice of numbers that holds 3 (07's PCF sizes): 3 is a right answer
        return out
    return {"'red'": "red", "'#12345'": "#12345", "(2, 0, 0)": (2, 0, 0), "(nan, 0, 0)": (NAN, 0.0, 0.0),
            "(1, 1)": (1, 1), "None": None, "5": 5, "'#gggggg'": "#gggggg"}


def good_values(spec) -> dict:
    """{what: value}: values of every form the figure must still take."""
    kind, v = spec["type"], spec["value"]
    if kind == "float":
        return {"numpy float32": np.float32(v), "the minimum": spec["min"], "the maximum": spec["max"]}
    if kind == "int":
        return {"numpy int64": np.int64(v), "a whole float": float(v)}
    if kind == "toggle":
        return {"numpy bool": np.bool_(not v), "the other": not v}
    if kind == "choice":
        return {"each option": o for o in spec["options"][-1:]}
    return {"(r, g, b)": (0.2, 0.4, 0.6), "'#rrggbb'": "#336699"}


def calls(obj):
    """(control, what, value) of every bad call of this figure object's controls."""
    specs = {s["name"]: viewer.check_spec(s) for s in obj.controls()}
    return [(name, what, v) for name, spec in specs.items() for what, v in bad_values(spec).items()]


def render_value(spec):
    """A control's default as render() receives it (a colour as (r, g, b))."""
    return viewer.hex_to_rgb(spec["value"]) if spec["type"] == "color" else spec["value"]


def opened(fname) -> tuple:
    """(figure object, {name: spec}, the defaults as render() takes them, {"camera": ...} or {})."""
    obj = FIGURES[fname]()
    specs = {s["name"]: viewer.check_spec(s) for s in obj.controls()}
    camera = {"camera": obj.camera} if getattr(obj, "camera", None) is not None else {}
    return obj, specs, {n: render_value(s) for n, s in specs.items()}, camera


def try_call(fn) -> tuple:
    """("refused", message) for a ValueError, ("accepted", None), or ("other", "TypeName: message")."""
    try:
        fn()
    except ValueError as exc:
        return "refused", str(exc)
    except Exception as exc:  # what the probe counts as a crash of the wrong kind
        return "other", f"{type(exc).__name__}: {exc}"
    return "accepted", None


def probe(names=None) -> dict:
    """{route: {"refused": n, "accepted": [...], "other": [...]}} over every figure's bad calls."""
    out = {route: {"refused": 0, "accepted": [], "other": []} for route in ("render", "render_direct")}
    for fname in FIGURES:
        if names and fname not in names:
            continue
        obj, specs, base, camera = opened(fname)
        fig = viewer.Figure(obj, cache=False)
        for name, what, v in calls(obj):
            label = f"{fname} {name}={what}"
            for route, fn in (("render", lambda: obj.render(**{**base, name: v}, **camera)),
                              ("render_direct", lambda: fig.render_direct(**{name: v}))):
                verdict, message = try_call(fn)
                if verdict == "refused":
                    out[route]["refused"] += 1
                else:
                    out[route][verdict].append(label if message is None else f"{label}: {message}")
        fig.close()
    return out


@pytest.mark.parametrize("fname", list(FIGURES))
def test_render_and_render_direct_refuse_every_bad_value_saying_what_is_valid(fname):
    obj, specs, base, camera = opened(fname)
    wrong = []
    with viewer.Figure(obj, cache=False) as fig:
        before = fig.frame.copy()
        for name, what, v in calls(obj):
            label = str(specs[name].get("label") or name.replace("_", " "))     # as its widget shows it
            for route, fn in (("render", lambda: obj.render(**{**base, name: v}, **camera)),
                              ("render_direct", lambda: fig.render_direct(**{name: v}))):
                verdict, message = try_call(fn)
                if verdict != "refused":
                    wrong.append(f"{route}({name}={what}): {verdict} {message or ''}")
                elif "refused" not in message or label not in message:
                    wrong.append(f"{route}({name}={what}): the message {message!r} does not name the control "
                                 f"{label!r} and what is valid")
        assert np.array_equal(fig.frame, before), "a refused call leaves the figure's frame as it was"
        assert fig.values == {n: s["value"] for n, s in specs.items()}, "and its values"
    assert not wrong, "\n".join(wrong)


@pytest.mark.parametrize("fname", list(FIGURES))
def test_every_form_of_a_good_value_is_still_taken(fname):
    obj, specs, base, camera = opened(fname)
    for name, spec in specs.items():
        for what, v in good_values(spec).items():
            frame = obj.render(**{**base, name: v}, **camera)
            assert np.asarray(frame).shape[:2] == np.asarray(obj.render(**base, **camera)).shape[:2], (name, what)
    obj.close() if hasattr(obj, "close") else None


@pytest.mark.parametrize("light, words", [("directional", "parallel to the plane"), ("point", "lies on the plane")])
def test_a_light_level_with_the_floor_is_refused_by_the_figure_as_by_shadow_matrix(light, words):
    """A sun at elevation 0 (its rays parallel to the floor) or a point light on the floor: no projection exists,
    and the figure says so as shadow_matrix does, instead of drawing a frame without a shadow."""
    sun = shadows.steered_light(light, -30.0, 0.0, 4.0)
    with pytest.raises(ValueError, match=words):
        shadows.shadow_matrix((0.0, 1.0, 0.0, 0.0), sun.vector)
    obj = shadows.ShadowFigure(SIZE)
    with pytest.raises(ValueError, match=words):
        obj.render(light=light, elevation=0.0)
    with viewer.Figure(obj, cache=False) as fig:
        before = fig.frame.copy()
        with pytest.raises(ValueError, match=words):
            fig.set(light=light, elevation=0.0)
        assert np.array_equal(fig.frame, before) and fig.values["elevation"] == 35.0, "the frame and values kept"
        assert words in fig.status.value
        fig.set(light=light, elevation=1.0)            # just above the floor: a shadow again
    kind = {"directional": "directional", "point": "point"}[light]
    drag = shadows.LightDragFigure(SIZE)
    with pytest.raises(ValueError, match=words):
        drag.render(kind=kind, camera=scene.Camera.orbit(-30.0, 0.0, 3.0, (0.0, 0.0, 0.0)))
    drag.render(kind=kind, camera=scene.Camera.orbit(-30.0, 5.0, 3.0, (0.0, 0.0, 0.0)))
    drag.close()


class Tiny:
    """The smallest figure object: one slider."""

    def controls(self):
        return [viewer.slider("x", 0.0, 1.0, 0.5, 0.1)]

    def render(self, x):
        return np.full((4, 4, 4), int(x * 255), np.uint8)


@pytest.mark.parametrize("kw, words", [
    ({"quality": 1000}, "whole number from 1 to 100"), ({"quality": 0}, "whole number from 1 to 100"),
    ({"quality": 85.5}, "whole number from 1 to 100"), ({"quality": "85"}, "whole number from 1 to 100"),
    ({"quality": None}, "whole number from 1 to 100"), ({"quality": True}, "whole number from 1 to 100"),
    ({"settle": -1}, "number from 0.0 to 10.0"), ({"settle": NAN}, "number from 0.0 to 10.0"),
    ({"settle": INF}, "number from 0.0 to 10.0"), ({"settle": "0.3"}, "number from 0.0 to 10.0"),
    ({"cache": "yes"}, "True or False"), ({"cache": 1}, "True or False"), ({"cache": None}, "True or False")])
def test_the_figures_own_settings_are_refused_saying_what_is_valid(kw, words):
    with pytest.raises(ValueError, match=words):
        viewer.Figure(Tiny(), **kw)


def test_good_settings_are_taken():
    for kw in ({"quality": 1}, {"quality": np.int64(100)}, {"settle": 0}, {"settle": 10.0}, {"cache": np.bool_(False)}):
        with viewer.Figure(Tiny(), **kw) as fig:
            assert fig.frame[0, 0, 0] == 127


if __name__ == "__main__":
    found = probe(sys.argv[1:])
    for route, r in found.items():
        total = r["refused"] + len(r["accepted"]) + len(r["other"])
        print(f"{route}: {r['refused']} of {total} bad calls refused with a ValueError, {len(r['accepted'])} taken, "
              f"{len(r['other'])} another exception")
        for line in r["accepted"] + r["other"]:
            print("   ", line[:200])
