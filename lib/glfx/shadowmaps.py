"""Shadow maps (Williams 1978), with a depth bias and percentage-closer filtering (Reeves, Salesin and Cook 1987).

Two passes. First the scene is drawn from the light into a depth texture, the **depth map**: for each texel, how
far the nearest surface is from the light. The light's view and projection make the **light-space matrix**
S = P_light @ V_light (that order: the view first carries the point into the light's frame, then the projection):
an orthographic box around the scene for a sun (w = 0), a perspective frustum aimed at the scene for a lamp.
Then the scene is drawn from the camera, and each fragment asks S where it lies in the map: at texel t, at depth z.
It is lit if z - bias <= map[t]: nothing nearer to the light stands in front of it.

- Without a bias, a lit surface compares itself with its own, coarser, record in the map: half of it loses by a
  rounding and the surface is striped with **shadow acne**. A constant bias, plus a slope-scaled one
  (slope * tan of the angle between the normal and the light: a grazing surface spans more depth per texel), pushes
  the comparison past it; too much of it detaches the shadow from its caster: **peter-panning**. Both are counted
  in texels here: bias = (constant + slope * tan theta) / resolution, one texel being 1 / resolution of the map's
  depth range (exactly so for a sun's box, which is as deep as it is wide), so a finer map needs a smaller bias.
- One texel of the map covers many pixels of the screen when the map is coarse: **aliasing**, stair-stepped edges.
  **PCF** compares k x k neighbouring texels and averages the verdicts: the edge is softened, not sharpened.

The numpy references: the depth map (``depth_map_reference``, glfx.raster from the light), the surfaces the camera
sees (``visible_surfaces``) and the comparison with its bias and PCF (``compare_reference``), which takes the depth
map as the GPU made it, so the comparison is checked on its own. The GPU reads the map with texelFetch (no hardware
filtering), so the reference can make the very same comparisons.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import moderngl
import numpy as np

from . import gpu, raster, rawgl, scene, target, transforms as T
from .i18n import N_, _

PCF_SIZES = (1, 3, 5, 7)
MAX_TAN = 10.0          # the slope-scaled bias's tan(theta) is capped here (a surface edge-on to the light)
RESOLUTIONS = (32, 64, 128, 256, 512, 1024, 2048)


# ---------------------------------------------------------------------------------------------------------------
# The light's view: where the map is seen from
# ---------------------------------------------------------------------------------------------------------------
@dataclass
class LightView:
    """The light as a camera: its view and projection matrices (the renderer draws the map through it)."""

    view_matrix: np.ndarray
    proj_matrix: np.ndarray
    eye: tuple
    directional: bool

    def view(self) -> np.ndarray:
        return self.view_matrix

    def projection(self, aspect: float = 1.0) -> np.ndarray:
        """The light's projection (the map is square: aspect is not used)."""
        return self.proj_matrix

    @property
    def matrix(self) -> np.ndarray:
        """The light-space matrix S = P_light @ V_light: world points to the light's clip space."""
        return self.proj_matrix @ self.view_matrix

    def frustum_corners(self) -> np.ndarray:
        """The 8 corners (8, 3) of the light's frustum (or box) in world space: near face first, then far."""
        cube = np.array([[x, y, z, 1.0] for z in (-1, 1) for y in (-1, 1) for x in (-1, 1)])
        p = cube @ np.linalg.inv(self.matrix).T
        return p[:, :3] / p[:, 3:4]


def bounds(objects) -> tuple[np.ndarray, float]:
    """The bounding sphere (centre, radius) of every vertex of the objects, in world space."""
    pts = np.concatenate([T.apply(o.model, o.mesh.positions.astype(np.float64)) for o in objects])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = (lo + hi) / 2
    return centre, float(np.linalg.norm(pts - centre, axis=1).max())


def _up_for(direction) -> np.ndarray:
    d = np.asarray(direction, np.float64)
    return np.array([0.0, 0.0, 1.0]) if abs(d[1]) > 0.99 * np.linalg.norm(d) else np.array([0.0, 1.0, 0.0])


