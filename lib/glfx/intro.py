"""Chapter 00, the introduction: the first interactive figure, the demo scene lit by a light that turns around it."""
from __future__ import annotations

import numpy as np

from . import controls, scene
from .controls import checked
from .figures import DISPLAY_SAMPLES, RendererFigure
from .i18n import N_, _


class IntroFigure(RendererFigure):
    """The demo scene, orbited with the mouse; two sliders turn the light around it and raise it; a toggle shows
    it antialiased (4x multisampling, the default of every chapter figure) or single-sample (jagged edges)."""

    title = "The demo scene (drag to orbit)"
    main = "light_azimuth"

    def __init__(self, size=(512, 512), demo: scene.DemoScene | None = None):
        self.scene = demo or scene.demo_scene()
        self.camera = self.scene.camera
        super().__init__(size)

    def controls(self) -> list:
        """The light's azimuth (degrees) and height (how steeply its rays come down: the y of the direction towards it)."""
        return [controls.slider("light_azimuth", 0.0, 360.0, 30.0, step=1.0),
                controls.slider("light_height", 0.2, 3.0, 1.5),
                controls.toggle("antialiased", True, label="antialiased (4x multisampling)")]

    @checked
    def render(self, light_azimuth=30.0, light_height=1.5, antialiased=True, camera=None) -> np.ndarray:
        """One frame: the whole scene under a directional light coming from that azimuth and height, drawn into a
        multisampled framebuffer (resolved when read back) or a single-sample one."""
        self.renderer.target.set_samples(DISPLAY_SAMPLES if antialiased else 0)
        a = np.radians(light_azimuth)
        light = scene.Light.directional((np.sin(a), light_height, np.cos(a)))   # towards the light
        return self.renderer.render(self.scene.everything, camera or self.camera, [light])
