"""Controls that the current values make irrelevant are greyed out (issue 14, point 4): the viewer asks the figure
object's optional disabled(**values) on creation and after every change, and sets the widgets' ``disabled``.
The answer is a set of names or a mapping {name: reason} (issue 24): the reason is the greyed widget's tooltip and
the status line says it when the control goes grey; a set gets a generic reason."""
import numpy as np
import pytest

from glfx import viewer


class Fogish:
    """A figure object shaped like the fog figure: start/end matter under linear only, density under exp only."""

    title, main, camera = "fogish", "density", None

    def __init__(self):
        self.calls = []

    def controls(self):
        return [viewer.slider("density", 0.0, 1.0, 0.5), viewer.slider("start", 0.0, 10.0, 1.0),
                viewer.slider("end", 0.0, 10.0, 9.0), viewer.choice("mode", ["linear", "exp"], "exp"),
                viewer.color("tint", "#ff0000")]

    def disabled(self, *, mode, **_):
        return {"start", "end"} if mode == "exp" else {"density"}

    def render(self, density, start, end, mode, tint):
        self.calls.append(dict(density=density, start=start, end=end, mode=mode))
        v = density if mode == "exp" else (end - start) / 10
        return np.full((4, 4, 4), (int(255 * v), 0, 0, 255), np.uint8)


def greyed(fig):
    return {name for name, w in fig.controls.items() if w.disabled}


def test_disabled_controls_are_greyed_on_creation_and_follow_every_change():
    with viewer.Figure(Fogish()) as fig:
        assert greyed(fig) == {"start", "end"} == set(fig.disabled)
        fig.set(mode="linear")
        assert greyed(fig) == {"density"} == set(fig.disabled)
        fig.controls["mode"].value = "exp"            # a widget change, as the browser makes it
        assert greyed(fig) == {"start", "end"}


def test_a_disabled_control_can_still_be_set_and_is_kept_for_later():
    with viewer.Figure(Fogish()) as fig:
        before = fig.frame.copy()
        fig.set(start=4.0)                           # ignored by the picture under exp, but kept
        assert fig.values["start"] == 4.0 and fig.controls["start"].value == 4.0
        assert np.array_equal(fig.frame, before)
        fig.set(mode="linear")
        assert fig.frame[0, 0, 0] == int(255 * (9.0 - 4.0) / 10), "the value set while disabled was lost"


def test_a_figure_without_disabled_greys_nothing():
    fig = viewer.Figure(lambda level: np.full((4, 4, 4), level, np.uint8), [viewer.int_slider("level", 0, 255)])
    with fig:
        assert fig.disabled == {} and greyed(fig) == set()


class Wrong(Fogish):
    def __init__(self, answer):
        super().__init__()
        self.answer = answer

    def disabled(self, **values):
        return self.answer(values)


@pytest.mark.parametrize("answer, message", [
    (lambda v: {"strat": "why"}, r"'strat', which are not controls"),
    (lambda v: {"start": None}, "must map control names to reasons"),
    (lambda v: {"strat"}, r"'strat', which are not controls; controls: density, start, end, mode, tint"),
    (lambda v: "start", "must return a set of control names"),
    (lambda v: None, "must return a set of control names"),
    (lambda v: 3, "must return a set of control names"),
    (lambda v: {1}, "must return a set of control names"),
    (lambda v: {"start": 3}, "must map control names to reasons"),
    (lambda v: {"start": ""}, "must map control names to reasons"),
    (lambda v: {"strat": "typo"}, "'strat', which are not controls")])
def test_a_wrong_disabled_answer_is_refused_clearly(answer, message):
    with pytest.raises(ValueError, match=message):
        viewer.Figure(Wrong(answer))


def test_a_wrong_answer_after_a_change_rolls_back_like_a_refused_render():
    obj = Wrong(lambda v: {"nope"} if v["mode"] == "linear" else set())
    with viewer.Figure(obj) as fig:
        with pytest.raises(ValueError, match="'nope', which are not controls"):
            fig.set(mode="linear")
        assert fig.values["mode"] == "exp" and fig.controls["mode"].value == "exp"
        assert greyed(fig) == set()