def light_view(light, centre, radius, *, margin: float = 1.02) -> LightView:
    """The light's view around a bounding sphere: an orthographic box for a sun (w = 0) looking along its rays, a
    perspective frustum from a lamp (w = 1) just holding the sphere (at most 150 degrees wide)."""
    L = T.check_light(light)
    c = T.vector(centre, _("centre"), 3)
    r = T.number(radius, _("radius")) * margin
    if not r > 0:
        raise ValueError(_("the bounding sphere's radius must be > 0, got {radius}").format(radius=radius))
    if L[3] == 0:
        towards = L[:3] / np.linalg.norm(L[:3])
        eye = c + 2 * r * towards
        view = T.look_at(eye, c, _up_for(towards))
        return LightView(view, T.orthographic(-r, r, -r, r, r, 3 * r), tuple(eye), True)
    eye = L[:3] / L[3]
    d = float(np.linalg.norm(eye - c))
    if d == 0:
        raise ValueError(_("the lamp stands at the centre of the scene: no frustum from there holds it"))
    half = np.degrees(np.arcsin(min(r / d, 1.0))) if r < d else 75.0
    near, far = max(d - r, 0.05 * r), d + r
    view = T.look_at(eye, c, _up_for(c - eye))
    return LightView(view, T.perspective(min(2 * half, 150.0), 1.0, near, far), tuple(eye), False)


def light_space_matrix(light, centre, radius) -> np.ndarray:
    """S = P_light @ V_light for the light around that bounding sphere (see light_view)."""
    return light_view(light, centre, radius).matrix


def map_coordinates(points, matrix) -> np.ndarray:
    """(N, 3) (u, v, depth) in [0, 1] of world points through the light-space matrix: the map's texture
    coordinates (v upwards, as OpenGL's) and the depth the map would record there."""
    p = np.c_[np.asarray(points, np.float64).reshape(-1, 3), np.ones(len(np.asarray(points).reshape(-1, 3)))]
    h = p @ np.asarray(matrix, np.float64).T
    return h[:, :3] / h[:, 3:4] * 0.5 + 0.5


# ---------------------------------------------------------------------------------------------------------------
# The settings and the GPU side
# ---------------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Settings:
    """The map's resolution (texels a side), the constant and slope-scaled bias (in texels: see the module's
    docstring), PCF's k."""

    resolution: int = 1024
    bias: float = 1.0
    slope: float = 1.0
    pcf: int = 1

    def __post_init__(self):
        res = self.resolution
        if isinstance(res, bool) or not float(res).is_integer() or not 1 <= res <= 4096:
            raise ValueError(_("the map's resolution must be a whole number of texels from 1 to 4096, got "
                               "{value!r}").format(value=res))
        object.__setattr__(self, "resolution", int(res))
        object.__setattr__(self, "bias", T.number(self.bias, _("bias")))
        object.__setattr__(self, "slope", T.number(self.slope, _("slope-scaled bias")))
        if self.pcf not in PCF_SIZES or isinstance(self.pcf, bool):
            raise ValueError(_("PCF takes k x k samples with k one of {valid}, got {value!r}").format(
                valid=PCF_SIZES, value=self.pcf))
        object.__setattr__(self, "pcf", int(self.pcf))

    def but(self, **changes) -> "Settings":
        """A copy with some settings changed."""
        return replace(self, **changes)


class ShadowMap(gpu.Closable):
    """A square depth texture and the framebuffer that draws into it; resized on demand; close() frees them."""

    def __init__(self, resolution: int = 1024):
        self.ctx = gpu.context()
        self.texture = self.fbo = None
        self.resolution = 0
        self._depth = np.empty((0, 0), np.float32)
        self.resize(resolution)

    def resize(self, resolution: int) -> None:
        """Reallocate for resolution x resolution texels (nothing happens when it is already that size)."""
        res = Settings(resolution=resolution).resolution
        self._check_open()
        if res == self.resolution:
            return
        self._release_all()
        self.texture = self.ctx.depth_texture((res, res))
        self.texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.texture.repeat_x = self.texture.repeat_y = False
        self.fbo = self.ctx.framebuffer(depth_attachment=self.texture)     # depth only: no colour buffer at all
        self.resolution = res

    def _release_all(self) -> None:
        if self.fbo is not None:
            target.unbind(self.ctx)     # moderngl would bind the released framebuffer again (target.unbind)
        for obj in (self.fbo, self.texture):
            if obj is not None:
                obj.release()
        self.texture = self.fbo = None
        self.resolution = 0

    def render(self, renderer: scene.Renderer, objects, view: LightView) -> None:
        """Pass 1: the objects' depth seen from the light, into the map (no colour at all)."""
        self._check_open()
        unbind_unit(MAP_UNIT)    # the map must not stay bound for sampling while it is drawn into (a feedback loop)
        renderer.clear(framebuffer=self.fbo, depth=1.0)
        renderer.draw(objects, view, (), state=DEPTH_STATE, framebuffer=self.fbo, label=_(DEPTH_LABEL))

    def read(self) -> np.ndarray:
        """The depth map as a top-down float32 array (res, res): row 0 is the top of the light's view (v = 1).

        Read through the map's framebuffer (glReadPixels of its depth), which returns what every draw into it
        before the call left there."""
        self._check_open()
        if self._depth.shape != (self.resolution,) * 2:
            self._depth = np.empty((self.resolution,) * 2, np.float32)
        self.fbo.read_into(self._depth, attachment=-1, components=1, dtype="f4")
        return self._depth[::-1].copy()


