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
from dataclasses import dataclass

import numpy as np

from . import flipbook, transforms as T
from .encode import encode_jpeg, encode_png  # noqa: F401 (viewer.encode_jpeg / encode_png stay importable)

CONTROL_TYPES = ("float", "int", "choice", "toggle", "color")
ROUTES = ("image", "rfb")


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
        raise ValueError(f"a colour must be '#rrggbb', got {value!r}")
    return tuple(int(v[i:i + 2], 16) / 255 for i in (0, 2, 4))


def _finite_number(name, v):
    return T.finite(v, f"control {name!r}")


def check_spec(spec) -> dict:
    """Validate one control spec; ValueError naming what is wrong and what is valid."""
    if not isinstance(spec, dict):
        raise ValueError(f"a control spec is a dict (see glfx.viewer.slider, choice, toggle, color), got {spec!r}")
    kind = spec.get("type")
    if kind not in CONTROL_TYPES:
        raise ValueError(f"unknown control type {kind!r}; valid types: {', '.join(CONTROL_TYPES)}")
    name = spec.get("name")
    if not isinstance(name, str) or not name.isidentifier():
        raise ValueError(f"a control needs a name that is a Python identifier, got {name!r}")
    spec = dict(spec)
    if kind in ("float", "int"):
        for key in ("min", "max", "value"):
            if key not in spec:
                raise ValueError(f"{kind} control {name!r} needs {key!r}")
            _finite_number(f"{name}.{key}", spec[key])
        if not spec["min"] < spec["max"]:
            raise ValueError(f"control {name!r} needs min < max, got {spec['min']} and {spec['max']}")
        if not spec["min"] <= spec["value"] <= spec["max"]:
            raise ValueError(f"control {name!r}: value {spec['value']} is outside [{spec['min']}, {spec['max']}]")
    elif kind == "choice":
        if not spec.get("options"):
            raise ValueError(f"choice control {name!r} needs a non-empty list of options")
        if spec.get("value") not in spec["options"]:
            raise ValueError(f"choice control {name!r}: {spec.get('value')!r} is not one of {spec['options']}")
    elif kind == "color":
        hex_to_rgb(spec.get("value"))
    return spec


def _check_value(spec, v):
    kind, name = spec["type"], spec["name"]
    if kind in ("float", "int"):
        _finite_number(name, v)
        if not spec["min"] <= v <= spec["max"]:
            raise ValueError(f"control {name!r} refused {v!r}: valid range is [{spec['min']}, {spec['max']}]")
        return int(v) if kind == "int" else float(v)
    if kind == "choice":
        if v not in spec["options"]:
            raise ValueError(f"control {name!r} refused {v!r}; valid options: {spec['options']}")
        return v
    if kind == "toggle":
        if not isinstance(v, (bool, np.bool_)):
            raise ValueError(f"toggle {name!r} needs True or False, got {v!r}")
        return bool(v)
    hex_to_rgb(v)
    return v


_SLIDERS = {}


def _finite_slider(kind):
    """FloatSlider/IntSlider that refuses NaN and infinities instead of clamping them to the range."""
    if kind not in _SLIDERS:
        import ipywidgets as W
        from traitlets import TraitError, validate

        base = W.FloatSlider if kind == "float" else W.IntSlider

        class Finite(base):
            def __init__(self, *args, on_refuse=None, **kwargs):
                self._on_refuse = on_refuse
                self._from_front = False
                self._kernel_values = collections.deque(maxlen=4096)
                super().__init__(*args, **kwargs)

            @validate("value")
            def _validate_value(self, proposal):
                v = proposal["value"]
                if not math.isfinite(float(v)):
                    msg = f"control {self.description!r} refused {v!r}: the value must be a finite number"
                    if getattr(self, "_on_refuse", None):
                        self._on_refuse(msg)
                    raise TraitError(msg)
                v = super()._validate_value(proposal)
                if not getattr(self, "_from_front", True):
                    self._kernel_values.append(float(v))
                return v

            def set_state(self, sync_data):
                # The browser's slider (noUiSlider) re-snaps a value the kernel set with its own float arithmetic
                # (0.455 -> 0.45500000000000007) and sends it back. Behind a burst of kernel-side changes that
                # echo can arrive after the last one and would undo it: drop echoes of the kernel's own values.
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

        Finite.__name__ = f"Finite{base.__name__}"
        _SLIDERS[kind] = Finite
    return _SLIDERS[kind]


