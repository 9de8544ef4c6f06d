"""Camera, lights, materials and objects, drawn in passes: one list of objects, an extra matrix, a render state.

``RenderState`` describes a pass's draw state and ``apply_state`` is the one function that sets it; the
``Renderer`` draws every pass with it (its own program and target, or a program= and framebuffer= given).
"""
from __future__ import annotations

import functools
import gc
import re
from dataclasses import dataclass, field, replace
from importlib import resources

import moderngl
import numpy as np

from . import enums, gpu, meshes, rawgl, target, transforms as T
from .i18n import _

MAX_LIGHTS = 4


def _rgba(c, name="colour"):
    a = T.vector(c, name)
    if a.shape == (3,):
        a = np.r_[a, 1.0]
    if a.shape != (4,):
        raise ValueError(_("{name} must be RGB or RGBA, got {value}").format(name=name, value=np.shape(c)))
    if np.any(a < 0) or np.any(a > 1):
        raise ValueError(_("{name} components must lie in [0, 1], got {value}").format(name=name, value=a.tolist()))
    return a


# ---------------------------------------------------------------------------------------------------------------
# What is drawn
# ---------------------------------------------------------------------------------------------------------------
@dataclass
class Camera:
    """A perspective camera (gluLookAt + gluPerspective)."""

    eye: tuple = (0.0, 2.5, 6.0)
    target: tuple = (0.0, 0.5, 0.0)
    up: tuple = (0.0, 1.0, 0.0)
    fovy: float = 45.0
    near: float = 0.1
    far: float = 50.0

    @classmethod
    def orbit(cls, azimuth=0.0, elevation=20.0, distance=6.0, target=(0.0, 0.5, 0.0), **kw) -> "Camera":
        """A camera on a sphere around target (azimuth and elevation in degrees)."""
        eye = T.orbit_eye(azimuth, elevation, distance, target)
        return cls(eye=tuple(eye), target=tuple(target), **kw)

    def view(self) -> np.ndarray:
        return T.look_at(self.eye, self.target, self.up)

    def projection(self, aspect: float) -> np.ndarray:
        return T.perspective(self.fovy, aspect, self.near, self.far)


@dataclass
class Light:
    """A light as OpenGL's GL_POSITION: (x, y, z, 1) a point light at (x, y, z); (x, y, z, 0) a directional light.

    For w = 0, (x, y, z) points from the scene towards the light (the sun's direction in the sky), as in the Red
    Book and Kilgard's dinoshade.c: the rays travel along -(x, y, z). (0, 1, 0, 0) is the sun straight overhead.
    Any other w != 0 is divided out (a homogeneous point); w = 0 with (x, y, z) = 0 is refused.
    """

    vector: tuple = (1.0, 2.0, 1.0, 0.0)
    color: tuple = (1.0, 1.0, 1.0)

    def __post_init__(self):
        v = T.check_light(self.vector)
        if v[3] not in (0.0, 1.0):
            with np.errstate(over="ignore", invalid="ignore"):
                point = v / v[3]
            if not np.all(np.isfinite(point)):
                raise ValueError(_("the light {value} is the point (x/w, y/w, z/w), and w = {w!r} is so close to 0 "
                                   "that the point is out of range: use w = 1 for a point light at (x, y, z), or "
                                   "w = 0 for a directional light").format(value=v.tolist(), w=float(v[3])))
            v = point
        self.vector = tuple(v)
        self.color = tuple(T.vector(self.color, _("light colour"), 3))

    @classmethod
    def directional(cls, towards, color=(1.0, 1.0, 1.0)) -> "Light":
        """The sun: parallel rays coming from the direction towards (scene -> light); they travel along -towards."""
        return cls((*T.vector(towards, _("direction towards the light"), 3), 0.0), color)

    @classmethod
    def point(cls, position, color=(1.0, 1.0, 1.0)) -> "Light":
        """A point light at position."""
        return cls((*T.vector(position, "position", 3), 1.0), color)

    @property
    def is_directional(self) -> bool:
        return self.vector[3] == 0.0

    def transformed(self, m) -> "Light":
        """The light carried by a 4x4 matrix (a mirrored light for a reflection pass)."""
        v = np.asarray(m, np.float64) @ np.asarray(self.vector)
        return Light(tuple(v), self.color)


