"""Chapter 07, what came next: the scene, its figures, and planar projection, shadow volumes and shadow maps side
by side, each artefact counted in pixels and each technique's cost measured.

This module composes the two technique modules (glfx.volumes, glfx.shadowmaps) as glfx.result composes chapters
01 to 05. Chapter 03's planar projection is written again here in 07's terms (a few lines on
glfx.transforms.planar_projection, the shared core; chapters do not import each other): the floor's shadowed
pixels are marked in the stencil and drawn again in ambient light only, which is what the other two techniques
draw in shadow, so the three frames can be compared pixel by pixel.

The reference every artefact is counted against is the z-fail shadow volumes with the infinite projection, whose
stencil counts tests/test_volumes.py checks against numpy; a pixel differs when some channel differs by more than
``THRESHOLD`` / 255.
"""
from __future__ import annotations

import html
import time
from dataclasses import dataclass, field

import moderngl
import numpy as np

from . import images, meshes, scene, shadowmaps, stencil_state, transforms as T, volumes
from . import controls as C  # the control specs (slider, choice, toggle) and their validator
from .figures import RendererFigure
from .i18n import N_, _

THRESHOLD = 8                # 1/255 steps: a pixel differs when a channel differs by more
LIGHT_KINDS = ("directional", "point")
TECHNIQUES = (N_("planar projection"), N_("shadow volumes"), N_("shadow maps"))


def technique_name(name: str) -> str:
    """A technique's name (one of TECHNIQUES) in the student's language, for a printed table."""
    if name not in TECHNIQUES:
        raise ValueError(_("unknown technique {name!r}; valid: {valid}").format(name=name, valid=", ".join(TECHNIQUES)))
    return _(name)
BACKGROUND = volumes.BACKGROUND
FLOOR_PLANE = (0.0, 1.0, 0.0, 0.0)


# ---------------------------------------------------------------------------------------------------------------
# The chapter's scene and light
# ---------------------------------------------------------------------------------------------------------------
def chapter_scene(detail: int = 1) -> scene.DemoScene:
    """The course's floor and objects rearranged so each technique meets its limits, and a wall behind them.

    The sphere floats above the cube, whose top and side it shadows (a receiver that is not the floor); the tilted
    torus shadows itself; the wall is a second plane, which a projection onto the floor cannot shadow. Every object
    is closed (the wall is a flat box), so every object casts a volume.
    """
    d = max(1, int(detail))
    sc = scene.demo_scene(detail=d)
    mat = {o.name: o.material for o in sc.objects}
    sc.objects = [
        scene.Object(meshes.sphere(0.42, 32 * d, 64 * d), T.translate(-0.45, 1.45, 0.45), mat["sphere"],
                     name="sphere"),
        scene.Object(meshes.cube(0.8), T.translate(0.25, 0.4, -0.45) @ T.rotate(25, (0, 1, 0)), mat["cube"],
                     name="cube"),
        scene.Object(meshes.torus(0.45, 0.16, 48 * d, 24 * d), T.translate(1.25, 0.62, 0.75) @ T.rotate(55, (1, 0, 0)),
                     mat["torus"], name="torus"),
        scene.Object(meshes.cube(1.0), T.translate(0.0, 0.9, -1.25) @ T.scale(4.0, 1.8, 0.1),
                     scene.Material((0.85, 0.82, 0.75, 1.0), specular=0.05), name="wall"),
    ]
    sc.camera = scene.Camera.orbit(10, 22, 6.9, target=(0.0, 0.5, 0.0))
    sc.lights = [light_at("directional", LIGHT_AZIMUTH, LIGHT_ELEVATION)]
    return sc


LIGHT_AZIMUTH, LIGHT_ELEVATION, LIGHT_DISTANCE = -25.0, 32.0, 4.5


def light_at(kind: str = "directional", azimuth: float = LIGHT_AZIMUTH, elevation: float = LIGHT_ELEVATION,
             distance: float = LIGHT_DISTANCE) -> scene.Light:
    """Sunlight from (azimuth, elevation) in degrees, or a lamp at that spot, distance from the floor's centre."""
    if kind not in LIGHT_KINDS:
        raise ValueError(_("unknown light kind {kind!r}; valid: {valid}").format(kind=kind,
                                                                              valid=', '.join(LIGHT_KINDS)))
    towards = T.orbit_eye(azimuth, elevation, 1.0)
    if kind == "directional":
        return scene.Light.directional(towards)
    return scene.Light.point(towards * T.number(distance, _("light distance")))


def casters_of(sc: scene.DemoScene) -> list:
    """What casts a volume: the closed objects (the floor, a single open quad, only receives)."""
    return list(sc.objects)


# ---------------------------------------------------------------------------------------------------------------
# Chapter 03's planar projection, in 07's terms
# ---------------------------------------------------------------------------------------------------------------
def planar_matrix(plane, light) -> np.ndarray:
    """The projection onto the plane from the light (GL_POSITION), its sign chosen so that w > 0 on the lit side."""
    m = T.planar_projection(plane, light)
    return m if float(T.check_plane(plane) @ T.check_light(light)) > 0 else -m


