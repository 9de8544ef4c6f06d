"""Chapter 05, the stencil buffer: the slides' five-step scenario and the stencil explorer.

The stencil state itself (``state``, ``Face``, ``apply``, ``stencil_test``, ``stencil_op``, ``simulate`` ...) lives
in ``glfx.stencil_state``, which the other chapters import; its names stay importable from here
(``glfx.stencil.stencil_test``, ``glfx.stencil.stencil_op``, ``glfx.stencil.state`` are the pinned API).
The buffers as pictures (``stencil_image``, ``depth_image``, ``show_buffers`` ...) live in ``glfx.images``.
``Scenario`` runs the slides' five steps (floor, reflections, floor, shadows, objects) and ``Explorer`` is
chapter 05's interactive figure.
"""
from __future__ import annotations

import numpy as np

from . import meshes, scene as S, transforms as T, viewer as V  # S: the classes take a scene= argument
from .figures import RendererFigure
from .images import depth_image, side_by_side, stencil_image
from .stencil_state import (ALL_BITS, BITS, FACES, FUNCTIONS, MAX_BITS, OPERATIONS, Face, _check_int, apply, clear,
                            current, disabled, simulate, state, stencil_bits, stencil_op, stencil_test, two_sided)
from .switches import Switches

__all__ = ["ALL_BITS", "BITS", "FACES", "FUNCTIONS", "MAX_BITS", "OPERATIONS", "Face", "apply", "clear", "current",
           "disabled", "simulate", "state", "stencil_bits", "stencil_op", "stencil_test", "two_sided",
           "snapshot", "screen_rect", "rect_coverage", "mirror_y", "planar_shadow_y", "chapter_scene", "STEPS",
           "binoculars", "PATTERNS", "ExplorerFigure", "ScenarioFigure"]


def snapshot(renderer) -> dict:
    """The three buffers now: colour (H, W, 4), depth (H, W) and stencil (H, W)."""
    t = renderer.target
    return {"color": t.read(), "depth": t.read_depth(), "stencil": t.read_stencil()}


# ---------------------------------------------------------------------------------------------------------------
# Drawing helpers: objects placed in window pixels, the slides' scenario, the explorer figure
# ---------------------------------------------------------------------------------------------------------------
def screen_rect(x0, y0, x1, y1, size, camera, *, z: float = 0.0, back_facing: bool = False, material=None,
                texture=None, alpha_test: float = 0.0, name: str = "rect"):
    """A quad covering the window pixels [x0, x1) x [y0, y1) (top-down rows) at depth z in [-1, 1] (NDC).

    Its model matrix undoes the camera (inverse of projection @ view), so coverage is exact and known in
    advance: with edges on pixel boundaries, a pixel is covered when its centre is inside the rectangle.
    back_facing mirrors the quad so it is wound clockwise on screen (the back face).
    """
    w, h = size
    if not (0 <= x0 < x1 <= w and 0 <= y0 < y1 <= h):
        raise ValueError(f"rectangle ({x0}, {y0}, {x1}, {y1}) must lie inside the {w}x{h} window, x0 < x1, y0 < y1")
    if not -1 < z < 1:
        raise ValueError(f"z must lie inside the depth range (-1, 1), got {z}")
    nx0, nx1 = 2 * x0 / w - 1, 2 * x1 / w - 1
    ny0, ny1 = 1 - 2 * y1 / h, 1 - 2 * y0 / h
    ndc = T.translate((nx0 + nx1) / 2, (ny0 + ny1) / 2, z) @ T.scale((nx1 - nx0) / 2 * (-1 if back_facing else 1),
                                                                      (ny1 - ny0) / 2, 1)
    clip_from_world = camera.projection(w / h) @ camera.view()
    model = np.linalg.inv(clip_from_world) @ ndc
    global _QUAD
    if _QUAD is None:
        _QUAD = meshes.quad(2.0, 2.0)
    return S.Object(_QUAD, model, material or S.Material((1, 1, 1, 1)), name=name, texture=texture,
                    alpha_test=alpha_test)


_QUAD = None


def rect_coverage(x0, y0, x1, y1, size) -> np.ndarray:
    """The CPU rasterisation of screen_rect: a bool (H, W) mask of the pixels whose centres it covers."""
    w, h = size
    cx, cy = np.arange(w) + 0.5, np.arange(h) + 0.5
    return ((cy >= y0) & (cy < y1))[:, None] & ((cx >= x0) & (cx < x1))[None, :]


def mirror_y():
    """The slides' horizontal mirror glScalef(1, -1, 1) (a reflection in the floor y = 0)."""
    return T.mirror((0.0, 1.0, 0.0, 0.0))


