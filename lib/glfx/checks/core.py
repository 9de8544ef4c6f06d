"""What every exercise check shares: named cases, a diagnosis of each failure, partial credit, write-it-yourself.

A check is a plain function of the student's answer (``checks.fog.exp2(my_exp2)``). It makes a ``Check``, runs
its cases (``with check.case(label) as case:``) and ends with ``check.verdict()``:

- every case right: one line says so; nothing is returned (nbgrader gives the cell's points);
- nothing right: ``AssertionError`` listing the failed cases (nbgrader gives 0);
- some *parts* right (a check that declares parts): the failed cases are printed and the points earned are the
  cell's result, a ``Score``; nbgrader reads a grade cell's numeric result as partial credit.

A failure says which case failed, what kind of mistake it looks like (sign, factor, order, a missing term, a
hard-coded value, degrees for radians, shape or type, the library's own function), what came out and a hint.
It never prints the expected number, colour or state.

Where a task asks the student to write what the library has, the check runs the student's function with that
function unavailable (``forbid=``): the module attributes that hold it (in every glfx module) and the names the
student's function sees in its globals are replaced, for the call only, by a stand-in that raises
``LibraryFunctionCalled`` naming it.
"""
from __future__ import annotations

import collections
import functools
import math
import sys
import warnings
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from .. import scene
from ..i18n import N_, _

# the kinds of mistake a failure can look like (the list, in the student's words)
KINDS = {
    "sign": N_("a sign error"),
    "factor": N_("a wrong factor"),
    "order": N_("an order mistake"),
    "missing": N_("a missing term"),
    "hardcoded": N_("a hard-coded value"),
    "complement": N_("the complement, one minus the right quantity"),
    "degrees": N_("degrees where radians are needed"),
    "shape": N_("the wrong shape or type"),
    "library": N_("the library's own function, where the task asks you to write it"),
    "error": N_("an error in your code"),
    "unwritten": N_("not written yet"),
    "wrong": N_("not one of the usual mistakes"),
}
RECORD = collections.deque(maxlen=4)   # the last check runs: each case's inputs, outputs and expected values (tests)
MAX_SHOWN = 4              # failed cases listed in one message


class LibraryFunctionCalled(RuntimeError):
    """The student's answer called a library function the task asks them to write themselves."""


class _Failed(Exception):
    """Ends a case: carries its Failure."""


STATEMENTS = ("library", "shape", "error", "unwritten")     # kinds that are facts, not a diagnosis


@dataclass
class Failure:
    """One failed case, as the student reads it: which case, what kind of mistake, what came out, a hint."""

    case: str
    kind: str
    came_out: str = ""
    hint: str = ""
    detail: str = ""
    seen: object = field(default=None, repr=False, compare=False)    # the Case, for the tests

    def looks(self) -> str:
        """The diagnosis: "looks like a sign error: ...", a plain fact for the STATEMENTS kinds, "" when unknown."""
        if self.kind == "wrong":
            return self.detail
        kind = _(KINDS[self.kind])
        if self.kind not in STATEMENTS:
            kind = _("looks like {kind}").format(kind=kind)
        return _("{kind} ({detail})").format(kind=kind, detail=self.detail) if self.detail else kind

    def text(self, same_as_before: bool = False) -> str:
        """The case's line; "the same mistake" when the line before said the same."""
        looks = _("the same mistake") if same_as_before else self.looks()
        parts = [p for p in (looks, self.came_out) if p]
        sep = _("; ")     # between the phrases of a line (French: a space before the semicolon)
        return _("✗ {case}: {what}").format(case=self.case, what=sep.join(parts)) + "."


@dataclass(frozen=True)
class Mistake:
    """A typical wrong answer a check knows: its kind (KINDS), what it is, and the value it would give."""

    kind: str
    detail: str
    value: object = None


class Score(float):
    """The points a partly right answer earns: the cell's result, a number for nbgrader's partial credit."""

    def __new__(cls, earned: float, out_of: float):
        score = super().__new__(cls, round(float(earned), 4))
        score.out_of = float(out_of)
        return score

    def __repr__(self) -> str:            # text/plain, what nbgrader reads: the number alone
        return f"{float(self):g}"

    def _repr_markdown_(self) -> str:     # what JupyterLab shows
        return _("**Points earned: {earned} of {out_of}**").format(earned=points_text(self), out_of=points_text(self.out_of))


def points_text(x: float) -> str:
    """0.67, 2, 0.5: points as a teacher writes them."""
    return f"{float(x):.2f}".rstrip("0").rstrip(".")


