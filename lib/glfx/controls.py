"""A figure's controls: the spec builders chapters write, the one validator, and the panel of widgets a figure shows.

- **Specs** are plain dicts (``slider``, ``int_slider``, ``choice``, ``toggle``, ``color``), so a chapter or a
  notebook writes them inline; ``check_spec`` / ``check_specs`` refuse a bad one with what is valid.
- **One validator**, ``check_value(spec, value)`` (and ``check_values(specs, values)`` for several): the value a
  control takes, or a ``ValueError`` that names the control as the student sees it and says what is valid. The
  widgets' traits, ``Figure.set()`` and ``Figure.render_direct()`` all go through it, and so does every chapter
  figure's ``render(**values)``, decorated with ``@checked``.
- **Greyed controls**: ``disabled_controls(obj, specs, values)`` asks a figure object's optional
  ``disabled(**values)``, which names the controls those values make irrelevant, as a set of names or as a mapping
  ``{name: reason}``; the answer is always a mapping (a set gets a generic reason).
- **The panel**, ``ControlPanel``: the widgets (sliders whose browser echo is guarded, drop-downs, check boxes,
  colour pickers), the values, the last good values to roll back to, greying with the reason in each widget's
  tooltip and in the status line, and the status line itself.

Importing this module loads no widget library: chapters import it for their specs, so a chapter's numpy reference
stays free of ipywidgets and anywidget. ipywidgets is imported by the functions that build widgets.
"""
from __future__ import annotations

import collections
import functools
import html
import inspect
import math
from collections.abc import Mapping

import numpy as np

from . import transforms as T
from .i18n import _

CONTROL_TYPES = ("float", "int", "choice", "toggle", "color")
# how far outside [min, max] (a fraction of the range) a slider value may come and be taken as the end: the
# browser's slider adds steps in floating point (0.05 + 95 * 0.01 = 1.0000000000000002)
ROUNDING = 1e-9


# ---------------------------------------------------------------------------------------------------------------
# Specs: plain dicts, so notebooks can write them inline
# ---------------------------------------------------------------------------------------------------------------
def slider(name, min, max, value=None, step=None, label=None) -> dict:
    """A float slider control."""
    return {"type": "float", "name": name, "min": min, "max": max, "value": min if value is None else value,
            "step": step, "label": label}


def int_slider(name, min, max, value=None, step=1, label=None) -> dict:
    """An integer slider control."""
    return {"type": "int", "name": name, "min": min, "max": max, "value": min if value is None else value,
            "step": step, "label": label}


def choice(name, options, value=None, label=None) -> dict:
    """A drop-down of named options (fog modes, blend factors, ...)."""
    options = list(options)
    return {"type": "choice", "name": name, "options": options, "value": options[0] if value is None else value,
            "label": label}


def toggle(name, value=False, label=None) -> dict:
    """An on/off checkbox (glEnable / glDisable, or an artefact's fix)."""
    return {"type": "toggle", "name": name, "value": bool(value), "label": label}


def color(name, value="#808080", label=None) -> dict:
    """A colour picker; the render function receives an (r, g, b) tuple of floats in [0, 1]."""
    return {"type": "color", "name": name, "value": value, "label": label}


def hex_to_rgb(value: str) -> tuple:
    """'#rrggbb' as (r, g, b) floats in [0, 1]."""
    v = value.lstrip("#") if isinstance(value, str) else ""
    if len(v) == 3:
        v = "".join(c * 2 for c in v)
    if len(v) != 6 or any(c not in "0123456789abcdefABCDEF" for c in v):
        raise ValueError(_("a colour must be '#rrggbb', got {value!r}").format(value=value))
    return tuple(int(v[i:i + 2], 16) / 255 for i in (0, 2, 4))


def display_text(text: str) -> str:
    """A control's label, an option's label or a figure's title as the student reads it (the catalogue's language)."""
    return _(text)


def label_of(spec: dict) -> str:
    """The control's label as its widget shows it: the spec's label, else its name with spaces, translated."""
    return display_text(spec.get("label") or spec["name"].replace("_", " "))


def divides(step: float, length: float) -> bool:
    """True when `length` is a whole number of `step`s (to floating-point rounding)."""
    n = length / step
    return abs(n - round(n)) < 1e-6