@dataclass
class Material:
    """Phong material: colour with alpha (opacity), ambient fraction, specular strength and shininess."""

    color: tuple = (0.8, 0.8, 0.8, 1.0)
    ambient: float = 0.2
    specular: float = 0.3
    shininess: float = 32.0

    def __post_init__(self):
        self.color = tuple(_rgba(self.color, _("material colour")))
        self.ambient = T.number(self.ambient, _("material ambient (a fraction of its colour)"), 0, 1)
        self.specular = T.number(self.specular, _("material specular (strength of the highlight)"), 0, 1)
        self.shininess = T.number(self.shininess, _("material shininess (GL_SHININESS)"), 0, 128)


def phong(base, world, normal, eye, lights, material: Material | None = None) -> np.ndarray:
    """The numpy reference of shaders/phong.glsl: RGB (N, 3) of points world (N, 3) with normals (N, 3).

    ambient * base + sum over lights of colour * (max(N.L, 0) * base + specular * max(R.V, 0)^shininess), with L
    the unit vector from the point towards the light (its w = 0 vector itself, or its position minus the point).
    """
    m = material or Material()
    base = np.broadcast_to(np.asarray(base, np.float64).reshape(-1, 3), np.shape(world))
    p = np.asarray(world, np.float64).reshape(-1, 3)
    n = np.asarray(normal, np.float64).reshape(-1, 3)
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    v = np.asarray(eye, np.float64) - p
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    acc = m.ambient * base
    for light in lights:
        L = np.asarray(light.vector, np.float64)
        to = np.broadcast_to(L[:3], p.shape) if L[3] == 0 else L[:3] / L[3] - p
        to = to / np.linalg.norm(to, axis=1, keepdims=True)
        nl = np.sum(n * to, axis=1)
        diff = np.maximum(nl, 0.0)
        r = 2 * nl[:, None] * n - to                          # reflect(-l, n)
        spec = np.where(diff > 0, np.maximum(np.sum(r * v, axis=1), 0.0) ** m.shininess, 0.0)
        acc = acc + np.asarray(light.color) * (diff[:, None] * base + m.specular * spec[:, None])
    return acc


@dataclass(eq=False)
class Object:
    """A mesh placed in the world by a model matrix, with a material and an optional RGBA texture (H, W, 4)."""

    mesh: meshes.Mesh
    model: np.ndarray = field(default_factory=lambda: np.eye(4))
    material: Material = field(default_factory=Material)
    name: str = ""
    texture: np.ndarray | None = None
    alpha_test: float = 0.0

    def __post_init__(self):
        self.model = np.asarray(self.model, np.float64)
        if self.model.shape != (4, 4):
            raise ValueError(_("model matrix must be 4x4, got {shape}").format(shape=self.model.shape))
        if not self.name:
            self.name = self.mesh.name


# ---------------------------------------------------------------------------------------------------------------
# How it is drawn
# ---------------------------------------------------------------------------------------------------------------
@dataclass
class Blend:
    """glBlendFuncSeparate + glBlendEquationSeparate + glBlendColor: result = src_factor*S (eq) dst_factor*D."""

    src: str = "SRC_ALPHA"
    dst: str = "ONE_MINUS_SRC_ALPHA"
    equation: str = "ADD"
    src_alpha: str | None = None
    dst_alpha: str | None = None
    equation_alpha: str | None = None
    color: tuple = (0.0, 0.0, 0.0, 0.0)

    def __post_init__(self):
        self.src = enums.canonical("blend factor", self.src)
        self.dst = enums.canonical("blend factor", self.dst)
        self.equation = enums.canonical("blend equation", self.equation)
        self.src_alpha = enums.canonical("blend factor", self.src_alpha or self.src)
        self.dst_alpha = enums.canonical("blend factor", self.dst_alpha or self.dst)
        self.equation_alpha = enums.canonical("blend equation", self.equation_alpha or self.equation)
        self.color = tuple(_rgba(self.color, _("blend colour")))