def contained(check):
    """A check function that prints no warning (nbgrader gives 0 to a grade cell with anything on stderr) and
    releases the renderers it drew with (running a chapter again leaves no OpenGL object behind)."""
    @functools.wraps(check)
    def run(*args, **kwargs):
        __tracebackhide__ = True
        pool = _RENDERERS.setdefault("open", [])
        before = len(pool)
        try:
            with warnings.catch_warnings(), np.errstate(all="ignore"):
                warnings.simplefilter("ignore")
                return check(*args, **kwargs)
        finally:
            while len(pool) > before:
                pool.pop().close()
    return run


# ---------------------------------------------------------------------------------------------------------------
# Write it yourself: library functions made unavailable while the student's code runs
# ---------------------------------------------------------------------------------------------------------------
def _label(func) -> str:
    if isinstance(func, tuple):
        owner, attr = func
        return f"{getattr(owner, '__module__', '')}.{owner.__name__}.{attr}".lstrip(".")
    return f"{func.__module__}.{func.__qualname__}"


def _target(func):
    return getattr(*func) if isinstance(func, tuple) else func


def _stand_in(func, answer: str, calls: list):
    label = _label(func)

    def unavailable(*args, **kwargs):
        calls.append(label)
        raise LibraryFunctionCalled(_("the task asks you to write this yourself: {answer} calls {function}, which "
                                      "the check makes unavailable").format(answer=answer, function=label))
    unavailable.__name__ = getattr(_target(func), "__name__", "unavailable")
    return unavailable


@contextmanager
def unavailable(functions, answer: str, namespaces=()):
    """While the block runs, each library function (or (class, name)) raises LibraryFunctionCalled when called.

    Patched: every glfx module attribute (and class attribute, for a (class, name)) that holds it, and every
    name of the given namespaces (the student function's globals) bound to it. Yields the list of calls made."""
    calls, patched = [], []
    try:
        for func in functions:
            target, blocker = _target(func), _stand_in(func, answer, calls)
            if isinstance(func, tuple):
                patched.append((func[0], func[1], func[0].__dict__[func[1]]))
                setattr(func[0], func[1], blocker)
            holders = [vars(m) for n, m in list(sys.modules.items())
                       if m is not None and (n == "glfx" or n.startswith("glfx."))] + list(namespaces)
            for ns in holders:
                for name, value in list(ns.items()):
                    if value is target:
                        patched.append((ns, name, value))
                        ns[name] = blocker
        yield calls
    finally:
        for owner, name, value in reversed(patched):
            if isinstance(owner, dict):
                owner[name] = value
            else:
                setattr(owner, name, value)


# ---------------------------------------------------------------------------------------------------------------
# Values: what came out, in a few words; numbers compared; mistakes recognised
# ---------------------------------------------------------------------------------------------------------------
def show(value, digits: int = 4) -> str:
    """A value the student's code returned, printed short (numbers rounded, arrays abridged)."""
    if isinstance(value, (bool, np.bool_, str)) or value is None:
        return repr(value) if isinstance(value, str) else str(value)
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return f"{float(value):.{digits}g}"
    try:
        a = np.asarray(value)
    except Exception:   # noqa: BLE001 -- anything the student returned, printed as Python would
        return repr(value)[:80]
    if a.dtype == object or a.dtype.kind in "USV":
        return repr(value)[:80]
    fmt = {"float_kind": lambda v: f"{round(float(v), 6) + 0.0:.{digits}g}", "int_kind": str, "bool": str}
    text = np.array2string(a, threshold=8, edgeitems=2, separator=", ", formatter=fmt)
    return " ".join(text.split())


def close(a, b, atol=1e-9, rtol=1e-9) -> bool:
    """Same shape and close everywhere (NaN never close)."""
    try:
        a, b = np.asarray(a, float), np.asarray(b, float)
    except (TypeError, ValueError):
        return False
    return a.shape == b.shape and bool(np.all(np.isclose(a, b, atol=atol, rtol=rtol)))


def recognise(got, mistakes, atol=1e-6, rtol=1e-6):
    """The first Mistake whose value the answer equals (values compared as arrays, or as they are), else None."""
    for m in mistakes:
        v = m.value() if callable(m.value) else m.value
        if v is None:
            continue
        if isinstance(v, (str, list, tuple, dict)) and not _numeric(v):
            if got == v:
                return m
        elif close(got, v, atol, rtol):
            return m
    return None


def _numeric(v) -> bool:
    try:
        np.asarray(v, float)
        return True
    except (TypeError, ValueError):
        return False


def generic_mistake(got, want, atol=1e-6, rtol=1e-6):
    """A sign error or a constant factor, read from the answer and the expected value (neither is shown)."""
    try:
        g, w = np.asarray(got, float), np.asarray(want, float)
    except (TypeError, ValueError):
        return None
    if g.shape != w.shape or not np.any(np.abs(w) > atol):
        return None
    if close(g, -w, atol, rtol):
        return Mistake("sign", _("your result is the right one with its sign flipped"))
    big = np.abs(w) > atol
    ratio = g[big] / w[big]
    if np.all(np.isfinite(ratio)) and np.ptp(ratio) <= 1e-6 * max(1.0, np.abs(ratio).max()) \
            and not math.isclose(ratio[0], 1.0, rel_tol=1e-6) and close(g[~big], 0, atol):
        return Mistake("factor", _("every value is off by the same ratio"))
    return None