def draw_planar(renderer: scene.Renderer, sc: scene.DemoScene, camera: scene.Camera, light, *,
                background=BACKGROUND, meter=None) -> list:
    """Planar projected shadows: the scene lit, the visible floor marked 1 in the stencil, the casters flattened
    onto it (colour off) raising the marked pixels to 2, then the floor in ambient light where the stencil is 2."""
    light = light if isinstance(light, scene.Light) else scene.Light(tuple(T.check_light(light)))
    floor, others = sc.floor, [o for o in sc.everything if o is not sc.floor]
    renderer.clear(background, stencil=0)
    lit, mark = scene.RenderState(), scene.RenderState(depth_test=False, depth_write=False,
                                                       color_mask=(False,) * 4, lighting=False)
    flat = planar_matrix(FLOOR_PLANE, light.vector)
    steps = [
        (N_("floor, lit, writing 1 into the stencil"), stencil_state.state("ALWAYS", 1, zpass="REPLACE"),
         lambda change: renderer.draw([floor], camera, [light], state=change(lit))),
        (N_("the objects, lit, writing 0 where they hide the floor"), stencil_state.state("ALWAYS", 0, zpass="REPLACE"),
         lambda change: renderer.draw(others, camera, [light], state=change(lit))),
        (N_("the casters flattened onto the floor: 1 becomes 2"), stencil_state.state("EQUAL", 1, zpass="INCR"),
         lambda change: renderer.draw(casters_of(sc), camera, (), extra=flat, state=change(mark))),
        (N_("the floor in ambient light where the stencil is 2"), stencil_state.state("EQUAL", 2),
         lambda change: renderer.draw([floor], camera, (), state=change(lit.but(depth_func="LEQUAL")))),
    ]
    passes = []
    for label, stencil, redraw in steps:
        with stencil:
            redraw(lambda st: st)
        passes.append(_(label))
        if meter is not None:
            meter.measure(_(label), redraw)
    return passes


# ---------------------------------------------------------------------------------------------------------------
# Measuring: fill (fragments rasterised) per pass, milliseconds per frame
# ---------------------------------------------------------------------------------------------------------------
TOUCH = dict(depth_test=False, depth_write=False, color_mask=(False,) * 4, blend=None)


class FillMeter:
    """Counts the fragments each pass rasterises: the pass drawn again with every test off and nothing written,
    inside an occlusion query (GL_SAMPLES_PASSED then counts every fragment: the pass's fill, or pixels touched)."""

    def __init__(self, query):
        self.query = query
        self.rows: list = []

    def measure(self, label: str, redraw) -> None:
        with stencil_state.disabled():
            with self.query:
                redraw(lambda st: st.but(**TOUCH))
        self.rows.append((label, int(self.query.samples)))

    @property
    def total(self) -> int:
        return sum(n for _label, n in self.rows)


@dataclass
class Technique:
    """One technique's frame and what it cost: its image, its passes with the fragments each rasterised."""

    name: str
    image: np.ndarray
    passes: list = field(default_factory=list)
    ms: float | None = None

    @property
    def fill(self) -> int:
        return sum(n for _label, n in self.passes)


class Techniques:
    """The three techniques on one renderer: draw any of them, count their fill, time them (close() frees the
    shadow-volume drawer and the shadow map it made)."""

    def __init__(self, renderer: scene.Renderer, sc: scene.DemoScene | None = None):
        self.renderer = renderer
        self.scene = sc or chapter_scene()
        self.drawer = volumes.VolumeDrawer(renderer)
        self.smap = shadowmaps.ShadowMap(shadowmaps.Settings().resolution)
        # one occlusion query for every FillMeter (moderngl 5 cannot release a query: make it once)
        self.query = renderer.ctx.query(samples=True)

    def close(self) -> None:
        self.drawer.close()
        self.smap.close()

    def draw(self, name: str, camera, light, *, volume_settings=None, map_settings=None, meter=None):
        """Draw one technique's frame (no read-back); returns its passes' labels."""
        sc, r = self.scene, self.renderer
        if name == "planar projection":
            return draw_planar(r, sc, camera, light, meter=meter)
        if name == "shadow volumes":
            return volumes.draw_frame(r, self.drawer, sc.everything, casters_of(sc), camera, light,
                                      volume_settings, meter=meter).passes
        if name == "shadow maps":
            return shadowmaps.draw_frame(r, self.smap, sc.everything, sc.everything, camera, light, map_settings,
                                         meter=meter).passes
        raise ValueError(_("unknown technique {name!r}; valid: {valid}").format(name=name, valid=', '.join(TECHNIQUES)))

    def frame(self, name: str, camera, light, **settings) -> Technique:
        """One technique's frame with its passes and their fill (fragments rasterised, from occlusion queries)."""
        meter = FillMeter(self.query)
        self.draw(name, camera, light, meter=meter, **settings)
        return Technique(name, self.renderer.read(), meter.rows)

    def timed(self, name: str, camera, light, *, repeats: int = 5, **settings) -> float:
        """The median milliseconds of a whole frame of one technique, its read-back included (which waits for the
        GPU to finish)."""
        times = []
        for _i in range(repeats):
            t0 = time.perf_counter()
            self.draw(name, camera, light, **settings)
            self.renderer.read()
            times.append((time.perf_counter() - t0) * 1000)
        return float(np.median(times))


def artefacts(images_by_name: dict, threshold: int = THRESHOLD) -> dict:
    """Each technique's disagreement with the shadow volumes' frame, in pixels: too dark (a shadow where there is
    none: acne, aliasing) and too bright (light where there is shadow: a receiver it cannot shadow, peter-panning)."""
    ref = np.ascontiguousarray(images_by_name["shadow volumes"], np.uint8)
    out = {}
    for name, img in images_by_name.items():
        img = np.ascontiguousarray(img, np.uint8)
        where = np.flatnonzero(img.view(np.uint32) != ref.view(np.uint32))     # only the pixels that differ at all
        d = img.reshape(-1, 4)[where, :3].astype(np.int16) - ref.reshape(-1, 4)[where, :3]
        out[name] = {"too dark": int((d.min(axis=-1, initial=0) < -threshold).sum()),
                     "too bright": int((d.max(axis=-1, initial=0) > threshold).sum())}
    return out


# ---------------------------------------------------------------------------------------------------------------
# Greyed controls with their reasons
# ---------------------------------------------------------------------------------------------------------------
def greyed(reasons: dict) -> dict:
    """{control name: reason} with each reason in the student's language: what a figure's disabled() returns."""
    return {name: _(why) for name, why in reasons.items()}