def _widget(spec, on_refuse=None):
    import ipywidgets as W

    label = spec.get("label") or spec["name"].replace("_", " ")
    kind = spec["type"]
    style = {"description_width": "initial"}
    layout = W.Layout(width="360px")
    if kind == "float":
        step = spec.get("step") or (spec["max"] - spec["min"]) / 200
        return _finite_slider("float")(value=spec["value"], min=spec["min"], max=spec["max"], step=step,
                                       description=label, continuous_update=True, readout_format=".3g",
                                       style=style, layout=layout, on_refuse=on_refuse)
    if kind == "int":
        return _finite_slider("int")(value=spec["value"], min=spec["min"], max=spec["max"],
                                     step=spec.get("step") or 1, description=label, continuous_update=True,
                                     style=style, layout=layout, on_refuse=on_refuse)
    if kind == "choice":
        return W.Dropdown(options=spec["options"], value=spec["value"], description=label, style=style,
                          layout=layout)
    if kind == "toggle":
        return W.Checkbox(value=spec["value"], description=label, indent=False)
    return W.ColorPicker(value=spec["value"], description=label, concise=False, style=style)


# ---------------------------------------------------------------------------------------------------------------
# Encoding
# ---------------------------------------------------------------------------------------------------------------
def _check_frame(frame) -> np.ndarray:
    f = np.asarray(frame)
    if f.dtype != np.uint8 or f.ndim != 3 or f.shape[2] not in (3, 4):
        raise ValueError(f"a render function must return an (H, W, 3 or 4) uint8 image, got {f.dtype} {f.shape}")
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
            raise ValueError("render must be a function that returns an image")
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
            raise ValueError("Figure(render, controls): a render function needs its list of control specs")
        raise ValueError("Figure takes a figure object (with controls() and render(**values)) "
                         f"or a render function and its controls, got {figure!r}")
    return figure