def round_steps(least: float, most: float) -> list:
    """The round steps (1, 2, 2.5, 4 or 5 times a power of ten) from `least` up to `most`, smallest first."""
    out = []
    for k in range(math.floor(math.log10(least)) - 1, math.floor(math.log10(most)) + 2):
        out += [m * 10.0 ** k for m in (1, 2, 2.5, 4, 5) if least - 1e-12 <= m * 10.0 ** k <= most + 1e-12]
    return out


def slider_step(spec: dict) -> float:
    """The step a slider widget gets: the spec's; else 1 for an integer slider; else a round step near a hundredth
    of the range that reaches both ends and the value (0.2 to 3.0 from 1.5: 0.025), or a hundredth of the range."""
    if spec.get("step"):
        return spec["step"]
    if spec["type"] == "int":
        return 1
    span, offset = spec["max"] - spec["min"], spec["value"] - spec["min"]
    for c in reversed(round_steps(span / 250, span / 100)):
        if divides(c, span) and divides(c, offset):
            return c
    return span / 100


def check_spec(spec) -> dict:
    """Validate one control spec; ValueError naming what is wrong and what is valid."""
    if not isinstance(spec, dict):
        raise ValueError(_("a control spec is a dict (see glfx.controls.slider, choice, toggle, color), got "
                           "{spec!r}").format(spec=spec))
    kind = spec.get("type")
    if kind not in CONTROL_TYPES:
        raise ValueError(_("unknown control type {kind!r}; valid types: {value}").format(
                             kind=kind, value=', '.join(CONTROL_TYPES)))
    name = spec.get("name")
    if not isinstance(name, str) or not name.isidentifier():
        raise ValueError(_("a control needs a name that is a Python identifier, got {name!r}").format(name=name))
    spec = dict(spec)
    if kind in ("float", "int"):
        for key in ("min", "max", "value"):
            if key not in spec:
                raise ValueError(_("{kind} control {name!r} needs {key!r}").format(kind=kind, name=name, key=key))
            T.finite(spec[key], f"{name}.{key}")
        if not spec["min"] < spec["max"]:
            raise ValueError(_("control {name!r} needs min < max, got {min} and {max}").format(
                                 name=name, min=spec['min'], max=spec['max']))
        if not spec["min"] <= spec["value"] <= spec["max"]:
            raise ValueError(_("control {name!r}: value {value} is outside [{min}, {max}]").format(
                                 name=name, value=spec['value'], min=spec['min'], max=spec['max']))
    elif kind == "choice":
        if not spec.get("options"):
            raise ValueError(_("choice control {name!r} needs a non-empty list of options").format(name=name))
        if _option(spec.get("value"), spec["options"]) is _NONE:
            raise ValueError(_("choice control {name!r}: {value!r} is not one of {options}").format(
                                 name=name, value=spec.get('value'), options=spec['options']))
    elif kind == "color":
        hex_to_rgb(spec.get("value"))
    return spec


def check_specs(controls) -> dict:
    """{name: spec} of a figure's control specs, each checked; two controls may not share a name."""
    specs = {}
    for spec in controls:
        spec = check_spec(spec)
        if spec["name"] in specs:
            raise ValueError(_("two controls are named {name!r}").format(name=spec['name']))
        specs[spec["name"]] = spec
    return specs


# ---------------------------------------------------------------------------------------------------------------
# The one validator
# ---------------------------------------------------------------------------------------------------------------
_NONE = object()


def _comparable(v, o) -> bool:
    """A string only equals a string option, a bool only a bool option (True is not the option 1)."""
    if isinstance(o, str) or isinstance(v, str):
        return isinstance(v, str) and isinstance(o, str)
    return isinstance(v, (bool, np.bool_)) == isinstance(o, (bool, np.bool_))


def _option(v, options):
    """The option equal to v, or _NONE (never numpy's "truth value is ambiguous" for an array). An array is no
    option, even of one element equal to one (np.array([512]) == 512 is an array, not a choice)."""
    if isinstance(v, np.ndarray) and v.ndim:
        return _NONE
    for o in options:
        try:
            if _comparable(v, o) and bool(v == o):
                return o
        except (TypeError, ValueError):
            return _NONE
    return _NONE