DEPTH_STATE = scene.RenderState(color_mask=(False,) * 4, lighting=False)
MAP_UNIT = 1     # the texture unit the comparison pass reads the map from (unit 0 is the objects' own texture)


def unbind_unit(unit: int) -> None:
    """glActiveTexture(GL_TEXTURE0 + unit); glBindTexture(GL_TEXTURE_2D, 0): nothing bound there any more."""
    gl = rawgl.GL()
    gl.glActiveTexture(gl.GL_TEXTURE0 + unit)
    gl.glBindTexture(gl.GL_TEXTURE_2D, 0)
    gl.glActiveTexture(gl.GL_TEXTURE0)
DEPTH_LABEL = N_("depth map: the scene's depth seen from the light")
COMPARE_LABEL = N_("the scene from the camera, each fragment compared with the map")


def comparison_uniforms(view: LightView, settings: Settings, *, output: int = 0) -> dict:
    """The comparison pass's uniform values (the map itself is bound to texture unit 1)."""
    return {"u_light_matrix": T.to_gl(view.matrix), "u_map_size": settings.resolution, "u_bias": settings.bias,
            "u_slope": settings.slope, "u_pcf": settings.pcf, "u_output": int(output), "u_shadow_map": MAP_UNIT}


@dataclass
class MapFrame:
    """What draw_frame drew: the passes' labels, the light's view (its matrix and frustum) and the settings."""

    passes: list
    view: LightView
    settings: Settings


def _as_light(light) -> scene.Light:
    return light if isinstance(light, scene.Light) else scene.Light(tuple(T.check_light(light)))


def draw_frame(renderer: scene.Renderer, smap: ShadowMap, receivers, casters, camera: scene.Camera, light,
               settings: Settings | None = None, *, background=(0.78, 0.82, 0.88, 1.0), output: int = 0,
               view: LightView | None = None, meter=None, depth_map: bool = True) -> MapFrame:
    """A whole shadow-mapped frame: the depth map from the light (the casters), then the scene from the camera.

    output=1 draws each fragment's visibility (0 shadowed .. 1 lit) as grey instead of its colour. view: the light's
    view (default: around the bounding sphere of the receivers). meter: see glfx.volumes.draw_frame. depth_map=False
    leaves out the first pass: the map already holds that light's view at that resolution (a figure moving only the
    bias or the PCF draws it once).
    """
    s = settings or Settings()
    light = _as_light(light)
    receivers, casters = list(receivers), list(casters)
    if view is None:
        view = light_view(light.vector, *bounds(receivers))
    program = renderer.make_program("scene.vert.glsl", "shadowmap.frag.glsl")
    if depth_map:
        smap.resize(s.resolution)
        smap.render(renderer, casters, view)
    elif smap.resolution != s.resolution:
        raise ValueError(_("the map holds {held} x {held} texels, the settings ask for {res}: draw it again "
                           "(depth_map=True)").format(held=smap.resolution, res=s.resolution))
    passes = [_(DEPTH_LABEL)]
    if meter is not None and depth_map:
        meter.measure(_(DEPTH_LABEL), lambda change: renderer.draw(casters, view, (), state=change(DEPTH_STATE),
                                                                    framebuffer=smap.fbo))
    renderer.clear(background)
    uniforms = comparison_uniforms(view, s, output=output)

    def compare(change):
        smap.texture.use(MAP_UNIT)
        renderer.draw(receivers, camera, [light], state=change(scene.RenderState()), program=program,
                      uniforms=uniforms, label=_(COMPARE_LABEL))

    compare(lambda st: st)
    passes.append(_(COMPARE_LABEL))
    if meter is not None:
        meter.measure(_(COMPARE_LABEL), compare)
    return MapFrame(passes, view, s)


# ---------------------------------------------------------------------------------------------------------------
# The numpy references
# ---------------------------------------------------------------------------------------------------------------
def depth_map_reference(objects, view: LightView, resolution: int) -> raster.DepthBuffer:
    """Pass 1 in numpy: the objects rasterised from the light at texel centres, nearest depth kept (top-down)."""
    res = Settings(resolution=resolution).resolution
    surf = raster.surfaces(objects, view.matrix, (res, res))
    return raster.zbuffer(surf.frags, twins=surf.twins)