def test_disabled_receives_the_values_render_receives_without_the_camera():
    seen = []

    class Spy(Fogish):
        def disabled(self, **values):
            seen.append(values)
            return set()

    with viewer.Figure(Spy()):
        pass
    assert seen and set(seen[0]) == {"density", "start", "end", "mode", "tint"}
    assert seen[0]["tint"] == (1.0, 0.0, 0.0), "colours reach disabled() as render gets them"


def test_decks_sweep_only_the_main_control_and_keep_disabled_values():
    """The flipbook renders the main control's sweep with the other values as they are, disabled or not."""
    from glfx import flipbook

    obj = Fogish()
    with viewer.Figure(obj) as fig:
        fig.set(start=3.0)
        obj.calls.clear()
        values = flipbook.sweep_values(fig, 5)
        html = flipbook.html(fig, 5)
    assert 'class="glfx-flipbook"' in html and len(values) >= 5
    assert all(c["start"] == 3.0 and c["mode"] == "exp" for c in obj.calls)
    assert len({c["density"] for c in obj.calls}) == len(values)


class Reasoned(Fogish):
    """disabled() as issue 26's chapter figures answer it: {name: the reason, a sentence}."""

    def disabled(self, *, mode, **_):
        if mode == "exp":
            return {"start": "GL_EXP ignores GL_FOG_START", "end": "GL_EXP ignores GL_FOG_END"}
        return {"density": "GL_LINEAR has no density <it ramps>"}


def tips(fig):
    return {name: w.tooltip for name, w in fig.controls.items() if w.tooltip}


def test_a_mapping_greys_each_control_with_its_reason_in_the_tooltip_and_the_status_line():
    with viewer.Figure(Reasoned()) as fig:
        assert fig.disabled == {"start": "GL_EXP ignores GL_FOG_START", "end": "GL_EXP ignores GL_FOG_END"}
        assert greyed(fig) == {"start", "end"} and tips(fig) == fig.disabled
        assert "GL_EXP ignores GL_FOG_START" in fig.status.value and "GL_EXP ignores GL_FOG_END" in fig.status.value
        fig.controls["mode"].value = "linear"          # as the browser changes it
        assert greyed(fig) == {"density"} and tips(fig) == {"density": "GL_LINEAR has no density <it ramps>"}
        assert "GL_LINEAR has no density &lt;it ramps&gt;" in fig.status.value, "the reason, escaped, in the status"
        assert "GL_FOG_START" not in fig.status.value, "only the controls this change greyed"
        fig.set(density=0.7)                           # the greyed set stays: so does its line, at rest too
        assert "GL_LINEAR has no density" in fig.status.value and greyed(fig) == {"density"}
        fig.set(mode="exp")
        assert "GL_FOG_START" in fig.status.value and "density" not in fig.status.value


def test_a_set_gets_a_generic_reason_and_controls_greyed_for_one_reason_share_a_line():
    with viewer.Figure(Fogish()) as fig:
        assert set(tips(fig)) == {"start", "end"}
        assert set(tips(fig).values()) == {"no effect with the other controls as they are"}
        assert "start, end: no effect with the other controls as they are" in fig.status.value


def test_a_refusal_outranks_the_reasons_and_they_come_back_after_it():
    from traitlets import TraitError

    with viewer.Figure(Reasoned()) as fig:
        with pytest.raises(TraitError, match="finite"):
            fig.controls["density"].value = float("nan")
        assert "finite" in fig.status.value and "previous frame kept" in fig.status.value
        fig.set(mode="linear")
        assert "finite" not in fig.status.value and "GL_LINEAR has no density" in fig.status.value


def test_the_panel_takes_both_answers_through_the_one_function():
    from glfx import controls

    specs = controls.check_specs(Fogish().controls())
    values = {"mode": "exp"}
    assert set(controls.disabled_controls(Fogish(), specs, values)) == {"start", "end"}
    assert controls.disabled_controls(Reasoned(), specs, values)["start"] == "GL_EXP ignores GL_FOG_START"
    assert controls.disabled_controls(object(), specs, values) == {}
