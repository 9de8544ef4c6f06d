"""The lab's final scene ("Résultat du TP"): reflections and shadows on a floor, masked by the stencil, blended,
fogged, drawn in the slides' five-step scenario; every trick has a switch, dinoshade-style, and the artefacts
each switch lets through are counted in pixels.

The scenario (slide "Application (ombres et réflexions)"):

1. the floor into the stencil buffer: ref 1, ALWAYS, REPLACE; colour writes off, no depth test, no lighting;
2. the reflections where the stencil is EQUAL to 1 (KEEP): objects through the mirror matrix, front face
   flipped, lights mirrored, clipped at the floor;
3. the floor itself, blended over the reflections (floor alpha = 1 - reflectivity);
4. the shadows where the stencil is EQUAL to 1, once per pixel (zpass INCR), blended with src ZERO and
   dst SRC_ALPHA, pulled off the floor by a polygon offset;
5. the real objects.

With the eye under the floor (``transforms.side_of(plane, eye) < 0``) steps 2 and 4 are skipped, since
reflections and shadows lie on the floor's top, and step 3 draws the floor's underside. Each line of the pass log
is made from the pass as drawn: its RenderState, matrix, lights and the stencil state OpenGL holds.

How the artefacts are counted from the frame itself (no second render):

- the stencil's low 7 bits hold the floor (1) and the shadow guard (2); the top bit (0x80) records every pixel
  the reflection pass drew, also when the stencil switch is off (the test then always passes, so nothing is
  masked, but the coverage bit is still written);
- the colour buffer's alpha channel is kept out of every pass except the shadows, where it adds the shadow's
  alpha each time a pixel is darkened: alpha / shadow_alpha is how many times that pixel was darkened.
The returned image has alpha 255 everywhere; the raw alpha is only used for the counts.
"""
from __future__ import annotations

import html
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from . import controls, images, transforms as T
from . import stencil_state as stencil  # the state primitive
from .controls import checked
from .figures import RendererFigure
from .i18n import N_, _
from .switches import REFLECTION_FOG, ZFIGHT_FIXES, Switches
from .scene import Blend, Camera, DemoScene, Fog, Light, RenderState, demo_scene, facing, underside_state
from .reflections import reflection_matrix   # pinned chapter APIs: result.py composes them through the scene
from .shadows import shadow_extra

FLOOR_PLANE = (0.0, 1.0, 0.0, 0.0)
FLOOR_BIT = 0x01           # step 1 writes 1; the shadow guard increments it to 2
LOW_BITS = 0x7F
REFLECTION_BIT = 0x80      # coverage of the reflection pass, for counting
STEPS = (N_("floor into stencil"), N_("reflections"), N_("floor"), N_("shadows"), N_("objects"))
# the artefact counts as the caption shows them (Frame.counts keeps the code's keys; English: the key's words)
COUNT_NAMES = {"floor": N_("floor"), "reflection": N_("reflection"),
               "reflection_off_floor": N_("reflection off floor"),
               "shadow": N_("shadow"), "shadow_off_floor": N_("shadow off floor"),
               "shadow_twice": N_("shadow twice")}


@dataclass
class Frame:
    """One final frame: the image, the passes as drawn (and skipped), the artefact pixel counts and their masks."""

    image: np.ndarray
    passes: list
    counts: dict = field(default_factory=dict)
    masks: dict = field(default_factory=dict)
    stencil: np.ndarray | None = None
    switches: Switches = field(default_factory=Switches)


# ---------------------------------------------------------------------------------------------------------------
# The scene
# ---------------------------------------------------------------------------------------------------------------
def final_scene(detail: int = 1, sinking: bool = True, floor_size: float = 3.0) -> DemoScene:
    """The lab's scene: the course's objects over a smaller floor (so tricks spill), the torus sunk into it."""
    sc = demo_scene(floor_size=floor_size, detail=detail)
    sc.camera = Camera.orbit(30, 28, 5.6, target=(0.0, 0.3, 0.0))
    sc.lights = [light_from_angles(LIGHT_AZIMUTH, LIGHT_ELEVATION)]
    if sinking:
        torus = sc.objects[2]
        torus.model = T.translate(1.1, 0.12, 0.6) @ T.rotate(35, (0, 0, 1)) @ T.rotate(70, (1, 0, 0))
    return sc


