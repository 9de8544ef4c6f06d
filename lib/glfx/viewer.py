"""The interactive figure: ipywidgets controls beside a viewport that shows a render function's frames.

Route "image" (the default): an ``ipywidgets.Image`` fed JPEG while controls move and a PNG once they rest,
with ipyevents for mouse drags. Route "rfb": jupyter_rfb's RemoteFrameBuffer, kept so both routes can be
measured against each other (bench/ and the browser benchmark). In both, a value change renders at once, in
the kernel, so the last frame always matches the last values; the front end (ipywidgets' message throttle,
jupyter_rfb's frame feedback) drops intermediate values when the kernel is busy, so stale frames never queue.
A static PNG of the current frame stays in the output, for exported HTML and nbval.
"""
from __future__ import annotations

import asyncio
import collections
import math
import os
import threading
import time
import weakref
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from . import flipbook, gpu, transforms as T
from . import viewport as _vp
from .encode import encode_jpeg, encode_png, shown  # noqa: F401 (viewer.encode_jpeg / encode_png stay importable)
from .scene import Camera
from .i18n import _

CONTROL_TYPES = ("float", "int", "choice", "toggle", "color")
ROUTES = ("viewport", "image", "rfb")


# ---------------------------------------------------------------------------------------------------------------
# Control specs: plain dicts, so notebooks can write them inline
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


def _finite_number(name, v):
    return T.finite(v, _("control {name!r}").format(name=name))


def check_spec(spec) -> dict:
    """Validate one control spec; ValueError naming what is wrong and what is valid."""
    if not isinstance(spec, dict):
        raise ValueError(_("a control spec is a dict (see glfx.viewer.slider, choice, toggle, color), got "
                           "{spec!r}").format(
                                         spec=spec))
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
            _finite_number(f"{name}.{key}", spec[key])
        if not spec["min"] < spec["max"]:
            raise ValueError(_("control {name!r} needs min < max, got {min} and {max}").format(
                                 name=name, min=spec['min'], max=spec['max']))
        if not spec["min"] <= spec["value"] <= spec["max"]:
            raise ValueError(_("control {name!r}: value {value} is outside [{min}, {max}]").format(
                                 name=name, value=spec['value'], min=spec['min'], max=spec['max']))
    elif kind == "choice":
        if not spec.get("options"):
            raise ValueError(_("choice control {name!r} needs a non-empty list of options").format(name=name))
        if spec.get("value") not in spec["options"]:
            raise ValueError(_("choice control {name!r}: {value!r} is not one of {options}").format(
                                 name=name, value=spec.get('value'), options=spec['options']))
    elif kind == "color":
        hex_to_rgb(spec.get("value"))
    return spec


def _check_value(spec, v):
    kind, name = spec["type"], spec["name"]
    if kind in ("float", "int"):
        _finite_number(name, v)
        if kind == "int" and not float(v).is_integer():
            raise ValueError(_("control {name!r} refused {v!r}: it takes whole numbers from {min} to {max}").format(
                                 name=name, v=v, min=spec['min'], max=spec['max']))
        if not spec["min"] <= v <= spec["max"]:
            raise ValueError(_("control {name!r} refused {v!r}: valid range is [{min}, {max}]").format(
                                 name=name, v=v, min=spec['min'], max=spec['max']))
        return int(v) if kind == "int" else float(v)
    if kind == "choice":
        if v not in spec["options"]:
            raise ValueError(_("control {name!r} refused {v!r}; valid options: {options}").format(
                                 name=name, v=v, options=spec['options']))
        return v
    if kind == "toggle":
        if not isinstance(v, (bool, np.bool_)):
            raise ValueError(_("toggle {name!r} needs True or False, got {v!r}").format(name=name, v=v))
        return bool(v)
    hex_to_rgb(v)
    return v


_SLIDERS = {}


class _EchoGuard:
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


def _refusal(description, kind, v) -> str | None:
    """Why a slider refuses v (NaN and infinities; non-integers on an integer slider), or None."""
    if not math.isfinite(float(v)):
        return _("control {description!r} refused {value!r}: the value must be a finite number").format(
            description=description, value=v)
    if kind == "int" and not float(v).is_integer():
        return _("control {description!r} refused {value!r}: it takes whole numbers").format(
            description=description, value=v)
    return None