def greyed_caption(reasons: dict) -> str:
    """The reasons of the greyed controls as HTML lines."""
    return "".join(_("<br><i>{name}</i> greyed: {why}").format(name=html.escape(k), why=html.escape(v))
                   for k, v in sorted(reasons.items()))


# ---------------------------------------------------------------------------------------------------------------
# A frame in parts, each kept while its inputs stay
# ---------------------------------------------------------------------------------------------------------------
def camera_key(camera) -> tuple:
    """What a camera's picture depends on, as a hashable key (its far plane included: inf for the infinite one)."""
    return (tuple(float(c) for c in camera.eye), tuple(float(c) for c in camera.target),
            tuple(float(c) for c in camera.up), float(camera.fovy), float(camera.near), float(camera.far))


def light_key(light) -> tuple:
    """A light as a hashable key: its GL_POSITION vector and colour."""
    return tuple(float(c) for c in light.vector), tuple(float(c) for c in light.color)


class Kept:
    """The last few values made by a function of hashable inputs (a figure's controls move one input at a time, so
    what the others decide is made once); the least recently used goes first."""

    def __init__(self, size: int = 4):
        self.size = size
        self._values: dict = {}

    def get(self, key, make):
        if key in self._values:
            self._values[key] = self._values.pop(key)        # most recent last
        else:
            self._values[key] = make()
            while len(self._values) > self.size:
                self._values.pop(next(iter(self._values)))
        return self._values[key]

    def clear(self) -> None:
        self._values.clear()


class VolumeParts:
    """The shadow-volume frame of chapter 07's figures in parts, each kept while its inputs stay: the depth pass's
    picture (ambient light: it depends on the camera), the lit pass's (every visible surface lit, drawn without the
    stencil test: the camera and the light), the volumes (the light and the edges lost) and the stencil counts
    (all of these and the counting). The frame is composed from them (``volumes.compose``): the lit picture where
    the stencil is 0, the ambient one elsewhere, which is what the lit pass with glStencilFunc(GL_EQUAL, 0) draws
    over the depth pass (tests/test_beyond.py checks it against volumes.draw_frame: the same counts, the same pixels). So moving the
    counting method redraws only the stencil pass, moving the light skips the depth pass, and two frames that differ
    only in their counting (z-pass against z-fail, a leak against the watertight volumes) share their scene passes.
    """

    def __init__(self, renderer: scene.Renderer, drawer: volumes.VolumeDrawer, sc: scene.DemoScene):
        self.renderer, self.drawer, self.scene = renderer, drawer, sc
        self._ambient, self._lit, self._depth_pictures = Kept(3), Kept(3), Kept(2)
        self._volumes, self._stencils = Kept(), Kept(8)
        self._depth = None           # (camera key, the renderer's stats of that frame): the depth the target holds
        self._image = None           # the texture paint() puts a frame back into the colour buffer through
        self.program = renderer.make_program("image.vert.glsl", "image.frag.glsl")

    def close(self) -> None:
        if self._image is not None:
            self._image.release()
            self._image = None

    def clear(self) -> None:
        """Forget every part (the scene changed)."""
        for k in (self._ambient, self._lit, self._depth_pictures, self._volumes, self._stencils):
            k.clear()
        self._depth = None

    def _drew_depth(self, cam) -> None:
        self._depth = (camera_key(cam), self.renderer.stats)

    def _scene_pass(self, cam, lights, state) -> np.ndarray:
        r = self.renderer
        r.clear(BACKGROUND, stencil=0)
        r.draw(self.scene.everything, cam, lights, state=state)
        self._drew_depth(cam)
        return r.read()

    def ambient(self, cam) -> np.ndarray:
        """The depth pass's picture: the scene in ambient light (its depth left in the buffer when drawn)."""
        return self._ambient.get(camera_key(cam), lambda: self._scene_pass(cam, (), volumes.DEPTH_STATE))

    def lit(self, cam, light) -> np.ndarray:
        """The lit pass's picture over every visible surface (no stencil test): the scene lit by the light."""
        # LEQUAL: where two surfaces tie in depth the last drawn wins, as in the lit pass (EQUAL over the depth pass)
        return self._lit.get((camera_key(cam), light_key(light)),
                             lambda: self._scene_pass(cam, [light], volumes.DEPTH_STATE.but(depth_func="LEQUAL")))

    def depth(self, cam) -> np.ndarray:
        """The depth buffer of the camera's frame (top-down float32)."""
        def read():
            self.hold_depth(cam)
            return self.renderer.target.read_depth()
        return self._depth_pictures.get(camera_key(cam), read)

    def hold_depth(self, cam) -> None:
        """Make the target hold the camera's depth buffer (a depth-only pass, unless it holds it already)."""
        if self._depth != (camera_key(cam), self.renderer.stats):
            r = self.renderer
            r.clear(BACKGROUND, stencil=0)
            r.draw(self.scene.everything, cam, (), state=volumes.DEPTH_STATE.but(color_mask=(False,) * 4,
                                                                                lighting=False))
            self._drew_depth(cam)

    def volumes(self, light, lost_edges: int = 0) -> list:
        """Every caster's shadow volume (the first losing lost_edges silhouette edges)."""
        return self._volumes.get((light_key(light), int(lost_edges)), lambda: volumes.build_volumes(
            casters_of(self.scene), light.vector, volumes.Settings(lost_edges=lost_edges)))

    def stencils(self, cam, light, settings: volumes.Settings) -> list:
        """The stencil after each stencil pass (one, two-sided; two otherwise): [(label, counts)]."""
        def count():
            self.hold_depth(cam)
            self.renderer.target.clear_stencil(0)
            out = []
            volumes.draw_counts(self.drawer, self.volumes(light, settings.lost_edges), cam, settings,
                                done=lambda label, _redraw: out.append((_(label),
                                                                        self.renderer.target.read_stencil())))
            return out
        return self._stencils.get((camera_key(cam), light_key(light), settings), count)

    def frame(self, cam, light, settings: volumes.Settings) -> tuple[np.ndarray, np.ndarray]:
        """(the shadowed frame, its stencil counts) for a VolumeCamera, a light and the counting's settings."""
        amb, lit = self.ambient(cam), self.lit(cam, light)
        stencil = self.stencils(cam, light, settings)[-1][1]
        return volumes.compose(amb, lit, stencil), stencil

    def paint(self, image) -> None:
        """Put a frame back into the colour buffer, pixel for pixel (depth and stencil left as they are)."""
        img = np.ascontiguousarray(np.asarray(image, np.uint8)[::-1])
        h, w = img.shape[:2]
        if self._image is None or self._image.size != (w, h):
            if self._image is not None:
                self._image.release()
            self._image = self.renderer.ctx.texture((w, h), 4)
            self._image.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self._image.write(img.tobytes())
        self.renderer.quad(self.program, state=scene.RenderState(depth_test=False, depth_write=False,
                                                                 lighting=False),
                           textures=[self._image], uniforms={"u_image": 0})

    def glass(self, cam, light, settings: volumes.Settings, image) -> np.ndarray:
        """The frame with the volumes drawn over it as translucent glass, depth-tested against the scene."""
        self.hold_depth(cam)
        self.paint(image)
        volumes.draw_glass(self.drawer, self.volumes(light, settings.lost_edges), cam, settings)
        return self.renderer.read()