def default_fog() -> Fog:
    """The scene's fog: EXP2 by radial distance, the colour of the background."""
    return Fog(mode="exp2", color=BACKGROUND, density=0.12, coordinate="radial")


BACKGROUND = (0.62, 0.66, 0.72, 1.0)
LIGHT_AZIMUTH, LIGHT_ELEVATION = 320.0, 40.0


def light_from_angles(azimuth: float, elevation: float) -> Light:
    """A directional light whose rays come down from elevation degrees above the horizon, from azimuth."""
    for name, v in (("azimuth", azimuth), ("elevation", elevation)):
        T.number(v, f"light {name} (degrees)")
    if not 0.0 < float(elevation) <= 90.0:
        raise ValueError(_("light elevation must be in (0, 90] degrees (above the floor), got {elevation}").format(
            elevation=elevation))
    return Light.directional(T.orbit_eye(azimuth, elevation, 1.0))   # GL_POSITION w = 0: towards the light


def _as_light(light) -> Light:
    if isinstance(light, Light):
        return light
    v = T.vector(light, _("the light"))
    if v.shape not in ((3,), (4,)):
        raise ValueError(_("a light is a glfx.scene.Light, the direction (x, y, z) towards it or a vector (x, y, "
                           "z, w); got shape {shape}").format(
            shape=v.shape))
    return Light.directional(v) if v.shape == (3,) else Light(tuple(v))


def light_above(plane, light: Light) -> bool:
    """Does the light shine on the plane's front (its normal's side)? Otherwise the floor casts no shadow on top."""
    p, v = np.asarray(plane, np.float64), np.asarray(light.vector, np.float64)
    return float(p @ v) > 0     # GL_POSITION: w = 0 towards the light, w = 1 its position; both give n.L > 0 above


def _cull_for(matrix, flip: bool) -> str:
    """The front face to use through a matrix: a mirror (det < 0) turns CCW into CW."""
    mirrored = np.linalg.det(np.asarray(matrix)[:3, :3]) < 0
    return "CW" if (mirrored and flip) else "CCW"


# ---------------------------------------------------------------------------------------------------------------
# The frame
# ---------------------------------------------------------------------------------------------------------------
@dataclass
class _Job:
    """What the five steps of one final frame share: the switches and everything derived from the arguments."""

    sw: Switches
    camera: Camera
    lights: list
    plane: np.ndarray
    fog: Fog | None
    floor: object
    objects: list
    solid: RenderState = field(init=False)
    above: bool = field(init=False)

    def __post_init__(self):
        self.solid = RenderState(cull="BACK", fog=self.fog, color_mask=(True, True, True, False))
        self.above = facing(self.plane, self.camera)    # under the floor: no reflection, no shadow can be seen

    @property
    def background(self) -> tuple:
        return self.fog.color if self.fog is not None else BACKGROUND


def final_frame(renderer, scene: DemoScene, *, switches: Switches | None = None, camera: Camera | None = None,
                light=None, fog_params: Fog | None = None, plane=FLOOR_PLANE, upto: int = 5, count: bool = True,
                **overrides) -> Frame:
    """The five-step scenario (floor into stencil, reflections, floor, shadows, objects) with the given switches."""
    job = _job(renderer, scene, (switches or Switches()).but(**overrides), camera, light, fog_params, plane, upto)
    renderer.clear((*job.background[:3], 0.0), stencil=0)
    steps = (_step_floor_into_stencil, _step_reflections, _step_floor, _step_shadows, _step_objects)
    passes = [label for step in steps[:upto] if (label := step(renderer, job)) is not None]
    return _finish(renderer, passes, job.sw, count)


def _job(renderer, scene, sw, camera, light, fog_params, plane, upto) -> _Job:
    """Check final_frame's arguments (ValueError naming the bad one) and derive what the steps share."""
    if not getattr(renderer.target, "alpha", True):
        raise ValueError(_("the final scene needs an RGBA colour buffer (Renderer(alpha=True)): "
                         "the shadow count lives in the alpha channel"))
    if isinstance(upto, bool) or upto not in (1, 2, 3, 4, 5):
        raise ValueError(_("upto must be a step number 1..5 of the scenario ({steps}), got {upto!r}").format(
            steps=', '.join(_(step) for step in STEPS), upto=upto))
    plane = T.check_plane(plane)
    lights = [_as_light(light)] if light is not None else list(scene.lights)
    if not lights:
        raise ValueError(_("the final scene needs a light (it casts the shadows)"))
    if fog_params is not None and not isinstance(fog_params, Fog):
        raise ValueError(_("fog_params must be a glfx.scene.Fog, got {fog_params!r}").format(fog_params=fog_params))
    fog_state = (fog_params or default_fog()) if sw.fog else None
    return _Job(sw, camera or scene.camera, lights, plane / np.linalg.norm(plane[:3]), fog_state, scene.floor,
                list(scene.objects))