def _finite_slider(kind):
    """FloatSlider/IntSlider that refuses NaN and infinities instead of clamping them to the range."""
    if kind not in _SLIDERS:
        import ipywidgets as W
        from traitlets import Int, TraitError, validate

        base = W.FloatSlider if kind == "float" else W.IntSlider

        class Finite(_EchoGuard, base):
            if kind == "int":   # IntSlider's CInt would cast 2.7 to 2 without a word: refuse non-integers
                value = Int(0, help="Int value").tag(sync=True)

            def __init__(self, *args, on_refuse=None, **kwargs):
                self._on_refuse = on_refuse
                self._from_front = False
                self._kernel_values = collections.deque(maxlen=4096)
                super().__init__(*args, **kwargs)

            @validate("value")
            def _validate_value(self, proposal):
                v = proposal["value"]
                msg = _refusal(self.description, kind, v)
                if msg is not None:
                    if getattr(self, "_on_refuse", None):
                        self._on_refuse(msg)
                    raise TraitError(msg)
                v = super()._validate_value(proposal)
                if not getattr(self, "_from_front", True):
                    self._kernel_values.append(float(v))
                return v

        Finite.__name__ = f"Finite{base.__name__}"
        _SLIDERS[kind] = Finite
    return _SLIDERS[kind]


def display_text(text: str) -> str:
    """A control's label, an option's label or a figure's title as the student reads it (the catalogue's language)."""
    return _(text)


def _widget(spec, on_refuse=None):
    import ipywidgets as W

    label = display_text(spec.get("label") or spec["name"].replace("_", " "))
    kind = spec["type"]
    style = {"description_width": "initial"}
    layout = {"width": "360px"}    # a dict: ipywidgets makes the Layout widget only for the widget that takes it
    if kind == "float":
        step = spec.get("step") or (spec["max"] - spec["min"]) / 100
        return _finite_slider("float")(value=spec["value"], min=spec["min"], max=spec["max"], step=step,
                                       description=label, continuous_update=True, readout_format=".3g",
                                       style=style, layout=layout, on_refuse=on_refuse)
    if kind == "int":
        return _finite_slider("int")(value=spec["value"], min=spec["min"], max=spec["max"],
                                     step=spec.get("step") or 1, description=label, continuous_update=True,
                                     style=style, layout=layout, on_refuse=on_refuse)
    if kind == "choice":
        return W.Dropdown(options=[(display_text(str(o)), o) for o in spec["options"]], value=spec["value"],
                          description=label, style=style,
                          layout=layout)
    if kind == "toggle":
        # width from the label (a French label is longer than the English one; the default width cuts it)
        return W.Checkbox(value=spec["value"], description=label, indent=False, layout={"width": "auto"})
    return W.ColorPicker(value=spec["value"], description=label, concise=False, style=style)


# ---------------------------------------------------------------------------------------------------------------
# Encoding
# ---------------------------------------------------------------------------------------------------------------
def _check_frame(frame) -> np.ndarray:
    f = np.asarray(frame)
    if f.dtype != np.uint8 or f.ndim != 3 or f.shape[2] not in (3, 4):
        raise ValueError(_("a render function must return an (H, W, 3 or 4) uint8 image, got {dtype} "
                           "{shape}").format(
                                         dtype=f.dtype, shape=f.shape))
    if f.shape[2] == 3:
        f = np.dstack([f, np.full(f.shape[:2], 255, np.uint8)])
    return f


# ---------------------------------------------------------------------------------------------------------------
# The figure
# ---------------------------------------------------------------------------------------------------------------
@dataclass
class _Orbit:
    azimuth: float
    elevation: float
    distance: float
    target: tuple


class Custom:
    """A figure object made from a render function and its control specs (exercises write their own render)."""

    def __init__(self, render, controls, *, camera=None, title: str | None = None, main: str | None = None):
        if not callable(render):
            raise ValueError(_("render must be a function that returns an image"))
        self._render, self._controls = render, list(controls)
        self.camera, self.title, self.main = camera, title, main

    def controls(self) -> list:
        """The control specs."""
        return list(self._controls)

    def render(self, **values):
        """The frame for these values."""
        return self._render(**values)

    def close(self) -> None:
        """Nothing to release: the render function's owner keeps its GL objects."""


def figure_object(figure, controls=None, *, camera=None, title=None, main=None):
    """The figure protocol object behind ``Figure(...)``: a chapter figure as it is, or a render function wrapped."""
    if controls is not None:
        return Custom(figure, controls, camera=camera, title=title, main=main)
    if not (callable(getattr(figure, "render", None)) and callable(getattr(figure, "controls", None))):
        if callable(figure):
            raise ValueError(_("Figure(render, controls): a render function needs its list of control specs"))
        raise ValueError(_("Figure takes a figure object (with controls() and render(**values)) or a render "
                           "function and its controls, got {figure!r}").format(figure=figure))
    return figure