def planar_shadow_y(direction, y: float = 0.0):
    """Squash points onto the plane y = const along parallel light rays travelling along direction."""
    d = T.vector(direction, "light direction", 3)
    if d[1] >= 0:
        raise ValueError(f"the light's rays must travel downwards (negative y) to cast onto the floor, got {direction}")
    return T.planar_projection((0.0, 1.0, 0.0, -float(y)), (*d, 0.0)) / d[1]  # scaled so that w = 1


def chapter_scene(floor_size: float = 3.0):
    """The demo scene on a smaller floor (so reflections and shadows would spill), lighter meshes, a closer camera."""
    sc = S.demo_scene(floor_size=floor_size)
    lighter = {"sphere": meshes.sphere(0.5, 24, 48), "torus": meshes.torus(0.45, 0.16, 48, 24)}
    for obj in sc.objects:
        obj.mesh = lighter.get(obj.name, obj.mesh)
    sc.camera = S.Camera.orbit(20, 28, 5.6, target=(0.0, 0.3, 0.0))
    return sc


STEPS = (
    "1. the floor into the stencil: ALWAYS, ref 1, REPLACE (colour masked off, no depth, no lighting)",
    "2. the reflections, where the stencil is EQUAL to 1, KEEP",
    "3. the floor itself, blended over its reflections",
    "4. the shadows, where the stencil is EQUAL to 1 (INCR on pass: each pixel darkened once)",
    "5. the real objects",
)


class _StencilFigure(RendererFigure):
    """What chapter 05's figures share: the chapter's scene on a dark background."""

    samples = 0   # they show and count stencil values, one per pixel
    BACKGROUND = (0.10, 0.10, 0.13, 1.0)
    make_scene = staticmethod(chapter_scene)

    def __init__(self, size=(512, 512), renderer=None, scene=None):
        self.S = S
        super().__init__(size, renderer, scene)


