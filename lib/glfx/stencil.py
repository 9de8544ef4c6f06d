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

from . import meshes, scene as S, transforms as T, controls as V  # S: the classes take a scene= argument
from .figures import RendererFigure
from .i18n import N_, _
from .images import depth_image, label, side_by_side, stencil_image
from .stencil_state import (ALL_BITS, BITS, FACES, FUNCTIONS, MAX_BITS, OPERATIONS, Face, _check_int, apply, clear,
                            clear_columns, current, disabled, simulate, state, stencil_bits, stencil_op, stencil_test, two_sided)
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
        raise ValueError(_("rectangle ({x0}, {y0}, {x1}, {y1}) must lie inside the {w}x{h} window, x0 < x1, y0 < "
                           "y1").format(
            x0=x0, y0=y0, x1=x1, y1=y1, w=w, h=h))
    if not -1 < z < 1:
        raise ValueError(_("z must lie inside the depth range (-1, 1), got {z}").format(z=z))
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


def planar_shadow_y(towards, y: float = 0.0):
    """Squash points onto the plane y = const along parallel rays from a sun in direction towards (GL_POSITION w = 0)."""
    d = T.vector(towards, _("direction towards the light"), 3)
    if d[1] <= 0:
        raise ValueError(_("the light must be above the floor (direction towards it with positive y) to cast onto "
                           "it, got {towards}").format(
            towards=towards))
    return T.planar_projection((0.0, 1.0, 0.0, -float(y)), (*d, 0.0)) / d[1]  # scaled so that w = 1


def chapter_scene(floor_size: float = 3.0):
    """The demo scene on a smaller floor (so reflections and shadows would spill), lighter meshes, a closer camera."""
    sc = S.demo_scene(floor_size=floor_size)
    lighter = {"sphere": meshes.sphere(0.5, 24, 48), "torus": meshes.torus(0.45, 0.16, 48, 24)}
    for obj in sc.objects:
        obj.mesh = lighter.get(obj.name, obj.mesh)
    sc.camera = S.Camera.orbit(20, 28, 5.6, target=(0.0, 0.3, 0.0))
    return sc