def _step_floor_into_stencil(renderer, job: _Job) -> str:
    """1. the floor into the stencil: ref 1, ALWAYS, REPLACE; no colour, no depth test, no lighting."""
    state1 = RenderState(depth_test=False, depth_write=False, color_mask=(False,) * 4, lighting=False)
    with stencil.state("ALWAYS", FLOOR_BIT, 0xFF, "KEEP", "KEEP", "REPLACE", writemask=LOW_BITS):
        return _draw(renderer, job, _("1 floor -> stencil"), [job.floor], (), state1)


def _step_reflections(renderer, job: _Job) -> str | None:
    """2. the reflections: mirrored objects where the stencil is EQUAL to 1 (the top bit records their pixels)."""
    sw = job.sw
    if not sw.reflections:
        return None
    if not job.above:
        return _("2 reflections skipped: the eye is under the floor, behind the mirror")   # listed, not drawn
    mirror = reflection_matrix(job.plane)
    mlights = [light.transformed(mirror) for light in job.lights] if sw.mirror_lights else job.lights
    if sw.reflection_fog == "none" or job.fog is None:
        rfog = None
    else:
        rfog = replace(job.fog, coordinate="radial" if sw.reflection_fog == "radial" else "eye")
    state2 = job.solid.but(front_face=_cull_for(mirror, sw.flip_culling),
                           clip_plane=tuple(-job.plane) if sw.clip else None, fog=rfog)
    if sw.stencil:
        st = stencil.state("EQUAL", REFLECTION_BIT | FLOOR_BIT, FLOOR_BIT, "KEEP", "KEEP", "REPLACE",
                           writemask=REFLECTION_BIT)
    else:   # the test always passes; the top bit still records the pass's pixels, for the counts
        st = stencil.state("ALWAYS", REFLECTION_BIT, 0, "KEEP", "KEEP", "REPLACE", writemask=REFLECTION_BIT)
    with st:
        return _draw(renderer, job, _("2 reflections"), job.objects, mlights, state2, extra=mirror)


def _step_floor(renderer, job: _Job) -> str:
    """3. the floor itself, blended over the reflections (opaque when there are none; its back seen from below)."""
    floor, lights = job.floor, job.lights
    if not job.above:
        title, state3, lights = _("3 floor seen from below (its underside)"), underside_state(job.solid), ()
    elif job.sw.reflections:
        m = job.floor.material
        floor = replace(job.floor, material=replace(m, color=(*m.color[:3], 1.0 - job.sw.reflectivity)))
        title = _("3 floor over the reflections")
        state3 = job.solid.but(blend=Blend("SRC_ALPHA", "ONE_MINUS_SRC_ALPHA"))
    else:
        title, state3 = _("3 floor (opaque: no reflections to blend over)"), job.solid
    with stencil.disabled():
        return _draw(renderer, job, title, [floor], lights, state3)


