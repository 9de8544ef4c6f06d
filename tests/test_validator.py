"""The one validator (glfx.controls.check_value / check_values): what the widgets' traits, Figure.set() and
Figure.render_direct() all take, and the message for what they refuse."""
import math

import numpy as np
import pytest
from traitlets import TraitError

from glfx import controls, viewer

SPECS = controls.check_specs([
    controls.slider("density", 0.0, 1.0, 0.2, 0.01, label="GL_FOG_DENSITY"), controls.int_slider("n", 0, 9, 3),
    controls.choice("mode", ["linear", "exp"], "exp"), controls.toggle("fog", True), controls.color("tint", "#ABC")])


@pytest.mark.parametrize("name, value, taken", [
    ("density", 0.5, 0.5), ("density", np.float32(0.25), 0.25), ("density", 1, 1.0),
    ("density", 1.0000000000000002, 1.0),           # the browser's float arithmetic past the end: the end
    ("n", 4.0, 4), ("n", np.int64(7), 7), ("mode", "linear", "linear"), ("fog", np.bool_(False), False),
    ("tint", "#ABC", "#aabbcc"), ("tint", "#102030", "#102030")])
def test_what_each_kind_takes(name, value, taken):
    got = controls.check_value(SPECS[name], value)
    assert got == taken and type(got) is type(taken)


@pytest.mark.parametrize("name, value, words", [
    ("density", math.nan, "'GL_FOG_DENSITY' refused nan: the value must be a finite number"),
    ("density", math.inf, "finite"), ("density", 1.5, "valid range is [0.0, 1.0]"),
    ("density", "0.5", "it takes numbers from 0.0 to 1.0"), ("density", True, "it takes numbers"),
    ("n", 2.5, "whole numbers from 0 to 9"), ("n", 10, "valid range"),
    ("mode", "cubic", "valid options: 'linear', 'exp'"), ("mode", np.array(["exp"]), "valid options"),
    ("mode", 1, "valid options"),
    ("fog", 1, "it takes True or False"), ("fog", "False", "it takes True or False"),
    ("tint", "blue", "a colour is '#rrggbb'")])
def test_what_each_kind_refuses_and_says(name, value, words):
    with pytest.raises(ValueError) as err:
        controls.check_value(SPECS[name], value)
    assert words in str(err.value)


def test_set_render_direct_and_the_widgets_refuse_alike():
    fig = viewer.Figure(lambda density, n, mode, fog, tint: np.zeros((4, 4, 4), np.uint8), list(SPECS.values()))
    with fig:
        for call in (lambda: fig.set(fog="False"), lambda: fig.render_direct(fog="False")):
            with pytest.raises(ValueError, match="True or False"):
                call()
        with pytest.raises(TraitError, match="True or False"):
            fig.controls["fog"].value = 1
        with pytest.raises(ValueError, match="no control named 'densty'; controls: density, n, mode, fog, tint"):
            fig.render_direct(densty=0.1)
        assert fig.values == {"density": 0.2, "n": 3, "mode": "exp", "fog": True, "tint": "#aabbcc"}