FLOOR_PLANE = (0.0, 1.0, 0.0, 0.0)
STEPS = (
    N_("1. the floor into the stencil: ALWAYS, ref 1, REPLACE (colour masked off, no depth, no lighting)"),
    N_("2. the reflections, where the stencil is EQUAL to 1, KEEP"),
    N_("3. the floor itself, blended over its reflections"),
    N_("4. the shadows, where the stencil is EQUAL to 1 (INCR on pass: each pixel darkened once)"),
    N_("5. the real objects"),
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

        Step 4 runs without the depth test: in this order nothing stands in front of the floor yet, so the stencil
        alone places the shadows (chapter 06 keeps the test and a polygon offset instead; the colours are the same,
        tests/test_result.py checks it). From under the floor steps 2 and 4 are skipped and step 3 draws its back.
        """
        if isinstance(upto, bool) or upto not in (0, 1, 2, 3, 4, 5):
            raise ValueError(_("upto must be a step number from 0 to 5, got {upto!r}").format(upto=upto))
        sw = (switches or Switches()).but(**changes)
        S, r, sc = self.S, self.renderer, self.scene
        cam = camera or self.camera
        shots = []
        r.clear(self.BACKGROUND, stencil=0)
        above = S.facing(FLOOR_PLANE, cam)   # under the floor: no reflection or shadow on its top can be seen
        steps = [None,
                 lambda: self._step1(cam, sw.color_mask, sw.plain_stencil_pass),
                 lambda: above and self._step2(cam, sw.stencil),
                 lambda: self._step3(cam, sw.reflectivity, above),
                 lambda: above and self._step4(cam, sw.stencil, sw.stencil_once, sw.shadow_alpha),
                 lambda: r.draw(sc.objects, cam, sc.lights, state=S.RenderState(cull="BACK"), label=_("5 objects"))]
        for i in range(1, upto + 1):
            steps[i]()
            if snapshots:
                shots.append({"step": i, "label": _(STEPS[i - 1]), **snapshot(r), "log": list(r.log)})
        return shots

    def _step1(self, cam, color_mask, plain):
        S = self.S
        st = (S.RenderState(depth_test=False, depth_write=False, lighting=False, color_override=(1, 1, 1, 1))
              if plain else S.RenderState())
        if color_mask:
            st = st.but(color_mask=(False, False, False, False))
        with state("ALWAYS", 1, 0xFF, "KEEP", "KEEP", "REPLACE"):
            self.renderer.draw([self.scene.floor], cam, self.scene.lights, state=st, label=_("1 floor -> stencil"))

    def _step2(self, cam, stencil_on):
        S = self.S
        st = S.RenderState(cull="BACK", front_face="CW", clip_plane=(0.0, -1.0, 0.0, 0.0))
        with state("EQUAL", 1, 0xFF, "KEEP", "KEEP", "KEEP", enabled=stencil_on):
            self.renderer.draw(self.scene.objects, cam, self._mirror_lights, extra=mirror_y(), state=st,
                               label=_("2 reflections"))

    def _step3(self, cam, reflectivity, above):
        S, r = self.S, self.renderer
        if not above:   # seen from below: the floor's back, opaque (steps 2 and 4 were skipped)
            r.draw([self.scene.floor], cam, (), state=S.underside_state(), label=_("3 floor seen from below"))
            return
        blend = S.Blend("SRC_ALPHA", "ONE_MINUS_SRC_ALPHA", src_alpha="ONE")
        r.draw([self._floor(1 - reflectivity)], cam, self.scene.lights, label=_("3 floor"),
               state=S.RenderState(cull="BACK", blend=blend))

    def _step4(self, cam, stencil_on, once, alpha):
        S = self.S
        d = np.asarray(self.light.vector[:3])
        st = S.RenderState(depth_test=False, depth_write=False, lighting=False, color_override=(0, 0, 0, alpha),
                           blend=S.Blend("ZERO", "SRC_ALPHA", src_alpha="ZERO", dst_alpha="ONE"))
        with state("EQUAL", 1, 0xFF, "KEEP", "KEEP", "INCR" if once else "KEEP", enabled=stencil_on):
            self.renderer.draw(self.scene.objects, cam, (), extra=planar_shadow_y(d, 0.0), state=st,
                               label=_("4 shadows"))

    def floor_coverage(self, camera=None) -> np.ndarray:
        """The floor's footprint on screen, from its colour alone (drawn white on black, no stencil)."""
        S, r = self.S, self.renderer
        r.clear((0, 0, 0, 1))
        with disabled():
            r.draw([self.scene.floor], camera or self.camera, (),
                   state=S.RenderState(depth_test=False, lighting=False, color_override=(1, 1, 1, 1)))
        return r.read()[..., 0] > 127

    @V.checked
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

    @staticmethod
    def disabled(**values) -> dict:
        """The controls these values make irrelevant, with the reasons: the stencil switch before step 2, the guard
        before step 4 or without the stencil test."""
        step, on = int(values.get("step", 5)), values.get("stencil", True)
        off = {"stencil": _("the stencil test starts in step 2: step 1 only writes the floor into it")} \
            if step < 2 else {}
        if step < 4:
            off["stencil_once"] = _("the guard (INCR) belongs to step 4, the shadows: move to step 4 or 5")
        elif not on:
            off["stencil_once"] = _("the guard works through the stencil test, which is off")
        return off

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


PATTERNS = ("ramp", "bars", "binoculars", "floor", "overdraw")
def ramp_values(width: int) -> np.ndarray:
    """The ramp pattern's stored value in each column: 0 at the left edge growing to 255 at the right (256 x / width)."""
    return (np.arange(int(width)) * 256) // int(width)


_CASES = {"fail": N_("the stencil test failed"), "zfail": N_("the stencil test passed, the depth test failed"),
          "zpass": N_("both tests passed")}


def explorer_disabled(func="LEQUAL", fail="KEEP", zfail="KEEP", zpass="KEEP", writemask=255, enabled=True,
                      **_values) -> dict:
    """The stencil explorer's controls that these values make irrelevant, each with the reason (the viewer greys
    them out and shows it)."""
    if not enabled:                              # glDisable(GL_STENCIL_TEST): no test, no write
        return dict.fromkeys(("func", "ref", "mask", "fail", "zfail", "zpass", "writemask"),
                             _("the stencil test is off (glDisable(GL_STENCIL_TEST)): nothing is tested or written"))
    off = {}
    if func in ("ALWAYS", "NEVER"):
        off["mask"] = _("GL_ALWAYS and GL_NEVER compare nothing, so there is nothing to mask")
        if func == "ALWAYS":
            off["fail"] = _("under GL_ALWAYS the stencil test never fails")
        else:
            off["zfail"] = off["zpass"] = _("under GL_NEVER the stencil test never passes")
        used = {"ALWAYS": (zfail, zpass), "NEVER": (fail,)}[func]
        if "REPLACE" not in used:
            off["ref"] = _("the reference is neither compared (GL_ALWAYS, GL_NEVER) nor written (no REPLACE)")
    if int(writemask) == 0:
        for name in ("fail", "zfail", "zpass"):
            off.setdefault(name, _("the write mask 0 protects every bit: no operation changes anything"))
    if all(op == "KEEP" for op in (fail, zfail, zpass)):
        off["writemask"] = _("every operation is KEEP: nothing is written, so there is nothing to protect")
    return off


class ExplorerFigure(_StencilFigure):
    """The stencil explorer: write a pattern into the stencil, then draw the scene under any func, ref, mask, ops.

    The scene is drawn objects first, then the floor, so the floor's fragments behind the objects fail the depth
    test: that is where zfail runs. One pixel is picked (pick_x, pick_y): marked with a cross, and the caption
    reads out its stored value before and after, the test with the numbers, and how many pixels each case changed.
    """

    title = "glStencilFunc(func, ref, mask) + glStencilOp(fail, zfail, zpass) + glStencilMask"
    main = "ref"

    def __init__(self, size=(512, 512), renderer=None, scene=None):
        super().__init__(size, renderer, scene)
        if scene is None:   # closer than the chapter's camera: the floor spans the window, so every ref matters
            self.camera = self.S.Camera.orbit(10, 40, 4.8, target=(0.15, 0.2, 0.0))
        self._mask_tex = binoculars()
        self._objects_cache = {}
        self._last = None          # the values and the buffers of the last frame, for the caption

    def disabled(self, **values) -> dict:
        """The controls these values make irrelevant, with the reasons (see explorer_disabled)."""
        return explorer_disabled(**values)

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

    def write_pattern(self, pattern: str = "ramp", clear_value: int = 0, camera=None) -> None:
        """Clear (glClearStencil(clear_value)) and write a pattern into the stencil buffer only."""
        if pattern not in PATTERNS:
            raise ValueError(_("unknown stencil pattern {pattern!r}; valid patterns: {patterns}").format(
                pattern=pattern, patterns=', '.join(PATTERNS)))
        S, r, cam = self.S, self.renderer, camera or self.camera
        r.clear(self.BACKGROUND, stencil=_check_int(_("clear value"), clear_value, 0, (1 << BITS) - 1))
        mask_only = S.RenderState(depth_test=False, depth_write=False, lighting=False, color_mask=(False,) * 4)
        if pattern == "floor":
            with state("ALWAYS", 1, zpass="REPLACE"):
                r.draw([self.scene.floor], cam, (), state=mask_only, label=_("floor -> stencil"))
        elif pattern == "overdraw":
            with state("ALWAYS", 0, zpass="INCR"):
                r.draw(self.scene.everything, cam, (), state=mask_only, label=_("overdraw count"))
        elif pattern == "ramp":   # column x holds 256 x / width: one scissored glClear per value
            clear_columns(r.target, ramp_values(r.size[0]))
        elif pattern == "bars":
            with state("ALWAYS", 0, zpass="INCR"):
                r.draw(self._pattern_objects(pattern, cam), cam, (), state=mask_only, label="bars")
        else:
            with state("ALWAYS", 1, zpass="REPLACE"):
                r.draw(self._pattern_objects(pattern, cam), cam, (), state=mask_only, label="binoculars")

    def draw(self, func="LEQUAL", ref=150, mask=0xFF, fail="KEEP", zfail="KEEP", zpass="KEEP", writemask=0xFF,
             pattern="ramp", enabled=True, clear_value=0, camera=None, before: list | None = None) -> None:
        """The pattern, then the whole scene drawn with this stencil state (glStencilFunc, glStencilOp, glStencilMask).

        The objects go first and the floor last, so the floor behind them fails the depth test (zfail).
        With a list as `before`, the stencil buffer between the two is read back and appended to it.
        """
        cam = camera or self.camera
        face = Face(func, ref, mask, fail, zfail, zpass, writemask)  # refuse bad values before drawing anything
        self.write_pattern(pattern, clear_value, cam)
        if before is not None:
            before.append(self.renderer.target.read_stencil())
        with state(face.func, face.ref, face.mask, face.fail, face.zfail, face.zpass, writemask=face.writemask,
                   enabled=enabled):
            self.renderer.draw([*self.scene.objects, self.scene.floor], cam, self.scene.lights,
                               state=self.S.RenderState(cull="BACK"),
                               label=f"scene, {face.func} {face.ref} {face.mask:#x}")

    @V.checked
    def render(self, func="LEQUAL", ref=150, mask=255, fail="KEEP", zfail="KEEP", zpass="KEEP", writemask=255,
               pattern="ramp", enabled=True, pick_x=None, pick_y=None, camera=None) -> np.ndarray:
        """The figure's frame: the colour buffer, and beside it the stencil after the pass (top) and before (bottom).

        A cross marks the picked pixel (pick_x, pick_y, in pixels of the colour buffer, from the top-left).
        """
        before = []
        self.draw(func, ref, mask, fail, zfail, zpass, writemask, pattern, enabled, camera=camera, before=before)
        t = self.renderer.target
        color = t.read()
        color[..., 3] = 255
        after = t.read_stencil()
        w, h = self.renderer.size
        px, py = self._pick(pick_x, pick_y)
        self._last = (dict(func=func, ref=int(ref), mask=int(mask), fail=fail, zfail=zfail, zpass=zpass,
                           writemask=int(writemask), enabled=enabled, x=px, y=py), before[0], after, color)
        vmax = max(4, int(after.max()), int(before[0].max()))
        small = (slice(None, None, 2), slice(None, None, 2))
        top = _cross(stencil_image(after[small], vmax=vmax), px // 2, py // 2)
        bottom = _cross(stencil_image(before[0][small], vmax=vmax), px // 2, py // 2)
        column = np.vstack([label(top, _("stencil after (0..{vmax})").format(vmax=vmax)),
                            label(bottom, _("before: the pattern"))])
        return side_by_side(label(_cross(color, px, py), _("colour")), column[: color.shape[0]])

    def _pick(self, pick_x, pick_y):
        w, h = self.renderer.size
        px = w // 2 if pick_x is None else int(np.clip(int(pick_x), 0, w - 1))
        py = h // 2 if pick_y is None else int(np.clip(int(pick_y), 0, h - 1))
        return px, py

    def controls(self) -> list:
        """glStencilFunc's three arguments, glStencilOp's three, glStencilMask, the pattern, the picked pixel."""
        w, h = self.renderer.size
        return [V.choice("func", FUNCTIONS, "LEQUAL"), V.int_slider("ref", 0, 255, 150),
                V.int_slider("mask", 0, 255, 255),
                V.choice("fail", OPERATIONS, "KEEP"), V.choice("zfail", OPERATIONS, "KEEP"),
                V.choice("zpass", OPERATIONS, "KEEP"), V.int_slider("writemask", 0, 255, 255),
                V.choice("pattern", PATTERNS, "ramp"), V.toggle("enabled", True, "glEnable(GL_STENCIL_TEST)"),
                V.int_slider("pick_x", 0, w - 1, w // 2, label="picked pixel x"),
                V.int_slider("pick_y", 0, h - 1, h // 2, label="picked pixel y")]

    def readout(self) -> dict:
        """The last frame's numbers: the picked pixel's stored values and test, and the pixels each case changed."""
        if self._last is None:
            raise ValueError(_("nothing rendered yet: call render() first"))
        v, before, after, color = self._last
        stored, now = int(before[v["y"], v["x"]]), int(after[v["y"], v["x"]])
        passed = bool(stencil_test(v["func"], v["ref"], v["mask"], stored)) if v["enabled"] else None
        changed = before != after
        return {"x": v["x"], "y": v["y"], "before": stored, "after": now, "passed": passed,
                "left": v["ref"] & v["mask"], "right": stored & v["mask"],
                "changed": int(changed.sum()), "values": v,
                "candidates": {case: int(stencil_op(v[case], stored, v["ref"], writemask=v["writemask"]))
                               for case in _CASES}}

    def caption(self) -> str:
        """The picked pixel's test with the numbers filled in, and how many stencil values the pass changed (HTML)."""
        r = self.readout()
        v = r["values"]
        head = _("pixel ({x}, {y}): stored {before} before the pass, {after} after it").format(
            x=r["x"], y=r["y"], before=r["before"], after=r["after"])
        if r["passed"] is None:
            return _("{head}<br>GL_STENCIL_TEST disabled: no test, nothing written ({changed} values changed)"
                     ).format(head=head, changed=r["changed"])
        verdict = _("passes") if r["passed"] else _("fails")
        test = _("({ref} &amp; {mask:#04x}) {func} ({stored} &amp; {mask:#04x}) = {left} {func} {right}: "
                 "the stencil test {verdict}").format(ref=v["ref"], mask=v["mask"], func=v["func"],
                                                      stored=r["before"], left=r["left"], right=r["right"],
                                                      verdict=verdict)
        cases = ["fail"] if not r["passed"] else ["zfail", "zpass"]
        ops = _("; ").join(_("{case} ({when}): {op} gives {value}").format(case=c, when=_(_CASES[c]), op=v[c],
                                                                          value=r["candidates"][c]) for c in cases)
        return _("{head}<br>{test}<br>{ops} (the first fragment here; the floor behind an object is a second one)"
                 "<br>the pass changed {changed} stencil values").format(head=head, test=test, ops=ops,
                                                                          changed=r["changed"])


def _cross(image, x: int, y: int) -> np.ndarray:
    """A copy of the image with a red cross centred on pixel (x, y) (column, row from the top-left), sized to the
    image (arms of 4 % of its width, at least 6 px; 3 px thick from 384 px up), so it stays easy to see."""
    out = np.array(image, np.uint8, copy=True)
    h, w = out.shape[:2]
    arm, half = max(6, w // 25), max(1, w // 192) // 2
    x, y = min(max(x, 0), w - 1), min(max(y, 0), h - 1)
    out[max(y - half, 0):y + half + 1, max(x - arm, 0):x + arm + 1] = (255, 40, 40, 255)
    out[max(y - arm, 0):y + arm + 1, max(x - half, 0):x + half + 1] = (255, 40, 40, 255)
    return out