def _step_shadows(renderer, job: _Job) -> str | None:
    """4. the shadows: flattened objects, once per floor pixel, darkening what is there."""
    sw = job.sw
    if not sw.shadows:
        return None
    if not light_above(job.plane, job.lights[0]):
        return _("4 shadows skipped: the light is below the floor, its top is not lit")   # listed, not drawn
    if not job.above:
        return _("4 shadows skipped: the eye is under the floor, the shadows lie on its top")
    fogged = job.fog is not None and sw.fog_shadows
    # RGB: the slide's ZERO, SRC_ALPHA (with fog: add back the fog the shadow must not darken);
    # alpha: ONE, ONE, so the alpha channel counts how many times a pixel was darkened.
    blend = Blend("ONE_MINUS_SRC_ALPHA" if fogged else "ZERO", "SRC_ALPHA", src_alpha="ONE", dst_alpha="ONE")
    state4 = RenderState(cull=None, depth_write=False, blend=blend, lighting=False,
                         color_override=(0.0, 0.0, 0.0, sw.shadow_alpha),
                         polygon_offset=sw.offset if sw.zfight == "offset" else (0.0, 0.0),
                         fog=job.fog if fogged else None)
    if sw.stencil and sw.stencil_once:
        st = stencil.state("EQUAL", FLOOR_BIT, LOW_BITS, "KEEP", "KEEP", "INCR", writemask=LOW_BITS)
    elif sw.stencil:
        st = stencil.state("EQUAL", FLOOR_BIT, LOW_BITS, "KEEP", "KEEP", "KEEP", writemask=0)
    else:
        st = stencil.disabled()
    with st:
        return _draw(renderer, job, _("4 shadows"), job.objects, (), state4,
                     extra=shadow_extra(job.plane, job.lights[0].vector, sw))


def _step_objects(renderer, job: _Job) -> str:
    """5. the real objects."""
    with stencil.disabled():
        return _draw(renderer, job, _("5 objects"), job.objects, job.lights, job.solid)


# ---------------------------------------------------------------------------------------------------------------
# The pass log: what each pass really does, read from the state it is drawn with (and the stencil from OpenGL)
# ---------------------------------------------------------------------------------------------------------------
def _draw(renderer, job: _Job, title: str, objects, lights, state: RenderState, extra=None) -> str:
    """Draw one pass and return its log line, made from the pass's own state, matrix and lights."""
    label = describe_pass(title, state, stencil.current(), extra=extra, plane=job.plane, lights=lights,
                          scene_lights=job.lights, scene_fog=job.fog)
    renderer.draw(objects, job.camera, lights, extra=extra, state=state, label=label)
    return label


def describe_pass(title: str, state: RenderState, stencil_now: dict, *, extra=None, plane=FLOOR_PLANE,
                  lights=(), scene_lights=(), scene_fog: Fog | None = None) -> str:
    """One line of the pass log: the title, then the stencil, the matrix, the lights and the render state."""
    parts = [_stencil_words(stencil_now), *_matrix_words(extra, plane), *_light_words(state, lights, scene_lights,
                                                                                       extra), *_state_words(state)]
    if state.fog is not None:
        parts.append(_("fog {mode} by {coordinate} distance").format(mode=state.fog.mode.upper(),
                                                                      coordinate=_(state.fog.coordinate)))
    elif scene_fog is not None:
        parts.append(_("NO fog"))
    sep = _("; ")     # between the phrases of a pass log line (French: a space before the semicolon)
    return _("{title}: {parts}").format(title=title, parts=sep.join(p for p in parts if p))


def _stencil_words(now: dict) -> str:
    if not now["enabled"]:
        return _("stencil test off")
    f = now["front"]
    mask, wm = f.mask & 0xFF, f.writemask & 0xFF
    words = f"stencil {f.func}"
    if f.func not in ("ALWAYS", "NEVER"):           # the test compares ref & mask with stencil & mask
        words += f" {f.ref & mask}" + (_(" under mask {mask:#04x}").format(mask=mask) if mask != 0xFF else "")
    ops = [f"{name} {op}" + (_(" with {value:#04x}").format(value=f.ref & wm) if op == "REPLACE" else "")
           for name, op in (("fail", f.fail), ("zfail", f.zfail), ("zpass", f.zpass)) if op != "KEEP"]
    words += ", " + (", ".join(ops) if ops else "KEEP")
    if wm != 0xFF:
        words += _(" (writemask {mask:#04x})").format(mask=wm)
    return words


def _matrix_words(extra, plane) -> list:
    """Which matrix the pass goes through, read from the matrix: a mirror (det < 0) or a flattening onto the plane."""
    if extra is None:
        return []
    m = np.asarray(extra, np.float64)
    det = np.linalg.det(m[:3, :3])
    if abs(np.linalg.det(m)) < 1e-9:       # flattening: every point lands at one height above the plane
        h = T.side_of(plane, T.apply(m, np.array([[0.3, 1.0, -0.2]]))[0])
        return [_("flattened onto the floor") + (_(", raised by {h:.3g}").format(h=h) if abs(h) > 1e-9 else "")]
    return [_("through the mirror matrix (det -1)") if det < 0 else _("through a matrix (det +1)")]


