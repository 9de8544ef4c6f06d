"""The interactive figure: a figure object's frames beside its controls, redrawn whenever a control or the camera moves.

``Figure(obj)`` composes three parts, each with one job:

- the controls, ``glfx.controls.ControlPanel``: the widgets, the values, the one validator, rollback, greyed
  controls with their reasons, the status line;
- the view. On the default route, "viewport", a canvas in the browser (``glfx.viewport.Viewport``) and its frame
  cache (``glfx.viewport.FrameCache``), which fills the browser with the frames of the states one step away, so the
  browser paints one step of any control by itself. Routes "image" (an ``ipywidgets.Image`` fed JPEG then PNG, with
  ipyevents for drags) and "rfb" (jupyter_rfb's RemoteFrameBuffer) are kept to measure the viewport against;
- the camera's orbit controller, ``glfx.orbit.Orbit``, fed pointer down / move / up by every route.

The figure itself renders on the thread that owns the OpenGL context (``GLThread`` hands work over from any other
thread, such as a kernel subshell's), drafts single-sample frames while a control moves and draws the exact frame
once the controls rest (``settle`` seconds after the last change), then lets the cache fill. A change the browser
cannot paint by itself renders at once, so the last frame always matches the last values. A static PNG of the
current frame stays in the output, for exported HTML and nbval. A registry of live figures by notebook cell and by
figure object closes a figure when its cell runs again or a new figure takes its object.
"""
from __future__ import annotations

import asyncio
import os
import threading
import time
import weakref

import numpy as np

from . import controls as C, flipbook, gpu, transforms as T, viewport as vp
from .controls import (CONTROL_TYPES, check_spec, check_value, choice, color, display_text,  # noqa: F401
                       hex_to_rgb, int_slider, slider, toggle)   # (the spec builders stay importable from viewer)
from .encode import encode_jpeg, encode_png, shown
from .figures import FigureObject
from .i18n import _
from .orbit import Orbit

ROUTES = ("viewport", "image", "rfb")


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


def figure_object(figure, controls=None, *, camera=None, title=None, main=None) -> FigureObject:
    """The figure protocol object behind ``Figure(...)``: a chapter figure as it is, or a render function wrapped."""
    if controls is not None:
        return Custom(figure, controls, camera=camera, title=title, main=main)
    if not isinstance(figure, FigureObject):
        if callable(figure):
            raise ValueError(_("Figure(render, controls): a render function needs its list of control specs"))
        raise ValueError(_("Figure takes a figure object (with controls() and render(**values)) or a render "
                           "function and its controls, got {figure!r}").format(figure=figure))
    return figure


def check_frame(frame) -> np.ndarray:
    """A render function's frame as (H, W, 4) uint8; ValueError for anything else."""
    f = np.asarray(frame)
    if f.dtype != np.uint8 or f.ndim != 3 or f.shape[2] not in (3, 4):
        raise ValueError(_("a render function must return an (H, W, 3 or 4) uint8 image, got {dtype} "
                           "{shape}").format(dtype=f.dtype, shape=f.shape))
    if f.shape[2] == 3:
        f = np.dstack([f, np.full(f.shape[:2], 255, np.uint8)])
    return f


def _running_loop():
    try:
        return asyncio.get_running_loop()
    except RuntimeError:
        return None


def _check_gl_thread(what: str) -> None:
    owner = gpu.owner_thread()
    if owner is not None and owner is not threading.current_thread():
        raise RuntimeError(
            _("{what} must be made on the thread that owns the OpenGL context ({name}), not on {name2}: make "
              "figures in a notebook cell; set()/orbit() may then be called from any thread").format(
                what=what, name=owner.name, name2=threading.current_thread().name))