class MapParts:
    """The shadow map of chapter 07's figures in parts: the depth map from the light (it depends on the light, the
    map's resolution and the casters) drawn once per light and resolution, with its picture; the comparison pass
    (the bias, the PCF) drawn every frame over it."""

    def __init__(self, renderer: scene.Renderer, sc: scene.DemoScene, resolution: int = 512):
        self.renderer, self.scene = renderer, sc
        self.smap = shadowmaps.ShadowMap(resolution)
        self._held = None            # (light key, resolution): what the map holds now
        self._pictures = Kept()

    def close(self) -> None:
        self.smap.close()

    def view(self, light) -> shadowmaps.LightView:
        return shadowmaps.light_view(light.vector, *shadowmaps.bounds(self.scene.everything))

    def hold(self, light, resolution: int) -> shadowmaps.LightView:
        """Make the map hold the light's depth at that resolution (its first pass, unless it holds it already)."""
        view = self.view(light)
        key = (light_key(light), int(resolution))
        if self._held != key:
            self.smap.resize(resolution)
            self.smap.render(self.renderer, self.scene.everything, view)
            self._held = key
        return view

    def picture(self, light, resolution: int, height: int) -> np.ndarray:
        """The depth map as a height x height grey picture."""
        def make():
            self.hold(light, resolution)
            return map_picture(self.smap.read(), height)
        return self._pictures.get((light_key(light), int(resolution), int(height)), make)

    def frame(self, camera, light, settings: shadowmaps.Settings, *, output: int = 0) -> shadowmaps.MapFrame:
        """The shadow-mapped frame (both passes; the first only when the map does not hold it already)."""
        view = self.hold(light, settings.resolution)
        return shadowmaps.draw_frame(self.renderer, self.smap, self.scene.everything, self.scene.everything, camera,
                                     light, settings, output=output, view=view, depth_map=False)


# ---------------------------------------------------------------------------------------------------------------
# The figures
# ---------------------------------------------------------------------------------------------------------------
def light_controls(azimuth=LIGHT_AZIMUTH, elevation=LIGHT_ELEVATION) -> list:
    """The sun's direction: azimuth and elevation sliders."""
    return [C.slider("azimuth", -180.0, 180.0, azimuth, 1.0, label=N_("light azimuth")),
            C.slider("elevation", 15.0, 85.0, elevation, 1.0, label=N_("light elevation"))]


HALF = (slice(None, None, 2), slice(None, None, 2))     # every other row and column: a half-size picture


def buffers_column(stencil, depth, height: int, vmax: int = 4) -> np.ndarray:
    """The stencil counts (top) over the depth buffer (bottom), each at half size, labelled: a column beside a frame."""
    top = images.label(images.stencil_image(np.ascontiguousarray(np.asarray(stencil)[HALF]), vmax=vmax),
                       _("stencil (0 dark .. {vmax}+ bright)").format(vmax=vmax))
    bottom = images.label(images.depth_image(np.asarray(depth)[HALF]), _("depth"))
    return np.vstack([top, bottom])[:height]


def stencil_column(stencil, picture, label: str, height: int, vmax: int = 4) -> np.ndarray:
    """The stencil counts (top) over another picture (bottom), each at half size, labelled."""
    top = images.label(images.stencil_image(np.ascontiguousarray(np.asarray(stencil)[HALF]), vmax=vmax),
                       _("stencil"))
    return np.vstack([top, images.label(np.asarray(picture)[HALF], label)])[:height]


