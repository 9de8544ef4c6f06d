"""glfx.checks' core, on its own: verdicts and partial credit as nbgrader reads them, library functions made
unavailable and put back, no warning on stderr, and the tests' leak detector (tests/nbrun.py) able to fail."""
import sys
import warnings

import numpy as np
import pytest

import nbrun
from glfx import checks, fog
from glfx.checks import core



def _check(answer, parts=(), points=1.0, cases=(("a", None, True), ("b", None, True))):
    check = core.Check("answer", answer, parts=parts, points=points)
    for label, part, right in cases:
        with check.case(label, part=part) as case:
            case.got(len(label))
            if not right:
                case.fail("sign", came_out="came out", hint="a hint")
    return check


def test_all_right_prints_one_line_and_returns_nothing(capsys):
    assert _check(None).verdict() is None
    assert "✓ answer: all 2 cases right." in capsys.readouterr().out


def test_nothing_right_raises_with_every_case_and_the_hint():
    with pytest.raises(AssertionError) as e:
        _check(None, cases=(("a", None, False), ("b", None, False))).verdict()
    text = str(e.value)
    assert "answer: 2 of 2 cases wrong." in text and "✗ a: looks like a sign error; came out." in text
    assert "✗ b: the same mistake; came out." in text and text.endswith("Hint: a hint")


def test_a_part_right_returns_the_points_as_a_number_nbgrader_reads(capsys):
    nbgrader_utils = pytest.importorskip("nbgrader.utils")      # the instructor's install
    score = _check(None, parts=("p", "q", "r"), points=3,
                   cases=(("a", "p", True), ("b", "q", False), ("c", "r", True))).verdict()
    assert isinstance(score, core.Score) and score == 2.0 and repr(score) == "2"
    out = capsys.readouterr().out
    assert "✗ b" in out and "Right: p, r. Points earned: 2 of 3." in out
    assert nbgrader_utils.get_partial_grade({"data": {"text/plain": repr(score)}}, 3) == 2.0
    third = core.Score(1 / 3, 1)
    assert nbgrader_utils.get_partial_grade({"data": {"text/plain": repr(third)}}, 1) == pytest.approx(1 / 3, abs=1e-4)
    assert "Points earned: 0.33 of 1" in third._repr_markdown_()


def test_a_part_with_a_wrong_case_earns_nothing():
    check = _check(None, parts=("p", "q"), cases=(("a", "p", True), ("b", "p", False), ("c", "q", True)))
    assert check.earned() == 0.5


def test_an_unwritten_answer_raises_notimplementederror():
    def stub(x):
        raise NotImplementedError()
    check = core.Check("stub", stub)
    for x in (1, 2):
        with check.case(str(x)) as case:
            case.call(x)
    with pytest.raises(NotImplementedError, match="stub is not written yet"):
        check.verdict()


def test_a_value_left_at_the_placeholder_says_write_it_first():
    with pytest.raises(AssertionError, match=r"my_pixel: still \.\.\. .* write your prediction there first"):
        core.Check("my_pixel", ..., unanswered="your prediction")


def my_exp2(z, density):                     # the library's one-liner, as a student would write it
    return fog.fog_factor(z, "exp2", density=density)


def test_a_forbidden_function_raises_in_the_module_and_in_the_answers_globals_then_comes_back():
    from glfx import fog as fog_module
    alias = fog.fog_factor
    globals()["my_alias"] = alias
    with core.unavailable((fog.fog_factor,), "my_exp2", [globals()]) as calls:
        with pytest.raises(core.LibraryFunctionCalled, match="my_exp2 calls glfx.fog.fog_factor"):
            my_exp2(1.0, 0.5)
        with pytest.raises(core.LibraryFunctionCalled):
            globals()["my_alias"](1.0, "exp")
        assert fog_module.fog_factor is not alias and sys.modules["glfx.fog"].fog_factor is not alias
    assert calls == ["glfx.fog.fog_factor", "glfx.fog.fog_factor"]
    assert fog_module.fog_factor is alias and globals()["my_alias"] is alias
    assert float(my_exp2(0.0, 1.0)) == 1.0


def test_a_forbidden_call_caught_by_the_answer_still_fails_the_case():
    def sly(z, density):
        try:
            return fog.fog_factor(z, "exp2", density=density)
        except Exception:   # noqa: BLE001 -- a student hiding the error
            return np.exp(-(density * np.asarray(z)) ** 2)
    check = core.Check("sly", sly, forbid=(fog.fog_factor,))
    with check.case("one") as case:
        case.call(np.array([1.0]), 0.5)
    assert [f.kind for f in check.failures] == ["library"]


def test_a_forbidden_method_is_put_back():
    from glfx import scene
    before = scene.Light.__dict__["transformed"]
    with core.unavailable(((scene.Light, "transformed"),), "x"):
        with pytest.raises(core.LibraryFunctionCalled):
            scene.Light.directional((0, 1, 0)).transformed(np.eye(4))
    assert scene.Light.__dict__["transformed"] is before


def test_checks_print_no_warning(capfd):
    def noisy(z, density):
        warnings.warn("careful")
        return np.exp(-(density * np.asarray(z, float)) ** 2) + np.float64(0) / 0 * 0   # a RuntimeWarning too
    with pytest.raises(AssertionError):
        checks.fog.exp2(noisy)
    assert capfd.readouterr().err == ""


def test_the_leak_detector_can_fail():
    """nbrun.RECORD_CELL's detector: a number of a failure's text equal to an expected value (at the precision
    printed) is a leak, unless the answer was given it or produced it."""
    ns = {}
    exec(nbrun.RECORD_CELL.split("if _core is not None:")[0], ns)
    failure = {"case": "density 0.02", "came_out": "the GPU has f = 0.4066, you give 0.7408", "hint": "", "detail": "",
               "inputs": [np.array([0.3])], "outputs": [np.array([0.74081])], "expected": [np.array([0.40657])]}
    assert ns["_glfx_leaks"](failure) == ["0.4066"]
    failure["came_out"] = "you give 0.7408"
    assert ns["_glfx_leaks"](failure) == []