class ScenarioFigure(_StencilFigure):
    """The slides' five-step scenario on the demo scene, with a switch for every precaution."""

    title = "The five-step scenario: colour | stencil over depth"
    main = "step"

    def __init__(self, size=(512, 512), scene=None, renderer=None):
        super().__init__(size, renderer, scene)
        self.light = self.scene.lights[0]
        f = self.scene.floor
        self._floor_tex = f.texture
        self._mirror_lights = [light.transformed(mirror_y()) for light in self.scene.lights]

    def _floor(self, alpha):
        S, f = self.S, self.scene.floor
        return S.Object(f.mesh, f.model, S.Material((1, 1, 1, alpha), specular=f.material.specular),
                        name="floor", texture=f.texture)

    def draw(self, upto: int = 5, *, camera=None, switches: Switches | None = None, snapshots: bool = False,
             **changes) -> list:
        """Clear, then draw steps 1 .. upto; with snapshots=True, the buffers after each step.

        The precautions are ``switches`` (glfx.switches, every one on by default) with ``changes`` by name:
        stencil=False draws steps 2 and 4 without the stencil test (they spill past the floor);
        color_mask=False lets step 1 write the floor into the colour buffer (glDrawBuffer(GL_NONE) forgotten);
        plain_stencil_pass=False draws step 1 with depth test, depth writes and lighting, as a normal pass;
        stencil_once=False keeps the stencil in step 4, so overlapping shadow triangles darken twice;
        reflectivity and shadow_alpha are step 3's and step 4's blends.
        """
        if isinstance(upto, bool) or upto not in (0, 1, 2, 3, 4, 5):
            raise ValueError(f"upto must be a step number from 0 to 5, got {upto!r}")
        sw = (switches or Switches()).but(**changes)
        S, r, sc = self.S, self.renderer, self.scene
        cam = camera or self.camera
        shots = []
        r.clear(self.BACKGROUND, stencil=0)
        steps = [None,
                 lambda: self._step1(cam, sw.color_mask, sw.plain_stencil_pass),
                 lambda: self._step2(cam, sw.stencil),
                 lambda: r.draw([self._floor(1 - sw.reflectivity)], cam, sc.lights, label="3 floor",
                                state=S.RenderState(cull="BACK", blend=S.Blend("SRC_ALPHA", "ONE_MINUS_SRC_ALPHA",
                                                                                     src_alpha="ONE"))),
                 lambda: self._step4(cam, sw.stencil, sw.stencil_once, sw.shadow_alpha),
                 lambda: r.draw(sc.objects, cam, sc.lights, state=S.RenderState(cull="BACK"), label="5 objects")]
        for i in range(1, upto + 1):
            steps[i]()
            if snapshots:
                shots.append({"step": i, "label": STEPS[i - 1], **snapshot(r), "log": list(r.log)})
        return shots

    def _step1(self, cam, color_mask, plain):
        S = self.S
        st = (S.RenderState(depth_test=False, depth_write=False, lighting=False, color_override=(1, 1, 1, 1))
              if plain else S.RenderState())
        if color_mask:
            st = st.but(color_mask=(False, False, False, False))
        with state("ALWAYS", 1, 0xFF, "KEEP", "KEEP", "REPLACE"):
            self.renderer.draw([self.scene.floor], cam, self.scene.lights, state=st, label="1 floor -> stencil")

    def _step2(self, cam, stencil_on):
        S = self.S
        st = S.RenderState(cull="BACK", front_face="CW", clip_plane=(0.0, -1.0, 0.0, 0.0))
        with state("EQUAL", 1, 0xFF, "KEEP", "KEEP", "KEEP", enabled=stencil_on):
            self.renderer.draw(self.scene.objects, cam, self._mirror_lights, extra=mirror_y(), state=st,
                               label="2 reflections")

    def _step4(self, cam, stencil_on, once, alpha):
        S = self.S
        d = np.asarray(self.light.vector[:3])
        st = S.RenderState(depth_test=False, depth_write=False, lighting=False, color_override=(0, 0, 0, alpha),
                           blend=S.Blend("ZERO", "SRC_ALPHA", src_alpha="ZERO", dst_alpha="ONE"))
        with state("EQUAL", 1, 0xFF, "KEEP", "KEEP", "INCR" if once else "KEEP", enabled=stencil_on):
            self.renderer.draw(self.scene.objects, cam, (), extra=planar_shadow_y(d, 0.0), state=st,
                               label="4 shadows")

    def floor_coverage(self, camera=None) -> np.ndarray:
        """The floor's footprint on screen, from its colour alone (drawn white on black, no stencil)."""
        S, r = self.S, self.renderer
        r.clear((0, 0, 0, 1))
        with disabled():
            r.draw([self.scene.floor], camera or self.camera, (),
                   state=S.RenderState(depth_test=False, lighting=False, color_override=(1, 1, 1, 1)))
        return r.read()[..., 0] > 127

    def render(self, step: int = 5, camera=None, **switches) -> np.ndarray:
        """The figure's frame after the chosen step: colour, and beside it stencil (top) over depth (bottom)."""
        self.draw(int(step), camera=camera, **switches)
        t = self.renderer.target
        color = t.read()
        color[..., 3] = 255
        h = color.shape[0]
        small = (slice(None, None, 2), slice(None, None, 2))
        column = np.vstack([stencil_image(t.read_stencil()[small], vmax=2), depth_image(t.read_depth()[small])])[:h]
        return side_by_side(color, column)

    def controls(self) -> list:
        """The figure's controls: the step, and one switch per precaution."""
        return [V.int_slider("step", 1, 5, 5, label="step (colour | stencil over depth)"),
                V.toggle("stencil", True, "stencil test in steps 2 and 4"),
                V.toggle("color_mask", True, "colour mask in step 1 (glDrawBuffer(GL_NONE))"),
                V.toggle("plain_stencil_pass", True, "step 1 without depth test or lighting"),
                V.toggle("stencil_once", True, "INCR in step 4 (no double blending)")]


def binoculars(size: int = 256) -> np.ndarray:
    """An (size, size, 4) RGBA texture whose alpha is two overlapping discs: an irregular stencil mask."""
    t = (np.arange(size) + 0.5) / size
    x, y = np.meshgrid(t, t)
    inside = ((x - 0.34) ** 2 + (y - 0.5) ** 2 < 0.27 ** 2) | ((x - 0.66) ** 2 + (y - 0.5) ** 2 < 0.27 ** 2)
    img = np.zeros((size, size, 4), np.uint8)
    img[..., :3] = 255
    img[..., 3] = np.where(inside, 255, 0)
    return img


PATTERNS = ("bars", "binoculars", "floor", "overdraw")