def counts_over(color, stencil, vmax: int = 4) -> np.ndarray:
    """The colour frame with the stencil counts painted over it, half and half, where the count is not 0."""
    tint = images.stencil_image(np.asarray(stencil), vmax=vmax)
    out = np.array(color, np.uint8, copy=True)
    on = np.asarray(stencil) != 0
    out[on, :3] = ((out[on, :3].astype(np.uint16) + tint[on, :3]) // 2).astype(np.uint8)
    return out


class _Figure(RendererFigure):
    """What chapter 07's figures share: the chapter's scene, single-sample frames (they count pixels), a drawer for
    the volumes, the frame's parts kept by their inputs (VolumeParts), the last frame's numbers for the caption.

    set_draft(True) (the viewer's quick frames while a control moves, and its cache's) draws the same picture but
    leaves out what only the caption's numbers need (a figure that counts its artefacts against a reference it
    does not show); the frame at rest is drawn again with them."""

    samples = 0
    make_scene = staticmethod(chapter_scene)

    def __init__(self, size=(512, 512), renderer=None, scene=None):
        super().__init__(size, renderer, scene)
        self.drawer = volumes.VolumeDrawer(self.renderer)
        self.parts = VolumeParts(self.renderer, self.drawer, self.scene)
        self.draft = False
        self.last: dict = {}

    def set_draft(self, on: bool) -> None:
        """Quick frames while on: the same picture, the caption's counts left for the frame at rest."""
        super().set_draft(on)
        self.draft = bool(on)

    def close(self) -> None:
        """Release the parts and the drawer, then the renderer if this figure made it."""
        self.parts.close()
        self.drawer.close()
        super().close()

    def reference(self, camera, light, settings: volumes.Settings | None = None) -> np.ndarray:
        """The watertight frame (by default z-fail, far plane at infinity: the artefacts' reference) for this camera
        and light."""
        s = settings or volumes.Settings()
        return self.parts.frame(volumes.volume_camera(camera, None if s.infinite else s.far), light, s)[0]

    def caption(self) -> str:
        """The last frame's numbers, and why each greyed control is greyed."""
        return self.last.get("caption", "")


class PassesFigure(_Figure):
    """The frame after each pass, with the stencil counts beside it: depth pass, INCR faces, DECR faces, lit pass."""

    title = N_("Shadow volumes: colour | stencil counts over depth, after each pass")
    main = "step"

    @staticmethod
    def controls() -> list:
        """The pass to stop after, the counting method, one pass or two, the wrapping ops, the sun."""
        return [C.int_slider("step", 1, 4, 2, label=N_("after pass (1 depth, 2-3 stencil, 4 lit)")),
                C.choice("method", list(volumes.METHODS), "zpass", label=N_("counting")),
                C.toggle("two_sided", False, label=N_("both faces in one pass (two-sided stencil)")),
                C.toggle("wrap", True, label=N_("INCR_WRAP / DECR_WRAP (off: INCR / DECR)")),
                *light_controls()]

    @staticmethod
    def disabled(two_sided=False, **_values) -> dict:
        """wrap matters only in one pass (or with the eye inside a volume, which this figure's camera is not)."""
        return greyed({} if two_sided else {
            "wrap": N_("two passes apply every INCR before any DECR: with the eye outside every volume no count "
                       "dips below 0, so INCR and INCR_WRAP agree")})

    @C.checked
    def render(self, step=2, method="zpass", two_sided=False, wrap=True, azimuth=LIGHT_AZIMUTH,
               elevation=LIGHT_ELEVATION, camera=None) -> np.ndarray:
        """The colour after the chosen pass, and beside it the stencil counts and the depth then."""
        s = volumes.Settings(method=method, two_sided=two_sided, wrap=wrap)
        cam = volumes.volume_camera(camera or self.camera)
        light = light_at("directional", azimuth, elevation)
        ambient = self.parts.ambient(cam)
        counted = self.parts.stencils(cam, light, s)
        final = volumes.compose(ambient, self.parts.lit(cam, light), counted[-1][1])
        passes = [_(volumes.DEPTH_LABEL), *(label for label, _c in counted), _(volumes.LIT_LABEL)]
        stencils = [np.zeros_like(counted[0][1]), *(c for _label, c in counted), counted[-1][1]]
        colors = [ambient] * (len(passes) - 1) + [final]
        step = int(step)
        i = step - 1 if len(passes) == 4 else (0, 1, 1, 2)[step - 1]
        shown = colors[i] if i == len(passes) - 1 else counts_over(colors[i], stencils[i])
        color = images.label(shown, _("after pass {n}: {label}").format(n=i + 1, label=passes[i]))
        depth = self.parts.depth(cam)
        column = buffers_column(stencils[i], depth, color.shape[0])
        shadowed = int(((stencils[-1] != 0) & (depth < 1)).sum())
        self.last = {"passes": passes, "caption": _("passes: {passes}<br>shadowed pixels (stencil not 0): "
                                                    "{n}").format(passes=html.escape(" | ".join(passes)), n=shadowed)
                     + greyed_caption(self.disabled(two_sided=two_sided))}
        return images.side_by_side(color, column)


def ray_hits(obj: scene.Object, origin, direction, t_max: float = np.inf) -> bool:
    """Does the ray origin + t direction, 0 < t < t_max, cross the object's surface? (Moller and Trumbore, numpy.)"""
    p = T.apply(obj.model, obj.mesh.positions.astype(np.float64))[obj.mesh.indices.astype(np.int64)]
    o, d = np.asarray(origin, np.float64), np.asarray(direction, np.float64)
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    h = np.cross(d, e2)
    a = np.einsum("ij,ij->i", e1, h)
    ok = np.abs(a) > 1e-12
    f = np.where(ok, 1.0 / np.where(ok, a, 1.0), 0.0)
    s = o - p[:, 0]
    u = f * np.einsum("ij,ij->i", s, h)
    q = np.cross(s, e1)
    v = f * (q @ d)
    t = f * np.einsum("ij,ij->i", e2, q)
    return bool(np.any(ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 1e-9) & (t < t_max)))


def volumes_holding(point, casters, light) -> list:
    """The casters whose shadow volume holds the point: those the ray from it towards the light crosses, all the
    way for a sun, up to the lamp for a lamp. The eye in one of them is what z-pass gets wrong."""
    L = T.check_light(getattr(light, "vector", light))
    p = np.asarray(point, np.float64)
    if L[3] == 0:
        return [o.name for o in casters if ray_hits(o, p, L[:3])]
    return [o.name for o in casters if ray_hits(o, p, L[:3] / L[3] - p, t_max=1.0)]


def different(a, b, threshold: int = THRESHOLD) -> np.ndarray:
    """Pixels where two frames differ by more than threshold / 255 in some channel."""
    a, b = (np.ascontiguousarray(x, np.uint8) for x in (a, b))
    out = a.view(np.uint32)[..., 0] != b.view(np.uint32)[..., 0]      # the pixels that differ at all, first
    where = np.flatnonzero(out)
    d = a.reshape(-1, 4)[where, :3].astype(np.int16) - b.reshape(-1, 4)[where, :3]
    out.flat[where] = np.abs(d).max(axis=-1) > threshold
    return out