class Figure:
    """An interactive figure: a figure object's render(**values) -> image, redrawn whenever a control or the camera moves.

    ``Figure(obj)`` takes a chapter's figure object: ``obj.controls()`` gives the control specs, ``obj.render(**values)``
    the frame (with ``camera=`` where ``obj.camera`` is set), and ``obj.title`` / ``obj.main`` the title and the main
    control; an optional ``obj.caption()`` returns HTML shown under the controls after every frame (passes, counts). ``Figure(render, controls, camera=..., title=..., main=...)`` wraps a render function (exercises).
    """

    def __init__(self, figure, controls=None, *, camera=None, route: str = "image", quality: int = 85,
                 settle: float = 0.3, title: str | None = None, main: str | None = None):
        import ipywidgets as W

        if route not in ROUTES:
            raise ValueError(f"unknown viewer route {route!r}; valid routes: {', '.join(ROUTES)}")
        self.source = figure_object(figure, controls, camera=camera, title=title, main=main)
        controls = self.source.controls()
        camera = camera if camera is not None else getattr(self.source, "camera", None)
        title = title if title is not None else getattr(self.source, "title", None)
        main = main if main is not None else getattr(self.source, "main", None)
        render = self.source.render
        self.specs = {}
        for spec in controls:
            spec = check_spec(spec)
            if spec["name"] in self.specs:
                raise ValueError(f"two controls are named {spec['name']!r}")
            self.specs[spec["name"]] = spec
        if main is not None and main not in self.specs:
            raise ValueError(f"main={main!r} is not a control; controls: {', '.join(self.specs)}")
        sweepable = [n for n, sp in self.specs.items() if sp["type"] in ("float", "int")] or list(self.specs)
        self.main = main or (sweepable[0] if sweepable else None)
        self.title = title
        self.render_fn = render
        self.route = route
        self.quality = int(quality)
        self.settle = float(settle)
        self.values = {name: _check_value(s, s["value"]) for name, s in self.specs.items()}
        self.camera = camera
        self._orbit = self._orbit_from(camera) if camera is not None else None
        self.frames_rendered = 0
        self.error: str | None = None
        self._reverting = False
        self._holding = False
        self._settle_handle = None
        self._drag = None
        # OpenGL lives on the thread that made the context (the notebook's main thread). JupyterLab 4.6 delivers
        # widget messages on a kernel subshell thread, where GL calls silently do nothing and the read-back
        # would return the previous frame: such updates are handed to the main thread's loop, one at a time.
        self._gl_thread = threading.current_thread()
        self._gl_loop = _running_loop()
        self._handoff = None
        self._handoff_lock = threading.Lock()

        self.controls = {}
        for name, spec in self.specs.items():
            w = _widget(spec, on_refuse=self._refuse)
            w.observe(self._on_change, names="value")
            self.controls[name] = w
        self.status = W.HTML(value="")
        # optional part of the protocol: caption() -> HTML shown under the controls, refreshed after every frame
        self.caption = W.HTML(value="") if callable(getattr(self.source, "caption", None)) else None
        self.frame = self._render_now()
        if self.frame is None:
            raise ValueError(f"the figure's first frame failed: {self.error}")
        if route == "image":
            self.view = W.Image(value=encode_png(self.frame), format="png",
                                layout=W.Layout(width=f"{self.frame.shape[1]}px", height=f"{self.frame.shape[0]}px"))
            self._events = None
            if camera is not None:
                self._attach_mouse()
        else:
            self.view = _make_rfb(self)
        header = [W.HTML(f"<b>{title}</b>")] if title else []
        extra = [self.caption] if self.caption is not None else []
        panel = W.VBox(list(self.controls.values()) + [self.status] + extra, layout=W.Layout(padding="0 0 0 12px"))
        self.widget = W.VBox(header + [W.HBox([self.view, panel])])

    # -- public API -----------------------------------------------------------------
    def set(self, **values) -> np.ndarray:
        """Set several controls at once (one render); ValueError on an unknown name or a bad value."""
        checked = {}
        for name, v in values.items():
            if name not in self.specs:
                raise ValueError(f"no control named {name!r}; controls: {', '.join(self.specs)}")
            checked[name] = _check_value(self.specs[name], v)
        self._holding = True
        try:
            for name, v in checked.items():
                self.controls[name].value = v
                self.values[name] = v
        finally:
            self._holding = False
        self._update(lossy=False)
        if self.error:
            raise ValueError(self.error)
        return self.frame

    def orbit(self, d_azimuth: float = 0.0, d_elevation: float = 0.0) -> np.ndarray:
        """Turn the camera about its target by some degrees, as a mouse drag does."""
        if self._orbit is None:
            raise ValueError("this figure has no camera to orbit (pass camera=... to Figure)")
        o = self._orbit
        o.azimuth = (o.azimuth + float(d_azimuth)) % 360
        o.elevation = float(np.clip(o.elevation + float(d_elevation), -89.0, 89.0))
        self.camera = self._camera_from(o)
        self._update(lossy=True)
        return self.frame

    def refresh(self) -> np.ndarray:
        """Render again with the current values."""
        self._update(lossy=False)
        return self.frame

    def render_direct(self, **values) -> np.ndarray:
        """What the render function gives for these values (the current ones by default), bypassing the widgets."""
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

    # -- internals ------------------------------------------------------------------
    def _kwargs(self, values):
        kw = {}
        for name, v in values.items():
            kw[name] = hex_to_rgb(v) if self.specs[name]["type"] == "color" else v
        if self.camera is not None:
            kw["camera"] = self.camera
        return kw

    def _render_now(self):
        try:
            frame = _check_frame(self.render_fn(**self._kwargs(self.values)))
        except Exception as exc:  # a bad value must not kill the kernel nor blank the figure
            self.error = f"{type(exc).__name__}: {exc}"
            self._refuse(self.error)
            return None
        self.error = None
        self.status.value = ""
        self.frames_rendered += 1
        if self.caption is not None:
            self.caption.value = self.source.caption()
        return frame

    def _refuse(self, message: str) -> None:
        self.error = message
        self.status.value = f"<span style='color:#b00'>&#9888; {_html(message)} (previous frame kept)</span>"

    def _on_change(self, change):
        if self._reverting or self._holding:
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
        self._update(lossy=True)

    def _update(self, lossy: bool):
        if threading.current_thread() is not self._gl_thread and self._gl_loop is not None \
                and not self._gl_loop.is_closed():
            # the render happens on the GL thread with the values as they are then, so the last frame matches
            # the last values; while one hand-off is pending, later changes ride on it
            with self._handoff_lock:
                pending = self._handoff is not None
                self._handoff = lossy if not pending else (self._handoff and lossy)
            if not pending:
                self._gl_loop.call_soon_threadsafe(self._run_handoff)
            return
        frame = self._render_now()
        if frame is None:
            return
        self.frame = frame
        if self.route == "rfb":
            self.view.request_draw()
            return
        loop = _running_loop()
        if lossy and loop is not None and self.settle > 0:
            self.view.format = "jpeg"
            self.view.value = encode_jpeg(frame, self.quality)
            if self._settle_handle is not None:
                self._settle_handle.cancel()
            self._settle_handle = loop.call_later(self.settle, self._send_lossless)
        else:
            self._send_lossless()

    def _run_handoff(self):
        with self._handoff_lock:
            lossy, self._handoff = self._handoff, None
        if lossy is not None:
            self._update(lossy)

    def _send_lossless(self):
        self._settle_handle = None
        self.view.format = "png"
        self.view.value = encode_png(self.frame)

    def _orbit_from(self, camera):
        eye, tgt = np.asarray(camera.eye, float), np.asarray(camera.target, float)
        d = eye - tgt
        dist = float(np.linalg.norm(d))
        return _Orbit(math.degrees(math.atan2(d[0], d[2])), math.degrees(math.asin(d[1] / dist)), dist, tuple(tgt))

    def _camera_from(self, o):
        from .scene import Camera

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
            self.orbit(-0.5 * dx, 0.5 * dy)

    def _repr_mimebundle_(self, **kwargs):
        data = self.widget._repr_mimebundle_(**kwargs) or {}
        data = dict(data)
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
            return fig.frame[..., :3]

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
                fig.orbit(-0.5 * dx, 0.5 * dy)

    h, w = fig.frame.shape[:2]
    view = _FigureRFB(css_width=f"{w}px", css_height=f"{h}px", resizable=False, quality=fig.quality)
    view.request_draw()
    return view