def disabled_controls(source, specs, values) -> dict:
    """The controls that these values make irrelevant, each with the reason: the figure object's optional
    disabled(**values), checked. It returns a mapping {control name: reason} (a sentence in the student's language)
    or, from older figure objects, a set of names (no reason: "")."""
    fn = getattr(source, "disabled", None)
    if not callable(fn):
        return {}
    names = fn(**values)
    if isinstance(names, Mapping):
        if not all(isinstance(n, str) and isinstance(r, str) for n, r in names.items()):
            raise ValueError(_("disabled(**values) must map control names to reasons (strings), "
                               "got {names!r}").format(names=names))
        reasons = dict(names)
    elif isinstance(names, (set, frozenset, list, tuple)) and all(isinstance(n, str) for n in names):
        reasons = dict.fromkeys(names, "")
    else:
        raise ValueError(_("disabled(**values) must return a set of control names, got {names!r}").format(
            names=names))
    unknown = sorted(set(reasons) - set(specs))
    if unknown:
        raise ValueError(_("disabled(**values) named {unknown}, which are not controls; controls: "
                           "{controls}").format(
            unknown=', '.join(map(repr, unknown)), controls=', '.join(specs)))
    return reasons


def _specs(controls) -> dict:
    specs = {}
    for spec in controls:
        spec = check_spec(spec)
        if spec["name"] in specs:
            raise ValueError(_("two controls are named {name!r}").format(name=spec['name']))
        specs[spec["name"]] = spec
    return specs


def _check_gl_thread(what: str) -> None:
    owner = gpu.owner_thread()
    if owner is not None and owner is not threading.current_thread():
        raise RuntimeError(
            _("{what} must be made on the thread that owns the OpenGL context ({name}), not on {name2}: make "
              "figures in a notebook cell; set()/orbit() may then be called from any thread").format(
                what=what, name=owner.name, name2=threading.current_thread().name))


def _close_tree(w) -> None:
    """Close a widget, its children, and the layout and style widgets that ipywidgets makes for each."""
    for child in getattr(w, "children", ()):
        _close_tree(child)
    for part in ("layout", "style"):
        sub = getattr(w, part, None)
        if sub is not None and hasattr(sub, "close"):
            sub.close()
    w.close()


# Live figures by the notebook cell that made them and by their figure object: a cell run again, or a new figure of
# the same object, closes the old figure (weak references: a figure nobody holds is not kept alive here).
_BY_CELL: dict = {}
_BY_SOURCE: dict = {}
_cell_counter = {"parent": None, "n": 0}


def _cell_key():
    """(cell, n): the n-th figure made by the notebook cell being executed, or None outside a kernel."""
    try:
        from IPython import get_ipython
    except ImportError:
        return None
    ip = get_ipython()
    kernel = getattr(ip, "kernel", None)
    try:
        parent = kernel.get_parent() if kernel is not None else None
    except Exception:  # older or other kernels
        parent = None
    if not parent:
        return None
    cell = (parent.get("metadata") or {}).get("cellId")      # JupyterLab sends it; nbclient sends the code only
    if cell is None:
        code = (parent.get("content") or {}).get("code")
        if code is None:
            return None
        cell = hash(code)
    msg_id = (parent.get("header") or {}).get("msg_id")
    if _cell_counter["parent"] != msg_id:
        _cell_counter.update(parent=msg_id, n=0)
    _cell_counter["n"] += 1
    return cell, _cell_counter["n"]


def _replace_previous(fig) -> None:
    old_figs = []
    key = _cell_key()
    fig._cell = key
    if key is not None:
        old_figs.append(_BY_CELL.get(key))
        _BY_CELL[key] = weakref.ref(fig)
    old_figs.append(_BY_SOURCE.get(id(fig.source)))
    _BY_SOURCE[id(fig.source)] = weakref.ref(fig)
    for ref in old_figs:
        old = ref() if ref is not None else None
        if old is not None and old is not fig and not old.closed:
            old.close(source=old._owns_source and old.source is not fig.source)


def _forget(fig) -> None:
    for table, key in ((_BY_CELL, fig._cell), (_BY_SOURCE, id(fig.source))):
        ref = table.get(key)
        if ref is not None and ref() is fig:
            del table[key]