class InsideFigure(_Figure):
    """Walk the eye into a shadow volume: z-pass loses the count of the volume it never entered, z-fail does not."""

    title = N_("The eye inside a shadow volume: z-pass against z-fail")
    main = "walk"

    def __init__(self, size=(512, 512), renderer=None, scene=None):
        super().__init__(size, renderer, scene)
        self.camera = None      # the walk is the camera: no orbit

    @staticmethod
    def controls() -> list:
        """Where along the walk across the sphere's shadow (0 and 1 outside it, 0.5 on its axis), and the method."""
        return [C.slider("walk", 0.0, 1.0, 0.5, 0.02, label=N_("walk across the sphere's shadow")),
                C.choice("method", list(volumes.METHODS), "zpass", label=N_("counting"))]

    def walk_camera(self, walk: float) -> scene.Camera:
        """The eye on a walk across the sphere's shadow volume, looking at the torus: outside the volume at both
        ends, on its axis half-way. It walks across both the light's rays and its own line of sight, so the near
        plane enters the volume with the eye."""
        t = float(np.clip(T.number(walk, "walk"), 0.0, 1.0))
        sphere, torus = (next(o for o in self.scene.objects if o.name == n) for n in ("sphere", "torus"))
        towards = np.asarray(self.light.vector[:3]) / np.linalg.norm(self.light.vector[:3])
        axis_point = np.asarray(sphere.model, np.float64)[:3, 3] - 0.8 * towards
        look = np.asarray(torus.model, np.float64)[:3, 3] - axis_point
        across = np.cross(towards, look)
        across /= np.linalg.norm(across)
        eye = axis_point + (2 * t - 1) * 0.6 * across
        return scene.Camera(tuple(eye), tuple(eye + look), fovy=70.0)

    @property
    def light(self) -> scene.Light:
        return self.scene.lights[0]

    @C.checked
    def render(self, walk=0.5, method="zpass") -> np.ndarray:
        """The frame counted by the chosen method, and beside it its stencil counts and the z-fail frame."""
        cam = self.walk_camera(walk)
        right = self.reference(cam, self.light)
        img, stencil = self.parts.frame(volumes.volume_camera(cam), self.light, volumes.Settings(method=method))
        holding = volumes_holding(cam.eye, casters_of(self.scene), self.light)
        wrong = int(different(img, right).sum())
        column = stencil_column(stencil, right, _("z-fail (right)"), img.shape[0])
        where = ", ".join(holding) if holding else _("none")
        self.last = {"holding": holding, "wrong": wrong,
                     "caption": _("the eye is inside the shadow volume of: {where}<br>pixels where this frame "
                                  "differs from z-fail: {wrong}").format(where=html.escape(where), wrong=wrong)}
        return images.side_by_side(images.label(img, method), column)


class FarPlaneFigure(_Figure):
    """z-fail with a finite far plane: the volumes' far ends are clipped, and the counts they held are lost."""

    title = N_("z-fail and the far plane: clipped volumes, and the projection to infinity")
    main = "far"

    @staticmethod
    def controls() -> list:
        """The far plane's distance, the projection to infinity, the kind of light."""
        return [C.slider("far", 9.0, 15.0, 11.0, 0.2, label=N_("far plane distance")),
                C.toggle("infinite", False, label=N_("far plane at infinity")),
                C.choice("light", list(LIGHT_KINDS), "point", label=N_("light"))]

    @staticmethod
    def disabled(infinite=False, **_values) -> dict:
        """The far distance means nothing once the far plane is at infinity."""
        return greyed({"far": N_("the far plane is at infinity")} if infinite else {})

    @C.checked
    def render(self, far=11.0, infinite=False, light="point", camera=None) -> np.ndarray:
        """The z-fail frame with this far plane, and beside it its stencil counts and the volumes as glass."""
        cam = camera or self.camera
        lamp = light_at(light)
        s = volumes.Settings(method="zfail", infinite=infinite, far=far)
        vcam = volumes.volume_camera(cam, None if infinite else far)
        right = self.reference(cam, lamp)
        img, stencil = self.parts.frame(vcam, lamp, s)
        glass = self.parts.glass(vcam, lamp, s, img)
        wrong = int(different(img, right).sum())
        column = stencil_column(stencil, glass, _("the volumes, clipped as drawn"), img.shape[0])
        self.last = {"wrong": wrong, "caption": _("pixels the clipped volumes count wrong (against the far plane at "
                                                  "infinity): {wrong}").format(wrong=wrong)
                     + greyed_caption(self.disabled(infinite=infinite))}
        return images.side_by_side(img, column)


