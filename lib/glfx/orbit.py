"""The orbit controller: a camera turned about its target by pointer drags, knowing no widget.

Every viewer route feeds it the same three events, in the pixels of the picture: ``down(x, y)``, ``move(x, y)``
(which turns the camera by the distance moved since the last event, half a degree a pixel) and ``up()``; code
turns it by angles with ``turn(d_azimuth, d_elevation)``. Elevation stays within ±89° so the camera never flips
over the pole. ``generation`` counts the camera's changes: a picture made for another generation shows another
view (the frame cache keys its frames with it).
"""
from __future__ import annotations

import math

import numpy as np

from . import transforms as T
from .scene import Camera

DEGREES_PER_PIXEL = 0.5
MAX_ELEVATION = 89.0


class Orbit:
    """Azimuth, elevation and distance of a camera about its target, turned by drags; ``camera`` is the current one."""

    def __init__(self, camera: Camera, degrees_per_pixel: float = DEGREES_PER_PIXEL):
        self.degrees_per_pixel = float(degrees_per_pixel)
        self.generation = 0
        self._last = None           # the pointer's position while a button is down
        self._take(camera)

    def reset(self, camera: Camera) -> None:
        """Back to this camera (a rollback): its azimuth, elevation and distance about its target."""
        if camera is not self.camera:
            self._take(camera)
            self.generation += 1

    def _take(self, camera: Camera) -> None:
        eye, target = np.asarray(camera.eye, float), np.asarray(camera.target, float)
        d = eye - target
        dist = float(np.linalg.norm(d))
        self.azimuth = math.degrees(math.atan2(d[0], d[2]))
        self.elevation = math.degrees(math.asin(float(np.clip(d[1] / dist, -1.0, 1.0))))
        self.distance, self.target = dist, tuple(target)
        self._base, self.camera = camera, camera

    @property
    def dragging(self) -> bool:
        """True between a pointer down and its pointer up."""
        return self._last is not None

    def down(self, x: float, y: float) -> None:
        """A button pressed on the picture at (x, y)."""
        self._last = (float(x), float(y))

    def move(self, x: float, y: float) -> bool:
        """The pointer at (x, y): while a button is down, turn by the distance moved; True when the camera turned."""
        if self._last is None:
            return False
        dx, dy = float(x) - self._last[0], float(y) - self._last[1]
        self._last = (float(x), float(y))
        if dx == 0 and dy == 0:
            return False
        self.turn(-self.degrees_per_pixel * dx, self.degrees_per_pixel * dy)
        return True

    def up(self) -> bool:
        """The button released; True when a drag ended (the picture at rest is then drawn exactly)."""
        was, self._last = self._last is not None, None
        return was

    def turn(self, d_azimuth: float, d_elevation: float) -> Camera:
        """Turn about the target by these angles (degrees); the new camera."""
        d_azimuth = T.number(d_azimuth, "d_azimuth")
        d_elevation = T.number(d_elevation, "d_elevation")
        self.azimuth = (self.azimuth + d_azimuth) % 360
        self.elevation = float(np.clip(self.elevation + d_elevation, -MAX_ELEVATION, MAX_ELEVATION))
        base = self._base
        self.camera = Camera.orbit(self.azimuth, self.elevation, self.distance, self.target, up=base.up,
                                   fovy=base.fovy, near=base.near, far=base.far)
        self.generation += 1
        return self.camera