# ---------------------------------------------------------------------------------------------------------------
# A check: its cases, and the verdict
# ---------------------------------------------------------------------------------------------------------------
class Case:
    """One configuration of a check; its methods end the case with a Failure when something is wrong."""

    def __init__(self, check: "Check", label: str, part: str | None):
        self.check, self.label, self.part = check, label, part
        self.values: list = []       # a sample of what the answer produced (the "same everywhere" test)
        self.words: list = []
        self.inputs: list = []       # what the answer was given, what it produced, and what was expected:
        self.outputs: list = []      # kept for the tests, which check that no message shows an expected value
        self.expected: list = []     # the answer did not produce too

    def fail(self, kind: str, came_out: str = "", hint: str = "", detail: str = ""):
        """End this case as failed."""
        raise _Failed(Failure(self.label, kind, came_out, hint, detail))

    def got(self, value):
        """Remember what the answer produced in this case (the tests read it); returns the value."""
        if isinstance(value, str):
            self.words.append(value)
            return value
        try:
            flat = np.asarray(value, float).ravel()
        except (TypeError, ValueError):
            return value
        self.outputs.append(flat)
        if flat.size > 64:          # a big array: its sum and 63 samples spread over it
            flat = np.r_[flat.sum(), flat[np.linspace(0, flat.size - 1, 63).astype(int)]]
        self.values += [float(v) for v in flat if np.isfinite(v)]
        return value

    def expect(self, *values):
        """Note the values this case expects (never shown): the tests check that no message prints them."""
        for v in values:
            try:
                self.expected.append(np.asarray(v, float).ravel())
            except (TypeError, ValueError):
                pass

    def call(self, *args, error_hint: str = "", **kwargs):
        """The student's answer called with these arguments, the forbidden library functions unavailable."""
        for a in list(args) + list(kwargs.values()):
            try:
                self.inputs.append(np.asarray(a, float).ravel())
            except (TypeError, ValueError):
                pass
        fn = self.check.answer
        name = self.check.name
        globs = [getattr(fn, "__globals__", None)] if getattr(fn, "__globals__", None) is not None else []
        with unavailable(self.check.forbid, name, globs) as calls:
            try:
                out = fn(*args, **kwargs)
                error = None
            except NotImplementedError:
                self.check.unwritten += 1
                self.fail("unwritten", hint=_("replace `raise NotImplementedError()` in the cell above with your "
                                              "answer"))
            except LibraryFunctionCalled as e:
                error = e
            except Exception as e:   # noqa: BLE001 -- the student's code: any error is a finding, said plainly
                error = e
        if calls:
            self.fail("library", came_out=_("{name} calls {function}").format(name=name, function=calls[0]),
                      hint=self.check.forbid_hint or _("write it with numpy, from the formula"))
        if error is not None:
            self.fail("error", came_out=f"{type(error).__name__}: {str(error)[:160]}",
                      hint=error_hint or _("run your cell with this case's inputs and read the error"))
        return out

    def array(self, value, what: str, shape=None, hint: str = ""):
        """The value as a float array of the given shape (None: any), or a failure saying what was expected."""
        try:
            a = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            self.fail("shape", came_out=_("{what} is {value}").format(what=what, value=show(value)),
                      hint=hint or _("return numbers (a float or a numpy array)"))
        if shape is not None and a.shape != tuple(shape):
            self.fail("shape", came_out=_("{what} has shape {got}").format(what=what, got=a.shape),
                      hint=hint or _("expected shape {want}").format(want=tuple(shape)))
        if not np.all(np.isfinite(a)):
            self.fail("wrong", came_out=_("{what} holds NaN or infinite values").format(what=what),
                      hint=hint or _("look for a division by zero"))
        return self.got(a)

    def compare(self, got, want, *, came_out: str, hint: str, mistakes=(), atol=1e-9, rtol=1e-9):
        """Fail unless got is close to want; the failure names the mistake it looks like (never want)."""
        self.expect(want)
        if close(got, want, atol, rtol):
            return
        m = recognise(got, mistakes, max(atol, 1e-9), max(rtol, 1e-9)) or generic_mistake(got, want, atol, rtol)
        if m is None:
            self.fail("wrong", came_out=came_out, hint=hint)
        self.fail(m.kind, came_out=came_out, hint=hint, detail=m.detail)