class GlassFigure(_Figure):
    """The volumes drawn as translucent glass over the frame, and the leaks: a cap left out, silhouette edges lost."""

    title = N_("Shadow volumes as glass, and volumes that leak")
    main = "azimuth"

    @staticmethod
    def controls() -> list:
        """The glass, each part of the volume, the counting method, the light."""
        return [*light_controls(),
                C.choice("light", list(LIGHT_KINDS), "point", label=N_("light")),
                C.toggle("glass", True, label=N_("draw the volumes as glass")),
                C.choice("method", list(volumes.METHODS), "zfail", label=N_("counting")),
                C.toggle("front_cap", True, label=N_("front cap")),
                C.toggle("back_cap", True, label=N_("back cap")),
                C.int_slider("lost_edges", 0, 48, 0, label=N_("silhouette edges lost"))]

    @staticmethod
    def disabled(method="zfail", light="point", **_values) -> dict:
        """The caps are drawn only by z-fail; a sun's back cap is a single point."""
        out = {}
        if method == "zpass":
            out = {"front_cap": N_("z-pass draws no caps"), "back_cap": N_("z-pass draws no caps")}
        elif light == "directional":
            out = {"back_cap": N_("a sun's rays meet at one point at infinity: its back cap has no area")}
        return greyed(out)

    @C.checked
    def render(self, azimuth=LIGHT_AZIMUTH, elevation=LIGHT_ELEVATION, light="point", glass=True, method="zfail",
               front_cap=True, back_cap=True, lost_edges=0, camera=None) -> np.ndarray:
        """The frame (with the volumes as glass), and beside it the stencil counts and the watertight frame."""
        cam = volumes.volume_camera(camera or self.camera)
        lamp = light_at(light, azimuth, elevation)
        s = volumes.Settings(method=method, front_cap=front_cap, back_cap=back_cap, lost_edges=lost_edges)
        right = self.reference(cam, lamp, volumes.Settings(method=method))
        plain, stencil = self.parts.frame(cam, lamp, s)
        img = self.parts.glass(cam, lamp, s, plain) if glass else plain
        leak = int(different(plain, right).sum())
        vols = self.parts.volumes(lamp, lost_edges)
        closed = method == "zpass" or all(v.is_closed(s.parts) for v in vols)
        column = stencil_column(stencil, right, _("watertight volumes"), img.shape[0])
        self.last = {"leak": leak, "closed": closed,
                     "caption": _("volumes closed: {closed}; pixels the leaks get wrong: {leak}").format(
                         closed=_("not needed (z-pass)") if method == "zpass" else _("yes") if closed else _("no"),
                         leak=leak) + greyed_caption(self.disabled(method=method, light=light))}
        return images.side_by_side(img, column)


def frustum_lines(view: shadowmaps.LightView) -> np.ndarray:
    """The 12 edges of the light's frustum (or box) as 24 homogeneous corners (w = 1), two a line."""
    c = view.frustum_corners()
    pairs = [(0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7), (0, 4), (1, 5), (2, 6), (3, 7)]
    return np.array([[*c[i], 1.0] for pair in pairs for i in pair])


def map_picture(depth_map, height: int) -> np.ndarray:
    """The depth map as a height x height grey picture (nearest texel; near the light bright, far dark)."""
    d = np.asarray(depth_map)
    idx = np.arange(height) * d.shape[0] // height
    return images.depth_image(d[idx][:, idx])


def _map_controls() -> list:
    return [C.slider("log_bias", -2.0, 2.5, -0.5, 0.05, label=N_("constant bias in texels: 10 to the power")),
            C.slider("slope", 0.0, 4.0, 0.0, 0.05, label=N_("slope-scaled bias in texels (times tan theta)")),
            C.choice("resolution", list(shadowmaps.RESOLUTIONS), 512, label=N_("map resolution (texels a side)")),
            C.choice("pcf", list(shadowmaps.PCF_SIZES), 1, label=N_("PCF: k x k samples")),
            C.toggle("frustum", False, label=N_("draw the light's frustum")),
            C.choice("light", list(LIGHT_KINDS), "directional", label=N_("light")),
            *light_controls()]


def map_values(values: dict) -> shadowmaps.Settings:
    """The shadow map's settings from a figure's control values."""
    return shadowmaps.Settings(resolution=values["resolution"], bias=10.0 ** values["log_bias"],
                               slope=values["slope"], pcf=values["pcf"])


def counts_caption(counts: dict | None) -> str:
    """The shadow map's artefacts against the shadow volumes, in pixels (or that they are counted at rest)."""
    if counts is None:
        return _("pixels counted against the shadow volumes once the controls rest")
    return _("against the shadow volumes: {dark} pixels too dark (acne, aliasing), {bright} too bright "
             "(peter-panning, aliasing)").format(dark=counts["too dark"], bright=counts["too bright"])


class MapFigure(_Figure):
    """The shadow-mapped scene beside its depth map, every setting a control; the artefacts counted against the
    shadow volumes' frame. ``show`` keeps only some controls (a pitfall's figure), ``values`` changes their starting
    values, ``fixed`` sets values without a control (see glfx.shadows.ShadowFigure, the same pattern)."""

    title = N_("Shadow map: the scene | the depth map seen from the light")
    main = "azimuth"

    def __init__(self, size=(512, 512), renderer=None, scene=None, *, show=None, values=None, fixed=None,
                 title=None, main=None):
        specs = _map_controls()
        names = [sp["name"] for sp in specs]
        values, fixed = dict(values or {}), dict(fixed or {})
        for name in [*(show or ()), *values, *fixed]:
            if name not in names:
                raise ValueError(_("no shadow map figure control named {name!r}; controls: {names}").format(
                    name=name, names=', '.join(names)))
        hidden = [n for n in values if show is not None and n not in show]
        if hidden:
            raise ValueError(_("values= sets the controls shown; {names} are not shown: give them with "
                               "fixed=").format(names=', '.join(hidden)))
        self._base = {**{sp["name"]: sp["value"] for sp in specs}, **values, **fixed}
        by_name = {sp["name"]: sp for sp in specs}
        self._specs = [dict(by_name[n], value=values.get(n, by_name[n]["value"])) for n in (show or names)]
        if title is not None:
            self.title = title
        if main is not None or show is not None:
            self.main = main if main is not None else next(
                (n for n in (show or ()) if by_name[n]["type"] in ("float", "int")), None)
        super().__init__(size, renderer, scene)
        self.maps = MapParts(self.renderer, self.scene)

    def close(self) -> None:
        """Release the shadow map, the parts, the drawer, and the renderer if this figure made it."""
        self.maps.close()
        super().close()

    def controls(self) -> list:
        """The control specs this figure shows."""
        return [dict(sp) for sp in self._specs]

    @C.checked
    def render(self, camera=None, **values) -> np.ndarray:
        """The shadow-mapped frame (with the light's frustum if asked), and beside it the depth map."""
        v = {**self._base, **values}
        cam = camera or self.camera
        lamp = light_at(v["light"], v["azimuth"], v["elevation"])
        settings = map_values(v)
        right = None if self.draft else self.reference(cam, lamp)
        fr = self.maps.frame(cam, lamp, settings)
        plain = self.renderer.read()
        counts = None if right is None else artefacts({"shadow maps": plain, "shadow volumes": right})["shadow maps"]
        img = plain
        if v["frustum"]:
            span = self.drawer.upload([frustum_lines(fr.view)])[0]
            with stencil_state.disabled():
                self.drawer.draw(span, np.eye(4), cam, scene.RenderState(lighting=False), color=(1.0, 0.1, 0.6, 1.0),
                                 mode=moderngl.LINES)
            img = self.renderer.read()
        h = img.shape[0]
        depth = images.label(self.maps.picture(lamp, settings.resolution, h),
                             _("depth map, {res} x {res} texels (near the light: bright)").format(
                                 res=settings.resolution))
        self.last = {"counts": counts, "view": fr.view, "caption": counts_caption(counts)}
        return images.side_by_side(img, depth)