@dataclass
class Surface:
    """What the camera sees at each pixel: world position (H, W, 3), unit normal (H, W, 3), covered (H, W), and the
    pixels where the GPU may see another triangle (unsure: near an edge where the surface does not go on)."""

    world: np.ndarray
    normal: np.ndarray
    covered: np.ndarray
    unsure: np.ndarray


def visible_surfaces(objects, camera: scene.Camera, size) -> Surface:
    """The nearest surface at each pixel centre, with the vertex normals interpolated as the shaders do."""
    w, h = int(size[0]), int(size[1])
    m = raster.f32(camera.projection(w / h)) @ raster.f32(camera.view())
    surf = raster.surfaces(objects, m, (w, h))
    zb = raster.zbuffer(surf.frags, twins=surf.twins)
    win = zb.winner.ravel()
    have = win >= 0
    f = win[have]
    tri = surf.frags.tri[f]
    owner = surf.owner(tri)
    world = np.zeros((h * w, 3))
    normal = np.zeros((h * w, 3))
    for k, obj in enumerate(surf.objects):
        sel = owner == k
        local = tri[sel] - surf.starts[k]
        idx = obj.mesh.indices.astype(np.int64)[local]
        wts = surf.frags.weights[f[sel]]
        model = raster.f32(obj.model)
        p = np.einsum("fi,fij->fj", wts, obj.mesh.positions.astype(np.float64)[idx])
        n = np.einsum("fi,fij->fj", wts, obj.mesh.normals.astype(np.float64)[idx])
        pix = np.flatnonzero(have)[sel]
        world[pix] = p @ model[:3, :3].T + model[:3, 3]
        normal[pix] = n @ T.normal_matrix(model).T
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
    return Surface(world.reshape(h, w, 3), normal.reshape(h, w, 3), have.reshape(h, w), zb.unsure)


def slope_tan(normals, points, light) -> np.ndarray:
    """tan of the angle between each unit normal and the direction towards the light, capped at MAX_TAN."""
    L = T.check_light(light)
    p = np.asarray(points, np.float64).reshape(-1, 3)
    to = np.broadcast_to(L[:3], p.shape) if L[3] == 0 else L[:3] / L[3] - p
    to = to / np.linalg.norm(to, axis=1, keepdims=True)
    c = np.clip(np.einsum("ij,ij->i", np.asarray(normals, np.float64).reshape(-1, 3), to), 0.0, 1.0)
    return np.minimum(np.sqrt(1 - c * c) / np.maximum(c, 1e-6), MAX_TAN)


def compare_reference(depth_map, points, normals, light, view: LightView, settings: Settings | None = None, *,
                      gap: float = 1e-5) -> tuple[np.ndarray, np.ndarray]:
    """The comparison in numpy: (visibility (N,) in [0, 1], undecided (N,)) of world points with unit normals.

    depth_map: the map as ShadowMap.read() gives it (top-down). A point outside the light's view is lit. A sample
    is undecided when z - bias is within gap of the stored depth, or the point within 1/1000 texel of a texel's
    border (float32 on the GPU may fall either way there).
    """
    s = settings or Settings()
    d = np.asarray(depth_map, np.float64)
    res = d.shape[0]
    if d.shape != (res, res):
        raise ValueError(_("a depth map is square (res, res), got shape {shape}").format(shape=d.shape))
    p = np.asarray(points, np.float64).reshape(-1, 3)
    uvz = map_coordinates(p, raster.f32(view.matrix))
    h = np.c_[p, np.ones(len(p))] @ view.matrix.T
    outside = (h[:, 3] <= 0) | np.any(uvz[:, :2] < 0, axis=1) | np.any(uvz[:, :2] > 1, axis=1) | (uvz[:, 2] > 1)
    bias = (s.bias + s.slope * slope_tan(normals, p, light)) / res
    st = uvz[:, :2] * res
    texel = np.floor(st).astype(np.int64)
    border = np.any(np.abs(st - np.round(st)) < 1e-3, axis=1)
    r = (s.pcf - 1) // 2
    lit = np.zeros(len(p))
    close = np.zeros(len(p), bool)
    for j in range(-r, r + 1):
        for i in range(-r, r + 1):
            tx = np.clip(texel[:, 0] + i, 0, res - 1)
            ty = np.clip(texel[:, 1] + j, 0, res - 1)
            stored = d[res - 1 - ty, tx]                      # top-down rows: texel row ty counts from the bottom
            diff = uvz[:, 2] - bias - stored
            lit += diff <= 0
            close |= np.abs(diff) < gap
    vis = np.where(outside, 1.0, lit / s.pcf ** 2)
    return vis, ~outside & (close | border)