def _light_words(state: RenderState, lights, scene_lights, extra) -> list:
    if not state.lighting or state.color_override is not None:
        flat = state.color_override
        rgba = ", ".join(f"{float(c):.2f}" for c in flat) if flat is not None else ""
        return [_("no lighting") + (_(", flat colour ({rgba})").format(rgba=rgba) if rgba else "")]
    vectors = [tuple(np.round(light.vector, 9)) for light in lights]
    if extra is not None and vectors == [tuple(np.round(light.transformed(extra).vector, 9)) for light in
                                         scene_lights]:
        return [_("lights mirrored")]
    return [_("lights NOT mirrored") if extra is not None else _("the scene's lights")]


def _state_words(s: RenderState) -> list:
    words = []
    if s.cull is None:
        words.append(_("no culling"))
    else:
        words.append(_("cull {cull}, front face {front}").format(cull=s.cull, front=s.front_face))
    if not any(s.color_mask):
        words.append(_("colour mask off"))
    if not s.depth_test:
        words.append(_("no depth test"))
    elif not s.depth_write:
        words.append(_("depth writes off"))
    if s.blend is not None:
        b = s.blend
        words.append(_("blend {src}, {dst}").format(src=b.src, dst=b.dst) + (_(" (alpha {src}, {dst})").format(
            src=b.src_alpha, dst=b.dst_alpha)
                                                  if (b.src_alpha, b.dst_alpha) != (b.src, b.dst) else ""))
    if s.polygon_offset != (0.0, 0.0):
        factor, units = s.polygon_offset
        words.append(_("polygon offset ({factor:g}, {units:g})").format(factor=factor, units=units))
    if s.clip_plane is not None:
        words.append(_("clipped at the floor (gl_ClipDistance)"))
    return words


def _finish(renderer, passes, sw: Switches, count: bool) -> Frame:
    """The frame read back (alpha 255 in the image), with the artefact masks and counts from its raw alpha."""
    raw = renderer.read()
    image = raw.copy()
    image[..., 3] = 255
    frame = Frame(image=image, passes=passes, switches=sw)
    if count:
        frame.stencil = renderer.target.read_stencil()
        frame.masks = artefact_masks(raw, frame.stencil, sw.shadow_alpha)
        frame.counts = {k: int(v.sum()) for k, v in frame.masks.items()}
    return frame


def artefact_masks(raw: np.ndarray, stencil_buffer: np.ndarray, shadow_alpha: float) -> dict:
    """Masks from a final frame's raw alpha and stencil: floor, reflection, shadow, and their artefacts."""
    s = np.asarray(stencil_buffer)
    alpha = np.asarray(raw)[..., 3].astype(np.float64)
    step = 255.0 * float(shadow_alpha)
    once = alpha >= 0.5 * step
    twice = alpha >= 0.5 * (step + min(255.0, 2 * step))
    floor = (s & LOW_BITS) >= FLOOR_BIT
    reflection = (s & REFLECTION_BIT) != 0
    return {
        "floor": floor,
        "reflection": reflection,
        "reflection_off_floor": reflection & ~floor,
        "shadow": once,
        "shadow_off_floor": once & ~floor,
        "shadow_twice": twice,
    }


def changed_pixels(a: np.ndarray, b: np.ndarray, tolerance: int = 8) -> np.ndarray:
    """Pixels whose RGB differ by more than tolerance (of 255) between two frames: an artefact's footprint."""
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        raise ValueError(_("frames must have the same shape, got {shape} and {shape2}").format(
            shape=a.shape, shape2=b.shape))
    return images.diff(a, b) > tolerance


def floor_footprint(scene: DemoScene, camera: Camera, size) -> np.ndarray:
    """The floor's pixels computed in numpy (its corners projected, pixel centres tested): step 1's reference."""
    w, h = int(size[0]), int(size[1])
    lo, hi = scene.floor.mesh.bounds()
    y = float(lo[1])
    corners = np.array([[lo[0], y, lo[2]], [hi[0], y, lo[2]], [hi[0], y, hi[2]], [lo[0], y, hi[2]]])
    corners = T.apply(scene.floor.model, corners)
    px, clip_w = T.to_screen(corners, camera, (w, h))                 # top-down pixel coordinates
    if np.any(clip_w <= 0):
        raise ValueError(_("floor_footprint needs the whole floor in front of the camera"))
    yy, xx = np.mgrid[0:h, 0:w] + 0.5
    inside = np.ones((h, w), bool)
    for i in range(4):
        (x0, y0), (x1, y1) = px[i], px[(i + 1) % 4]
        e = (x1 - x0) * (yy - y0) - (y1 - y0) * (xx - x0)
        s = np.sign((x1 - x0) * (px[(i + 2) % 4][1] - y0) - (y1 - y0) * (px[(i + 2) % 4][0] - x0))
        inside &= e * s >= 0
    return inside