def check_value(spec: dict, v):
    """The value control `spec` takes for v (an int for an integer slider, a float, an option, a bool, '#rrggbb'),
    or ValueError naming the control by its label and saying what is valid. The one check of a control's value:
    the widgets' traits, ``Figure.set()`` and ``Figure.render_direct()`` all call it."""
    kind, name = spec["type"], repr(label_of(spec))
    if kind in ("float", "int"):
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
            raise ValueError(_("control {name} refused {v!r}: it takes numbers from {min} to {max}").format(
                name=name, v=v, min=spec['min'], max=spec['max']))
        if not math.isfinite(float(v)):
            raise ValueError(_("control {name} refused {v!r}: the value must be a finite number").format(
                name=name, v=v))
        if kind == "int" and not float(v).is_integer():
            raise ValueError(_("control {name} refused {v!r}: it takes whole numbers from {min} to {max}").format(
                name=name, v=v, min=spec['min'], max=spec['max']))
        lo, hi = spec["min"], spec["max"]
        slack = ROUNDING * (hi - lo) if kind == "float" else 0
        if not lo - slack <= v <= hi + slack:
            raise ValueError(_("control {name} refused {v!r}: valid range is [{min}, {max}]").format(
                name=name, v=v, min=lo, max=hi))
        return int(v) if kind == "int" else float(min(max(v, lo), hi))
    if kind == "choice":
        o = _option(v, spec["options"])
        if o is _NONE:
            raise ValueError(_("control {name} refused {v!r}; valid options: {options}").format(
                name=name, v=v, options=', '.join(map(repr, spec['options']))))
        return o
    if kind == "toggle":
        if not isinstance(v, (bool, np.bool_)):
            raise ValueError(_("control {name} refused {v!r}: it takes True or False").format(name=name, v=v))
        return bool(v)
    try:
        rgb = hex_to_rgb(v)
    except ValueError:
        raise ValueError(_("control {name} refused {v!r}: a colour is '#rrggbb'").format(name=name, v=v)) from None
    return "#" + "".join(f"{round(c * 255):02x}" for c in rgb)


def check_values(specs: dict, values: dict) -> dict:
    """check_value for each of several values: {name: value taken}; ValueError on an unknown name or a bad value."""
    checked = {}
    for name, v in values.items():
        if name not in specs:
            raise ValueError(_("no control named {name!r}; controls: {value}").format(
                                 name=name, value=', '.join(specs)))
        checked[name] = check_value(specs[name], v)
    return checked


def render_values(specs: dict, values: dict) -> dict:
    """The values as a render function receives them: colours as (r, g, b) floats, the rest as they are."""
    return {name: hex_to_rgb(v) if specs[name]["type"] == "color" else v for name, v in values.items()}


def disabled_controls(source, specs: dict, values: dict) -> dict:
    """{name: reason} of the controls these values make irrelevant: the figure object's optional
    disabled(**values), checked. It may answer a set of names (each then gets a generic reason) or a mapping
    {name: reason}, the reason a sentence in the student's language."""
    fn = getattr(source, "disabled", None)
    if not callable(fn):
        return {}
    answer = fn(**values)
    if isinstance(answer, Mapping):
        if not all(isinstance(n, str) and isinstance(r, str) and r.strip() for n, r in answer.items()):
            raise ValueError(_("disabled(**values) must map control names to reasons (sentences), "
                               "got {names!r}").format(names=answer))
        reasons = dict(answer)
    elif isinstance(answer, (set, frozenset, list, tuple)) and all(isinstance(n, str) for n in answer):
        reasons = dict.fromkeys(answer)
    else:
        raise ValueError(_("disabled(**values) must return a set of control names or a mapping {{name: reason}}, "
                           "got {names!r}").format(names=answer))
    unknown = sorted(set(reasons) - set(specs))
    if unknown:
        raise ValueError(_("disabled(**values) named {unknown}, which are not controls; controls: "
                           "{controls}").format(
            unknown=', '.join(map(repr, unknown)), controls=', '.join(specs)))
    generic = _("no effect with the other controls as they are")
    return {n: r if r is not None else generic for n, r in reasons.items()}