class GLThread:
    """The thread that owns the OpenGL context, and its running event loop: work from any other thread is handed over.

    The course's JupyterLab settings send widget messages to the main shell (this thread). Where comms go over kernel
    subshells (JupyterLab 4.6's default with ipykernel 7, or a student's choice), they arrive on another thread,
    where GL calls silently do nothing: ``handoff`` passes such changes to the loop, one at a time (later changes ride
    on the pending one, which renders the values as they are then); ``call`` runs a job there and waits for it.
    """

    def __init__(self):
        self.thread = threading.current_thread()
        self.loop = _running_loop()
        self._pending = None
        self._lock = threading.Lock()

    def here(self) -> bool:
        """True on the OpenGL thread."""
        return threading.current_thread() is self.thread

    def alive(self) -> bool:
        """True while the OpenGL thread's event loop runs (it can take work)."""
        loop = self.loop
        return loop is not None and not loop.is_closed() and loop.is_running()

    def post(self, fn, *args) -> None:
        """fn(*args) on the OpenGL thread: now when called there, else soon (dropped without a running loop)."""
        if self.here():
            fn(*args)
        elif self.alive():
            self.loop.call_soon_threadsafe(fn, *args)

    def handoff(self, lossy: bool, fn) -> None:
        """fn(lossy) soon on the OpenGL thread, once for any number of calls made while one is pending."""
        with self._lock:
            pending = self._pending is not None
            self._pending = lossy if not pending else (self._pending and lossy)
        if not pending:
            self.loop.call_soon_threadsafe(self._run, fn)

    def _run(self, fn):
        with self._lock:
            lossy, self._pending = self._pending, None
        if lossy is not None:
            fn(lossy)

    def call(self, fn, *args, timeout: float) -> None:
        """fn(*args) on the OpenGL thread, waited for; its exception is raised here."""
        if self.here():
            fn(*args)
            return
        if not self.alive():
            raise RuntimeError(
                _("glfx renders on the thread that owns the OpenGL context ({name}); this is {name2}, and no "
                  "running event loop on the OpenGL thread can take the render. Call set/orbit from the OpenGL "
                  "thread, or run the figure under a running event loop (a Jupyter kernel has one).").format(
                    name=self.thread.name, name2=threading.current_thread().name))
        done, box = threading.Event(), {}

        def job():
            try:
                fn(*args)
            except BaseException as exc:  # handed back to the caller's thread
                box["exc"] = exc
            finally:
                done.set()

        self.loop.call_soon_threadsafe(job)
        if not done.wait(timeout):
            raise TimeoutError(
                _("the OpenGL thread ({name}) did not render within {timeout:g} s: it is busy (a cell still "
                  "running, or waiting for this thread?). Let the cell finish, or raise Figure.timeout").format(
                    name=self.thread.name, timeout=timeout))
        if "exc" in box:
            raise box["exc"]


# Live figures by the notebook cell that made them and by their figure object: a cell run again, or a new figure of
# the same object, closes the old figure (weak references: a figure nobody holds is not kept alive here).
_BY_CELL: dict = {}
_BY_SOURCE: dict = {}
_cell_counter = {"parent": None, "n": 0}


def cell_key():
    """(cell, n): the n-th figure made by the notebook cell being executed, or None outside a kernel."""
    try:
        from IPython import get_ipython
    except ImportError:
        return None
    kernel = getattr(get_ipython(), "kernel", None)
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
    key = cell_key()
    fig.cell = key
    if key is not None:
        old_figs.append(_BY_CELL.get(key))
        _BY_CELL[key] = weakref.ref(fig)
    old_figs.append(_BY_SOURCE.get(id(fig.source)))
    _BY_SOURCE[id(fig.source)] = weakref.ref(fig)
    for ref in old_figs:
        old = ref() if ref is not None else None
        if old is not None and old is not fig and not old.closed:
            old.close(source=old.owns_source and old.source is not fig.source)


def _forget(fig) -> None:
    for table, key in ((_BY_CELL, fig.cell), (_BY_SOURCE, id(fig.source))):
        ref = table.get(key)
        if ref is not None and ref() is fig:
            del table[key]