# ---------------------------------------------------------------------------------------------------------------
# The interactive figure
# ---------------------------------------------------------------------------------------------------------------
TOGGLES = ("stencil", "flip_culling", "mirror_lights", "clip", "stencil_once", "fog",
           "fog_shadows")


class ResultFigure(RendererFigure):
    """The final scene's figure: the light dragged by two sliders, one toggle per trick; caption() lists the
    passes as drawn and the artefacts counted in pixels (the last Frame is kept as ``last``)."""

    samples = 0   # the artefact counts read the stencil and alpha of each pixel: single-sample
    title = "06 · the final scene: every trick switchable"
    main = "light_azimuth"

    def __init__(self, size=(512, 512), *, renderer=None, scene: DemoScene | None = None, count: bool = True):
        super().__init__(size, renderer)
        self.scene = scene or final_scene()
        self.camera = self.scene.camera
        self.count = bool(count)
        self.last: Frame | None = None

    @staticmethod
    def controls() -> list:
        """The light's two angles, the blend amounts, one toggle per trick, the fog of the reflections."""
        d = Switches()
        return [
            controls.slider("light_azimuth", 0.0, 360.0, LIGHT_AZIMUTH, 1.0),
            controls.slider("light_elevation", 15.0, 90.0, LIGHT_ELEVATION, 1.0),
            controls.slider("reflectivity", 0.0, 1.0, d.reflectivity, 0.01),
            controls.slider("shadow_alpha", 0.05, 0.9, d.shadow_alpha, 0.01),
            *[controls.toggle(name, getattr(d, name)) for name in TOGGLES],
            controls.choice("zfight", ZFIGHT_FIXES, d.zfight, "against z-fighting"),
            controls.choice("reflection_fog", REFLECTION_FOG, d.reflection_fog),
        ]

    @staticmethod
    def disabled(**values) -> dict:
        """The controls these values make irrelevant, with the reasons: the fog's two switches without fog, the
        guard without the stencil."""
        d = Switches()
        off = {} if values.get("fog", d.fog) else dict.fromkeys(
            ("fog_shadows", "reflection_fog"), _("there is no fog: switch the fog on first"))
        if not values.get("stencil", d.stencil):
            off["stencil_once"] = _("the guard works through the stencil test, which is off")
        return off

    @checked
    def render(self, light_azimuth=LIGHT_AZIMUTH, light_elevation=LIGHT_ELEVATION, camera=None, **switches):
        """The final frame for these switches, lit from these angles (the Frame is kept as ``last``)."""
        light = light_from_angles(light_azimuth, light_elevation)
        self.last = final_frame(self.renderer, self.scene, camera=camera, light=light, count=self.count, **switches)
        return self.last.image

    def caption(self) -> str:
        """The last frame's passes, one a line, and its artefact counts, as HTML."""
        if self.last is None:
            return ""
        passes = "".join(f"<div>{html.escape(p)}</div>" for p in self.last.passes)
        counts = " · ".join(_("{name}: <b>{count}</b>").format(name=html.escape(_(COUNT_NAMES.get(k, k))), count=v)
                             for k, v in self.last.counts.items())
        return f"<div style='font-family:monospace;font-size:11px'>{passes}</div><div>{counts}</div>"


def export_dir(name: str = "06_result") -> Path:
    """Where chapter 06 writes its still and animation: the checkout's build/<name>/ (which make clean removes and
    git ignores) when glfx runs from its repository, else build/<name>/ under the current folder."""
    root = Path(__file__).resolve().parents[2]
    base = root if (root / "pyproject.toml").is_file() and (root / "notebooks").is_dir() else Path.cwd()
    out = base / "build" / name
    out.mkdir(parents=True, exist_ok=True)
    return out