# ---------------------------------------------------------------------------------------------------------------
# A figure object's render(**values), checked by the same validator
# ---------------------------------------------------------------------------------------------------------------
def render_value(spec: dict, v):
    """check_value for a value as a render function receives it: the same, except that a colour comes as
    (r, g, b) in [0, 1] (what the viewer passes; '#rrggbb' is taken too and turned into it)."""
    if spec["type"] != "color":
        return check_value(spec, v)
    if isinstance(v, str):
        return hex_to_rgb(check_value(spec, v))
    name = repr(label_of(spec))
    try:
        rgb = np.asarray(v, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        rgb = None
    if rgb is None or rgb.shape != (3,) or not np.all(np.isfinite(rgb)) or rgb.min() < 0 or rgb.max() > 1:
        raise ValueError(_("control {name} refused {v!r}: a colour is '#rrggbb' or (r, g, b) from 0 to 1").format(
            name=name, v=v))
    return tuple(float(c) for c in rgb)


def checked(render):
    """Decorator of a figure object's ``render(**values)``: each value of one of the figure's controls passes the one
    validator (``check_value``, as ``Figure.set()`` and the widgets) before anything is drawn, so
    ``render(stencil='False')`` is a ValueError that names the control and says what is valid, never a stencil
    turned on. Arguments that are no control (``camera=``) pass as they are; a name the render function does not
    take is Python's TypeError, as before. The specs are the figure's ``controls()``, or its ``render_controls()``
    where it has one (a figure that shows only some of the controls its render() takes)."""
    signature = inspect.signature(render)
    rest = next((p.name for p in signature.parameters.values() if p.kind is p.VAR_KEYWORD), None)

    @functools.wraps(render)
    def render_checked(self, *args, **values):
        if args:                       # positional values: checked by the name they bind to
            bound = signature.bind_partial(self, *args, **values).arguments
            bound.pop(next(iter(signature.parameters)))
            values = {**bound.pop(rest, {}), **bound} if rest else dict(bound)
        specs = check_specs(getattr(self, "render_controls", self.controls)())
        return render(self, **{n: render_value(specs[n], v) if n in specs else v for n, v in values.items()})

    render_checked.checked = True
    return render_checked


# ---------------------------------------------------------------------------------------------------------------
# Widgets
# ---------------------------------------------------------------------------------------------------------------
class EchoGuard:
    """Slider mixin: the browser's slider (noUiSlider) re-snaps a value the kernel set with its own float arithmetic
    (0.455 -> 0.45500000000000007) and sends it back. Behind a burst of kernel-side changes that echo can arrive
    after the last one and would undo it: echoes of the kernel's own values are dropped."""

    def set_state(self, sync_data):
        if "value" in sync_data and self._is_echo(sync_data["value"]):
            sync_data = {k: v for k, v in sync_data.items() if k != "value"}
            if not sync_data:
                return
        self._from_front = True
        try:
            super().set_state(sync_data)
        finally:
            self._from_front = False
        if "value" in sync_data:
            self._kernel_values.clear()

    def _is_echo(self, v) -> bool:
        try:
            v, current = float(v), float(self.value)
        except (TypeError, ValueError):
            return False

        def near(a, b):
            return a != b and abs(a - b) <= 1e-9 * max(1.0, abs(b))

        if near(v, current):
            return True                      # the current value, re-snapped: nothing changes
        if any(near(v, k) for k in self._kernel_values):
            self.send_state("value")         # a stale one: put the browser back on the current value
            return True
        return False


_CLASSES: dict = {}


def widget_class(kind: str):
    """The ipywidgets class of a control kind, whose value trait is checked by check_value (sliders also drop the
    browser's late echoes, EchoGuard). A refusal calls the widget's on_refuse(message), then raises TraitError."""
    if kind in _CLASSES:
        return _CLASSES[kind]
    import ipywidgets as W
    from traitlets import Any, Int, TraitError, validate

    base = {"float": W.FloatSlider, "int": W.IntSlider, "choice": W.Dropdown, "toggle": W.Checkbox,
            "color": W.ColorPicker}[kind]
    mixins = (EchoGuard,) if kind in ("float", "int") else ()

    class Checked(*mixins, base):
        if kind == "int":   # IntSlider's CInt would cast 2.7 to 2 without a word: check_value refuses it
            value = Int(0, help="Int value").tag(sync=True)
        elif kind == "toggle":   # Checkbox's Bool would take 1 as True: on/off takes booleans only
            value = Any(False, help="Bool value").tag(sync=True)

        if not mixins:
            def set_state(self, sync_data):
                self._from_front = True    # a change the browser made (a student's), not one of code
                try:
                    super().set_state(sync_data)
                finally:
                    self._from_front = False

        def __init__(self, *args, spec=None, on_refuse=None, **kwargs):
            self._spec, self._on_refuse = spec, on_refuse
            self._from_front = False
            self._kernel_values = collections.deque(maxlen=4096)
            super().__init__(*args, **kwargs)

        @validate("value")
        def _validate_value(self, proposal):
            spec = getattr(self, "_spec", None)
            if spec is not None:
                try:
                    proposal["value"] = check_value(spec, proposal["value"])
                except ValueError as exc:
                    if getattr(self, "_on_refuse", None):
                        self._on_refuse(str(exc))
                    raise TraitError(str(exc)) from None
            parent = getattr(super(), "_validate_value", None)
            v = parent(proposal) if parent is not None else proposal["value"]
            if kind in ("float", "int") and not getattr(self, "_from_front", True):
                self._kernel_values.append(float(v))
            return v

    Checked.__name__ = f"Checked{base.__name__}"
    _CLASSES[kind] = Checked
    return Checked


def make_widget(spec: dict, on_refuse=None, step=None):
    """The widget of one control spec, labelled in the student's language (step: a slider's own, if given)."""
    label, kind = label_of(spec), spec["type"]
    cls = widget_class(kind)
    style = {"description_width": "initial"}
    layout = {"width": "360px"}    # a dict: ipywidgets makes the Layout widget only for the widget that takes it
    # tooltip "": ipywidgets writes the tooltip into the label's title, and None shows there as "null"
    common = dict(spec=spec, on_refuse=on_refuse, value=spec["value"], description=label, tooltip="")
    if kind in ("float", "int"):
        extra = dict(readout_format=".3g") if kind == "float" else {}
        return cls(min=spec["min"], max=spec["max"], step=step or slider_step(spec), continuous_update=True,
                   style=style, layout=layout, **extra, **common)
    if kind == "choice":
        return cls(options=[(display_text(str(o)), o) for o in spec["options"]], style=style, layout=layout,
                   **common)
    if kind == "toggle":
        # width from the label (a French label is longer than the English one; the default width cuts it)
        return cls(indent=False, layout={"width": "auto"}, **common)
    return cls(concise=False, style=style, **common)


def close_tree(w) -> None:
    """Close a widget, its children, and the layout and style widgets that ipywidgets makes for each."""
    for child in getattr(w, "children", ()):
        close_tree(child)
    for part in ("layout", "style"):
        sub = getattr(w, part, None)
        if sub is not None and hasattr(sub, "close"):
            sub.close()
    w.close()


# ---------------------------------------------------------------------------------------------------------------
# The panel
# ---------------------------------------------------------------------------------------------------------------
class ControlPanel:
    """The controls of one figure: a widget per spec, the current values, the last good values, greying, status.

    ``on_change(name, value, from_browser)`` is called for every change a student makes in a widget
    (``from_browser`` True) or code makes to a widget's value, once the value passed ``check_value``;
    ``set_values`` changes widgets without calling it. ``commit()``
    records the values of a frame that rendered; ``roll_back()`` returns to them after a refusal. ``grey(reasons)``
    greys the controls named (the reason in each widget's tooltip and in the status line); ``refuse(message)``
    writes a refusal in the status line, in red; ``clear()`` empties it (or leaves the reasons of greyed controls).
    """

    def __init__(self, specs: dict, *, main: str | None = None, on_change=None, steps: dict | None = None,
                 caption: bool = False):
        import ipywidgets as W

        self.specs, self.main = specs, main
        self.values = {name: check_value(s, s["value"]) for name, s in specs.items()}
        self.disabled: dict = {}        # {name: reason} of the greyed controls
        self.error: str | None = None
        self._on_change, self._quiet = on_change, False
        self._good = dict(self.values)
        self._notes = ""                # the status line's reasons for controls greyed by the last change
        self.widgets = {}
        for name, spec in specs.items():
            w = make_widget(spec, on_refuse=self.refuse, step=(steps or {}).get(name))
            w.observe(self._changed, names="value")
            w.add_class(f"glfx-control-{name}")
            if name == main:
                w.add_class("glfx-main")
            self.widgets[name] = w
        # wraps within the controls' width; tooltip "" keeps ipywidgets from titling it "null"
        self.status = W.HTML(value="", tooltip="", layout={"width": "360px"})
        self.status.add_class("glfx-status")
        self.caption = W.HTML(value="", tooltip="") if caption else None
        extra = [self.caption] if self.caption is not None else []
        self.box = W.VBox(list(self.widgets.values()) + [self.status] + extra, layout=W.Layout(padding="0 0 0 12px"))

    def close(self) -> None:
        """Close every widget of the panel (layouts and styles included) and let go of them, the status and caption
        too: a closed figure, still referenced (IPython's Out history keeps it), holds none of them. The values stay
        readable."""
        if self.box is not None:
            close_tree(self.box)
        self.widgets, self.status, self.caption, self.box = {}, None, None, None

    def _changed(self, change):
        if self._quiet:
            return
        w = change["owner"]
        name = next(n for n, x in self.widgets.items() if x is w)
        self.values[name] = change["new"]
        if self._on_change is not None:
            self._on_change(name, change["new"], bool(getattr(w, "_from_front", False)))

    def check(self, values: dict) -> dict:
        """The values these controls take (check_values): ValueError on an unknown name or a bad value."""
        return check_values(self.specs, values)

    def set_values(self, checked: dict) -> None:
        """Set checked values and their widgets, without on_change (code changed them; the figure renders once)."""
        self._quiet = True
        try:
            for name, v in checked.items():
                self.values[name] = v
                if self.widgets[name].value != v:
                    self.widgets[name].value = v
        finally:
            self._quiet = False

    def commit(self) -> None:
        """The current values rendered: a later refusal rolls back to them."""
        self._good = dict(self.values)

    def roll_back(self) -> set:
        """Back to the values of the last frame rendered; the names that changed."""
        back = {n: v for n, v in self._good.items() if self.values.get(n) != v}
        self.set_values(back)
        return set(back)

    def grey(self, reasons: dict) -> None:
        """Grey out the controls named in {name: reason}, the reason as each one's tooltip; un-grey the others. The
        status line tells the reasons of the controls the last change of the greyed set greyed (all of them the
        first time), until the set changes again."""
        if reasons == self.disabled and self.widgets:
            return
        new = {n: r for n, r in reasons.items() if n not in self.disabled}
        for name, w in self.widgets.items():
            reason = reasons.get(name)
            if w.disabled != (reason is not None):
                w.disabled = reason is not None
            tip = reason or ""               # the label's title: hovering the greyed control's name says why
            if w.tooltip != tip:
                w.tooltip = tip
        self.disabled = dict(reasons)
        by_reason: dict = {}
        for n in (n for n in self.specs if n in new):   # in panel order; one line per reason
            by_reason.setdefault(new[n], []).append(label_of(self.specs[n]))
        self._notes = "<br>".join(
            f"<span style='color:#777'>{html.escape(', '.join(labels))}: {html.escape(r)}</span>"
            for r, labels in by_reason.items())
        if self.error is None:
            self.status.value = self._notes

    def refuse(self, message: str) -> None:
        """A refusal in the status line (in red), with the note that the previous frame stays."""
        self.error = message
        kept = _("{message} (previous frame kept)").format(message=html.escape(message))
        self.status.value = f"<span style='color:#b00'>&#9888; {kept}</span>"

    def clear(self) -> None:
        """No refusal any more: the status line keeps only the reasons of the controls the last change greyed."""
        self.error = None
        if self.status.value != self._notes:
            self.status.value = self._notes
