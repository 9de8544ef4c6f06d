"""Stencil shadow volumes (Heidmann 1991; Everitt and Kilgard 2002, "Carmack's reverse"): shadows counted in the
stencil buffer.

The region a caster keeps the light from is a solid: behind the caster as the light sees it, bounded by the
caster's light-facing triangles (the front cap), quads swept from its silhouette edges away from the light (the
sides), and its other triangles pushed to infinity (the back cap). A point of the scene is in shadow when it is
inside such a volume. Along the eye's ray to a visible point, each volume face crossed in front of it says "in"
(a face turned towards the eye) or "out" (turned away): count them in the stencil buffer, and the point is lit
where the count is 0.

- The **depth pass** draws the scene (ambient light only) to fill the depth buffer.
- The **stencil pass** draws the volumes, colour and depth writes off. z-pass (Heidmann): front faces INCR and back
  faces DECR where the depth test passes (the faces in front of the scene). It goes wrong when the eye is inside a
  volume, whose entry was never crossed. z-fail (Carmack's reverse): back faces INCR and front faces DECR where the
  depth test fails (the faces behind the scene): right wherever the eye is, but it needs both caps and a far plane
  that never clips them: the projection with its far plane at infinity.
- Both faces in one pass: two-sided stencil (glStencilOpSeparate) with INCR_WRAP and DECR_WRAP, whose modulo-256
  arithmetic does not care in which order the faces arrive; INCR and DECR saturate and lose counts in one pass.
- The **lit pass** draws the scene again with its light, depth test EQUAL, where the stencil is 0.

Every pass has its numpy reference here: the silhouette and the volume's corners and triangles (``silhouette``,
``shadow_volume``), the depth pass (``depth_reference``, a rasteriser of glfx.raster), and the stencil count
(``stencil_reference``), exact wherever the pixel is decided. Volumes are built in each caster's own object space,
so that a cap is drawn through the same model matrix and the same float32 corners as the caster itself and lands on
exactly its depth (z-fail counts the caster's own lit face as behind the visible surface only if it is equal).
"""
from __future__ import annotations

import weakref
from dataclasses import dataclass, field, fields, replace

import moderngl
import numpy as np

from . import gpu, meshes, raster, scene, stencil_state, transforms as T
from .i18n import N_, _

METHODS = ("zpass", "zfail")
PARTS = ("sides", "front_cap", "back_cap")
EPSILON = 2.0 ** -16      # the infinite projection's z_ndc = 1 - EPSILON at infinity (Everitt and Kilgard's tweak)
DEPTH_GAP = 2e-6          # window depths closer than this may compare either way on the GPU (24-bit, float32)


# ---------------------------------------------------------------------------------------------------------------
# The camera: a finite far plane, or none
# ---------------------------------------------------------------------------------------------------------------
@dataclass
class VolumeCamera(scene.Camera):
    """A scene camera whose far plane can be at infinity (far = inf): T.infinite_perspective then, with EPSILON."""

    def projection(self, aspect: float) -> np.ndarray:
        if np.isinf(self.far):
            return T.infinite_perspective(self.fovy, aspect, self.near, EPSILON)
        return super().projection(aspect)


def volume_camera(camera: scene.Camera, far: float | None = None) -> VolumeCamera:
    """The camera with its far plane at far (None or inf: at infinity), everything else kept."""
    far = np.inf if far is None else T.number(far, _("far plane"))
    if not far > camera.near:
        raise ValueError(_("the far plane must lie beyond the near plane ({near}), got {far}").format(
            near=camera.near, far=far))
    return VolumeCamera(camera.eye, camera.target, camera.up, camera.fovy, camera.near, far)


# ---------------------------------------------------------------------------------------------------------------
# Geometry: adjacency, light-facing triangles, silhouette, the volume
# ---------------------------------------------------------------------------------------------------------------
_ADJACENCY: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()   # mesh -> (weld, twins)


