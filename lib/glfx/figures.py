"""What every chapter figure shares: the figure protocol's attributes and the renderer it draws with.

A chapter figure is an object with ``controls()`` (the control specs), ``render(**values)`` (the frame, a top-down
(H, W, 4) uint8 image; ``camera=`` too when ``camera`` is set, and the viewer orbits it), ``title``, ``main`` (the
control a deck's flipbook sweeps) and ``close()``; optionally ``caption()`` and ``disabled(**values)``, the controls
those values make irrelevant, each with the reason, ``{name: reason}`` (a sentence through ``_()``: the viewer greys
them and shows why). ``glfx.viewer.Figure(obj)`` shows it.
"""
from __future__ import annotations

from .scene import Camera, Renderer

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
