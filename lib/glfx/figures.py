"""What every chapter figure shares: the figure protocol (``FigureObject``) and the renderer it draws with.

``glfx.viewer.Figure(obj)`` shows a figure object live, ``glfx.flipbook`` precomputes it for decks, ``bench/`` and
``browser/`` time it. ``RendererFigure`` is the base of the chapters' figures: a renderer (made or borrowed), a scene,
and the single-sample drafts the viewer asks for while a control is dragged.
"""
from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from .scene import Camera, Renderer


@runtime_checkable
class FigureObject(Protocol):
    """The figure protocol. Required: ``controls()``, the control specs (``glfx.controls``), and
    ``render(**values)``, the frame of those values as a top-down (H, W, 3 or 4) uint8 image (with ``camera=`` too
    when the object has a ``camera``, which the viewer then orbits).

    Optional, looked up by name: ``title`` and ``main`` (the control a deck's flipbook sweeps, the first slider when
    absent); ``camera``; ``caption()``, HTML shown under the controls after every frame; ``disabled(**values)``, the
    controls those values make irrelevant, as a set of names or as {name: reason} (greyed out, the reason shown);
    ``set_draft(on)``, quick single-sample frames while a control is dragged; ``close()``, what the figure releases.
    """

    def controls(self) -> list:
        """The control specs."""

    def render(self, **values) -> np.ndarray:
        """The frame of these values."""

DISPLAY_SAMPLES = 4    # samples per pixel of the pictures students look at (4x multisampling, resolved on read)


def renderer(size=(512, 512), samples: int = DISPLAY_SAMPLES) -> Renderer:
    """The renderer chapter figures draw with: antialiased (``samples`` multisampling, resolved on read-back).

    The one way to get it: a figure that makes its own renderer calls this, and so does a notebook that lends one
    renderer to several figures (``shadows.figure("zfight", renderer=figures.renderer((512, 512)))``), so a lent
    renderer draws the same picture as the figure's own. A plain ``scene.Renderer(size)`` is single-sample: the
    one for measuring (counts, references, exercise checks), not for showing.
    """
    return Renderer(size, samples=samples)


_chapter_renderer = renderer   # RendererFigure's own (its __init__ has a parameter of that name)


class RendererFigure:
    """A chapter figure drawing with one Renderer: made here (then close() releases it) or borrowed (then not).

    A figure with a scene names the function that makes it (``make_scene``) or is given one (``scene=``); its
    camera is the scene's unless the class sets its own. The renderer it makes is antialiased (``samples``
    multisampling); a figure whose own frames are measured pixel by pixel (counts, references, stencil pictures)
    sets ``samples = 0``. A borrowed renderer is used as it is.
    """

    title: str | None = None
    main: str | None = None
    camera: Camera | None = None
    make_scene = None
    samples: int = DISPLAY_SAMPLES

    def __init__(self, size=(512, 512), renderer: Renderer | None = None, scene=None):
        self._owns_renderer = renderer is None
        self.renderer = renderer or _chapter_renderer(size, self.samples)
        if scene is not None or self.make_scene is not None:
            self.scene = scene if scene is not None else type(self).make_scene()
            if self.camera is None:
                self.camera = self.scene.camera

    def set_draft(self, on: bool) -> None:
        """Draw single-sample while on: the viewer's quick frames while a control is dragged (the frame at rest is
        drawn again antialiased). Keeps a multisampled figure's drag frames at the single-sample cost."""
        self.renderer.target.set_draft(on)

    def close(self) -> None:
        """Release the renderer, if this figure made it."""
        if self._owns_renderer:
            self.renderer.close()