def adjacency(mesh: meshes.Mesh) -> tuple[np.ndarray, np.ndarray]:
    """(weld (N,), twins (M, 3)) of a closed mesh: each vertex's welded corner, each edge's neighbour across it.

    Raises ValueError for an open mesh: a shadow volume needs a closed caster, or it leaks where a border is.
    """
    entry = _ADJACENCY.get(mesh)
    if entry is None:
        weld, twins = meshes.weld(mesh), raster.mesh_twins(mesh)
        if np.any(twins < 0):
            raise ValueError(_("{name} is not closed ({count} edges have no neighbour): a shadow volume needs a "
                               "closed caster").format(name=mesh.name, count=int((twins < 0).sum())))
        entry = _ADJACENCY[mesh] = (weld, twins)
    return entry


def light_in_object_space(model, light) -> np.ndarray:
    """The light (GL_POSITION (x, y, z, w)) carried into an object's own space by the inverse of its model matrix."""
    return np.linalg.inv(np.asarray(model, np.float64)) @ T.check_light(light)


def triangle_planes(positions, triangles) -> np.ndarray:
    """(T, 4) the plane (n, -n.a) of each triangle (a, b, c), n = (b - a) x (c - a)."""
    p = np.asarray(positions, np.float64)[np.asarray(triangles, np.int64)]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    return np.c_[n, -np.einsum("ij,ij->i", n, p[:, 0])]


def facing_light(positions, triangles, light) -> np.ndarray:
    """Which triangles face the light: their plane (n, -n.a), n = (b - a) x (c - a), dotted with L is > 0."""
    return triangle_planes(positions, triangles) @ np.asarray(light, np.float64) > 0


_PLANES: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()   # mesh -> its triangles' planes


def _facing(mesh: meshes.Mesh, light) -> np.ndarray:
    """facing_light for a mesh's own triangles, its planes computed once per mesh."""
    planes = _PLANES.get(mesh)
    if planes is None:
        planes = _PLANES[mesh] = triangle_planes(mesh.positions, mesh.indices)
    return planes @ np.asarray(light, np.float64) > 0


def silhouette(mesh: meshes.Mesh, light) -> np.ndarray:
    """The silhouette edges (E, 2) seen from the light (object space): between a light-facing triangle and one that
    is not, each as its light-facing triangle runs it (a -> b), in vertex indices of the mesh."""
    return _silhouette(mesh, _facing(mesh, light))