class Figure:
    """An interactive figure: a figure object's render(**values) -> image, redrawn whenever a control or the camera moves.

    ``Figure(obj)`` takes a chapter's figure object: ``obj.controls()`` gives the control specs, ``obj.render(**values)``
    the frame (with ``camera=`` where ``obj.camera`` is set), and ``obj.title`` / ``obj.main`` the title and the main
    control; an optional ``obj.caption()`` returns HTML shown under the controls after every frame (passes, counts);
    an optional ``obj.disabled(**values)`` returns the controls those values make irrelevant (fog start and end
    under GL_EXP), each with the reason ({name: reason}; a set of names is accepted too): they are greyed out after
    every change, the reason in their tooltip, and ``fig.disabled`` holds their names.
    ``Figure(render, controls, camera=..., title=..., main=...)`` wraps a render function (exercises).

    A figure owns its widgets and, unless told otherwise, its figure object: ``close()`` (or ``with``) releases both.
    A figure made again by the same notebook cell, or a new figure of the same figure object, closes the old one,
    so re-running cells does not pile up widgets and OpenGL objects.

    Threads: OpenGL lives on the thread that made the context (the notebook's main thread). ``set``, ``orbit`` and
    ``refresh`` may be called from any thread: off that thread they hand the render to it and wait for the frame
    (``timeout`` seconds), or raise when no running event loop can take it.
    """

    timeout = 10.0

    def __init__(self, figure, controls=None, *, camera=None, route: str = "viewport", quality: int = 85,
                 settle: float = 0.3, title: str | None = None, main: str | None = None, cache: bool = True):
        if route not in ROUTES:
            raise ValueError(_("unknown viewer route {route!r}; valid routes: {value}").format(
                                 route=route, value=', '.join(ROUTES)))
        _check_gl_thread(_("a glfx figure"))
        self.source = figure_object(figure, controls, camera=camera, title=title, main=main)
        self._owns_source = controls is None
        self.specs = _specs(self.source.controls())
        main = main if main is not None else getattr(self.source, "main", None)
        if main is not None and main not in self.specs:
            raise ValueError(_("main={main!r} is not a control; controls: {value}").format(
                                 main=main, value=', '.join(self.specs)))
        sweepable = [n for n, sp in self.specs.items() if sp["type"] in ("float", "int")] or list(self.specs)
        self.main = main or (sweepable[0] if sweepable else None)
        self.title = title if title is not None else getattr(self.source, "title", None)
        self.render_fn = self.source.render
        self.route = route
        self.quality = int(quality)
        self.settle = float(settle)
        self.values = {name: _check_value(s, s["value"]) for name, s in self.specs.items()}
        self.camera = camera if camera is not None else getattr(self.source, "camera", None)
        self._orbit = self._orbit_from(self.camera) if self.camera is not None else None
        self.frames_rendered = 0
        self.disabled: frozenset = frozenset()   # controls the current values make irrelevant (greyed out)
        self.error: str | None = None
        self.closed = False
        self._reverting = False
        self._holding = False
        self._settle_handle = None
        self._last_moved = -1e9          # when a control last moved (drafting, see _render_and_show)
        self._drag = None
        self._events = None
        # The course's JupyterLab settings send widget messages to the main shell (the GL thread). Where comms go over
        # kernel subshells (JupyterLab 4.6's default with ipykernel 7, or a student's choice), they arrive on another
        # thread, where GL calls silently do nothing: such updates are handed to the GL thread's loop, one at a time.
        self._gl_thread = threading.current_thread()
        self._gl_loop = _running_loop()
        self._handoff = None
        self._handoff_lock = threading.Lock()
        # the viewport route's frame cache of the main control (see glfx.viewport)
        self._gen, self._sent, self._sent_bytes, self._stale = 0, set(), 0, False
        self._ready, self._fill_handle, self._fill_task = False, None, None
        self.cache = bool(cache)       # False: the viewport route without the main control's frames (measuring)
        self.cache_stats: dict = {}    # the last fill: seconds to the first frames and to the whole range, bytes
        self._build_widgets()
        _replace_previous(self)

    def _build_widgets(self):
        import ipywidgets as W

        self.controls = {}
        for name, spec in self.specs.items():
            w = _widget(spec, on_refuse=self._refuse)
            w.observe(self._on_change, names="value")
            w.add_class(f"glfx-control-{name}")
            if name == self.main:
                w.add_class("glfx-main")
            self.controls[name] = w
        self.status = W.HTML(value="")
        # optional part of the protocol: caption() -> HTML shown under the controls, refreshed after every frame
        self.caption = W.HTML(value="") if callable(getattr(self.source, "caption", None)) else None
        self._good = (dict(self.values), self.camera)
        self.frame = self._render_now()
        if self.frame is None:
            raise ValueError(_("the figure's first frame failed: {error}").format(error=self.error))
        if self.route == "viewport":
            self.view = self._make_viewport()
        elif self.route == "image":
            h, w = self.frame.shape[:2]
            self.view = W.Image(value=encode_png(self.frame), format="png",
                                layout=W.Layout(width=f"{w}px", height=f"{h}px"))
            if self.camera is not None:
                self._attach_mouse()
        else:
            self.view = _make_rfb(self)
        header = [W.HTML(f"<b>{display_text(self.title)}</b>")] if self.title else []
        extra = [self.caption] if self.caption is not None else []
        panel = W.VBox(list(self.controls.values()) + [self.status] + extra, layout=W.Layout(padding="0 0 0 12px"))
        self.widget = W.VBox(header + [W.HBox([self.view, panel])])
        self.widget.add_class("glfx-figure")

    # -- public API -----------------------------------------------------------------
    def set(self, **values) -> np.ndarray:
        """Set several controls at once (one render); ValueError on an unknown name or a bad value.

        A disabled control (one the other values make irrelevant, see ``disabled``) may still be set: its value is
        kept, as OpenGL keeps GL_FOG_START under GL_EXP, and matters again once the control is enabled.
        """
        self._check_open()
        checked = {}
        for name, v in values.items():
            if name not in self.specs:
                raise ValueError(_("no control named {name!r}; controls: {value}").format(
                                     name=name, value=', '.join(self.specs)))
            checked[name] = _check_value(self.specs[name], v)
        return self._from_any_thread(self._apply_values, checked)

    def orbit(self, d_azimuth: float = 0.0, d_elevation: float = 0.0) -> np.ndarray:
        """Turn the camera about its target by some degrees, as a mouse drag does."""
        self._check_open()
        if self._orbit is None:
            raise ValueError(_("this figure has no camera to orbit (pass camera=... to Figure)"))
        da = float(_finite_number("d_azimuth", d_azimuth))
        de = float(_finite_number("d_elevation", d_elevation))
        return self._from_any_thread(self._turn, da, de, False)

    def refresh(self) -> np.ndarray:
        """Render again with the current values."""
        self._check_open()
        return self._from_any_thread(self._render_and_show, False)

    def render_direct(self, **values) -> np.ndarray:
        """What the render function gives for these values (the current ones by default), bypassing the widgets."""
        self._check_open()
        return _check_frame(self.render_fn(**self._kwargs({**self.values, **values})))

    def sweep(self, n: int = 24) -> list:
        """[(value, frame), ...] over the main control's range (all options of a choice), other values as now."""
        if self.main is None:
            return [(None, self.frame)]
        spec = self.specs[self.main]
        if spec["type"] == "float":
            values = [float(v) for v in np.linspace(spec["min"], spec["max"], n)]
        elif spec["type"] == "int":
            values = sorted({int(round(v)) for v in np.linspace(spec["min"], spec["max"], n)})
        elif spec["type"] == "choice":
            values = list(spec["options"])
        elif spec["type"] == "toggle":
            values = [False, True]
        else:
            values = [spec["value"]]
        return [(v, self.render_direct(**{self.main: v})) for v in values]

    def close(self, *, source: bool | None = None) -> None:
        """Release the figure's widgets and (if it owns it) its figure object's OpenGL objects; idempotent."""
        if self.closed:
            return
        self.closed = True
        self._gen += 1                      # a fill still running stops at its next frame
        for handle in (self._settle_handle, self._fill_handle):
            if handle is not None:
                handle.cancel()
        self._settle_handle = self._fill_handle = None
        for w in [self.widget, self._events]:
            if w is not None:
                _close_tree(w)
        owns = self._owns_source if source is None else source
        if owns and callable(getattr(self.source, "close", None)):
            self.source.close()
        _forget(self)
        # IPython's output history (Out, _) keeps every figure a cell showed: a closed one holds nothing large
        self.source = self.render_fn = self._events = self.frame = None
        self.controls, self.view, self.widget = {}, None, None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- internals ------------------------------------------------------------------
    def _check_open(self):
        if self.closed:
            raise ValueError(_("this figure was closed (a newer figure replaced it, or close() was called); run its "
                               "cell again to get a live one"))

    def _on_gl_thread(self) -> bool:
        return threading.current_thread() is self._gl_thread

    def _loop_alive(self) -> bool:
        loop = self._gl_loop
        return loop is not None and not loop.is_closed() and loop.is_running()

    def _from_any_thread(self, fn, *args):
        """Run fn(*args) on the GL thread and return the frame; raise ValueError with the render's refusal."""
        if self._on_gl_thread():
            fn(*args)
        elif self._loop_alive():
            done, box = threading.Event(), {}

            def job():
                try:
                    fn(*args)
                except BaseException as exc:  # handed back to the caller's thread
                    box["exc"] = exc
                finally:
                    done.set()

            self._gl_loop.call_soon_threadsafe(job)
            if not done.wait(self.timeout):
                raise TimeoutError(
                    _("the OpenGL thread ({name}) did not render within {timeout:g} s: it is busy (a cell still "
                      "running, or waiting for this thread?). Let the cell finish, or raise Figure.timeout").format(
                        name=self._gl_thread.name, timeout=self.timeout))
            if "exc" in box:
                raise box["exc"]
        else:
            raise RuntimeError(
                _("glfx renders on the thread that owns the OpenGL context ({name}); this is {name2}, and no "
                  "running event loop on the OpenGL thread can take the render. Call set/orbit from the OpenGL "
                  "thread, or run the figure under a running event loop (a Jupyter kernel has one).").format(
                    name=self._gl_thread.name, name2=threading.current_thread().name))
        if self.error:
            raise ValueError(self.error)
        return self.frame

    def _apply_values(self, checked):
        self._holding = True
        try:
            for name, v in checked.items():
                self.controls[name].value = v
                self.values[name] = v
            if set(checked) - {self.main}:
                self._invalidate_cache()
        finally:
            self._holding = False
        self._render_and_show(False)

    def _sync_disabled(self):
        """Grey out the controls the current values make irrelevant (the figure object's optional disabled())."""
        reasons = disabled_controls(self.source, self.specs, self._kwargs(self.values, camera=False))
        self.disabled = frozenset(reasons)
        for name, w in self.controls.items():
            if w.disabled != (name in reasons):
                w.disabled = name in reasons
            tip = reasons.get(name) or None           # why it is greyed, shown when the pointer rests on it
            if w.tooltip != tip:
                w.tooltip = tip

    def _turn_camera(self, d_azimuth, d_elevation):
        o = self._orbit
        o.azimuth = (o.azimuth + d_azimuth) % 360
        o.elevation = float(np.clip(o.elevation + d_elevation, -89.0, 89.0))
        self.camera = self._camera_from(o)
        self._invalidate_cache()

    def _turn(self, d_azimuth, d_elevation, lossy):
        self._turn_camera(d_azimuth, d_elevation)
        self._render_and_show(lossy)

    def _kwargs(self, values, camera=True):
        kw = {}
        for name, v in values.items():
            kw[name] = hex_to_rgb(v) if self.specs[name]["type"] == "color" else v
        if camera and self.camera is not None:
            kw["camera"] = self.camera
        return kw

    def _render_now(self, draft: bool = False):
        """Render the current values; draft=True asks a figure with set_draft() for its quick single-sample frame."""
        set_draft = getattr(self.source, "set_draft", None) if draft else None
        try:
            if set_draft is not None:
                set_draft(True)
            try:
                frame = _check_frame(self.render_fn(**self._kwargs(self.values)))
            finally:
                if set_draft is not None:
                    set_draft(False)
            self._sync_disabled()
        except Exception as exc:  # a bad value must not kill the kernel nor blank the figure
            message = str(exc) if isinstance(exc, ValueError) else f"{type(exc).__name__}: {exc}"
            self._roll_back()
            self._refuse(message)
            return None
        self.error = None
        self.status.value = ""
        self.frames_rendered += 1
        self._good = (dict(self.values), self.camera)
        if self.caption is not None:
            self.caption.value = self.source.caption()
        return frame

    def _roll_back(self):
        """Back to the values (and camera) of the last frame rendered, so one refusal does not poison later changes."""
        values, camera = self._good
        self._reverting = True
        try:
            for name, v in values.items():
                if self.values.get(name) != v:
                    self.values[name] = v
                    if name in getattr(self, "controls", {}):
                        self.controls[name].value = v
        finally:
            self._reverting = False
        if camera is not self.camera and camera is not None:
            self.camera = camera
            self._orbit = self._orbit_from(camera)
        self._invalidate_cache()

    def _refuse(self, message: str) -> None:
        self.error = message
        kept = _("{message} (previous frame kept)").format(message=_html(message))
        self.status.value = f"<span style='color:#b00'>&#9888; {kept}</span>"

    def _on_change(self, change):
        if self._reverting or self._holding or self.closed:
            return
        name = next(n for n, w in self.controls.items() if w is change["owner"])
        try:
            v = _check_value(self.specs[name], change["new"])
        except ValueError as exc:
            self._refuse(str(exc))
            self._reverting = True
            try:
                change["owner"].value = change["old"]
            finally:
                self._reverting = False
            return
        self.values[name] = v
        if name != self.main:
            self._invalidate_cache()
        self._update(lossy=True)

    def _update(self, lossy: bool):
        """A widget-driven change: render now on the GL thread, or hand it over without waiting (widget threads)."""
        if not self._on_gl_thread() and self._loop_alive():
            # the render happens on the GL thread with the values as they are then, so the last frame matches
            # the last values; while one hand-off is pending, later changes ride on it
            with self._handoff_lock:
                pending = self._handoff is not None
                self._handoff = lossy if not pending else (self._handoff and lossy)
            if not pending:
                self._gl_loop.call_soon_threadsafe(self._run_handoff)
            return
        self._render_and_show(lossy)

    def _render_and_show(self, lossy: bool):
        if self.closed:
            return
        if lossy and self._cached_in_browser():
            # the browser paints this step of the main control from its cache: the exact frame follows at rest
            try:
                self._sync_disabled()
            except ValueError:
                pass                 # the render at rest reports it, and rolls back
            self._stale = True
            self._arm_settle()
            return
        moving = lossy and self.route != "rfb" and _running_loop() is not None and self.settle > 0
        # a drag: changes closer together than the settle time; the first change of a burst (or one set from
        # code) is drawn in full, so fig.frame is then what render_direct() gives
        now = time.monotonic()
        draft = moving and now - self._last_moved < self.settle
        self._last_moved = now if moving else self._last_moved
        frame = self._render_now(draft=draft)
        if frame is None:
            return
        self.frame, self._stale = frame, False
        if self.route == "rfb":
            self.view.request_draw()
            return
        if moving:
            self._publish(frame, lossy=True)
            # a drafted (single-sample) frame is drawn again, antialiased, when the controls rest
            self._stale = draft and hasattr(self.source, "set_draft")
            self._arm_settle()
        else:
            self._send_lossless()
            self._schedule_fill()

    def _publish(self, frame, lossy: bool):
        """Send a frame to the viewport: JPEG while a control moves, lossless PNG at rest; opaque RGB either way."""
        data = encode_jpeg(frame, self.quality) if lossy else encode_png(frame)
        fmt = "jpeg" if lossy else "png"
        if self.route == "viewport":
            with self.view.hold_sync():
                self.view.frame_format = fmt
                self.view.frame = data
                self.view.frame_key = [self._gen, self._main_index()]
                self.view.frame_seq += 1
        else:
            self.view.format = fmt
            self.view.value = data

    def _arm_settle(self):
        loop = _running_loop()
        if loop is None or self.settle <= 0:
            self._settle_now()
            return
        if self._settle_handle is not None:
            self._settle_handle.cancel()
        self._settle_handle = loop.call_later(self.settle, self._settle_now)

    def _settle_now(self):
        """The controls rest: render what the cache stood in for, send the lossless frame, refill the cache."""
        self._settle_handle = None
        if self.closed:
            return
        if self._stale:
            frame = self._render_now()
            if frame is None:
                return
            self.frame, self._stale = frame, False
        self._send_lossless()
        self._schedule_fill()

    def _run_handoff(self):
        with self._handoff_lock:
            lossy, self._handoff = self._handoff, None
        if lossy is not None:
            self._update(lossy)

    def _send_lossless(self):
        self._settle_handle = None
        if self.closed:
            return
        self._publish(self.frame, lossy=False)

    # -- the viewport route's frame cache (glfx.viewport) ------------------------------
    def _make_viewport(self):
        h, w = self.frame.shape[:2]
        self._grid = _vp.grid_for(self.specs[self.main], self.controls[self.main]) if self.main else None
        if self.cache and self._grid is not None and self._grid["every"] > 1:
            # step = grid: every position the main slider can reach is a frame the browser holds
            widget = self.controls[self.main]
            widget.step = _vp.grid_step(self.specs[self.main], widget.step)
            self._grid = _vp.grid_for(self.specs[self.main], widget)
        view = _vp.Viewport(width=w, height=h, frame=encode_png(self.frame), frame_format="png",
                            frame_key=[0, self._main_index()], grid=self._grid or {},
                            main=self.controls[self.main] if self._grid else None, orbit=self.camera is not None)
        view.on_msg(self._on_view_msg)
        return view

    def _main_index(self) -> int:
        if getattr(self, "_grid", None) is None:
            return -1
        return _vp.index_of(self._grid, self.specs[self.main], self.values[self.main])

    def _cached_in_browser(self) -> bool:
        return self.route == "viewport" and self._main_index() in self._sent

    def _invalidate_cache(self):
        """Anything but the main control changed: the cached frames are stale (a new generation)."""
        self._gen += 1
        self._sent, self._sent_bytes = set(), 0

    def _on_gl(self, fn, *args):
        if self._on_gl_thread():
            fn(*args)
        elif self._loop_alive():
            self._gl_loop.call_soon_threadsafe(fn, *args)

    def _on_view_msg(self, _widget, content, _buffers):
        kind = content.get("kind")
        if kind == "ready":
            self._ready = True
            self._on_gl(self._schedule_fill)
        elif kind == "drag" and self._orbit is not None:
            self._drag_by(-0.5 * float(content.get("dx", 0)), 0.5 * float(content.get("dy", 0)))
        elif kind == "release":
            self._on_gl(self._settle_now)

    def _schedule_fill(self, delay: float = 0.0):
        """Pre-render the main control's range in the background on the GL thread (nearest the current value first)."""
        if self.route != "viewport" or not (self.cache and self._ready) or self._grid is None or self.closed \
                or not self._loop_alive():
            return
        if self._fill_handle is not None:
            self._fill_handle.cancel()
        self._fill_handle = self._gl_loop.call_later(delay, self._start_fill)

    def _start_fill(self):
        self._fill_handle = None
        task = self._fill_task
        if task is not None and not task.done() and getattr(task, "glfx_gen", None) == self._gen:
            return
        self._fill_task = self._gl_loop.create_task(self._fill(self._gen))
        self._fill_task.glfx_gen = self._gen

    async def _fill(self, gen: int):
        grid, spec = self._grid, self.specs[self.main]
        order = [i for i in _vp.fill_order(grid, self._main_index()) if i not in self._sent]
        quality, batch, size = None, [], 2
        t0 = time.perf_counter()
        self.cache_stats = {"gen": gen, "t0": t0, "first_s": None, "full_s": None, "frames": 0, "bytes": 0}
        for i in order:
            if self.closed or gen != self._gen:
                return
            try:
                frame = self.render_direct(**{self.main: _vp.value_at(grid, spec, i)})
            except Exception:  # a refused combination: that step stays a round trip
                continue
            if quality is None:    # fit the whole range in the browser's budget
                quality = _vp.cache_quality(len(encode_jpeg(frame, self.quality)) * len(order), self.quality)
            data = encode_jpeg(frame, quality)
            if self._sent_bytes + sum(len(d) for _, d in batch) + len(data) > _vp.CACHE_BUDGET:
                break
            batch.append((i, data))
            if len(batch) >= size:
                self._send_frames(gen, batch)
                batch, size = [], 8
            await asyncio.sleep(0)   # widget messages and interactive renders go first: they wait one frame at most
        self._send_frames(gen, batch)
        if gen == self._gen and self.cache_stats.get("gen") == gen:
            self.cache_stats["full_s"] = time.perf_counter() - t0

    def _send_frames(self, gen, batch):
        if not batch or gen != self._gen or self.closed:
            return
        self.view.send({"kind": "frames", "gen": gen, "indexes": [i for i, _ in batch]},
                       buffers=[d for _, d in batch])
        self._sent.update(i for i, _ in batch)
        self._sent_bytes += sum(len(d) for _, d in batch)
        st = self.cache_stats
        if st.get("gen") == gen:
            t = time.perf_counter() - st.setdefault("t0", time.perf_counter())
            st["first_s"] = t if st["first_s"] is None else st["first_s"]
            st.update(frames=len(self._sent), bytes=self._sent_bytes, last_s=t)

    def _orbit_from(self, camera):
        eye, tgt = np.asarray(camera.eye, float), np.asarray(camera.target, float)
        d = eye - tgt
        dist = float(np.linalg.norm(d))
        return _Orbit(math.degrees(math.atan2(d[0], d[2])), math.degrees(math.asin(d[1] / dist)), dist, tuple(tgt))

    def _camera_from(self, o):
        base = self.camera
        return Camera.orbit(o.azimuth, o.elevation, o.distance, o.target, up=base.up, fovy=base.fovy,
                            near=base.near, far=base.far)

    def _attach_mouse(self):
        from ipyevents import Event

        ev = Event(source=self.view, watched_events=["mousedown", "mouseup", "mousemove", "mouseleave"],
                   prevent_default_action=True, throttle_or_debounce="throttle", wait=15)
        ev.on_dom_event(self._on_mouse)
        self._events = ev

    def _on_mouse(self, event):
        if self.closed:
            return
        kind = event.get("type")
        x, y = event.get("clientX", 0), event.get("clientY", 0)
        if kind == "mousedown":
            self._drag = (x, y)
        elif kind in ("mouseup", "mouseleave"):
            if self._drag is not None:
                self._drag = None
                self._send_lossless() if self.route == "image" else None
        elif kind == "mousemove" and self._drag is not None and event.get("buttons", 1):
            dx, dy = x - self._drag[0], y - self._drag[1]
            self._drag = (x, y)
            self._drag_by(-0.5 * dx, 0.5 * dy)

    def _drag_by(self, d_azimuth, d_elevation):
        """A mouse drag (on a widget thread, maybe): turn now on the GL thread, or hand over without waiting."""
        self._turn_camera(d_azimuth, d_elevation)
        self._update(lossy=True)

    def _repr_mimebundle_(self, **kwargs):
        if self.closed:
            return {"text/plain": f"<glfx figure, closed: {', '.join(self.specs) or 'no controls'}>"}
        data = dict(self.widget._repr_mimebundle_(**kwargs) or {})
        data["image/png"] = encode_png(self.frame)
        if os.environ.get("GLFX_FLIPBOOK"):
            # Slide decks (make slides): a precomputed sweep of the main control, pure HTML + JS, no kernel.
            data["text/html"] = flipbook.html(self)
        data["text/plain"] = f"<glfx figure: {', '.join(self.specs) or 'no controls'}>"
        return data


def _html(text: str) -> str:
    import html

    return html.escape(text)


def _running_loop():
    try:
        return asyncio.get_running_loop()
    except RuntimeError:
        return None


def _make_rfb(fig: Figure):
    from jupyter_rfb import RemoteFrameBuffer

    class _FigureRFB(RemoteFrameBuffer):
        def get_frame(self):
            return shown(fig.frame)

        def handle_event(self, event):
            kind = event.get("event_type")
            if fig._orbit is None:
                return
            if kind == "pointer_down":
                fig._drag = (event["x"], event["y"])
            elif kind == "pointer_up":
                fig._drag = None
            elif kind == "pointer_move" and fig._drag is not None:
                dx, dy = event["x"] - fig._drag[0], event["y"] - fig._drag[1]
                fig._drag = (event["x"], event["y"])
                fig._drag_by(-0.5 * dx, 0.5 * dy)

    h, w = fig.frame.shape[:2]
    view = _FigureRFB(css_width=f"{w}px", css_height=f"{h}px", resizable=False, quality=fig.quality)
    view.request_draw()
    return view