class Figure:
    """An interactive figure: a figure object's render(**values) -> image, redrawn whenever a control or the camera moves.

    ``Figure(obj)`` takes a chapter's figure object (``glfx.figures.FigureObject``): ``obj.controls()`` gives the
    control specs, ``obj.render(**values)`` the frame (with ``camera=`` where ``obj.camera`` is set), and
    ``obj.title`` / ``obj.main`` the title and the main control; an optional ``obj.caption()`` returns HTML shown
    under the controls after every frame; an optional ``obj.disabled(**values)`` names the controls those values
    make irrelevant, as a set or as {name: reason}: they are greyed out after every change, with the reason in their
    tooltip and the status line, and ``fig.disabled`` holds {name: reason}. ``Figure(render, controls, camera=...,
    title=..., main=...)`` wraps a render function (exercises).

    ``quality`` (a whole number from 1 to 100) is the JPEG quality of the frames a drag shows, ``settle`` (0 to 10 s)
    the rest before the exact frame, ``cache`` (True or False) the browser's frame cache; anything else is refused.

    A figure owns its widgets and, unless told otherwise, its figure object: ``close()`` (or ``with``) releases both,
    and a closed figure keeps nothing it showed. A figure made again by the same notebook cell, or a new figure of
    the same figure object, closes the old one.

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
        quality = T.whole(quality, "quality", 1, 100)        # the JPEG quality of the frames of a drag
        settle = T.number(settle, "settle", 0.0, 10.0)       # seconds of rest before the exact frame
        cache = T.boolean(cache, "cache")
        _check_gl_thread(_("a glfx figure"))
        self.source = figure_object(figure, controls, camera=camera, title=title, main=main)
        self.owns_source = controls is None
        self.specs = C.check_specs(self.source.controls())
        self.main = self._pick_main(main if main is not None else getattr(self.source, "main", None))
        self.title = title if title is not None else getattr(self.source, "title", None)
        self.render_fn = self.source.render
        self.route, self.quality, self.settle = route, quality, settle
        camera = camera if camera is not None else getattr(self.source, "camera", None)
        self.orbit_control = Orbit(camera) if camera is not None else None
        self.gl = GLThread()
        self.frames_rendered, self.closed, self.cell = 0, False, None
        self._settle_handle, self._stale, self._moved, self._good_camera = None, False, None, camera
        self._last_moved = -1e9          # when a control last moved (a burst of changes from code is drafted)
        steps = {}
        if cache and route == "viewport" and self.main and self.specs[self.main]["type"] in ("float", "int"):
            spec = self.specs[self.main]    # step = grid: every position the main slider reaches is a cached frame
            steps[self.main] = vp.grid_step(spec, C.slider_step(spec))
        self.panel = C.ControlPanel(self.specs, main=self.main, on_change=self._on_control, steps=steps,
                                    caption=callable(getattr(self.source, "caption", None)))
        self.frame = self._render()
        if self.frame is None:
            raise ValueError(_("the figure's first frame failed: {error}").format(error=self.error))
        self.transport = {"viewport": CanvasRoute, "image": ImageRoute, "rfb": RFBRoute}[route](self, cache)
        self.view, self.cache = self.transport.widget, self.transport.cache
        self._build()
        _replace_previous(self)

    def _pick_main(self, main):
        if main is not None and main not in self.specs:
            raise ValueError(_("main={main!r} is not a control; controls: {value}").format(
                                 main=main, value=', '.join(self.specs)))
        sweepable = [n for n, sp in self.specs.items() if sp["type"] in ("float", "int")] or list(self.specs)
        return main or (sweepable[0] if sweepable else None)

    def _build(self):
        import ipywidgets as W

        header = [W.HTML(f"<b>{display_text(self.title)}</b>")] if self.title else []
        self.widget = W.VBox(header + [W.HBox([self.view, self.panel.box])])
        self.widget.add_class("glfx-figure")

    # -- the parts, as attributes ------------------------------------------------------
    controls = property(lambda self: self.panel.widgets, doc="{name: widget} of the controls")
    values = property(lambda self: self.panel.values, doc="{name: value} of the controls now")
    status = property(lambda self: self.panel.status, doc="the status line (refusals, greyed controls' reasons)")
    caption = property(lambda self: self.panel.caption, doc="the figure object's caption() widget, or None")
    error = property(lambda self: self.panel.error, doc="the last refusal, or None once a frame rendered")
    disabled = property(lambda self: self.panel.disabled, doc="{name: reason} of the greyed controls")
    generation = property(lambda self: self.orbit_control.generation if self.orbit_control else 0,
                          doc="counts the camera's changes (the first part of every cached frame's key)")

    @property
    def camera(self):
        """The camera the frames are drawn with (None for a figure without one); setting it moves the view."""
        return self.orbit_control.camera if self.orbit_control is not None else None

    @camera.setter
    def camera(self, camera):
        if self.orbit_control is None:
            raise ValueError(_("this figure has no camera to orbit (pass camera=... to Figure)"))
        self.orbit_control.reset(camera)

    # -- public API -----------------------------------------------------------------
    def set(self, **values) -> np.ndarray:
        """Set several controls at once (one render); ValueError on an unknown name or a bad value.

        A disabled control (one the other values make irrelevant, see ``disabled``) may still be set: its value is
        kept, as OpenGL keeps GL_FOG_START under GL_EXP, and matters again once the control is enabled.
        """
        self._check_open()
        checked = self.panel.check(values)
        return self._from_any_thread(self._apply_values, checked)

    def orbit(self, d_azimuth: float = 0.0, d_elevation: float = 0.0) -> np.ndarray:
        """Turn the camera about its target by some degrees, as a mouse drag does."""
        self._check_open()
        if self.orbit_control is None:
            raise ValueError(_("this figure has no camera to orbit (pass camera=... to Figure)"))
        da, de = T.number(d_azimuth, "d_azimuth"), T.number(d_elevation, "d_elevation")
        return self._from_any_thread(self._turn, da, de)

    def refresh(self) -> np.ndarray:
        """Render again with the current values."""
        self._check_open()
        return self._from_any_thread(self._show, False)

    def render_direct(self, **values) -> np.ndarray:
        """What the render function gives for these values (the current ones by default), bypassing the widgets;
        the values pass the same check as set() (controls.check_values)."""
        self._check_open()
        return self._draw({**self.values, **self.panel.check(values)})

    def render_draft(self, **values) -> np.ndarray:
        """The quick frame a drag shows for these values (single-sample where the figure has set_draft(), as the
        frame cache's frames are), bypassing the widgets; the values pass the same check as set()."""
        self._check_open()
        return self._draw({**self.values, **self.panel.check(values)}, draft=True)

    def sweep(self, n: int = 24) -> list:
        """[(value, frame), ...] over the main control's positions (at most n; all options of a choice)."""
        if self.main is None:
            return [(None, self.frame)]
        step = getattr(self.controls[self.main], "step", None)
        return [(v, self.render_direct(**{self.main: v})) for v in vp.positions(self.specs[self.main], step, n=n)]

    def close(self, *, source: bool | None = None) -> None:
        """Release the figure's widgets and (if it owns it) its figure object's OpenGL objects; idempotent."""
        if self.closed:
            return
        self.closed = True
        if self._settle_handle is not None:
            self._settle_handle.cancel()
        self._settle_handle = None
        self.transport.close()
        C.close_tree(self.widget)
        owns = self.owns_source if source is None else source
        if owns and callable(getattr(self.source, "close", None)):
            self.source.close()
        _forget(self)
        # IPython's output history (Out, _) keeps every figure a cell showed: a closed one holds nothing it showed
        # (frames, the canvas and its PNG, widgets, the figure object and its scene)
        self.panel.close()
        self.source = self.render_fn = self.frame = self.view = self.widget = self.transport = self.cache = None
        self.orbit_control = self._good_camera = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- rendering --------------------------------------------------------------------
    def _check_open(self):
        if self.closed:
            raise ValueError(_("this figure was closed (a newer figure replaced it, or close() was called); run its "
                               "cell again to get a live one"))

    def _from_any_thread(self, fn, *args):
        """Run fn(*args) on the GL thread and return the frame; raise ValueError with the render's refusal, or the
        closed figure's message when close() came first (from another thread, while this one waited)."""
        try:
            self.gl.call(fn, *args, timeout=self.timeout)
        except Exception:
            if not self.closed:
                raise
        self._check_open()
        if self.error:
            raise ValueError(self.error)
        return self.frame

    def _draw(self, values: dict, draft: bool = False) -> np.ndarray:
        """The render function's frame of these values (checked ones) with the camera; draft=True asks a figure with
        set_draft() for its quick single-sample frame."""
        set_draft = getattr(self.source, "set_draft", None) if draft else None
        kw = C.render_values(self.specs, values)
        if self.camera is not None:
            kw["camera"] = self.camera
        if set_draft is not None:
            set_draft(True)
        try:
            return check_frame(self.render_fn(**kw))
        finally:
            if set_draft is not None:
                set_draft(False)

    def _grey(self):
        """Grey out the controls the current values make irrelevant (the figure object's optional disabled())."""
        self.panel.grey(C.disabled_controls(self.source, self.specs, C.render_values(self.specs, self.values)))

    def _render(self, draft: bool = False):
        """The frame of the current values, or None when refused (then rolled back, the status line says why)."""
        try:
            frame = self._draw(self.values, draft)
            self._grey()
        except Exception as exc:  # a bad value must not kill the kernel nor blank the figure
            message = str(exc) if isinstance(exc, ValueError) else f"{type(exc).__name__}: {exc}"
            self.panel.roll_back()
            if self.orbit_control is not None:
                self.orbit_control.reset(self._good_camera)
            self.panel.refuse(message)
            return None
        self.panel.clear()
        self.frames_rendered += 1
        self.panel.commit()
        self._good_camera = self.camera
        if self.caption is not None:
            self.caption.value = self.source.caption()
        return frame

    # -- changes, drafts and rest ------------------------------------------------------------
    def _apply_values(self, checked):
        if self.closed:            # closed since set() checked: _from_any_thread says so
            return
        self.panel.set_values(checked)
        if checked:
            self._moved = list(checked)[-1]
        self._show(False)

    def _turn(self, d_azimuth, d_elevation):
        if self.closed:
            return
        self.orbit_control.turn(d_azimuth, d_elevation)
        self._show(False)

    def _on_control(self, name, _value, from_browser):
        """A widget changed: a student's move (drafted, maybe painted by the browser's cache) or code setting a
        widget's value (drawn in full at once, so fig.frame is what render_direct() gives, unless it is a burst)."""
        if self.closed:
            return
        self._moved = name
        self._changed(lossy=True, browser=from_browser)

    def pointer(self, kind: str, x: float, y: float) -> None:
        """A pointer event in the picture ("down", "move", "up"), from any route: a drag orbits the camera."""
        o = self.orbit_control
        if self.closed or o is None:
            return
        if kind == "down":
            o.down(x, y)
        elif kind == "move" and o.move(x, y):
            self._changed(lossy=True, browser=True)
        elif kind == "up" and o.up():
            self.gl.post(self._settle_now)

    def _changed(self, lossy: bool, browser: bool):
        """A widget-driven change: show it now on the GL thread, or hand it over without waiting (widget threads)."""
        if not self.gl.here() and self.gl.alive():
            self.gl.handoff(lossy, lambda lossy: self._show(lossy, browser))
            return
        self._show(lossy, browser)

    def _show(self, lossy: bool, browser: bool = False):
        """Show the current state: a change from the browser that its cache holds is painted there; anything else
        renders now, drafted while moving (a change from the browser, or one of a burst), exact at rest."""
        if self.closed:
            return
        if self.cache is not None:
            self.cache.pause()
        moving = lossy and self.route != "rfb" and _running_loop() is not None and self.settle > 0
        now = time.monotonic()
        burst, self._last_moved = now - self._last_moved < self.settle, now if moving else self._last_moved
        if moving and browser and self.transport.holds(self.values, self.generation):
            try:                     # the browser paints this state by itself: the exact frame follows at rest
                self._grey()
            except ValueError:
                pass                 # the render at rest reports it, and rolls back
            self._stale = True
            self._arm_settle()
            return
        frame = self._render(draft=moving and (browser or burst))
        if frame is None:
            self._rest()
            return
        self.frame = frame
        if moving:   # a drafted (single-sample) frame is drawn again, antialiased, when the controls rest
            self.transport.publish(frame, lossy=True)
            self._stale = (browser or burst) and hasattr(self.source, "set_draft")
            self._arm_settle()
        else:
            self._stale = False
            self.transport.publish(frame, lossy=False)
            self._rest()

    def _arm_settle(self):
        loop = _running_loop()
        if loop is None or self.settle <= 0:
            self._settle_now()
            return
        if self._settle_handle is not None:
            self._settle_handle.cancel()
        self._settle_handle = loop.call_later(self.settle, self._settle_now)

    def _settle_now(self):
        """The controls rest: render what the cache or a draft stood in for, send the exact frame, let the cache fill."""
        if self._settle_handle is not None:
            self._settle_handle.cancel()
        self._settle_handle = None
        if self.closed:
            return
        if self._stale:
            frame = self._render()
            if frame is None:
                self._rest()
                return
            self.frame, self._stale = frame, False
        self.transport.publish(self.frame, lossy=False)
        self._rest()

    def _rest(self):
        """The figure rests: the cache plans the states one step away and fills the browser with them."""
        if self.cache is not None and self._settle_handle is None and not self.closed:
            self.cache.rest(self.values, self.generation, self._moved)

    def _on_view_message(self, content: dict) -> None:
        kind = content.get("kind")
        if kind == "ready" and self.cache is not None:
            self.cache.ready()
            self.gl.post(self._rest)
        elif kind == "pointer":
            self.pointer(content.get("type"), float(content.get("x", 0)), float(content.get("y", 0)))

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


# ---------------------------------------------------------------------------------------------------------------
# The routes: how frames reach the page and pointer events come back
# ---------------------------------------------------------------------------------------------------------------
class CanvasRoute:
    """The viewport route: the canvas widget (glfx.viewport.Viewport) and, with cache=True, its frame cache."""

    def __init__(self, fig: Figure, cache: bool):
        self.fig = fig
        h, w = fig.frame.shape[:2]
        self.grids = [vp.grid(spec, getattr(fig.controls[n], "step", None)) for n, spec in fig.specs.items()]
        self.widget = vp.Viewport(width=w, height=h, frame=encode_png(fig.frame), frame_format="png",
                                  frame_key=self.key(fig.values) or "", grids=self.grids,
                                  models=list(fig.controls.values()), main=fig.main or "",
                                  orbit=fig.orbit_control is not None, generation=fig.generation)
        self.widget.on_receive = fig._on_view_message
        self.cache = None
        if cache and fig.main is not None:
            # fill frames: drafts of the states the plan names, with the camera as it is (a key holds its generation)
            self.cache = vp.FrameCache(self.grids, fig.specs, fig.main, render=lambda values: fig._draw(values, True),
                                       send=lambda content, buffers: self.widget.send(content, buffers),
                                       loop=fig.gl.loop, quality=fig.quality)

    def key(self, values, generation=0):
        return vp.state_key(self.grids, self.fig.specs, values, generation)

    def holds(self, values, generation) -> bool:
        return self.cache is not None and self.cache.holds(self.key(values, generation))

    def publish(self, frame, lossy: bool):
        """Send a frame to the canvas: JPEG while a control moves, lossless PNG at rest; opaque RGB either way."""
        data = encode_jpeg(frame, self.fig.quality) if lossy else encode_png(frame)
        fig = self.fig
        with self.widget.hold_sync():
            self.widget.generation = fig.generation
            self.widget.frame_format = "jpeg" if lossy else "png"
            self.widget.frame = data
            self.widget.frame_key = self.key(fig.values, fig.generation) or ""
            self.widget.frame_seq += 1

    def close(self):
        if self.cache is not None:
            self.cache.close()


class ImageRoute:
    """The image route: an ipywidgets.Image fed JPEG while moving and PNG at rest; ipyevents for camera drags."""

    cache = None

    def __init__(self, fig: Figure, _cache: bool):
        import ipywidgets as W

        self.fig, self.events = fig, None
        h, w = fig.frame.shape[:2]
        self.widget = W.Image(value=encode_png(fig.frame), format="png", layout=W.Layout(width=f"{w}px", height=f"{h}px"))
        if fig.orbit_control is not None:
            from ipyevents import Event

            self.events = Event(source=self.widget, watched_events=["mousedown", "mouseup", "mousemove", "mouseleave"],
                                prevent_default_action=True, throttle_or_debounce="throttle", wait=15)
            self.events.on_dom_event(self.on_mouse)

    def on_mouse(self, event):
        """An ipyevents mouse event in the picture, as a pointer event of the figure."""
        kind = {"mousedown": "down", "mousemove": "move", "mouseup": "up", "mouseleave": "up"}.get(event.get("type"))
        if kind == "move" and not event.get("buttons", 1):
            kind = "up"
        if kind is not None:
            self.fig.pointer(kind, event.get("clientX", 0), event.get("clientY", 0))

    def holds(self, values, generation) -> bool:
        return False

    def publish(self, frame, lossy: bool):
        self.widget.format = "jpeg" if lossy else "png"
        self.widget.value = encode_jpeg(frame, self.fig.quality) if lossy else encode_png(frame)

    def close(self):
        if self.events is not None:
            C.close_tree(self.events)


class RFBRoute:
    """The rfb route: jupyter_rfb's RemoteFrameBuffer (its own JPEG-then-PNG and frame feedback)."""

    cache = None

    def __init__(self, fig: Figure, _cache: bool):
        from jupyter_rfb import RemoteFrameBuffer

        class FigureRFB(RemoteFrameBuffer):
            def get_frame(self):
                return shown(fig.frame)

            def handle_event(self, event):
                kind = {"pointer_down": "down", "pointer_move": "move", "pointer_up": "up"}.get(
                    event.get("event_type"))
                if kind is not None:
                    fig.pointer(kind, event.get("x", 0), event.get("y", 0))

        h, w = fig.frame.shape[:2]
        self.widget = FigureRFB(css_width=f"{w}px", css_height=f"{h}px", resizable=False, quality=fig.quality)
        self.widget.request_draw()

    def holds(self, values, generation) -> bool:
        return False

    def publish(self, frame, lossy: bool):
        self.widget.request_draw()

    def close(self):
        pass