FOG_COORDINATES = ("eye", "radial", "height")


@dataclass
class Fog:
    """glFog: mode LINEAR/EXP/EXP2, colour, density, start, end; the distance used; per vertex or per pixel."""

    mode: str = "linear"
    color: tuple = (0.7, 0.75, 0.8, 1.0)
    density: float = 0.3
    start: float = 2.0
    end: float = 12.0
    coordinate: str = "eye"     # eye-plane depth, radial distance, or height below `height`
    per_vertex: bool = False
    height: float = 0.5

    def __post_init__(self):
        self.mode = enums.canonical("fog mode", self.mode).lower()
        self.color = tuple(_rgba(self.color, _("fog colour")))
        self.density = T.number(self.density, _("fog density"), low=0)
        self.start = T.number(self.start, _("fog start"))
        self.end = T.number(self.end, _("fog end"))
        self.height = T.number(self.height, _("fog height"))
        if self.mode == "linear" and self.end == self.start:
            raise ValueError(_("GL_LINEAR fog needs end != start (both are {start})").format(start=self.start))
        self.coordinate = T.choice(self.coordinate, _("fog coordinate"), FOG_COORDINATES)
        self.per_vertex = T.boolean(self.per_vertex, _("per_vertex (fog computed per vertex)"))


@dataclass
class RenderState:
    """Per-pass state: depth test and writes, culling, colour mask, blending, polygon offset, clipping, fog."""

    depth_test: bool = True
    depth_write: bool = True
    depth_func: str = "LESS"
    cull: str | None = None            # None, "BACK", "FRONT", "FRONT_AND_BACK"
    front_face: str = "CCW"
    color_mask: tuple = (True, True, True, True)
    blend: Blend | None = None
    polygon_offset: tuple = (0.0, 0.0)  # glPolygonOffset(factor, units)
    clip_plane: tuple | None = None     # world-space (a, b, c, d): keep ax + by + cz + d >= 0
    lighting: bool = True
    color_override: tuple | None = None  # one flat RGBA for every object, untextured (shadows, masks)
    fog: Fog | None = None

    def __post_init__(self):
        for name in ("depth_test", "depth_write", "lighting"):
            setattr(self, name, T.boolean(getattr(self, name), name))
        self.depth_func = enums.canonical("compare function", self.depth_func)
        self.front_face = enums.canonical("front face", self.front_face)
        if self.cull is not None:
            self.cull = enums.canonical("cull face", self.cull)
        self.polygon_offset = tuple(T.vector(self.polygon_offset, _("polygon offset (factor, units)"), 2))
        if self.clip_plane is not None:
            self.clip_plane = tuple(T.check_plane(self.clip_plane))
        if self.color_override is not None:
            self.color_override = tuple(_rgba(self.color_override, _("override colour")))
        mask = self.color_mask
        four = isinstance(mask, (tuple, list)) and len(mask) == 4 or isinstance(mask, np.ndarray) and mask.shape == (4,)
        if not four:
            raise ValueError(_("color_mask must be 4 switches (r, g, b, a), each True or False, got {value!r}").format(
                                 value=mask))
        self.color_mask = tuple(T.boolean(c, "color_mask") for c in mask)
        if self.blend is not None and not isinstance(self.blend, Blend):
            raise ValueError(_("blend must be None (no blending) or a scene.Blend(src, dst, ...), got {value!r}").format(
                                 value=self.blend))
        if self.fog is not None and not isinstance(self.fog, Fog):
            raise ValueError(_("fog must be None (no fog) or a scene.Fog(mode, ...), got {value!r}").format(
                                 value=self.fog))

    def but(self, **changes) -> "RenderState":
        """A copy with some fields changed."""
        return replace(self, **changes)


