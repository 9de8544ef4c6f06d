"""What every chapter figure shares: the figure protocol's attributes and the renderer it draws with.

A chapter figure is an object with ``controls()`` (the control specs), ``render(**values)`` (the frame, a top-down
(H, W, 4) uint8 image; ``camera=`` too when ``camera`` is set, and the viewer orbits it), ``title``, ``main`` (the
control a deck's flipbook sweeps) and ``close()``; optionally ``caption()`` and ``disabled(**values)``, the names of
the controls those values make irrelevant (greyed out by the viewer). ``glfx.viewer.Figure(obj)`` shows it.
"""
from __future__ import annotations

from .scene import Camera, Renderer


class RendererFigure:
    """A chapter figure drawing with one Renderer: made here (then close() releases it) or borrowed (then not).

    A figure with a scene names the function that makes it (``make_scene``) or is given one (``scene=``); its
    camera is the scene's unless the class sets its own.
    """

    title: str | None = None
    main: str | None = None
    camera: Camera | None = None
    make_scene = None

    def __init__(self, size=(512, 512), renderer: Renderer | None = None, scene=None):
        self._owns_renderer = renderer is None
        self.renderer = renderer or Renderer(size)
        if scene is not None or self.make_scene is not None:
            self.scene = scene if scene is not None else type(self).make_scene()
            if self.camera is None:
                self.camera = self.scene.camera

    def close(self) -> None:
        """Release the renderer, if this figure made it."""
        if self._owns_renderer:
            self.renderer.close()