def _silhouette(mesh: meshes.Mesh, lit) -> np.ndarray:
    _weld, twins = adjacency(mesh)
    tris = mesh.indices.astype(np.int64)
    t, k = np.nonzero(lit[:, None] & ~lit[twins // 3])
    return np.c_[tris[t, k], tris[t, (k + 1) % 3]]


def along_loops(edges: np.ndarray, weld: np.ndarray) -> np.ndarray:
    """The order of silhouette edges (E, 2) that walks each loop of the silhouette in turn, from the first edge on:
    each edge followed by the one that starts where it ends (welded corners). Losing the first k edges of this
    order opens one gap k edges wide in a volume's side, not k slits scattered over it."""
    starts: dict = {}
    for i, a in enumerate(weld[edges[:, 0]]):
        starts.setdefault(int(a), []).append(i)
    ends = weld[edges[:, 1]]
    seen = np.zeros(len(edges), bool)
    order = []
    for first in range(len(edges)):
        i = first
        while i is not None and not seen[i]:
            seen[i] = True
            order.append(i)
            i = next((j for j in starts.get(int(ends[i]), ()) if not seen[j]), None)
    return np.asarray(order, np.int64)


def extrude(points, light) -> np.ndarray:
    """Points pushed to infinity away from the light: (w P - l, 0) for L = (l, w); a sun's (w = 0) all go to (-l, 0)."""
    p = np.asarray(points, np.float64).reshape(-1, 3)
    L = np.asarray(light, np.float64)
    return np.c_[L[3] * p - L[:3], np.zeros(len(p))]


@dataclass(eq=False)
class Volume:
    """One caster's shadow volume, in the caster's object space: homogeneous corners (N, 4) and three triangle lists
    into them, each wound counter-clockwise seen from outside the volume.

    corners: the mesh's vertices (w = 1), then the points at infinity (w = 0); sides: two triangles a silhouette edge
    (one for a sun, whose rays all meet at one point at infinity); front_cap: the light-facing triangles; back_cap:
    the others at infinity (none for a sun: they all shrink to that point); cap_source: the mesh triangle each
    front-cap triangle is; edges: the silhouette; welded: each corner's identity (shared corners have one).
    """

    obj: scene.Object
    corners: np.ndarray
    sides: np.ndarray
    front_cap: np.ndarray
    back_cap: np.ndarray
    cap_source: np.ndarray
    edges: np.ndarray
    welded: np.ndarray

    @property
    def model(self) -> np.ndarray:
        return np.asarray(self.obj.model, np.float64)

    def triangles(self, parts=PARTS) -> np.ndarray:
        """The triangles of the parts asked for, in drawing order: sides, front cap, back cap."""
        check_parts(parts)
        return np.concatenate([getattr(self, p) for p in PARTS if p in parts] + [np.zeros((0, 3), np.int64)])

    def homogeneous(self, parts=PARTS) -> np.ndarray:
        """(K, 3, 4) object-space corners of those triangles."""
        return self.corners[self.triangles(parts)]

    def sources(self, parts=PARTS) -> np.ndarray:
        """For each triangle of triangles(parts): the mesh triangle it lies on (front cap), else -1."""
        return np.concatenate([self.cap_source if p == "front_cap" else np.full(len(getattr(self, p)), -1)
                               for p in PARTS if p in parts] + [np.zeros(0, np.int64)]).astype(np.int64)

    def is_closed(self, parts=PARTS) -> bool:
        """Is the volume watertight (every edge shared by two of its triangles, run once each way)?"""
        return meshes.is_closed(self.welded[self.triangles(parts)])


def check_parts(parts) -> tuple:
    bad = [p for p in parts if p not in PARTS]
    if bad:
        raise ValueError(_("unknown volume part {part!r}; valid parts: {valid}").format(
            part=bad[0], valid=', '.join(PARTS)))
    return tuple(parts)


def shadow_volume(obj: scene.Object, light, *, lost_edges: int = 0) -> Volume:
    """The shadow volume of a closed caster lit by light (GL_POSITION, world space), extruded to infinity.

    lost_edges > 0 leaves out the sides of that many silhouette edges (a volume that leaks, for the tests and the
    figures; a silhouette found on a mesh that is not closed loses edges the same way).
    """
    mesh = obj.mesh
    weld, _twins = adjacency(mesh)
    Lo = light_in_object_space(obj.model, light)
    tris = mesh.indices.astype(np.int64)
    lit = _facing(mesh, Lo)
    edges = _silhouette(mesh, lit)
    if lost_edges > 0:                   # one gap in the volume's side, as wide as the edges lost
        edges = edges[along_loops(edges, weld)][int(lost_edges):]
    pos = mesh.positions.astype(np.float64)
    n = len(pos)
    if Lo[3] == 0:                       # a sun: one point at infinity, shared by every side; no back cap
        corners = np.vstack([np.c_[pos, np.ones(n)], extrude(pos[:1], Lo)])
        sides = np.c_[edges[:, 1], edges[:, 0], np.full(len(edges), n)]
        back = np.zeros((0, 3), np.int64)
        welded = np.r_[weld, n]
    else:                                # a lamp: each welded corner has its own point at infinity
        corners = np.vstack([np.c_[pos, np.ones(n)], extrude(pos[weld], Lo)])
        a, b = edges[:, 0], edges[:, 1]
        ia, ib = n + weld[a], n + weld[b]
        sides = np.concatenate([np.c_[b, a, ia], np.c_[b, ia, ib]])
        back = n + weld[tris[~lit]]
        welded = np.r_[weld, n + weld]
    return Volume(obj, corners, sides.astype(np.int64), tris[lit], back.astype(np.int64),
                  np.flatnonzero(lit), edges, welded.astype(np.int64))


# ---------------------------------------------------------------------------------------------------------------
# The passes' settings, and their stencil state
# ---------------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Settings:
    """How the volumes are counted, every trick a switch (each one off shows an artefact).

    method: "zpass" (Heidmann) or "zfail" (Carmack's reverse); two_sided: both faces in one pass with
    glStencilOpSeparate (False: two passes, culling one face each); wrap: INCR_WRAP / DECR_WRAP (False: the
    saturating INCR / DECR); infinite: the camera's far plane at infinity (False: at ``far``); front_cap and
    back_cap: drawn (z-fail needs both; z-pass neither); lost_edges: silhouette edges left out (a leak).
    """

    method: str = "zfail"
    two_sided: bool = True
    wrap: bool = True
    infinite: bool = True
    far: float = 50.0
    front_cap: bool = True
    back_cap: bool = True
    lost_edges: int = 0

    def __post_init__(self):
        if self.method not in METHODS:
            raise ValueError(_("unknown shadow volume method {method!r}; valid: {valid}").format(
                method=self.method, valid=', '.join(METHODS)))
        for f in fields(self):
            if f.type == "bool" and not isinstance(getattr(self, f.name), (bool, np.bool_)):
                raise ValueError(_("setting {name!r} needs True or False, got {value!r}").format(
                    name=f.name, value=getattr(self, f.name)))
        object.__setattr__(self, "far", T.number(self.far, _("far plane")))
        lost = self.lost_edges
        if isinstance(lost, bool) or not float(lost).is_integer() or lost < 0:
            raise ValueError(_("lost_edges must be a whole number >= 0, got {value!r}").format(value=lost))
        object.__setattr__(self, "lost_edges", int(lost))

    def but(self, **changes) -> "Settings":
        """A copy with some settings changed."""
        return replace(self, **changes)

    @property
    def parts(self) -> tuple:
        """The volume parts drawn: the sides, and for z-fail each cap switched on (z-pass draws no caps: the front
        cap lies on its caster, never in front of it, and the back cap at infinity is behind everything)."""
        if self.method == "zpass":
            return ("sides",)
        return ("sides",) + (("front_cap",) if self.front_cap else ()) + (("back_cap",) if self.back_cap else ())


def operations(settings: Settings) -> dict:
    """The stencil operation of each face: {"front": (zfail op, zpass op), "back": (...)} as glStencilOpSeparate."""
    inc, dec = ("INCR_WRAP", "DECR_WRAP") if settings.wrap else ("INCR", "DECR")
    if settings.method == "zpass":
        return {"front": ("KEEP", inc), "back": ("KEEP", dec)}
    return {"front": (dec, "KEEP"), "back": (inc, "KEEP")}


def stencil_faces(settings: Settings) -> tuple[stencil_state.Face, stencil_state.Face]:
    """(front, back) stencil Faces of the stencil pass: the test always passes; the ops by method and wrap."""
    ops = operations(settings)
    return tuple(stencil_state.Face("ALWAYS", 0, 0xFF, "KEEP", *ops[side]) for side in ("front", "back"))


def stencil_passes(settings: Settings) -> list:
    """The stencil pass as drawn: [(label, cull, front Face, back Face)], one entry (two-sided) or two."""
    front, back = stencil_faces(settings)
    if settings.two_sided:
        return [(N_("stencil pass, both faces (two-sided stencil)"), None, front, back)]
    first_incr = "front" if settings.method == "zpass" else "back"   # INCR first, so no count starts below 0
    order = [("front", front, "BACK"), ("back", back, "FRONT")]
    if first_incr == "back":
        order.reverse()
    return [(N_("stencil pass, front faces") if side == "front" else N_("stencil pass, back faces"), cull, face,
             face) for side, face, cull in order]


# ---------------------------------------------------------------------------------------------------------------
# Drawing homogeneous triangles made on the CPU
# ---------------------------------------------------------------------------------------------------------------
class VolumeDrawer(gpu.Closable):
    """Draws triangles (or lines) with homogeneous corners made anew each frame: one program, one growing buffer,
    one vertex array, through scene.apply_state (nothing is allocated per frame unless the buffer must grow)."""

    def __init__(self, renderer: scene.Renderer):
        self.renderer = renderer
        self.ctx = renderer.ctx
        self.program = renderer.make_program("volume.vert.glsl", "volume.frag.glsl")
        self._vbo = self.ctx.buffer(reserve=1 << 16)
        self._vao = self.ctx.vertex_array(self.program, [(self._vbo, "4f", "in_corner")])

    def _release_all(self) -> None:
        self._vao.release()
        self._vbo.release()

    def upload(self, chunks) -> list:
        """Write every chunk of corners ((n, 4) arrays) into the buffer at once; returns each one's (first, count)."""
        self._check_open()
        data = np.ascontiguousarray(np.concatenate([np.asarray(c, np.float64).reshape(-1, 4) for c in chunks]
                                                   + [np.zeros((0, 4))]), "f4")
        if data.nbytes > self._vbo.size:
            self._vbo.orphan(1 << int(np.ceil(np.log2(data.nbytes))))
        if data.nbytes:
            self._vbo.write(data.tobytes())
        counts = [len(np.asarray(c).reshape(-1, 4)) for c in chunks]
        return list(zip(np.cumsum([0] + counts[:-1]).tolist(), counts))

    def draw(self, span, model, camera: scene.Camera, state: scene.RenderState, *, color=(1, 1, 1, 1),
             back_color=None, mode=moderngl.TRIANGLES, framebuffer=None) -> None:
        """One draw of an uploaded span (first, count) through model, with the pass's state (no clear)."""
        self._check_open()
        first, count = span
        fb = framebuffer or self.renderer.target
        scene.apply_state(self.ctx, fb, state)
        w, h = fb.size
        p = self.program
        p["u_model"].write(T.to_gl(model))
        p["u_view"].write(T.to_gl(camera.view()))
        p["u_proj"].write(T.to_gl(camera.projection(w / h)))
        p["u_color"].value = tuple(float(c) for c in color)
        p["u_back_color"].value = tuple(float(c) for c in (back_color or color))
        if count:
            self._vao.render(mode, vertices=int(count), first=int(first))
        self.renderer.stats["draws"] += 1


# ---------------------------------------------------------------------------------------------------------------
# The frame: depth pass, stencil pass(es), lit pass
# ---------------------------------------------------------------------------------------------------------------
BACKGROUND = (0.78, 0.82, 0.88, 1.0)
DEPTH_STATE = scene.RenderState()
STENCIL_STATE = scene.RenderState(depth_write=False, color_mask=(False,) * 4, lighting=False)
LIT_STATE = scene.RenderState(depth_func="EQUAL", depth_write=False)
DEPTH_LABEL = N_("depth pass: the scene in ambient light")
LIT_LABEL = N_("lit pass: the light where the stencil is 0")


@dataclass
class VolumeFrame:
    """What draw_frame drew: the passes' labels, the volumes, the camera, and (when asked) the stencil and the
    colour buffer after each pass."""

    passes: list
    volumes: list
    camera: VolumeCamera
    stencils: list = field(default_factory=list)
    colors: list = field(default_factory=list)


def _as_light(light) -> scene.Light:
    return light if isinstance(light, scene.Light) else scene.Light(tuple(T.check_light(light)))


def build_volumes(casters, light, settings: Settings | None = None) -> list:
    """Every caster's volume (the first caster loses settings.lost_edges silhouette edges)."""
    s = settings or Settings()
    return [shadow_volume(o, _as_light(light).vector, lost_edges=s.lost_edges if i == 0 else 0)
            for i, o in enumerate(casters)]


def draw_frame(renderer: scene.Renderer, drawer: VolumeDrawer, receivers, casters, camera: scene.Camera, light,
               settings: Settings | None = None, *, background=BACKGROUND, snapshots: bool = False,
               meter=None) -> VolumeFrame:
    """A whole shadowed frame: clear, the depth pass (ambient), the stencil pass(es), the lit pass where stencil = 0.

    receivers: everything drawn (casters included); casters: the closed objects that cast volumes. snapshots=True
    reads the stencil and the colour back after each pass. meter: an object with measure(label, redraw) called after
    each pass, where redraw(change) draws the pass again with its RenderState changed by change (a cost meter counts
    its fragments).
    """
    s = settings or Settings()
    light = _as_light(light)
    cam = volume_camera(camera, None if s.infinite else s.far)
    renderer.clear(background, stencil=0)
    frame = VolumeFrame([], build_volumes(casters, light.vector, s), cam)

    def done(label, redraw):
        frame.passes.append(_(label))
        renderer.log.append(_(label))
        renderer.stats["passes"] += 1
        if snapshots:
            frame.stencils.append(renderer.target.read_stencil())
            frame.colors.append(renderer.read())
        if meter is not None:
            meter.measure(_(label), redraw)

    def scene_pass(lights, state):
        return lambda change: renderer.draw(receivers, cam, lights, state=change(state))

    scene_pass((), DEPTH_STATE)(lambda st: st)
    done(DEPTH_LABEL, scene_pass((), DEPTH_STATE))
    draw_counts(drawer, frame.volumes, cam, s, done=done)
    with stencil_state.state("EQUAL", 0):
        scene_pass([light], LIT_STATE)(lambda st: st)
    done(LIT_LABEL, scene_pass([light], LIT_STATE))
    return frame


def draw_counts(drawer: VolumeDrawer, volumes, camera: scene.Camera, settings: Settings | None = None, *,
                done=None) -> None:
    """The stencil pass(es) alone: the volumes counted into the stencil over the depth buffer the depth pass left
    (nothing cleared; colour and depth are not written). done(label, redraw) is called after each pass (see
    draw_frame)."""
    s = settings or Settings()
    spans = drawer.upload([v.homogeneous(s.parts).reshape(-1, 4) for v in volumes])

    def volume_pass(cull):
        def redraw(change):
            for v, span in zip(volumes, spans):
                drawer.draw(span, v.model, camera, change(STENCIL_STATE.but(cull=cull)))
        return redraw

    for label, cull, front, back in stencil_passes(s):
        with stencil_state.two_sided(front, back):
            volume_pass(cull)(lambda st: st)
        if done is not None:
            done(label, volume_pass(cull))


def compose(ambient, lit, stencil) -> np.ndarray:
    """The frame the lit pass makes over the depth pass: the lit picture (the lit pass drawn without the stencil
    test) where the stencil is 0, the ambient picture (the depth pass's colour) elsewhere."""
    amb, lt = (np.ascontiguousarray(a, np.uint8) for a in (ambient, lit))
    pixels = lambda a: a.view(np.uint32).reshape(a.shape[:2])      # noqa: E731 -- one RGBA pixel as one word
    return np.where(np.asarray(stencil) == 0, pixels(lt), pixels(amb)).view(np.uint8).reshape(amb.shape)


def draw_glass(drawer: VolumeDrawer, volumes, camera: scene.Camera, settings: Settings | None = None, *,
               front=(1.0, 0.55, 0.1, 0.22), back=(0.2, 0.45, 1.0, 0.22)) -> None:
    """The volumes drawn as translucent glass over the frame (front faces orange, back faces blue), depth-tested
    against the scene but not written, so the sides show where they dive into the floor."""
    s = settings or Settings()
    spans = drawer.upload([v.homogeneous(s.parts).reshape(-1, 4) for v in volumes])
    glass = scene.RenderState(depth_write=False, blend=scene.Blend("SRC_ALPHA", "ONE_MINUS_SRC_ALPHA"),
                              lighting=False)
    with stencil_state.disabled():
        for v, span in zip(volumes, spans):
            drawer.draw(span, v.model, camera, glass, color=front, back_color=back)


# ---------------------------------------------------------------------------------------------------------------
# The numpy references of the depth pass and the stencil pass
# ---------------------------------------------------------------------------------------------------------------
def clip_matrix(camera: scene.Camera, size) -> np.ndarray:
    """projection @ view of the camera for a frame of this size, each rounded to float32 as uploaded."""
    w, h = int(size[0]), int(size[1])
    return raster.f32(camera.projection(w / h)) @ raster.f32(camera.view())


@dataclass
class DepthReference:
    """The depth pass predicted: the depth buffer (glfx.raster.DepthBuffer) and where each receiver's triangles
    start in its triangle numbering (offset by object, in the receivers' order)."""

    buffer: raster.DepthBuffer
    offsets: dict


def depth_reference(receivers, camera: scene.Camera, size) -> DepthReference:
    """The depth pass in numpy: every receiver triangle rasterised at pixel centres, the nearest kept (GL_LESS)."""
    surf = raster.surfaces(receivers, clip_matrix(camera, size), size)
    return DepthReference(raster.zbuffer(surf.frags, gap=DEPTH_GAP, twins=surf.twins), surf.offsets)


@dataclass
class StencilReference:
    """The stencil pass predicted: the buffer (H, W), the pixels left undecided (a GPU may round either way there),
    and each pixel's number of faces crossed that count "in" and "out" (before any saturation or wrap)."""

    stencil: np.ndarray
    undecided: np.ndarray
    ins: np.ndarray
    outs: np.ndarray


def stencil_reference(volumes, camera: scene.Camera, size, depth: DepthReference,
                      settings: Settings | None = None) -> StencilReference:
    """The stencil buffer after the stencil pass(es), predicted from the volumes and the depth pass.

    Each volume fragment compares its depth with the depth buffer (GL_LESS); a front-cap fragment on the very
    triangle the depth buffer holds there is equal (the same corners through the same matrices), so it fails.
    The ops follow operations(settings); two passes apply every INCR before any DECR; one pass applies them in
    drawing order (volume after volume; sides, front cap, back cap), which matters only for the saturating ops.
    """
    s = settings or Settings()
    w, h = int(size[0]), int(size[1])
    m = clip_matrix(camera, size)
    clips, source, twins, start = [], [], [], 0
    for v in volumes:
        clips.append(raster.clip_triangles(m @ raster.f32(v.model), v.homogeneous(s.parts).astype(np.float32)))
        src = v.sources(s.parts)
        off = depth.offsets.get(id(v.obj))
        source.append(np.where((src >= 0) & (off is not None), src + (off or 0), -1))
        t = meshes.edge_twins(v.welded[v.triangles(s.parts)])
        twins.append(np.where(t >= 0, t + 3 * start, -1))
        start += len(src)
    frags = raster.fragments(np.concatenate(clips + [np.zeros((0, 3, 4))]), size)
    src = np.concatenate(source + [np.zeros(0, np.int64)])[frags.tri]
    settled = frags.settled(np.concatenate(twins + [np.zeros((0, 3), np.int64)]))
    if s.two_sided and not s.wrap:          # the order counts: a neighbour across an edge is drawn at another time
        settled &= frags.edge >= raster.EDGE_PX
    buf = depth.buffer
    zd, zt = buf.depth.ravel()[frags.pixel], buf.tri.ravel()[frags.pixel]
    same = (src >= 0) & (src == zt)
    passes = (frags.depth < zd) & ~same
    close = ~same & (np.abs(frags.depth - zd) <= DEPTH_GAP)
    counted = passes if s.method == "zpass" else ~passes
    inc_face = frags.front if s.method == "zpass" else ~frags.front
    delta = np.where(counted & frags.inside, np.where(inc_face, 1, -1), 0)
    doubt = close | (counted & ~settled) | (buf.unsure.ravel()[frags.pixel] & (frags.inside | ~settled))
    n = h * w
    ins = np.bincount(frags.pixel[delta > 0], minlength=n)
    outs = np.bincount(frags.pixel[delta < 0], minlength=n)
    if s.wrap:
        count = (ins - outs) % 256
    elif not s.two_sided:
        count = np.maximum(np.minimum(ins, 255) - outs, 0)
    else:
        keep = delta != 0
        count = _saturated_in_order(frags.pixel[keep], delta[keep], n)
    undecided = np.bincount(frags.pixel[doubt], minlength=n) > 0
    return StencilReference(count.reshape(h, w).astype(np.uint8), undecided.reshape(h, w), ins.reshape(h, w),
                            outs.reshape(h, w))


def _saturated_in_order(pixel, delta, n) -> np.ndarray:
    """INCR and DECR applied in drawing order at each pixel, clamped at 0: the running sum minus its lowest dip."""
    order = np.lexsort((np.arange(len(pixel)), pixel))     # by pixel, then in drawing order
    pix, d = pixel[order], delta[order]
    total = np.bincount(pix, weights=d, minlength=n).astype(np.int64)
    if not len(pix):
        return total
    run = np.cumsum(d)
    first = np.r_[True, pix[1:] != pix[:-1]]
    start = np.maximum.accumulate(np.where(first, np.arange(len(pix)), 0))
    before = np.where(start > 0, run[start - 1], 0)
    local = run - before                                      # the running sum within each pixel
    low = np.minimum(np.minimum.reduceat(local, np.flatnonzero(first)), 0)
    dip = np.zeros(n, np.int64)
    dip[pix[first]] = low
    if total.max(initial=0) - dip.min(initial=0) > 255:
        raise ValueError(_("more than 255 volume faces at one pixel: INCR would saturate at the top as well"))
    return total - dip


def lit_reference(stencil: np.ndarray, depth: DepthReference) -> np.ndarray:
    """The pixels the lit pass draws: a receiver is there and the stencil is 0."""
    return (np.asarray(stencil) == 0) & (depth.buffer.winner >= 0)