#: The colour of a floor's or a mirror's back, seen from below or from behind: flat, unlit (it reflects nothing).
UNDERSIDE = (0.30, 0.26, 0.22, 1.0)


def facing(plane, camera) -> bool:
    """Is the eye on the plane's front (its normal's side)? Under a floor or behind a mirror it is not, and
    nothing drawn on the front (a reflection, a shadow) can be seen."""
    return T.side_of(plane, camera.eye) > 0


def underside_state(base: RenderState | None = None) -> RenderState:
    """A pass that draws a surface's back: no culling, the flat UNDERSIDE colour, opaque (base's fog kept)."""
    return (base or RenderState()).but(cull=None, blend=None, lighting=False, color_override=UNDERSIDE)


_DEPTH_FUNCS = {"NEVER": "0", "LESS": "<", "EQUAL": "==", "LEQUAL": "<=", "GREATER": ">",
                "NOTEQUAL": "!=", "GEQUAL": ">=", "ALWAYS": "1"}
_FOG_MODE = {"linear": 1, "exp": 2, "exp2": 3}


def apply_state(ctx, framebuffer, s: RenderState) -> None:
    """The one place GL state is set: bind the framebuffer, then depth, culling, masks, offset, blending, clipping.

    framebuffer: a glfx Target or a moderngl Framebuffer (several colour attachments get the same colour mask).
    The stencil state is set apart, by ``glfx.stencil_state.state(...)`` around the passes that use it.
    """
    fbo = _bind(ctx, framebuffer)
    flags = 0
    if s.depth_test:
        flags |= moderngl.DEPTH_TEST
    if s.cull is not None:
        flags |= moderngl.CULL_FACE
    if s.blend is not None:
        flags |= moderngl.BLEND
    ctx.enable_only(flags)
    ctx.depth_func = _DEPTH_FUNCS[s.depth_func]
    if s.cull is not None:
        ctx.cull_face = s.cull.lower()
    ctx.front_face = s.front_face.lower()
    _set_masks(fbo, s.color_mask, s.depth_write)
    _bind(ctx, framebuffer)  # moderngl applies the masks of the bound framebuffer on use()
    ctx.polygon_offset = s.polygon_offset
    if s.blend is not None:
        b = s.blend
        f = lambda n: enums.value("blend factor", n)  # noqa: E731
        ctx.blend_func = (f(b.src), f(b.dst), f(b.src_alpha), f(b.dst_alpha))
        ctx.blend_equation = (enums.value("blend equation", b.equation),
                              enums.value("blend equation", b.equation_alpha))
        rawgl.set_blend_color(b.color)
    rawgl.set_clip_distance(0, s.clip_plane is not None)


def _bind(ctx, framebuffer):
    """Bind a Target (its use()) or a moderngl Framebuffer with its full-size viewport; return the moderngl one."""
    if isinstance(framebuffer, target.Target):
        framebuffer.use()
        return framebuffer.fbo
    framebuffer.use()
    ctx.viewport = (0, 0, *framebuffer.size)
    return framebuffer


def _set_masks(fbo, color_mask, depth_write) -> None:
    attached = fbo.color_attachments      # None for a detected framebuffer (a Target's); () for one with no colour
    if attached is None or len(attached) == 1:
        fbo.color_mask = tuple(color_mask)
    elif attached:
        fbo.color_mask = (tuple(color_mask),) * len(attached)
    # no colour attachment at all (a depth map's framebuffer): there is no colour to mask
    fbo.depth_mask = bool(depth_write)


def _write(uniforms: dict, name: str, value) -> None:
    """Upload one uniform if the program has it (bytes for matrices and arrays, a value otherwise)."""
    u = uniforms.get(name)
    if u is None:
        return
    if isinstance(value, bytes):
        u.write(value)
    else:
        u.value = value


def _normal_matrix(model) -> np.ndarray:
    """The normal matrix; a flattening matrix (a shadow projection) has none, so use its pseudo-inverse."""
    try:
        return T.normal_matrix(model)
    except np.linalg.LinAlgError:
        return np.linalg.pinv(np.asarray(model, np.float64)[:3, :3]).T


