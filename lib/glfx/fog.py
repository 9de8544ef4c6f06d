"""Chapter 01, fog: the three glFog equations as a numpy reference, the fog coordinate, and the culling they allow.

The GPU side lives in shaders/fog.glsl and scene.Fog (glEnable(GL_FOG) + glFog*); this module holds
- the slide's equations: fog_factor(z, mode, density=, start=, end=) clamped to [0, 1] like OpenGL,
- the blend with the fog colour: fogged_color(surface, fog_color, f) = f * Cs + (1 - f) * Cfog,
- the distance the factor is taken of: fog_coordinate(eye positions, "eye" | "radial" | "height"),
  and eye_from_depth() to get eye positions back from a depth buffer,
- the optimisation the slide promises (visibility is limited, so far objects need not be drawn):
  cutoff_distance() where f falls under 1/255, cull() and render_culled() that skip those objects and
  count the draws and the pixels saved,
- FogFigure: the chapter's scene (a row of objects at growing depth) and its interactive figure, with the
  f(z) curves drawn beside the render; HeatFigure: eye-plane minus radial fog as a heat-map beside the render.
"""
from __future__ import annotations

import math
import weakref
from dataclasses import dataclass, field

import numpy as np

from . import enums, images, meshes, scene, transforms as T, controls as V
from .figures import RendererFigure
from .i18n import N_, _

MODES = ("linear", "exp", "exp2")
COORDINATES = scene.FOG_COORDINATES      # ("eye", "radial", "height")
THRESHOLD = 1.0 / 255.0                  # one step of an 8-bit framebuffer


# ---------------------------------------------------------------------------------------------------------------
# The slide's equations
# ---------------------------------------------------------------------------------------------------------------
def mode_name(mode) -> str:
    """GL_FOG_MODE as "linear", "exp" or "exp2" (any case, GL_ prefix accepted); ValueError otherwise."""
    try:
        return enums.canonical("fog mode", mode).lower()
    except ValueError:
        raise ValueError(_("unknown fog mode {mode!r}; valid modes: GL_LINEAR, GL_EXP, GL_EXP2 (any case, with or "
                           "without GL_)").format(mode=mode)) from None


def _scalar(value, name) -> float:
    return T.number(value, f"fog {name}")


def _params(mode, density, start, end):
    mode = mode_name(mode)
    density, start, end = _scalar(density, "density"), _scalar(start, "start"), _scalar(end, "end")
    if density < 0:
        raise ValueError(_("GL_FOG_DENSITY must be >= 0 (OpenGL refuses negative densities), got {density}").format(
            density=density))
    if mode == "linear" and end == start:
        raise ValueError(_("GL_LINEAR fog divides by end - start: end must differ from start (both are "
                           "{start})").format(start=start))
    return mode, density, start, end


