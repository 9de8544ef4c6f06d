"""What every chapter figure shares: the figure protocol's attributes and the renderer it draws with.

A chapter figure is an object with ``controls()`` (the control specs), ``render(**values)`` (the frame, a top-down
(H, W, 4) uint8 image; ``camera=`` too when ``camera`` is set, and the viewer orbits it), ``title``, ``main`` (the
control a deck's flipbook sweeps) and ``close()``. ``glfx.viewer.Figure(obj)`` shows it.
"""
from __future__ import annotations

from . import scene


class RendererFigure:
    """A chapter figure drawing with one Renderer: made here (then close() releases it) or borrowed (then not)."""

    title: str | None = None
    main: str | None = None
    camera: scene.Camera | None = None

    def __init__(self, size=(512, 512), renderer: scene.Renderer | None = None):
        self._owns_renderer = renderer is None
        self.renderer = renderer or scene.Renderer(size)

    def close(self) -> None:
        """Release the renderer, if this figure made it."""
        if self._owns_renderer:
            self.renderer.close()