@functools.lru_cache(maxsize=None)
def _shader(name: str) -> str:
    """A GLSL source from glfx/shaders with its `#include "x.glsl"` lines replaced by those files (read once: a
    figure asking for its program every frame does not read the files again)."""
    src = resources.files("glfx").joinpath("shaders", name).read_text()
    return re.sub(r'^#include "([\w.]+)"$', lambda m: _shader(m.group(1)), src, flags=re.M)


GLSL_COMMENT = re.compile(r"//[ ]?(.*?)[ \t]*$", re.M)   # a // comment's text (tools/po.py extracts them)


def shader_source(name: str) -> str:
    """A glfx shader's GLSL as a student reads it: the file (glfx/shaders/<name>), its // comments in the course's
    language."""
    names = sorted(p.name for p in resources.files("glfx").joinpath("shaders").iterdir() if p.name.endswith(".glsl"))
    if name not in names:
        raise ValueError(_("unknown shader {name!r}; glfx's shaders: {valid}").format(name=name, valid=", ".join(names)))
    src = resources.files("glfx").joinpath("shaders", name).read_text()
    return GLSL_COMMENT.sub(lambda m: "// " + _(m.group(1)) if m.group(1) else m.group(0), src)


# ---------------------------------------------------------------------------------------------------------------
# The renderer
# ---------------------------------------------------------------------------------------------------------------
_PROGRAMS: dict = {}


def shared_program(ctx, vertex_shader: str, fragment_shader: str):
    """The one program of the process for these two GLSL sources, compiled on first use and kept.

    Renderers come and go with re-run cells; their programs do not: llvmpipe compiles a new machine-code variant
    of a program for every blend and depth state it meets (the blend explorer meets dozens), and memory it gave to
    compiled code is not handed back when a program is deleted. One program per source keeps a kernel's memory
    flat over re-runs (tests/test_rerun.py) and makes a re-run cell skip the compile.
    """
    key = (id(ctx), vertex_shader, fragment_shader)
    prog = _PROGRAMS.get(key)
    if prog is None:
        prog = _PROGRAMS[key] = ctx.program(vertex_shader=vertex_shader, fragment_shader=fragment_shader)
    return prog