def fog_factor(distance, mode, *, density=1.0, start=0.0, end=1.0) -> np.ndarray:
    """The fog factor f of the slide's equations (LINEAR, EXP, EXP2) at distance z, clamped to [0, 1] as OpenGL does."""
    mode, density, start, end = _params(mode, density, start, end)
    try:
        z = np.asarray(distance, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(_("fog distance must be numbers, got {distance!r}").format(distance=distance)) from None
    if not np.all(np.isfinite(z)):
        raise ValueError(_("fog distance must be finite numbers (found NaN or infinity)"))
    with np.errstate(over="ignore"):     # huge arguments overflow to inf, and clamp to 0 or 1 as they should
        if mode == "linear":
            f = (end - z) / (end - start)
        elif mode == "exp":
            f = np.exp(-(density * z))
        else:
            f = np.exp(-((density * z) ** 2))
    return np.clip(f, 0.0, 1.0)


def fogged_color(surface, fog_color, f) -> np.ndarray:
    """The colour after fog: C = f * C_surface + (1 - f) * C_fog on RGB; alpha (if given) is the surface's."""
    cs = np.asarray(surface, np.float64)
    cf = np.asarray(fog_color, np.float64)
    f = np.asarray(f, np.float64)
    if cs.shape[-1] not in (3, 4) or cf.shape[-1] not in (3, 4):
        raise ValueError(_("colours must be RGB or RGBA in the last axis, got {shape} and {shape2}").format(
            shape=cs.shape, shape2=cf.shape))
    if np.any(~np.isfinite(f)) or np.any(f < 0) or np.any(f > 1):
        raise ValueError(_("the fog factor f must lie in [0, 1] (use fog_factor, which clamps)"))
    rgb = f[..., None] * cs[..., :3] + (1.0 - f[..., None]) * cf[..., :3]
    if cs.shape[-1] == 4:
        return np.concatenate([rgb, np.broadcast_to(cs[..., 3:], rgb.shape[:-1] + (1,))], axis=-1)
    return rgb


def fog_coordinate(eye, coordinate="eye", *, world=None, height=0.5) -> np.ndarray:
    """The distance fog is computed from: eye-plane depth |z_eye|, radial distance |p_eye|, or height below `height`."""
    if coordinate not in COORDINATES:
        raise ValueError(_("unknown fog coordinate {coordinate!r}; valid: {coordinates}").format(
            coordinate=coordinate, coordinates=', '.join(COORDINATES)))
    if coordinate == "height":
        if world is None:
            raise ValueError(_("height fog needs the world-space positions (world=...)"))
        w = np.asarray(world, np.float64)
        return np.maximum(float(height) - w[..., 1], 0.0)
    e = np.asarray(eye, np.float64)
    if e.shape[-1] != 3:
        raise ValueError(_("eye-space positions need 3 components in the last axis, got shape {shape}").format(
            shape=e.shape))
    if coordinate == "radial":
        return np.sqrt(np.einsum("...i,...i->...", e, e))    # |p_eye|, without norm's slow pass over a 3-axis
    return np.abs(e[..., 2])


def eye_from_depth(depth, camera: scene.Camera) -> np.ndarray:
    """Eye-space positions (H, W, 3) of a top-down depth buffer (read_depth); NaN where nothing was drawn."""
    d = np.asarray(depth, np.float64)
    if d.ndim != 2:
        raise ValueError(_("a depth buffer is an (H, W) array, got shape {shape}").format(shape=d.shape))
    h, w = d.shape
    inv = np.linalg.inv(camera.projection(w / h))
    x = (np.arange(w) + 0.5) / w * 2 - 1
    y = 1 - (np.arange(h) + 0.5) / h * 2
    zn = 2 * d - 1
    # inv @ (x, y, z_ndc, 1) row by row; x and y stay broadcast and zero terms are skipped, so a perspective
    # inverse costs a few passes over the image instead of a (H, W, 4) matrix product
    terms = (x[None, :], y[:, None], zn)
    p = []
    for k in range(4):
        acc = np.float64(inv[k, 3])
        for j in range(3):
            if inv[k, j] != 0.0:
                acc = acc + inv[k, j] * terms[j]
        p.append(acc)
    eye = np.empty((h, w, 3))
    for k in range(3):
        np.divide(p[k], p[3], out=eye[..., k])
    eye[d >= 1.0] = np.nan
    return eye


def world_from_eye(eye, camera: scene.Camera) -> np.ndarray:
    """World-space positions from eye-space ones (the inverse of the camera's view matrix)."""
    e = np.asarray(eye, np.float64)
    inv = np.linalg.inv(camera.view())
    return e @ inv[:3, :3].T + inv[:3, 3]


def fog_image(depth, camera: scene.Camera, fog: scene.Fog) -> np.ndarray:
    """The per-pixel fog factor f (H, W) the shader should use, from a depth buffer; NaN where nothing was drawn."""
    eye = eye_from_depth(depth, camera)
    world = world_from_eye(eye, camera) if fog.coordinate == "height" else None
    z = fog_coordinate(eye, fog.coordinate, world=world, height=fog.height)
    out = np.full(z.shape, np.nan)
    ok = np.isfinite(z)
    out[ok] = fog_factor(z[ok], fog.mode, density=fog.density, start=fog.start, end=fog.end)
    return out


def gl_calls(fog: scene.Fog | None) -> str:
    """The GL 1.x calls of the slides that set this fog (glEnable(GL_FOG), glFogi, glFogf, glFogfv)."""
    if fog is None:
        return "glDisable(GL_FOG);"
    c = ", ".join(f"{v:.2f}" for v in fog.color)
    lines = ["glEnable(GL_FOG);", f"glFogi(GL_FOG_MODE, GL_{fog.mode.upper()});",
             f"GLfloat fog_color[4] = {{{c}}};", "glFogfv(GL_FOG_COLOR, fog_color);"]
    if fog.mode == "linear":
        lines += [f"glFogf(GL_FOG_START, {fog.start:g});", f"glFogf(GL_FOG_END, {fog.end:g});"]
    else:
        lines += [f"glFogf(GL_FOG_DENSITY, {fog.density:g});"]
    lines.append("glHint(GL_FOG_HINT, GL_FASTEST);  /* per vertex */" if fog.per_vertex
                 else "glHint(GL_FOG_HINT, GL_NICEST);   /* per pixel */")
    if fog.coordinate == "radial":
        lines.append("/* radial distance: GL_NV_fog_distance, glFogi(GL_FOG_DISTANCE_MODE_NV, GL_EYE_RADIAL_NV) */")
    elif fog.coordinate == "height":
        lines.append("/* height fog: glFogi(GL_FOG_COORDINATE_SOURCE, GL_FOG_COORDINATE) + glFogCoordf(h - y) */")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------------------------
# Visibility is limited, hence an optimisation: skip what the fog hides
# ---------------------------------------------------------------------------------------------------------------
def cutoff_distance(mode, *, density=1.0, start=0.0, end=1.0, threshold=THRESHOLD) -> float:
    """The fog coordinate beyond which f < threshold (1/255: invisible in 8 bits); inf if f never gets that low."""
    mode, density, start, end = _params(mode, density, start, end)
    t = _scalar(threshold, "threshold")
    if not 0 < t <= 1:
        raise ValueError(_("the threshold must lie in (0, 1], got {t}").format(t=t))
    if mode == "linear":
        if end < start:       # f grows with distance: far objects are the clear ones, nothing can be skipped
            return math.inf
        return end - t * (end - start)
    if density == 0:
        return math.inf
    if mode == "exp":
        return -math.log(t) / density
    return math.sqrt(-math.log(t)) / density


_QUERIES: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()   # renderer -> its samples query
# held weakly: a closed figure's meshes and objects are not kept alive by these caches
_SPHERES: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()   # mesh -> (centre, radius), local
_PLACED: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()    # object -> world sphere, current model


def bounding_sphere(obj: scene.Object, extra=None) -> tuple[np.ndarray, float]:
    """World-space (centre, radius) of a sphere holding every vertex of the object (through extra @ model)."""
    mesh = obj.mesh
    entry = _SPHERES.get(mesh)
    if entry is None:
        p = mesh.positions.astype(np.float64)
        c = 0.5 * (p.min(axis=0) + p.max(axis=0))
        entry = (c, float(np.linalg.norm(p - c, axis=1).max()) if len(p) else 0.0)
        _SPHERES[mesh] = entry
    m = obj.model if extra is None else np.asarray(extra, np.float64) @ obj.model
    key = m.tobytes()
    placed = _PLACED.get(obj)
    if placed is None or placed[0] != key or placed[1]() is not mesh:
        centre = m[:3, :3] @ entry[0] + m[:3, 3]
        grow = float(np.linalg.svd(m[:3, :3], compute_uv=False).max())   # the largest stretch of the model
        placed = (key, weakref.ref(mesh), centre, entry[1] * grow)
        _PLACED[obj] = placed
    return placed[2].copy(), placed[3]


def nearest_fog_coordinate(obj: scene.Object, camera: scene.Camera, coordinate="eye", *, height=0.5,
                           extra=None, view=None) -> float:
    """The smallest fog coordinate any point of the object's bounding sphere can have (a safe lower bound)."""
    centre, r = bounding_sphere(obj, extra)
    if coordinate == "height":
        return max(float(height) - (centre[1] + r), 0.0)
    v = camera.view() if view is None else view
    ce = v[:3, :3] @ centre + v[:3, 3]
    if coordinate == "radial":
        return max(float(np.linalg.norm(ce)) - r, 0.0)
    if coordinate == "eye":
        return max(abs(float(ce[2])) - r, 0.0)
    raise ValueError(_("unknown fog coordinate {coordinate!r}; valid: {coordinates}").format(
        coordinate=coordinate, coordinates=', '.join(COORDINATES)))


@dataclass
class CullReport:
    """What fog culling did: the cut-off distance, the objects kept and skipped, the draws and pixels saved."""

    cutoff: float
    kept: list = field(default_factory=list)
    skipped: list = field(default_factory=list)
    nearest: dict = field(default_factory=dict)   # object name -> nearest fog coordinate
    pixels_saved: int | None = None               # fragments the skipped objects would have written

    @property
    def draws_skipped(self) -> int:
        return len(self.skipped)

    def __str__(self):
        px = "" if self.pixels_saved is None else _(", {pixels} pixels not shaded").format(pixels=self.pixels_saved)
        cut = _("never") if math.isinf(self.cutoff) else f"{self.cutoff:.2f}"
        return _("fog cut-off {cut}: {kept} drawn, {skipped} skipped{pixels}").format(
            cut=cut, kept=len(self.kept), skipped=self.draws_skipped, pixels=px)


def cull(objects, camera: scene.Camera, fog: scene.Fog | None, *, threshold=THRESHOLD, extra=None) -> CullReport:
    """Split objects into kept and skipped: skipped ones have f < threshold on their whole bounding sphere."""
    objects = list(objects)
    if fog is None:
        return CullReport(math.inf, objects, [])
    cut = cutoff_distance(fog.mode, density=fog.density, start=fog.start, end=fog.end, threshold=threshold)
    rep = CullReport(cut)
    view = camera.view()
    for obj in objects:
        near = nearest_fog_coordinate(obj, camera, fog.coordinate, height=fog.height, extra=extra, view=view)
        rep.nearest[obj.name] = near
        (rep.skipped if near > cut else rep.kept).append(obj)
    return rep


def shaded_pixels(renderer: scene.Renderer, objects, camera: scene.Camera, *, state=None, extra=None,
                  label=None) -> int:
    """Fragments these objects would write if drawn now with the pass's state (colour masked): an occlusion query."""
    objects = list(objects)
    if not objects:
        return 0
    base = state or scene.RenderState()
    masked = base.but(color_mask=(False, False, False, False), blend=None, fog=None, lighting=False)
    query = _QUERIES.get(renderer)
    if query is None:                        # one occlusion query per renderer, reused every frame
        query = _QUERIES[renderer] = renderer.ctx.query(samples=True)
    with query:
        renderer.draw(objects, camera, (), extra=extra, state=masked,
                      label=label or _("fog cull: count the fragments the skipped objects would shade"))
    return int(query.samples)


def render_culled(renderer: scene.Renderer, objects, camera: scene.Camera, lights=(), *, state=None,
                  always=(), cull_enabled=True, count_pixels=True, threshold=THRESHOLD, background=None):
    """Draw objects with fog, skipping those the fog hides; returns (frame, CullReport). `always` is never culled."""
    state = state or scene.RenderState()
    fog = state.fog
    bg = (*fog.color[:3], 1.0) if (background is None and fog is not None) else (background or (0, 0, 0, 1))
    rep = cull(objects, camera, fog, threshold=threshold)
    if not cull_enabled:       # report where the cut-off is, but draw everything
        rep.kept, rep.skipped = list(objects), []
    renderer.clear(bg)
    renderer.draw([*always, *rep.kept], camera, lights, state=state, label=_("fogged scene"))
    if count_pixels and cull_enabled:
        rep.pixels_saved = shaded_pixels(renderer, rep.skipped, camera, state=state)
    return renderer.read(), rep


# ---------------------------------------------------------------------------------------------------------------
# The chapter's figure: a row of objects at growing depth, the f(z) curves beside it
# ---------------------------------------------------------------------------------------------------------------
DARK = (0.08, 0.08, 0.1)
# GL_FOG_DENSITY's slider range: the row of objects stands 3 to 35 units away, and at 0.2 GL_EXP2 has already
# hidden everything past 12 units; height fog measures z in the few units below its top, so it has its own slider.
DENSITY_MAX = 0.2
MIST_MAX = 4.0
FOG_ONLY = ("mode", "density", "mist_density", "start", "end", "distance", "fog_height", "per_vertex",
            "fine_floor", "cull")


def ignored_fog_controls(*, fog=True, mode="GL_EXP2", distance="eye", per_vertex=False, **_values) -> dict:
    """The fog figure's controls that these values make irrelevant, each with the reason (fog off; start and end
    under EXP and EXP2; the density under LINEAR or for height fog; the floor's cells under per-pixel fog)."""
    if not fog:
        return dict.fromkeys(FOG_ONLY, _("fog is off (glDisable(GL_FOG)): no fog parameter changes the picture"))
    if mode_name(mode) != "linear":
        ignored = dict.fromkeys(("start", "end"), _("GL_EXP and GL_EXP2 do not use GL_FOG_START and GL_FOG_END"))
    else:
        ignored = dict.fromkeys(("density", "mist_density"), _("GL_LINEAR does not use GL_FOG_DENSITY"))
    if distance == "height":
        ignored["density"] = _("height fog has its own density (the height fog's GL_FOG_DENSITY)")
    else:
        for name in ("fog_height", "mist_density"):
            ignored.setdefault(name, _("only height fog uses it: choose the fog coordinate “height”"))
    if not per_vertex:
        ignored["fine_floor"] = _("fog computed per pixel does not depend on the floor's triangles: turn per-vertex "
                                  "fog on to see what the small cells change")
    return ignored


def fog_row(count=9, spacing=4.0, first=3.0, detail=12) -> list:
    """A row of objects (sphere, cube, torus, ...) at growing depth along -z, alternating left and right."""
    kinds = [("sphere", meshes.sphere(0.6, detail, 2 * detail), (0.85, 0.25, 0.2, 1.0)),
             ("cube", meshes.cube(1.0), (0.25, 0.55, 0.85, 1.0)),
             ("torus", meshes.torus(0.5, 0.2, 2 * detail, detail), (0.95, 0.75, 0.2, 1.0))]
    row = []
    for i in range(count):
        name, mesh, color = kinds[i % 3]
        x = 1.3 if i % 2 == 0 else -1.3
        z = -(first + spacing * i)
        model = T.translate(x, 0.7, z) @ T.rotate(25 * i, (0, 1, 0))
        if name == "torus":
            model = model @ T.rotate(70, (1, 0, 0))
        row.append(scene.Object(mesh, model, scene.Material(color), name=f"{name} {i + 1}"))
    return row


def turned_camera(turn=0.0, eye=(0.0, 1.6, 4.0), pitch=-8.0, fovy=55.0, far=120.0) -> scene.Camera:
    """A camera that stays where it is and turns its head by `turn` degrees (left positive)."""
    d = (T.rotate(turn, (0, 1, 0)) @ T.rotate(pitch, (1, 0, 0)) @ np.array([0.0, 0.0, -1.0, 0.0]))[:3]
    e = np.asarray(eye, np.float64)
    return scene.Camera(eye=tuple(e), target=tuple(e + d), fovy=fovy, near=0.1, far=far)


AXES = {"eye": (N_("z = |z_eye|, the eye-plane depth"), 40.0),
        "radial": (N_("z = |p_eye|, the radial distance"), 40.0),
        "height": (N_("z = h - y, the depth below the top h"), 3.0)}
AXIS_FONT = 9


class CurvePlot:
    """The f(z) curves of LINEAR, EXP and EXP2 as a matplotlib panel, redrawn by blitting (a few ms a change)."""

    def __init__(self, size=(384, 512), zmax=40.0):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure as MplFigure

        w, h = size
        dpi = 100
        self.size, self.zmax = (int(w), int(h)), float(zmax)
        self.fig = MplFigure(figsize=(w / dpi, h / dpi), dpi=dpi)
        self.canvas = FigureCanvasAgg(self.fig)
        ax = self.ax = self.fig.add_axes((0.17, 0.11, 0.79, 0.71))
        ax.set_xlim(0, self.zmax)
        ax.set_ylim(-0.02, 1.05)
        ax.set_xlabel(_(AXES["eye"][0]), fontsize=AXIS_FONT)
        ax.set_ylabel(_("f (1 = no fog)"), fontsize=AXIS_FONT)
        ax.tick_params(labelsize=8)
        ax.grid(alpha=0.3)
        self.z = np.linspace(0, self.zmax, 241)
        self.axis = AXES["eye"] if self.zmax == AXES["eye"][1] else (AXES["eye"][0], self.zmax)
        colors = {"linear": "tab:blue", "exp": "tab:green", "exp2": "tab:red"}
        self.lines = {m: ax.plot(self.z, self.z * 0, color=colors[m], label=f"GL_{m.upper()}", animated=True)[0]
                      for m in MODES}
        ax.legend(loc="upper right", fontsize=8)
        self.cut = ax.axvline(0, color="k", ls="--", lw=1, animated=True)
        self.kept = ax.plot([], [], "o", color="k", ms=5, animated=True)[0]
        self.gone = ax.plot([], [], "x", color="tab:gray", ms=6, mew=2, animated=True)[0]
        self.canvas.draw()
        self.background = self.canvas.copy_from_bbox(self.fig.bbox)
        self._text_rows = int(h * (1 - 0.82)) - 4     # the strip above the axes, where the counts are written
        self._key = None
        self._image = None

    def image(self, fog: scene.Fog | None, *, mode="exp", density=0.1, start=0.0, end=30.0, markers=(),
              culled=(), cutoff=math.inf, lines=()) -> np.ndarray:
        """The panel as an (H, W, 4) uint8 image for these parameters (cached while they do not change)."""
        key = (None if fog is None else (fog.mode, fog.density, fog.start, fog.end, fog.coordinate),
               mode, density, start, end, tuple(np.round(markers, 3)), tuple(culled), cutoff, tuple(lines))
        if key == self._key:
            return self._image
        axis = AXES.get(fog.coordinate if fog is not None else "eye")
        if axis != self.axis:          # another kind of coordinate: new axis, one full redraw (tens of ms, once)
            self.axis = axis
            self.zmax = axis[1]
            self.z = np.linspace(0, self.zmax, 241)
            for line in self.lines.values():
                line.set_xdata(self.z)
            self.ax.set_xlim(0, self.zmax)
            self.ax.set_xlabel(_(axis[0]), fontsize=AXIS_FONT)
            self.canvas.draw()
            self.background = self.canvas.copy_from_bbox(self.fig.bbox)
        self.canvas.restore_region(self.background)
        sel = mode_name(mode)
        for m, line in self.lines.items():
            if m == "linear" and end == start:
                continue                      # undefined: the figure reports the error
            line.set_ydata(fog_factor(self.z, m, density=density, start=start, end=end))
            on = (m == sel)
            line.set_linewidth(2.6 if on else 1.0)
            line.set_alpha(1.0 if on else (0.45 if fog is not None else 0.25))
            self.ax.draw_artist(line)
        mk = np.asarray(markers, np.float64)
        cm = np.asarray(culled, bool) if len(culled) else np.zeros(len(mk), bool)
        if len(mk):
            fm = fog_factor(np.minimum(mk, self.zmax), sel, density=density, start=start, end=end)
            self.kept.set_data(mk[~cm], fm[~cm])
            self.gone.set_data(mk[cm], fm[cm])
            self.ax.draw_artist(self.kept)
            self.ax.draw_artist(self.gone)
        if math.isfinite(cutoff) and cutoff <= self.zmax:
            self.cut.set_xdata([cutoff, cutoff])
            self.ax.draw_artist(self.cut)
        self.canvas.blit(self.fig.bbox)
        image = np.asarray(self.canvas.buffer_rgba()).copy()
        if lines:   # the counts, written with PIL: matplotlib's text layout would cost more than the render
            from PIL import Image, ImageDraw

            top = image[:self._text_rows]           # only the strip above the axes
            pil = Image.fromarray(top)
            ImageDraw.Draw(pil).multiline_text((10, 8), "\n".join(lines), fill=(20, 20, 20, 255), font=self._font(),
                                               spacing=3)
            top[...] = np.asarray(pil)
        self._image, self._key = image, key
        return image


    @classmethod
    def _font(cls):
        return images.font()


@dataclass
class FogFigure(RendererFigure):
    """The chapter's figure: the fogged row of objects beside the f(z) curves, one control per glFog parameter."""

    title = "Fog: glFog parameters and the f(z) curves"
    main = "density"
    camera = None            # the camera turns with the "turn" slider, not with the mouse

    size: tuple = (512, 512)
    panel: int = 384
    count: int = 9

    def __post_init__(self):
        super().__init__(self.size)
        self.row = fog_row(self.count)
        tex = scene.checker(40, 480, a=(0.8, 0.8, 0.78), b=(0.45, 0.47, 0.5))
        mat = scene.Material((1, 1, 1, 1), specular=0.05)
        self.floors = {fine: scene.Object(meshes.floor(80.0, 80 if fine else 1), T.translate(0, 0, -30), mat,
                                          name="floor", texture=tex)
                       for fine in (False, True)}
        self.lights = [scene.Light.directional((0.5, 1.0, 0.6))]
        self.plot = CurvePlot((self.panel, self.size[1])) if self.panel else None
        self.last_report: CullReport | None = None

    @staticmethod
    def controls() -> list:
        """The figure's controls: glFog parameters, then one switch per variant and pitfall."""
        return [V.toggle("fog", True, "glEnable(GL_FOG)"),
                V.choice("mode", ["GL_LINEAR", "GL_EXP", "GL_EXP2"], "GL_EXP2", "GL_FOG_MODE"),
                V.slider("density", 0.0, DENSITY_MAX, 0.08, 0.002, "GL_FOG_DENSITY"),
                V.slider("start", 0.0, 40.0, 2.0, 0.5, "GL_FOG_START"),
                V.slider("end", 0.0, 60.0, 30.0, 0.5, "GL_FOG_END"),
                V.color("fog_color", "#b8c4d0", "GL_FOG_COLOR"),
                V.choice("distance", ["eye", "radial", "height"], "eye", "fog coordinate"),
                V.slider("fog_height", 0.0, 3.0, 1.0, 0.05, "height fog: top h"),
                V.slider("mist_density", 0.0, MIST_MAX, 2.0, 0.05, "GL_FOG_DENSITY of height fog"),
                V.toggle("per_vertex", False, "per vertex (GL_FOG_HINT GL_FASTEST)"),
                V.toggle("fine_floor", False, "floor in 80 x 80 cells"),
                V.toggle("clear_is_fog", True, "clear colour = fog colour"),
                V.toggle("cull", False, "skip objects past f < 1/255"),
                V.slider("turn", -40.0, 40.0, 0.0, 1.0, "turn the camera (deg)")]

    @staticmethod
    def disabled(**values) -> set:
        """The controls these values make irrelevant, with the reasons: greyed by the viewer (ignored_fog_controls)."""
        return ignored_fog_controls(**values)

    def fog_of(self, *, fog=True, mode="GL_EXP2", density=0.08, start=2.0, end=30.0, fog_color=(0.72, 0.77, 0.82),
               distance="eye", fog_height=1.0, mist_density=2.0, per_vertex=False, **_) -> scene.Fog | None:
        """The scene.Fog the controls describe (None when fog is off); height fog takes mist_density."""
        if not fog:
            return None
        return scene.Fog(mode, color=(*fog_color[:3], 1.0), density=mist_density if distance == "height" else density,
                         start=start, end=end, coordinate=distance, per_vertex=per_vertex, height=fog_height)

    @V.checked
    def render(self, **values) -> np.ndarray:
        """One frame of these control values (each checked as set() checks it): see draw()."""
        return self.draw(**values)

    def draw(self, *, fog=True, mode="GL_EXP2", density=0.08, start=2.0, end=30.0, fog_color=(0.72, 0.77, 0.82),
             distance="eye", fog_height=1.0, mist_density=2.0, per_vertex=False, fine_floor=False, clear_is_fog=True,
             cull=False, turn=0.0, camera=None, panel=True) -> np.ndarray:
        """One frame: the fogged row of objects (the scene's shader), beside the f(z) curves of the same values.
        Unchecked beyond scene.Fog's own checks: the heat figure draws with densities past this figure's slider."""
        fg = self.fog_of(fog=fog, mode=mode, density=density, start=start, end=end, fog_color=fog_color,
                         distance=distance, fog_height=fog_height, mist_density=mist_density, per_vertex=per_vertex)
        density = fg.density if fg is not None else density      # the curves show the density the fog uses
        cam = turned_camera(turn) if camera is None else camera
        bg = (*fog_color[:3], 1.0) if clear_is_fog else (*DARK, 1.0)
        fine = bool(fine_floor) and fg is not None and fg.per_vertex    # the cells matter to per-vertex fog only
        frame, rep = render_culled(self.renderer, self.row, cam, self.lights, state=scene.RenderState(fog=fg),
                                   always=[self.floors[fine]], cull_enabled=cull,
                                   count_pixels=cull, background=bg)
        self.last_report = rep
        if not (panel and self.plot):
            return frame
        sel = mode_name(mode)
        marks = [rep.nearest.get(o.name, 0.0) for o in self.row] if fg is not None else []
        culled = [o in rep.skipped for o in self.row] if fg is not None else []
        total = len(self.row) + 1
        if fg is None:
            text = ["glDisable(GL_FOG)", _("draws: {drawn} of {total}").format(drawn=total, total=total)]
        else:
            hidden = sum(n > rep.cutoff for n in marks)
            head = _("GL_{mode}, {distance} distance").format(mode=sel.upper(), distance=_(distance))
            cut = (_("f < 1/255 beyond z = {z:.1f}").format(z=rep.cutoff) if math.isfinite(rep.cutoff)
                   else _("f never < 1/255"))
            if cull:
                text = [head, cut, _("draws: {drawn} of {total} ({skipped} skipped)").format(
                            drawn=total - len(rep.skipped), total=total, skipped=len(rep.skipped)),
                        _("pixels not shaded: {pixels}").format(pixels=rep.pixels_saved)]
            else:
                text = [head, cut, _("draws: {drawn} of {total} ({hidden} could be skipped)").format(
                            drawn=total, total=total, hidden=hidden), _("culling off")]
        plot = self.plot.image(fg, mode=sel, density=density, start=start, end=end, markers=marks,
                               culled=culled, cutoff=rep.cutoff if fg is not None else math.inf, lines=text)
        return np.concatenate([frame, plot], axis=1)


class HeatFigure:
    """Eye-plane minus radial fog: the fogged scene, and beside it f(|z_eye|) - f(|p_eye|) at every pixel."""

    title = "eye-plane minus radial fog"
    main = "turn"
    camera = None

    def __init__(self, size=(512, 512)):
        self.fog_figure = FogFigure(size, panel=0)   # the same row of objects, without the curve panel

    @staticmethod
    def controls() -> list:
        """The camera's turn, the fog mode and density, the heat-map range."""
        return [V.slider("turn", -40.0, 40.0, 20.0, 1.0, "turn the camera (deg)"),
                V.choice("mode", ["GL_LINEAR", "GL_EXP", "GL_EXP2"], "GL_EXP"),
                V.slider("density", 0.01, 0.3, 0.08, 0.005),
                V.slider("scale", 0.01, 0.3, 0.05, 0.01, "heat-map range")]

    @staticmethod
    def disabled(*, mode="GL_EXP", **_values) -> dict:
        """GL_FOG_DENSITY does not enter GL_LINEAR fog."""
        return {"density": _("GL_LINEAR does not use GL_FOG_DENSITY")} if mode_name(mode) == "linear" else {}

    @V.checked
    def render(self, turn=20.0, mode="GL_EXP", density=0.08, scale=0.05) -> np.ndarray:
        """The frame as the fixed pipeline fogs it (eye-plane depth), then the heat-map computed in float64 from its
        depth buffer (NaN where nothing is drawn)."""
        cam = turned_camera(turn)
        frame = self.fog_figure.draw(panel=False, turn=turn, mode=mode, density=density, distance="eye")
        eye = eye_from_depth(self.fog_figure.renderer.target.read_depth(), cam)   # eye-space position of every pixel
        z_plane = np.nan_to_num(fog_coordinate(eye, "eye"))
        z_radial = np.nan_to_num(fog_coordinate(eye, "radial"))
        params = dict(density=density, start=2.0, end=30.0)
        diff = fog_factor(z_plane, mode, **params) - fog_factor(z_radial, mode, **params)
        diff[np.isnan(eye[..., 0])] = np.nan                                   # nothing drawn there
        return np.concatenate([frame, heat_image(diff, scale)], axis=1)

    def close(self) -> None:
        """Release the fog figure (and its renderer) this figure made."""
        self.fog_figure.close()


# ---------------------------------------------------------------------------------------------------------------
# The fog factor as an image, and the eye-plane minus radial heat-map
# ---------------------------------------------------------------------------------------------------------------
def gpu_fog_factor(renderer: scene.Renderer, objects, camera: scene.Camera, fg: scene.Fog, *,
                   extra=None) -> np.ndarray:
    """The GPU's fog factor per pixel, (H, W) floats: white unlit surfaces under black fog; NaN where nothing is."""
    black = scene.Fog(fg.mode, color=(0, 0, 0, 1), density=fg.density, start=fg.start, end=fg.end,
                      coordinate=fg.coordinate, per_vertex=fg.per_vertex, height=fg.height)
    renderer.clear((0, 0, 0, 0))
    renderer.draw(objects, camera, (), extra=extra,
                  label=_("fog factor ({coordinate})").format(coordinate=_(fg.coordinate)),
                  state=scene.RenderState(lighting=False, color_override=(1, 1, 1, 1), fog=black))
    img = renderer.read()
    f = img[..., 0] / 255.0
    f[img[..., 3] == 0] = np.nan
    return f


def heat_image(values, vmax, *, cmap="magma", legend=True, label=None) -> np.ndarray:
    """The chapter's heat map of eye-plane minus radial fog: values in [0, vmax] (NaN grey), with its colour bar."""
    return images.heat(values, vmax, cmap=cmap, legend=legend,
                       label=_("f(eye)\n-f(radial)") if label is None else label)