@dataclass
class Check:
    """The cases of one exercise's check and what they found; verdict() gives the grade."""

    name: str                          # the answer's name as the student wrote it: my_exp2, MY_STENCIL, ...
    answer: object = None              # the student's function (or value)
    forbid: tuple = ()                 # library functions the task asks them to write themselves
    forbid_hint: str = ""
    parts: tuple = ()                  # named parts, each worth points / len(parts); () = all or nothing
    points: float = 1.0
    unanswered: str = ""               # a value answer: what to write, when it is still the placeholder `...`
    failures: list = field(default_factory=list)
    results: list = field(default_factory=list)    # (part, ok, case label, values)
    unwritten: int = 0

    def __post_init__(self):
        __tracebackhide__ = True
        parts = self.answer if isinstance(self.answer, tuple) else (self.answer,)
        if self.unanswered and any(a is Ellipsis for a in parts):
            raise AssertionError(_("{name}: still ... in the cell above; write {what} there first").format(
                name=self.name, what=self.unanswered))

    @contextmanager
    def case(self, label: str, part: str | None = None):
        """with check.case("density 0.02") as case: ... -- a case that ends at its first finding."""
        c = Case(self, label, part)
        try:
            yield c
        except _Failed as f:
            self.failures.append(f.args[0])
            f.args[0].seen = c
            self.results.append((part, False, label, c.values + c.words))
        else:
            self.results.append((part, True, label, c.values + c.words))

    def same_everywhere(self) -> bool:
        """The answer produced the same values in every case (of two or more) whose answers should differ."""
        seen = [tuple(v) for _p, _ok, _l, v in self.results if v]
        return len(seen) >= 2 and len(set(seen)) == 1

    def earned(self) -> float:
        """Points earned: the parts whose every case is right."""
        if not self.parts:
            return self.points if all(ok for _p, ok, _l, _v in self.results) else 0.0
        right = [p for p in self.parts if all(ok for q, ok, _l, _v in self.results if q == p)
                 and any(q == p for q, _ok, _l, _v in self.results)]
        return self.points * len(right) / len(self.parts)

    def message(self) -> str:
        """The failed cases, as the student reads them: one line each, then the hints."""
        n, bad = len(self.results), len(self.failures)
        lines = [_("{name}: {bad} of {n} cases wrong.").format(name=self.name, bad=bad, n=n) if n > 1
                 else _("{name}: wrong.").format(name=self.name)]
        if self.same_everywhere() and not any(f.looks() for f in self.failures):
            lines.append(_("Your answer gives the same result in every case: it looks like {kind}, which fits one "
                           "case at most.").format(kind=_(KINDS["hardcoded"])))
        shown = self.failures[:MAX_SHOWN]
        for i, f in enumerate(shown):
            before = shown[i - 1] if i else None
            same = before is not None and (before.kind, before.detail) == (f.kind, f.detail) and f.looks()
            lines.append(f.text(bool(same)))
        if bad > MAX_SHOWN:
            lines.append(_("... and {more} more.").format(more=bad - MAX_SHOWN))
        for hint in dict.fromkeys(f.hint for f in shown if f.hint):
            lines.append(_("Hint: {hint}").format(hint=hint))
        return "\n".join(lines)

    def verdict(self, success: str = ""):
        """Print the success line, or raise with the failures, or return the partial Score."""
        __tracebackhide__ = True
        earned = self.earned()
        RECORD.append({"answer": self.name, "earned": earned, "points": self.points,
                       "failures": [{"case": f.case, "kind": f.kind, "came_out": f.came_out, "hint": f.hint,
                                     "detail": f.detail, "inputs": f.seen.inputs, "outputs": f.seen.outputs,
                                     "expected": f.seen.expected} for f in self.failures]})
        if not self.failures:
            n = len(self.results)
            print((_("✓ {name}: all {n} cases right.") if n > 1 else _("✓ {name}: right.")).format(
                name=self.name, n=n) + (" " + success if success else ""))
            return None
        if self.unwritten == len(self.results):
            raise NotImplementedError(_("{name} is not written yet: replace `raise NotImplementedError()` in the "
                                        "cell above with your answer first, then run this check again").format(
                                            name=self.name))
        if earned > 0:
            print(self.message())
            right = [p for p in self.parts if p not in {f_p for f_p, ok, _l, _v in self.results if not ok}]
            print(_("Right: {parts}. Points earned: {earned} of {points}.").format(
                parts=", ".join(right), earned=points_text(earned), points=points_text(self.points)))
            return Score(earned, self.points)
        raise AssertionError(self.message())


_RENDERERS: dict = {}


def renderer(size):
    """A small renderer for the check that is running, one per size; the check closes it when it ends."""
    size = (int(size[0]), int(size[1]))
    pool = _RENDERERS.setdefault("open", [])
    for r in pool:
        if r.size == size:
            return r
    r = scene.Renderer(size)
    pool.append(r)
    return r