class Renderer(gpu.Closable):
    """Draws objects into an offscreen Target in passes; GL objects are made once per mesh and reused.

    ``draw(..., program=, framebuffer=)`` draws with another program (same vertex inputs) into another
    framebuffer (a Target or a moderngl Framebuffer); ``quad(program, ...)`` draws a full-screen quad. Every pass
    sets its GL state through ``apply_state``. ``close()`` (or ``with Renderer(...) as r:``) releases every GL
    object the renderer made; a renderer that is garbage-collected has them released at the next frame.
    """

    def __init__(self, size=(512, 512), *, alpha: bool = True, samples: int = 0):
        self.ctx = gpu.context()
        gc.collect()      # renderers a re-run cell dropped (often in reference cycles) go before this one is made
        gpu.collect()
        self.target = target.Target(size, alpha=alpha, samples=samples)
        self.program = shared_program(self.ctx, _shader("scene.vert.glsl"), _shader("scene.frag.glsl"))
        self._uniform_maps: dict[int, tuple] = {}
        self._u = self._uniforms(self.program)
        self._meshes: dict[tuple, tuple] = {}
        self._textures: dict[int, tuple] = {}
        self._quad_vaos: dict[int, tuple] = {}
        self.stats = {"draws": 0, "triangles": 0, "passes": 0}
        self.log: list[str] = []

    @property
    def size(self):
        return self.target.size

    def resize(self, size) -> None:
        self._check_open()
        self.target.resize(size)

    # -- life -----------------------------------------------------------------------
    def make_program(self, vertex_shader: str, fragment_shader: str):
        """A program from two glfx/shaders files (or GLSL sources); shared by every renderer (see shared_program)."""
        src = [_shader(x) if x.endswith(".glsl") else x for x in (vertex_shader, fragment_shader)]
        self._check_open()
        return shared_program(self.ctx, *src)

    def _release_all(self) -> None:  # close(): its target, programs, buffers, vertex arrays, textures
        for entry in [*self._meshes.values(), *self._quad_vaos.values()]:
            for obj in entry[1:]:
                obj.release()
        for _key, tex in self._textures.values():   # not "_": that name is the catalogue's _()
            tex.release()
        self._meshes, self._textures, self._quad_vaos, self._uniform_maps = {}, {}, {}, {}
        self._u = {}
        self.target.close()

    # -- caches ---------------------------------------------------------------------
    def _uniforms(self, program) -> dict:
        entry = self._uniform_maps.get(id(program))
        if entry is None or entry[0] is not program:
            entry = (program, {name: program[name] for name in program})
            self._uniform_maps[id(program)] = entry
        return entry[1]

    def _vao(self, mesh: meshes.Mesh, program=None):
        program = program or self.program
        key = (id(mesh), id(program))
        entry = self._meshes.get(key)
        if entry is None or entry[0] is not mesh:
            data = np.hstack([mesh.positions, mesh.normals, mesh.uvs]).astype("f4")
            vbo = self.ctx.buffer(data.tobytes())
            ibo = self.ctx.buffer(mesh.indices.astype("u4").tobytes())
            attrs = ("in_position", "in_normal", "in_uv")
            names = [n for n in attrs if n in program]   # a program may not read every input: skip its bytes
            fmt = " ".join(f if n in names else f"{int(f[0]) * 4}x" for f, n in zip(("3f", "3f", "2f"), attrs))
            vao = self.ctx.vertex_array(program, [(vbo, fmt, *names)], index_buffer=ibo, index_element_size=4)
            entry = (mesh, vbo, ibo, vao)
            self._meshes[key] = entry
        return entry[3]

    def _texture(self, image: np.ndarray):
        entry = self._textures.get(id(image))
        if entry is None or entry[0] is not image:
            img = np.ascontiguousarray(np.asarray(image, np.uint8)[::-1])  # top-down image, uv (0, 0) bottom-left
            if img.ndim != 3 or img.shape[2] != 4:
                raise ValueError(_("a texture must be an (H, W, 4) RGBA uint8 image, got shape {shape}").format(
                                     shape=img.shape))
            tex = self.ctx.texture((img.shape[1], img.shape[0]), 4, img.tobytes())
            if img[..., 3].min() == 255:
                # an opaque texture is mipmapped (trilinear): a floor's checker seen far off or at a grazing angle
                # is averaged over the texels a pixel covers, not sampled once (multisampling does not reach
                # inside a triangle), so its squares do not break into stair-steps and moire. No anisotropic
                # filtering: llvmpipe's leaves blotches along magnified edges.
                tex.build_mipmaps()
                tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
            else:
                # a cut-out (alpha test, billboards) is not: averaged alpha would blur the outline its test draws
                tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
            tex.repeat_x = tex.repeat_y = False
            entry = (image, tex)
            self._textures[id(image)] = entry
        return entry[1]

    def _set(self, name, value):
        _write(self._u, name, value)

    # -- frames ---------------------------------------------------------------------
    def clear(self, color=(0.0, 0.0, 0.0, 1.0), *, depth: float = 1.0, stencil: int = 0, framebuffer=None) -> None:
        """Start a frame: clear colour, depth and stencil, and reset the draw counters.

        framebuffer: clear that moderngl Framebuffer's colour attachments and depth instead (no counters reset).
        """
        self._check_open()
        if framebuffer is not None:
            _set_masks(framebuffer, (True, True, True, True), True)
            _bind(self.ctx, framebuffer)
            framebuffer.clear(*color, depth=depth)
            return
        gpu.collect()
        self.target.clear(color, depth=depth, stencil=stencil)
        self.stats = {"draws": 0, "triangles": 0, "passes": 0}
        self.log = []

    def draw(self, objects, camera: Camera, lights=(), *, extra=None, state: RenderState | None = None,
             label: str = "", program=None, framebuffer=None, uniforms: dict | None = None) -> None:
        """One pass: every object drawn through extra @ model with the given state (no clear).

        program: another program reading the scene's vertex inputs and uniforms (default: the scene's Phong);
        framebuffer: a Target or a moderngl Framebuffer to draw into (default: this renderer's target);
        uniforms: more uniform values for that program, set once for the pass.
        """
        self._check_open()
        state = state or RenderState()
        lights = list(lights)
        if len(lights) > MAX_LIGHTS:
            raise ValueError(_("at most {MAX_LIGHTS} lights, got {value}").format(
                                 MAX_LIGHTS=MAX_LIGHTS, value=len(lights)))
        program = program or self.program
        fb = self.target if framebuffer is None else framebuffer
        apply_state(self.ctx, fb, state)
        u = self._uniforms(program)
        self._pass_uniforms(u, camera, lights, state, fb, uniforms)
        extra = np.eye(4) if extra is None else np.asarray(extra, np.float64)
        for obj in objects:
            self._object_uniforms(u, obj, extra @ obj.model, state)
            self._vao(obj.mesh, program).render(moderngl.TRIANGLES)
            self.stats["draws"] += 1
            self.stats["triangles"] += obj.mesh.triangle_count
        self._end_pass(fb, label)

    def quad(self, program, *, state: RenderState | None = None, framebuffer=None, textures=(),
             uniforms: dict | None = None, viewport=None, label: str = "") -> None:
        """A full-screen quad (4 vertices, no buffers; the program makes them from gl_VertexID) in one pass.

        textures: moderngl textures bound to units 0, 1, ...; viewport: (x, y, w, h) to draw into a part only.
        """
        self._check_open()
        fb = self.target if framebuffer is None else framebuffer
        apply_state(self.ctx, fb, state or RenderState(depth_test=False))
        if viewport is not None:
            self.ctx.viewport = tuple(int(v) for v in viewport)
        for unit, tex in enumerate(textures):
            tex.use(unit)
        u = self._uniforms(program)
        for name, value in (uniforms or {}).items():
            _write(u, name, value)
        entry = self._quad_vaos.get(id(program))
        if entry is None or entry[0] is not program:
            entry = (program, self.ctx.vertex_array(program, []))
            self._quad_vaos[id(program)] = entry
        entry[1].render(moderngl.TRIANGLE_STRIP, vertices=4)
        self._end_pass(fb, label)

    def _pass_uniforms(self, u, camera, lights, state, fb, uniforms) -> None:
        w, h = fb.size
        _write(u, "u_view", T.to_gl(camera.view()))
        _write(u, "u_proj", T.to_gl(camera.projection(w / h)))
        _write(u, "u_eye_world", tuple(float(c) for c in camera.eye))
        _write(u, "u_lighting", int(state.lighting and state.color_override is None))
        _write(u, "u_nlights", len(lights))
        if lights:
            vec = np.zeros((MAX_LIGHTS, 4), "f4")
            col = np.zeros((MAX_LIGHTS, 3), "f4")
            for i, light in enumerate(lights):
                vec[i], col[i] = light.vector, light.color
            _write(u, "u_light_vec", vec.tobytes())
            _write(u, "u_light_color", col.tobytes())
        self._set_fog(u, state.fog)
        _write(u, "u_clip_plane", tuple(state.clip_plane) if state.clip_plane else (0.0, 0.0, 0.0, 1.0))
        for name, value in (uniforms or {}).items():
            _write(u, name, value)

    def _object_uniforms(self, u, obj, model, state) -> None:
        _write(u, "u_model", T.to_gl(model))
        _write(u, "u_normal_matrix", np.ascontiguousarray(_normal_matrix(model).T, "f4").tobytes())
        m = obj.material
        _write(u, "u_color", tuple(state.color_override or m.color))
        _write(u, "u_ambient", float(m.ambient))
        _write(u, "u_specular", float(m.specular))
        _write(u, "u_shininess", float(m.shininess))
        _write(u, "u_alpha_test", float(obj.alpha_test))
        if obj.texture is not None and state.color_override is None and "u_texture" in u:
            self._texture(obj.texture).use(0)
            _write(u, "u_texture", 0)
            _write(u, "u_use_texture", 1)
        else:
            _write(u, "u_use_texture", 0)

    def _end_pass(self, fb, label) -> None:
        self.stats["passes"] += 1
        if label:
            self.log.append(label)
        _set_masks(fb.fbo if isinstance(fb, target.Target) else fb, (True, True, True, True), True)

    @staticmethod
    def _set_fog(u, fog: Fog | None) -> None:
        if fog is None:
            _write(u, "u_fog_mode", 0)
            return
        _write(u, "u_fog_mode", _FOG_MODE[fog.mode])
        _write(u, "u_fog_coord", FOG_COORDINATES.index(fog.coordinate))
        _write(u, "u_fog_per_vertex", int(fog.per_vertex))
        _write(u, "u_fog_density", fog.density)
        _write(u, "u_fog_start", fog.start)
        _write(u, "u_fog_end", fog.end)
        _write(u, "u_fog_height", fog.height)
        _write(u, "u_fog_color", tuple(fog.color))

    def read(self) -> np.ndarray:
        """The frame as a top-down (H, W, 4) uint8 image."""
        self._check_open()
        return self.target.read()

    def render(self, objects, camera: Camera, lights=(), *, background=(0.1, 0.1, 0.12, 1.0),
               state: RenderState | None = None) -> np.ndarray:
        """Clear, draw one pass, read the frame back."""
        self.clear(background)
        self.draw(objects, camera, lights, state=state)
        return self.read()