CAN_SHADOW = {   # what each technique can shadow (the table of the side-by-side)
    "planar projection": (N_("one plane, one pass per plane"), N_("no"), N_("no")),
    "shadow volumes": (N_("any surface"), N_("yes"), N_("yes (casters must be closed meshes)")),
    "shadow maps": (N_("any surface"), N_("yes"), N_("yes (with a bias)")),
}
CAN_SHADOW_HEADER = (N_("technique"), N_("receivers"), N_("on other objects"), N_("self-shadowing"))


def can_shadow_rows() -> list:
    """The table of what each technique can shadow, in the student's language: header row, then one row each."""
    return [[_(h) for h in CAN_SHADOW_HEADER]] + [[_(t), *(_(c) for c in CAN_SHADOW[t])] for t in TECHNIQUES]


class CompareFigure(_Figure):
    """One scene, three techniques side by side: planar projection | shadow volumes | shadow maps, each panel with
    what it gets wrong against the shadow volumes counted in pixels, and each technique's passes and fill (the
    fill is measured at rest: drawing every pass again inside an occlusion query)."""

    title = N_("Planar projection | shadow volumes | shadow maps")
    main = "azimuth"

    def __init__(self, size=(960, 400), renderer=None, scene=None):
        w, h = int(size[0]), int(size[1])
        self.panel = ((w - 8) // 3, h)
        super().__init__(self.panel, renderer, scene)
        self.techniques = Techniques(self.renderer, self.scene)
        self.maps = MapParts(self.renderer, self.scene)
        self._fill = Kept()

    def close(self) -> None:
        """Release the techniques' drawer and map, the figure's parts and drawer, and the renderer if it made it."""
        self.techniques.close()
        self.maps.close()
        super().close()

    @staticmethod
    def controls() -> list:
        """The light, and the shadow map's resolution, bias and PCF."""
        return [*light_controls(), C.choice("light", list(LIGHT_KINDS), "directional", label=N_("light")),
                C.choice("resolution", list(shadowmaps.RESOLUTIONS), 512, label=N_("map resolution (texels a side)")),
                C.slider("log_bias", -2.0, 2.5, 0.0, 0.05, label=N_("constant bias in texels: 10 to the power")),
                C.choice("pcf", list(shadowmaps.PCF_SIZES), 1, label=N_("PCF: k x k samples"))]

    def fill(self, camera, light, maps: shadowmaps.Settings) -> dict:
        """Each technique's passes with the fragments each rasterised (the map's depend on its resolution only)."""
        key = (camera_key(camera), light_key(light), maps.resolution)

        def measure():
            out = {n: self.techniques.frame(n, camera, light, **({"map_settings": maps} if n == "shadow maps"
                                                                 else {})).passes for n in TECHNIQUES}
            return out
        return self._fill.get(key, measure)

    @C.checked
    def render(self, azimuth=LIGHT_AZIMUTH, elevation=LIGHT_ELEVATION, light="directional", resolution=512,
               log_bias=0.0, pcf=1, camera=None) -> np.ndarray:
        """The three frames side by side, each labelled with its name, passes and fill."""
        cam = camera or self.camera
        lamp = light_at(light, azimuth, elevation)
        maps = shadowmaps.Settings(resolution=resolution, bias=10.0 ** log_bias, slope=1.0, pcf=pcf)
        fill = None if self.draft else self.fill(cam, lamp, maps)
        planar = draw_planar(self.renderer, self.scene, cam, lamp)
        frames = {"planar projection": self.renderer.read(), "shadow volumes": self.reference(cam, lamp)}
        self.maps.frame(cam, lamp, maps)
        frames["shadow maps"] = self.renderer.read()
        counts = artefacts(frames)
        passes = {"planar projection": len(planar), "shadow maps": 2,
                  "shadow volumes": 2 + len(volumes.stencil_passes(volumes.Settings()))}
        panels = [images.label(f, _("{name}: {passes} passes").format(name=_(n), passes=passes[n]))
                  for n, f in frames.items()]
        self.last = {"frames": frames, "fill": fill, "counts": counts,
                     "caption": compare_caption(passes, fill, counts)}
        return images.side_by_side(*panels)


def compare_caption(passes: dict, fill: dict | None, counts: dict) -> str:
    """The side-by-side's numbers as an HTML table: passes, fill, pixels too dark and too bright."""
    head = [_("technique"), _("passes drawn"), _("fragments rasterised"), _("too dark"), _("too bright")]
    cells = [(_(n), passes[n], "…" if fill is None else sum(k for _label, k in fill[n]), counts[n]["too dark"],
              counts[n]["too bright"]) for n in TECHNIQUES]
    rows = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>" for row in cells)
    return ("<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr>" + rows + "</table>"
            + _("(pixels counted against the shadow volumes, the exact technique here)")
            + ("" if fill is not None else " " + _("(fragments measured once the controls rest)")))