class ExplorerFigure(_StencilFigure):
    """The stencil explorer: write a pattern into the stencil, then draw the scene under any func, ref, mask, ops."""

    title = "glStencilFunc(func, ref, mask) + glStencilOp(fail, zfail, zpass) + glStencilMask"
    main = "func"

    def __init__(self, size=(512, 512), renderer=None, scene=None):
        super().__init__(size, renderer, scene)
        self._mask_tex = binoculars()
        self._objects_cache = {}

    def _pattern_objects(self, pattern, cam):
        w, h = self.renderer.size
        key = (pattern, w, h, cam.eye, cam.target)
        if key not in self._objects_cache:
            if pattern == "bars":  # three overlapping bars drawn with INCR: values 0 .. 3
                objs = [screen_rect(int(w * a), int(h * b), int(w * c), int(h * d), (w, h), cam)
                        for a, b, c, d in ((0.05, 0.10, 0.55, 0.90), (0.30, 0.20, 0.80, 0.80),
                                           (0.45, 0.30, 0.95, 0.70))]
            else:  # binoculars: one full-window quad, its texture's alpha discards the rest
                objs = [screen_rect(0, 0, w, h, (w, h), cam, texture=self._mask_tex, alpha_test=0.5)]
            self._objects_cache = {key: objs}
        return self._objects_cache[key]

    def write_pattern(self, pattern: str = "bars", clear_value: int = 0, camera=None) -> None:
        """Clear (glClearStencil(clear_value)) and write a pattern into the stencil buffer only."""
        if pattern not in PATTERNS:
            raise ValueError(f"unknown stencil pattern {pattern!r}; valid patterns: {', '.join(PATTERNS)}")
        S, r, cam = self.S, self.renderer, camera or self.camera
        r.clear(self.BACKGROUND, stencil=_check_int("clear value", clear_value, 0, (1 << BITS) - 1))
        mask_only = S.RenderState(depth_test=False, depth_write=False, lighting=False, color_mask=(False,) * 4)
        if pattern == "floor":
            with state("ALWAYS", 1, zpass="REPLACE"):
                r.draw([self.scene.floor], cam, (), state=mask_only, label="floor -> stencil")
        elif pattern == "overdraw":
            with state("ALWAYS", 0, zpass="INCR"):
                r.draw(self.scene.everything, cam, (), state=mask_only, label="overdraw count")
        elif pattern == "bars":
            with state("ALWAYS", 0, zpass="INCR"):
                r.draw(self._pattern_objects(pattern, cam), cam, (), state=mask_only, label="bars")
        else:
            with state("ALWAYS", 1, zpass="REPLACE"):
                r.draw(self._pattern_objects(pattern, cam), cam, (), state=mask_only, label="binoculars")

    def draw(self, func="EQUAL", ref=1, mask=0xFF, fail="KEEP", zfail="KEEP", zpass="KEEP", writemask=0xFF,
             pattern="bars", enabled=True, clear_value=0, camera=None, before: list | None = None) -> None:
        """The pattern, then the whole scene drawn with this stencil state (glStencilFunc, glStencilOp, glStencilMask).

        With a list as `before`, the stencil buffer between the two is read back and appended to it.
        """
        cam = camera or self.camera
        face = Face(func, ref, mask, fail, zfail, zpass, writemask)  # refuse bad values before drawing anything
        self.write_pattern(pattern, clear_value, cam)
        if before is not None:
            before.append(self.renderer.target.read_stencil())
        with state(face.func, face.ref, face.mask, face.fail, face.zfail, face.zpass, writemask=face.writemask,
                   enabled=enabled):
            self.renderer.draw(self.scene.everything, cam, self.scene.lights, state=self.S.RenderState(cull="BACK"),
                               label=f"scene, {face.func} {face.ref} {face.mask:#x}")

    def render(self, func="EQUAL", ref=1, mask=255, fail="KEEP", zfail="KEEP", zpass="KEEP", writemask=255,
               pattern="bars", enabled=True, camera=None) -> np.ndarray:
        """The figure's frame: the colour buffer, and beside it the stencil after the pass (top) and before (bottom)."""
        before = []
        self.draw(func, ref, mask, fail, zfail, zpass, writemask, pattern, enabled, camera=camera, before=before)
        t = self.renderer.target
        color = t.read()
        color[..., 3] = 255
        after = t.read_stencil()
        vmax = max(4, int(after.max()), int(before[0].max()))
        small = (slice(None, None, 2), slice(None, None, 2))
        column = np.vstack([stencil_image(after[small], vmax=vmax), stencil_image(before[0][small], vmax=vmax)])
        return side_by_side(color, column[: color.shape[0]])

    def controls(self) -> list:
        """The figure's controls: glStencilFunc's three arguments, glStencilOp's three, glStencilMask, the pattern."""
        return [V.choice("func", FUNCTIONS, "EQUAL"), V.int_slider("ref", 0, 255, 1), V.int_slider("mask", 0, 255, 255),
                V.choice("fail", OPERATIONS, "KEEP"), V.choice("zfail", OPERATIONS, "KEEP"),
                V.choice("zpass", OPERATIONS, "KEEP"), V.int_slider("writemask", 0, 255, 255),
                V.choice("pattern", PATTERNS, "bars"), V.toggle("enabled", True, "glEnable(GL_STENCIL_TEST)")]