# ---------------------------------------------------------------------------------------------------------------
# A ready scene
# ---------------------------------------------------------------------------------------------------------------
def checker(n: int = 8, size: int = 256, a=(0.85, 0.85, 0.85), b=(0.35, 0.38, 0.42)) -> np.ndarray:
    """An n x n checkerboard RGBA image of size x size pixels (a floor texture)."""
    idx = (np.arange(size) * n // size)
    mask = (idx[:, None] + idx[None, :]) % 2 == 0
    img = np.where(mask[..., None], np.array(a), np.array(b))
    return np.dstack([(img * 255).round().astype(np.uint8), np.full((size, size), 255, np.uint8)])


@dataclass
class DemoScene:
    """The course's standard set: a floor and three lit objects above it, a camera and a light."""

    floor: Object
    objects: list
    camera: Camera
    lights: list

    @property
    def everything(self) -> list:
        return [self.floor, *self.objects]


def demo_scene(floor_size: float = 4.0, detail: int = 1) -> DemoScene:
    """Floor (y = 0, checkerboard) with a sphere, a cube and a torus standing above it; ~6.4k triangles at detail 1."""
    d = max(1, int(detail))
    floor = Object(meshes.floor(floor_size), material=Material((1, 1, 1, 1), specular=0.1),
                   texture=checker(), name="floor")
    objs = [
        Object(meshes.sphere(0.5, 32 * d, 64 * d), T.translate(-1.1, 0.7, 0.2),
               Material((0.85, 0.25, 0.2, 1.0)), name="sphere"),
        Object(meshes.cube(0.8), T.translate(0.2, 0.55, -0.9) @ T.rotate(30, (0, 1, 0)),
               Material((0.25, 0.55, 0.85, 1.0)), name="cube"),
        Object(meshes.torus(0.45, 0.16, 48 * d, 24 * d), T.translate(1.1, 0.8, 0.6) @ T.rotate(60, (1, 0, 0)),
               Material((0.95, 0.75, 0.2, 1.0)), name="torus"),
    ]
    return DemoScene(floor, objs, Camera.orbit(25, 25, 6.5), [Light.directional((0.6, 1.0, 0.4))])
