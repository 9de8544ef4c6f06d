"""Chapter 02, blending: "la vérité sur α enfin dévoilée".

The slide's per-channel equation ``B_s·S + B_d·D`` as a numpy reference (``blend``), every OpenGL factor and
equation, and the GL passes that show it: full-screen quads blended into an 8-bit framebuffer (the blend
explorer grid), translucent objects drawn after the opaque ones (sorted or not, depth writes on or off), an
exact per-pixel sorted reference to measure the errors against, billboards with transparent texels (alpha
test vs blending, straight vs premultiplied alpha), the RGB-only framebuffer where DST_ALPHA means 1, and
weighted blended order-independent transparency (McGuire & Bavoil 2013) on the GPU and in numpy.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import moderngl
import numpy as np

from . import controls, enums, images, meshes, scene, target, transforms as T
from .controls import checked
from .figures import RendererFigure
from .i18n import N_, _

FACTORS = tuple(enums.BLEND_FACTORS)        # every single-source glBlendFunc factor, in the enum's order
DUAL_SOURCE_FACTORS = tuple(enums.DUAL_SOURCE_FACTORS)  # GL 3.3's SRC1_* factors: named here, never drawn
GL33_FACTORS = FACTORS + DUAL_SOURCE_FACTORS  # the 19 factors of the OpenGL 3.3 core specification (its table 4.2)
# Valid as a destination factor in OpenGL 3.3 core: all of them. SRC_ALPHA_SATURATE was source-only up to GL 3.2
# (a footnote of the factor table); ARB_blend_func_extended, core in 3.3, removed that footnote.
DESTINATION_FACTORS = FACTORS
SLIDE_FACTORS = ("ZERO", "ONE", "SRC_ALPHA", "DST_ALPHA", "ONE_MINUS_SRC_ALPHA", "ONE_MINUS_DST_ALPHA")
EQUATIONS = tuple(enums.BLEND_EQUATIONS)    # ADD, SUBTRACT, REVERSE_SUBTRACT, MIN, MAX


# ---------------------------------------------------------------------------------------------------------------
# The numpy reference
# ---------------------------------------------------------------------------------------------------------------
def _colors(values, name) -> np.ndarray:
    """An RGBA float64 array (..., 4) with every component in [0, 1]; uint8 images are read as k/255."""
    raw = np.asarray(values)
    if raw.dtype == np.uint8:
        a = raw.astype(np.float64) / 255.0
    else:
        try:
            a = raw.astype(np.float64)
        except (TypeError, ValueError):
            raise ValueError(_("{name} must be numbers (RGBA floats in [0, 1]), got {values!r}").format(
                name=name, values=values)) from None
    if a.ndim == 0 or a.shape[-1] != 4:
        raise ValueError(_("{name} must be RGBA with shape (..., 4), got shape {shape}").format(
            name=name, shape=a.shape))
    if not np.all(np.isfinite(a)):
        raise ValueError(_("{name} must be finite numbers, got NaN or infinity").format(name=name))
    if np.any(a[..., 3] < 0) or np.any(a[..., 3] > 1):
        bad = a[..., 3][(a[..., 3] < 0) | (a[..., 3] > 1)].ravel()[0]
        raise ValueError(_("{name}: alpha is an opacity and must lie in [0, 1], got {bad}").format(
            name=name, bad=bad))
    if np.any(a < 0) or np.any(a > 1):
        bad = a[(a < 0) | (a > 1)].ravel()[0]
        raise ValueError(_("{name}: colour components must lie in [0, 1], got {bad}").format(name=name, bad=bad))
    return a


def factor(name, src, dst, constant=(0.0, 0.0, 0.0, 0.0)) -> np.ndarray:
    """The blend factor B = (B_r, B_g, B_b, B_a) of glBlendFunc's table, for source S, destination D, colour C."""
    name = enums.canonical("blend factor", name)
    s, d = np.broadcast_arrays(_colors(src, "src"), _colors(dst, "dst"))
    c = np.broadcast_to(_colors(constant, "constant (glBlendColor)"), s.shape)
    one = np.ones_like(s)
    sa, da, ca = (np.repeat(x[..., 3:4], 4, axis=-1) for x in (s, d, c))
    table = {
        "ZERO": 0 * one, "ONE": one,
        "SRC_COLOR": s, "ONE_MINUS_SRC_COLOR": one - s,
        "DST_COLOR": d, "ONE_MINUS_DST_COLOR": one - d,
        "SRC_ALPHA": sa, "ONE_MINUS_SRC_ALPHA": one - sa,
        "DST_ALPHA": da, "ONE_MINUS_DST_ALPHA": one - da,
        "CONSTANT_COLOR": c, "ONE_MINUS_CONSTANT_COLOR": one - c,
        "CONSTANT_ALPHA": ca, "ONE_MINUS_CONSTANT_ALPHA": one - ca,
    }
    if name == "SRC_ALPHA_SATURATE":
        f = np.minimum(s[..., 3], 1.0 - d[..., 3])[..., None]
        return np.concatenate([np.repeat(f, 3, axis=-1), np.ones_like(f)], axis=-1)
    return np.array(table[name], dtype=np.float64)


def _combine(equation, s, fs, d, fd):
    if equation == "ADD":
        return s * fs + d * fd
    if equation == "SUBTRACT":
        return s * fs - d * fd
    if equation == "REVERSE_SUBTRACT":
        return d * fd - s * fs
    if equation == "MIN":            # OpenGL ignores the factors for MIN and MAX
        return np.minimum(s, d)
    return np.maximum(s, d)


def blend(src, dst, src_factor, dst_factor, *, equation="add", constant=(0.0, 0.0, 0.0, 0.0),
          src_alpha=None, dst_alpha=None, equation_alpha=None, dst_has_alpha=True) -> np.ndarray:
    """The framebuffer colour after blending src (fragment) over dst (framebuffer): B_s·S (eq) B_d·D, clamped to [0, 1].

    src_alpha, dst_alpha and equation_alpha give glBlendFuncSeparate / glBlendEquationSeparate (the alpha channel
    uses them, RGB uses src_factor, dst_factor, equation). dst_has_alpha=False is an RGB colour buffer: the
    destination alpha reads as 1 and the stored alpha stays 1.
    """
    s, d = np.broadcast_arrays(_colors(src, "src"), _colors(dst, "dst"))
    s, d = s.copy(), d.copy()
    c = _colors(constant, "constant (glBlendColor)")
    if c.shape != (4,):
        raise ValueError(_("constant must be one RGBA colour (4 numbers), got shape {shape}").format(shape=c.shape))
    if not dst_has_alpha:
        d[..., 3] = 1.0
    eq_rgb = enums.canonical("blend equation", equation)
    eq_a = enums.canonical("blend equation", equation_alpha or equation)
    f_s = factor(src_factor, s, d, c)
    f_d = factor(dst_factor, s, d, c)
    f_sa = factor(src_alpha or src_factor, s, d, c)[..., 3]
    f_da = factor(dst_alpha or dst_factor, s, d, c)[..., 3]
    out = np.empty_like(s)
    out[..., :3] = _combine(eq_rgb, s[..., :3], f_s[..., :3], d[..., :3], f_d[..., :3])
    out[..., 3] = _combine(eq_a, s[..., 3], f_sa, d[..., 3], f_da)
    out = np.clip(out, 0.0, 1.0)  # a fixed-point (8-bit) colour buffer clamps the result
    if not dst_has_alpha:
        out[..., 3] = 1.0
    return out


def quantize(x) -> np.ndarray:
    """Values rounded to the nearest k/255, as an 8-bit framebuffer stores them."""
    return np.round(np.clip(np.asarray(x, np.float64), 0, 1) * 255.0) / 255.0


def to_float(image) -> np.ndarray:
    """A uint8 image as floats in [0, 1]."""
    return np.asarray(image, np.float64) / 255.0


def to_uint8(image) -> np.ndarray:
    """Floats in [0, 1] as a uint8 image."""
    return (quantize(image) * 255.0).round().astype(np.uint8)


def premultiply(rgba) -> np.ndarray:
    """Premultiplied alpha: (r·a, g·a, b·a, a); blended with ONE, ONE_MINUS_SRC_ALPHA."""
    if np.asarray(rgba).dtype == np.uint8:
        a = to_float(rgba)
        return to_uint8(np.concatenate([a[..., :3] * a[..., 3:], a[..., 3:]], axis=-1))
    a = _colors(rgba, "colour")
    return np.concatenate([a[..., :3] * a[..., 3:], a[..., 3:]], axis=-1)


def over(layers, background) -> np.ndarray:
    """Layers (far first) composited with SRC_ALPHA, ONE_MINUS_SRC_ALPHA over a background, quantised per step."""
    out = quantize(_colors(background, "background"))
    for layer in layers:
        out = quantize(blend(layer, out, "SRC_ALPHA", "ONE_MINUS_SRC_ALPHA"))
    return out


# ---------------------------------------------------------------------------------------------------------------
# Full-screen quads blended on the GPU: the other side of blend(), and the blend explorer
# ---------------------------------------------------------------------------------------------------------------
_QUAD_VS = """
#version 330
void main() {
    vec2 p = vec2(float((gl_VertexID & 1) * 2 - 1), float((gl_VertexID >> 1) * 2 - 1));
    gl_Position = vec4(p, 0.0, 1.0);
}
"""
_QUAD_FS = """
#version 330
uniform sampler2D u_image;   // one texel per pixel of the viewport
uniform ivec2 u_origin;      // the viewport's lower-left corner
out vec4 frag_color;
void main() { frag_color = texelFetch(u_image, ivec2(gl_FragCoord.xy) - u_origin, 0); }
"""


def _texture_image(image) -> np.ndarray:
    a = _colors(image, "image")
    if a.ndim == 1:
        a = a[None, None]
    elif a.ndim == 2:
        a = a[None]
    if a.ndim != 3:
        raise ValueError(_("an image must have shape (H, W, 4), (N, 4) or (4,), got {shape}").format(shape=a.shape))
    return a


class Compositor:
    """Images drawn as full-screen quads, the second one blended over the first, in an 8-bit framebuffer.

    A user of scene.Renderer: its quads go through Renderer.quad (one state function, one uniform upload) into
    one Target per (size, alpha), kept for reuse; close() releases them all.
    """

    def __init__(self):
        self.renderer = scene.Renderer((1, 1))
        self.ctx = self.renderer.ctx
        self.program = self.renderer.make_program(_QUAD_VS, _QUAD_FS)
        self._targets: dict = {}
        self._textures: dict = {}

    def close(self) -> None:
        """Release the targets, textures and program (through the renderer's close)."""
        for t in self._targets.values():
            t.close()
        for tex in self._textures.values():
            tex.release()
        self._targets, self._textures = {}, {}
        self.renderer.close()

    def target(self, size, alpha=True) -> target.Target:
        key = (tuple(size), bool(alpha))
        if key not in self._targets:
            self._targets[key] = target.Target(size, alpha=alpha)
        return self._targets[key]

    def _texture(self, slot, image):
        h, w = image.shape[:2]
        tex = self._textures.get((slot, w, h))
        if tex is None:
            tex = self.ctx.texture((w, h), 4, dtype="f4")
            tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
            self._textures[(slot, w, h)] = tex
        tex.write(np.ascontiguousarray(image[::-1], "f4").tobytes())  # top-down image, GL rows bottom-up
        return tex

    def _quad(self, tgt, tex, origin, size, blend: scene.Blend | None):
        self.renderer.quad(self.program, state=scene.RenderState(depth_test=False, blend=blend), framebuffer=tgt,
                           textures=[tex], uniforms={"u_image": 0, "u_origin": tuple(int(v) for v in origin)},
                           viewport=(*origin, *size))

    def grid(self, src, dst, src_factors=FACTORS, dst_factors=FACTORS, *, equation="ADD", constant=(0, 0, 0, 0),
             gap=0, background=(1.0, 1.0, 1.0, 1.0), alpha=True, **separate) -> np.ndarray:
        """One image: cell (i, j) holds src blended over dst with src_factors[i], dst_factors[j] (uint8, top-down)."""
        s, d = _texture_image(src), _texture_image(dst)
        if s.shape != d.shape:
            raise ValueError(_("src and dst images must have the same shape, got {shape} and {shape2}").format(
                shape=s.shape, shape2=d.shape))
        src_factors = [enums.canonical("blend factor", n) for n in src_factors]
        dst_factors = [enums.canonical("blend factor", n) for n in dst_factors]
        h, w = s.shape[:2]
        rows, cols = len(src_factors), len(dst_factors)
        size = (cols * (w + gap) + gap, rows * (h + gap) + gap)
        tgt = self.target(size, alpha)
        tgt.clear(background)
        ts, td = self._texture(0, s), self._texture(1, d)
        for i, fs in enumerate(src_factors):
            for j, fd in enumerate(dst_factors):
                origin = (gap + j * (w + gap), size[1] - (i + 1) * (h + gap))
                self._quad(tgt, td, origin, (w, h), None)
                self._quad(tgt, ts, origin, (w, h), scene.Blend(fs, fd, equation, color=tuple(constant), **separate))
        tgt.use()
        return tgt.read()

    def blend(self, src, dst, src_factor, dst_factor, *, equation="ADD", constant=(0, 0, 0, 0), alpha=True,
              **separate) -> np.ndarray:
        """GPU blend: dst drawn unblended, then src blended over it; the framebuffer read back as floats (H, W, 4)."""
        img = self.grid(src, dst, [src_factor], [dst_factor], equation=equation, constant=constant, alpha=alpha,
                        **separate)
        return to_float(img)


def reference_grid(src, dst, src_factors=FACTORS, dst_factors=FACTORS, *, equation="ADD",
                   constant=(0, 0, 0, 0), gap=0, background=(1.0, 1.0, 1.0, 1.0), alpha=True, **separate):
    """The numpy twin of Compositor.grid: blend() of src over the 8-bit-quantised dst in every cell (uint8)."""
    s, d = _texture_image(src), _texture_image(dst)
    d = quantize(d)
    if not alpha:
        d[..., 3] = 1.0
    h, w = s.shape[:2]
    rows, cols = len(src_factors), len(dst_factors)
    out = np.empty((rows * (h + gap) + gap, cols * (w + gap) + gap, 4))
    out[:] = quantize(np.asarray(background, float))
    if not alpha:
        out[..., 3] = 1.0
    for i, fs in enumerate(src_factors):
        for j, fd in enumerate(dst_factors):
            y, x = gap + i * (h + gap), gap + j * (w + gap)
            out[y:y + h, x:x + w] = blend(s, d, fs, fd, equation=equation, constant=constant, dst_has_alpha=alpha,
                                          **separate)
    return to_uint8(out)


_COMPOSITOR = None


def compositor() -> Compositor:
    """The process's Compositor (made on first use)."""
    global _COMPOSITOR
    if _COMPOSITOR is None:
        _COMPOSITOR = Compositor()
    return _COMPOSITOR


def gpu_blend(src, dst, src_factor, dst_factor, *, equation="ADD", constant=(0, 0, 0, 0), alpha=True,
              **separate) -> np.ndarray:
    """What glBlendFunc(src_factor, dst_factor) + glBlendEquation(equation) really gives: floats read from the GPU."""
    return compositor().blend(src, dst, src_factor, dst_factor, equation=equation, constant=constant, alpha=alpha,
                              **separate)


def explorer_images(size=32, src_alpha=0.6):
    """The explorer's two test images: dst a colour wheel with alpha fading left to right, src a disc with alpha."""
    y, x = np.mgrid[0:size, 0:size] / (size - 1)
    ang = np.arctan2(y - 0.5, x - 0.5)
    dst = np.stack([0.5 + 0.5 * np.cos(ang), 0.5 + 0.5 * np.cos(ang - 2.094), 0.5 + 0.5 * np.cos(ang + 2.094),
                    0.25 + 0.75 * x], axis=-1)
    r = np.hypot(x - 0.5, y - 0.5)
    inside = (r < 0.42).astype(float)
    src = np.stack([np.full_like(x, 0.95), 0.2 + 0.6 * y, np.full_like(x, 0.15), src_alpha * inside], axis=-1)
    return np.clip(src, 0, 1), np.clip(dst, 0, 1)


# ---------------------------------------------------------------------------------------------------------------
# Translucent objects in a scene: render state, order, and an exact per-pixel sorted reference
# ---------------------------------------------------------------------------------------------------------------
ORDERS = ("back to front", "front to back", "as listed")

ALPHA_BLEND = scene.Blend("SRC_ALPHA", "ONE_MINUS_SRC_ALPHA")
ADDITIVE = scene.Blend("SRC_ALPHA", "ONE")
PREMULTIPLIED = scene.Blend("ONE", "ONE_MINUS_SRC_ALPHA")


def translucent_state(blend: scene.Blend | None = ALPHA_BLEND, *, depth_write=False, cull="BACK",
                      **more) -> scene.RenderState:
    """The render state of a blended pass: glEnable(GL_BLEND), glBlendFunc, and a read-only depth buffer."""
    return scene.RenderState(depth_test=True, depth_write=depth_write, cull=cull, blend=blend, **more)


def eye_depth(obj: scene.Object, camera: scene.Camera) -> float:
    """How far in front of the camera the centre of an object's box lies (eye-space -z)."""
    lo, hi = obj.mesh.bounds()
    c = T.apply(camera.view() @ obj.model, (lo + hi) / 2)
    return float(-c[2])


def sort_objects(objects, camera, order="back to front") -> list:
    """Objects in drawing order: "back to front" (far first), "front to back", or "as listed"."""
    if order not in ORDERS:
        raise ValueError(_("unknown drawing order {order!r}; valid: {orders}").format(
            order=order, orders=', '.join(ORDERS)))
    objects = list(objects)
    if order == "as listed":
        return objects
    return sorted(objects, key=lambda o: eye_depth(o, camera), reverse=(order == "back to front"))


def two_sided_quad(width=1.0, height=1.0) -> meshes.Mesh:
    """A rectangle with a front and a back face (so culling keeps exactly one of them from any side)."""
    q = meshes.quad(width, height)
    pos = np.vstack([q.positions, q.positions])
    nrm = np.vstack([q.normals, -q.normals])
    uv = np.vstack([q.uvs, q.uvs])
    idx = np.vstack([q.indices, q.indices[:, ::-1] + 4])
    return meshes.Mesh(pos, nrm, idx, uv, name="pane")


@dataclass
class GlassScene:
    """Opaque objects on a floor and translucent ones among them, a camera and a light."""

    opaque: list
    translucent: list
    camera: scene.Camera
    lights: list
    background: tuple = (0.1, 0.1, 0.12, 1.0)
    opaque_state: scene.RenderState = field(default_factory=lambda: scene.RenderState(cull="BACK"))

    def with_alpha(self, alpha: float) -> "GlassScene":
        """The same scene with every translucent material's alpha set to alpha."""
        if not 0 <= alpha <= 1:
            raise ValueError(_("alpha is an opacity and must lie in [0, 1], got {alpha}").format(alpha=alpha))
        objs = [scene.Object(o.mesh, o.model, scene.Material((*o.material.color[:3], alpha), o.material.ambient,
                                                             o.material.specular, o.material.shininess),
                             o.name, o.texture, o.alpha_test) for o in self.translucent]
        return GlassScene(self.opaque, objs, self.camera, self.lights, self.background, self.opaque_state)


def glass_scene(alpha=0.5, *, intersecting=False) -> GlassScene:
    """A floor, an opaque cube, and three coloured glass panes one behind the other (two crossing if intersecting)."""
    floor = scene.Object(meshes.floor(4.0), material=scene.Material((1, 1, 1, 1), specular=0.1),
                         texture=scene.checker(), name="floor")
    cube = scene.Object(meshes.cube(0.7), T.translate(0.9, 0.35, -1.2) @ T.rotate(25, (0, 1, 0)),
                        scene.Material((0.9, 0.85, 0.8, 1.0)), name="cube")
    pane = two_sided_quad(1.3, 1.0)
    if intersecting:
        placements = [T.translate(-0.2, 0.6, -0.1) @ T.rotate(35, (0, 1, 0)),
                      T.translate(0.2, 0.6, -0.1) @ T.rotate(-35, (0, 1, 0)),
                      T.translate(0.0, 0.55, 1.0) @ T.rotate(5, (0, 1, 0))]
    else:
        placements = [T.translate(0.0, 0.6, 0.0), T.translate(0.55, 0.6, 0.9), T.translate(-0.55, 0.6, -0.9)]
    colors = [(0.2, 0.85, 0.25), (0.2, 0.35, 0.95), (0.95, 0.2, 0.15)]
    names = ["green pane", "blue pane", "red pane"]  # listed middle, near, far: neither sorted nor reversed
    panes = [scene.Object(pane, m, scene.Material((*c, alpha), ambient=0.6, specular=0.0), n)
             for m, c, n in zip(placements, colors, names)]
    cam = scene.Camera.orbit(20, 18, 5.0, target=(0.0, 0.5, 0.0))
    return GlassScene([floor, cube], panes, cam, [scene.Light.directional((0.3, 1.0, 0.6))])


def draw_glass(renderer: scene.Renderer, gs: GlassScene, camera=None, *, order="back to front",
               translucent_last=True, depth_write=False, blend: scene.Blend | None = ALPHA_BLEND) -> None:
    """Clear and draw a GlassScene: opaque pass, then the translucent pass in the chosen order (or the reverse)."""
    camera = camera or gs.camera
    renderer.clear(gs.background)
    opaque = lambda: renderer.draw(gs.opaque, camera, gs.lights, state=gs.opaque_state, label="opaque")  # noqa
    glass = lambda: renderer.draw(sort_objects(gs.translucent, camera, order), camera, gs.lights,  # noqa
                                  state=translucent_state(blend, depth_write=depth_write), label="translucent")
    if translucent_last:
        opaque()
        glass()
    else:
        glass()
        opaque()


@dataclass
class Layers:
    """Each translucent object's own fragments: colour (N, H, W, 4) floats, window depth (N, H, W), inf where absent."""

    opaque: np.ndarray
    color: np.ndarray
    depth: np.ndarray
    eye_z: np.ndarray

    @property
    def covered(self) -> np.ndarray:
        return np.isfinite(self.depth)

    @property
    def count(self) -> np.ndarray:
        """How many translucent surfaces cover each pixel (the overlaps where draw order matters)."""
        return self.covered.sum(axis=0)


def _eye_z(depth, camera):
    n, f = camera.near, camera.far
    ndc = 2.0 * depth.astype(np.float64) - 1.0
    return 2.0 * f * n / (f + n - ndc * (f - n))


def layers(renderer: scene.Renderer, gs: GlassScene, camera=None) -> Layers:
    """Render every translucent object alone, unblended, against the opaque depth: its fragments, one per pixel."""
    camera = camera or gs.camera
    renderer.clear(gs.background)
    renderer.draw(gs.opaque, camera, gs.lights, state=gs.opaque_state)
    opaque = to_float(renderer.read())
    base_depth = renderer.target.read_depth()
    cols, deps = [], []
    for obj in gs.translucent:
        renderer.clear(gs.background)
        renderer.draw(gs.opaque, camera, gs.lights, state=gs.opaque_state.but(color_mask=(False,) * 4))
        renderer.draw([obj], camera, gs.lights, state=translucent_state(None, depth_write=True))
        d = renderer.target.read_depth()
        hit = d < base_depth
        cols.append(to_float(renderer.read()))
        deps.append(np.where(hit, d, np.inf))
    color = np.array(cols) if cols else np.zeros((0, *opaque.shape))
    depth = np.array(deps, np.float64) if deps else np.zeros((0, *opaque.shape[:2]))
    return Layers(opaque, color, depth, np.where(np.isfinite(depth), _eye_z(np.where(np.isfinite(depth), depth, 1), camera), np.inf))


def sorted_reference(ls: Layers) -> np.ndarray:
    """The order-independent reference: at every pixel the fragments sorted far to near, then blended over (floats)."""
    out = quantize(ls.opaque.copy())
    if len(ls.color) == 0:
        return out
    idx = np.argsort(-np.where(ls.covered, ls.depth, -np.inf), axis=0)  # far first, absent ones first (no-ops)
    col = np.take_along_axis(ls.color, idx[..., None], axis=0)
    cov = np.take_along_axis(ls.covered, idx, axis=0)
    for k in range(len(col)):
        step = quantize(blend(col[k], out, "SRC_ALPHA", "ONE_MINUS_SRC_ALPHA"))
        out = np.where(cov[k][..., None], step, out)
    out[..., 3] = ls.opaque[..., 3]
    return out


def order_indices(gs: GlassScene, camera, order) -> list:
    """The indices (into gs.translucent, the order of Layers) in which the translucent pass draws the objects."""
    drawn = sort_objects(gs.translucent, camera or gs.camera, order)
    return [next(i for i, o in enumerate(gs.translucent) if o is d) for d in drawn]


def draw_order_reference(ls: Layers, order, depth_write=False):
    """The translucent pass simulated in numpy: the objects in this order, GL_LESS against the opaque depth and,
    with depth writes, against the panes drawn before. Returns (frame as floats, per pixel how many pane fragments
    the depth test dropped): with depth writes off none, with them on a pane vanishes behind a nearer one drawn first."""
    out = quantize(ls.opaque.copy())
    zbuf = np.full(ls.opaque.shape[:2], np.inf)
    dropped = np.zeros(ls.opaque.shape[:2], np.int64)
    for k in order:
        passes = ls.covered[k] & (ls.depth[k] < zbuf)
        dropped += ls.covered[k] & ~passes
        step = quantize(blend(ls.color[k], out, "SRC_ALPHA", "ONE_MINUS_SRC_ALPHA"))
        out = np.where(passes[..., None], step, out)
        if depth_write:
            zbuf = np.where(passes, ls.depth[k], zbuf)
    out[..., 3] = ls.opaque[..., 3]
    return out, dropped


def error_map(frame, reference) -> np.ndarray:
    """Per-pixel colour error (max over R, G, B) in 1/255 steps between a frame and a reference."""
    return images.diff(frame, reference)


# ---------------------------------------------------------------------------------------------------------------
# Billboards: textures with transparent texels
# ---------------------------------------------------------------------------------------------------------------
def tree_texture(size=128) -> np.ndarray:
    """A procedural tree: a brown trunk and a green crown of three discs, alpha 0 around (RGBA uint8, top-down)."""
    y, x = (np.mgrid[0:size, 0:size] + 0.5) / size
    crown = np.zeros_like(x, bool)
    for cx, cy, r in ((0.5, 0.3, 0.26), (0.32, 0.5, 0.2), (0.68, 0.5, 0.2)):
        crown |= np.hypot(x - cx, y - cy) < r
    trunk = (np.abs(x - 0.5) < 0.07) & (y > 0.5) & (y < 0.98)
    shade = 0.75 + 0.25 * np.cos(9 * x) * np.cos(7 * y)
    rgb = np.zeros((size, size, 3))
    rgb[trunk] = (0.45, 0.28, 0.12)
    rgb[crown] = np.stack([0.15 * shade, 0.6 * shade, 0.18 * shade], axis=-1)[crown]
    a = (crown | trunk).astype(float)
    return to_uint8(np.dstack([rgb, a]))


def disc_texture(size=64, color=(1.0, 0.8, 0.3), softness=0.5) -> np.ndarray:
    """A round puff: colour with alpha falling off from the centre; straight (not premultiplied), black outside."""
    y, x = (np.mgrid[0:size, 0:size] + 0.5) / size
    r = np.hypot(x - 0.5, y - 0.5) / 0.4   # the disc fills 80 % of the texture; a transparent margin around
    a = np.clip((1 - r) / max(softness, 1e-6), 0, 1)
    rgb = np.where(a[..., None] > 0, np.array(color, float), 0.0)
    return to_uint8(np.dstack([rgb * np.ones_like(a)[..., None], a]))


def billboard(position, camera: scene.Camera, size=1.0, *, upright=True) -> np.ndarray:
    """The model matrix that turns a quad (xy plane, facing +z) towards the camera; upright keeps it vertical."""
    p = np.asarray(position, np.float64)
    to_eye = np.asarray(camera.eye, np.float64) - p
    if upright:
        to_eye[1] = 0.0
    if np.linalg.norm(to_eye) < 1e-12:
        to_eye = np.array([0.0, 0.0, 1.0])
    z = to_eye / np.linalg.norm(to_eye)
    up = np.array([0.0, 1.0, 0.0]) if upright else np.asarray(camera.up, np.float64)
    x = np.cross(up, z)
    if np.linalg.norm(x) < 1e-12:
        x = np.array([1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x * size, y * size, z * size, p
    return m


BILLBOARD_MODES = ("alpha test", "blend", "blend + alpha test")


def forest(camera: scene.Camera, texture=None, n=7, opacity=1.0) -> list:
    """Tree billboards on a diagonal line through the floor, turned towards the camera (in the listed order, near last).

    opacity is the material's alpha: the shader multiplies the texture's alpha by it."""
    if not 0 <= opacity <= 1:
        raise ValueError(_("opacity is an alpha and must lie in [0, 1], got {opacity}").format(opacity=opacity))
    texture = tree_texture() if texture is None else texture
    quad = meshes.quad(1.0, 1.0)
    out = []
    for k in range(n):
        t = k / max(n - 1, 1)
        pos = (-1.4 + 2.8 * t, 0.55, -1.4 + 2.8 * t * 0.9 + 0.3 * np.sin(5 * t))
        out.append(scene.Object(quad, billboard(pos, camera, 1.1), scene.Material((1, 1, 1, opacity), ambient=1.0,
                                                                                  specular=0.0),
                                f"tree {k}", texture=texture))
    return out


def draw_billboards(renderer: scene.Renderer, floor, boards, camera, lights, *, mode="alpha test", order="as listed",
                    threshold=0.5, background=(0.55, 0.7, 0.9, 1.0), blend=ALPHA_BLEND, depth_write=True) -> None:
    """Floor, then billboards: discarded below the alpha threshold, or blended (depth writes on, as a naive pass does)."""
    if mode not in BILLBOARD_MODES:
        raise ValueError(_("unknown billboard mode {mode!r}; valid: {billboard_modes}").format(
            mode=mode, billboard_modes=', '.join(BILLBOARD_MODES)))
    renderer.clear(background)
    renderer.draw([floor], camera, lights, state=scene.RenderState(cull="BACK"))
    test = threshold if mode != "blend" else 0.0
    objs = [scene.Object(o.mesh, o.model, o.material, o.name, o.texture, test) for o in boards]
    objs = sort_objects(objs, camera, order)
    state = scene.RenderState(lighting=False, depth_write=depth_write,
                              blend=None if mode == "alpha test" else blend)
    renderer.draw(objs, camera, lights, state=state)


# ---------------------------------------------------------------------------------------------------------------
# RGB colour buffers: why the DST factors need RGBA
# ---------------------------------------------------------------------------------------------------------------
def keyhole(renderer: scene.Renderer, gs: GlassScene, camera=None, radius=0.32) -> None:
    """A DST_ALPHA trick: write a disc into the framebuffer's alpha only, then draw the scene with DST_ALPHA,
    ONE_MINUS_DST_ALPHA, so it shows through the disc; on an RGB buffer DST_ALPHA is 1 and the keyhole is gone."""
    camera = camera or gs.camera
    w, h = renderer.size
    renderer.clear((*gs.background[:3], 0.0))
    # The mask: a disc of alpha 1 in front of the camera, written to the alpha channel alone.
    eye = np.asarray(camera.eye, float)
    fwd = np.asarray(camera.target, float) - eye
    fwd /= np.linalg.norm(fwd)
    dist = 1.0
    half_h = dist * np.tan(np.radians(camera.fovy) / 2)
    disc = scene.Object(meshes.quad(1.0, 1.0), billboard(eye + dist * fwd, camera, 2 * radius * 2 * half_h,
                                                         upright=False),
                        texture=disc_texture(64, (1, 1, 1), softness=1e-6), alpha_test=0.5)
    renderer.draw([disc], camera, [], state=scene.RenderState(depth_test=False, depth_write=False, lighting=False,
                                                               color_mask=(False, False, False, True)))
    state = gs.opaque_state.but(blend=scene.Blend("DST_ALPHA", "ONE_MINUS_DST_ALPHA", src_alpha="ZERO",
                                                  dst_alpha="ONE"))
    renderer.draw(gs.opaque + gs.translucent, camera, gs.lights, state=state)


# ---------------------------------------------------------------------------------------------------------------
# Weighted blended order-independent transparency (McGuire & Bavoil, JCGT 2013)
# ---------------------------------------------------------------------------------------------------------------
def oit_weight(z, alpha) -> np.ndarray:
    """The paper's depth weight (its equation 7) times alpha: near, opaque fragments count more."""
    z = np.abs(np.asarray(z, np.float64))
    w = np.clip(10.0 / (1e-5 + (z / 5.0) ** 2 + (z / 200.0) ** 6), 1e-2, 3e3)
    return np.asarray(alpha, np.float64) * w


def wboit_reference(ls: Layers) -> np.ndarray:
    """Weighted blended OIT in numpy: C = Σ c·a·w / Σ a·w · (1 − Π(1 − a)) + C_opaque · Π(1 − a)."""
    cov = ls.covered[..., None]
    a = np.where(ls.covered, ls.color[..., 3], 0.0)
    w = np.where(ls.covered, oit_weight(np.where(ls.covered, ls.eye_z, 1.0), a), 0.0)
    accum = (np.where(cov, ls.color[..., :3], 0.0) * w[..., None]).sum(axis=0)
    wsum = w.sum(axis=0)
    reveal = np.prod(1.0 - a, axis=0)
    avg = accum / np.maximum(wsum, 1e-5)[..., None]
    out = ls.opaque.copy()
    out[..., :3] = avg * (1 - reveal[..., None]) + ls.opaque[..., :3] * reveal[..., None]
    return np.clip(out, 0, 1)


_COMPOSITE_FS = """
#version 330
uniform sampler2D u_accum;    // rgb: sum of colour * alpha * weight, a: revealage = product of (1 - alpha)
uniform sampler2D u_weight;   // r: sum of alpha * weight
out vec4 frag_color;
void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec4 accum = texelFetch(u_accum, p, 0);
    float wsum = texelFetch(u_weight, p, 0).r;
    float reveal = accum.a;
    frag_color = vec4(accum.rgb / max(wsum, 1e-5), 1.0 - reveal);   // blended SRC_ALPHA, ONE_MINUS_SRC_ALPHA
}
"""


class WeightedOIT:
    """The GPU version: one accumulation pass into float targets (any order), then one composite over the opaque frame.

    A user of the scene's Renderer: its passes are Renderer.draw with the accumulation program and framebuffer,
    and Renderer.quad for the composite; close() releases the float targets (the programs go with the renderer).
    """

    ACCUMULATE = scene.Blend("ONE", "ONE", src_alpha="ZERO", dst_alpha="ONE_MINUS_SRC_ALPHA")
    COMPOSITE = scene.Blend("SRC_ALPHA", "ONE_MINUS_SRC_ALPHA", src_alpha="ZERO", dst_alpha="ONE")

    def __init__(self, renderer: scene.Renderer):
        self.renderer = renderer
        self.ctx = renderer.ctx
        self.program = renderer.make_program("scene.vert.glsl", "blending_wboit.frag.glsl")
        self.composite = renderer.make_program(_QUAD_VS, _COMPOSITE_FS)
        self._size = None
        self._gl = ()

    def _alloc(self):
        size = self.renderer.size
        if self._size == size:
            return
        self.close()
        ctx = self.ctx
        self.accum = ctx.texture(size, 4, dtype="f2")
        self.weight = ctx.texture(size, 4, dtype="f2")
        for t in (self.accum, self.weight):
            t.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.depth = ctx.depth_renderbuffer(size)
        self.fbo = ctx.framebuffer([self.accum, self.weight], self.depth)
        self._gl = (self.fbo, self.accum, self.weight, self.depth)
        self._size = size

    def close(self) -> None:
        """Release the accumulation framebuffer and its textures (made again on the next draw)."""
        for obj in self._gl:
            obj.release()
        self._gl, self._size = (), None

    def draw(self, gs: GlassScene, camera=None) -> None:
        """Clear the renderer, draw the opaque pass, then the translucent objects order-independently."""
        camera = camera or gs.camera
        r = self.renderer
        self._alloc()
        r.clear(gs.background)
        r.draw(gs.opaque, camera, gs.lights, state=gs.opaque_state, label="opaque")
        # The opaque depth, into the accumulation framebuffer's own depth buffer.
        r.clear((0.0, 0.0, 0.0, 1.0), framebuffer=self.fbo)  # accum (0, 0, 0, revealage 1); weight 0
        r.draw(gs.opaque, camera, gs.lights, state=scene.RenderState(cull="BACK", color_mask=(False,) * 4),
               program=self.program, framebuffer=self.fbo, uniforms={"u_pass": 0})
        # Accumulate: RGB += c·a·w (ONE, ONE); A *= (1 − a) (ZERO, ONE_MINUS_SRC_ALPHA); weight.r += a·w.
        r.draw(gs.translucent, camera, gs.lights, state=scene.RenderState(cull="BACK", depth_write=False,
                                                                          blend=self.ACCUMULATE),
               program=self.program, framebuffer=self.fbo, uniforms={"u_pass": 1}, label=_("oit accumulate"))
        # Composite over the opaque frame: C = avg·(1 − revealage) + C_opaque·revealage.
        r.quad(self.composite, state=scene.RenderState(depth_test=False, blend=self.COMPOSITE),
               textures=[self.accum, self.weight], uniforms={"u_accum": 0, "u_weight": 1}, label=_("oit composite"))


# ---------------------------------------------------------------------------------------------------------------
# The chapter's figures
# ---------------------------------------------------------------------------------------------------------------
GLASS_VIEWS = ("frame", "error map", "reference", "weighted OIT")


class GlassFigure(RendererFigure):
    """Translucent panes among opaque objects: draw order, depth writes and sorting as switches, with an error map."""

    title = "Translucent objects: order, depth writes, sorting"
    samples = 0   # measured against the per-pixel reference, and fed single-sample cached opaque frames
    main = "alpha"

    def __init__(self, size=(512, 512)):
        super().__init__(size)
        self.scenes = {False: glass_scene(0.5), True: glass_scene(0.5, intersecting=True)}
        self.camera = self.scenes[False].camera
        self._oit = self._cache_key = self._cache = None      # the OIT pass, made on first use; the last frame
        self.cache_opaque = True
        self._opaque = self._opaque_key = None                 # the opaque layer, kept while only alpha moves

    @staticmethod
    def controls() -> list:
        """glEnable(GL_BLEND), the drawing order, when the glass is drawn, depth writes, alpha, the view shown."""
        return [controls.toggle("blending", True, label="glEnable(GL_BLEND)"),
                controls.choice("order", list(ORDERS), "as listed"),
                controls.toggle("translucent_last", True, label="translucent objects last"),
                controls.toggle("depth_write", False, label="depth writes during the translucent pass"),
                controls.slider("alpha", 0.05, 1.0, 0.5, 0.01, label="glass alpha"),
                controls.toggle("additive", False, label="additive blending (SRC_ALPHA, ONE)"),
                controls.toggle("intersecting", False, label="crossing panes"),
                controls.choice("view", list(GLASS_VIEWS), "frame")]

    @staticmethod
    def disabled(view="frame", blending=True, additive=False, **_values) -> dict:
        """The reference and the OIT views ignore the drawing switches; without blending, additive means nothing."""
        if view in ("reference", "weighted OIT"):
            return dict.fromkeys(("blending", "order", "translucent_last", "depth_write", "additive"),
                                 _("this view is computed from the layers, not drawn with the drawing switches"))
        return {"additive": _("blending is off: there is no blend for additive to change")} if not blending else {}

    def close(self) -> None:
        """Release the renderer and the cached opaque pass this figure made."""
        super().close()
        if self._opaque is not None:
            self._opaque.close()

    def scene(self, alpha=0.5, intersecting=False) -> GlassScene:
        """The scene at this alpha, with or without the two crossing panes."""
        return self.scenes[bool(intersecting)].with_alpha(float(alpha))

    def reference(self, alpha=0.5, intersecting=False, camera=None):
        """(layers, per-pixel sorted reference) for this view, cached until the camera or the scene changes."""
        gs = self.scene(alpha, intersecting)
        camera = camera or gs.camera
        key = (float(alpha), bool(intersecting), tuple(camera.eye), tuple(camera.target), self.renderer.size)
        if key != self._cache_key:
            ls = layers(self.renderer, gs, camera)
            self._cache, self._cache_key = (ls, sorted_reference(ls)), key
        return self._cache

    def frame(self, alpha=0.5, order="back to front", translucent_last=True, depth_write=False, additive=False,
              intersecting=False, camera=None, blending=True) -> np.ndarray:
        """One frame of the translucent pass as configured (uint8, top-down); blending=False is glDisable(GL_BLEND)."""
        gs = self.scene(alpha, intersecting)
        blend_ = None if not blending else ADDITIVE if additive else ALPHA_BLEND
        if translucent_last and self.cache_opaque:
            # The opaque pass depends on the camera alone: drawn once per view, then copied (colour and depth,
            # glBlitFramebuffer) under the translucent pass at every slider move.
            camera = camera or gs.camera
            self._opaque_pass(gs, camera)
            self.renderer.ctx.copy_framebuffer(self.renderer.target.fbo, self._opaque.fbo)
            self.renderer.draw(sort_objects(gs.translucent, camera, order), camera, gs.lights,
                               state=translucent_state(blend_, depth_write=depth_write), label="translucent")
        else:
            draw_glass(self.renderer, gs, camera, order=order, translucent_last=translucent_last,
                       depth_write=depth_write, blend=blend_)
        return self.renderer.read()

    def _opaque_pass(self, gs, camera):
        key = (tuple(camera.eye), tuple(camera.target), tuple(camera.up), camera.fovy, self.renderer.size)
        if self._opaque is None or self._opaque.size != self.renderer.size:
            self._opaque = target.Target(self.renderer.size)
        if key != self._opaque_key:
            r = self.renderer
            r.clear(gs.background)
            r.draw(gs.opaque, camera, gs.lights, state=gs.opaque_state, label="opaque")
            r.ctx.copy_framebuffer(self._opaque.fbo, r.target.fbo)
            self._opaque_key = key
        self.renderer.stats = {"draws": 0, "triangles": 0, "passes": 0}
        self.renderer.log = ["opaque (cached)"]

    def oit(self, alpha=0.5, intersecting=False, camera=None) -> np.ndarray:
        """The weighted blended OIT frame (uint8)."""
        if self._oit is None:
            self._oit = WeightedOIT(self.renderer)
        gs = self.scene(alpha, intersecting)
        self._oit.draw(gs, camera or gs.camera)
        return self.renderer.read()

    @checked
    def render(self, alpha=0.5, order="back to front", translucent_last=True, depth_write=False, additive=False,
               intersecting=False, view="frame", camera=None, blending=True) -> np.ndarray:
        """The figure's render function: the frame, its error map against the sorted reference, the reference, or OIT."""
        if view not in GLASS_VIEWS:
            raise ValueError(_("unknown view {view!r}; valid: {glass_views}").format(
                view=view, glass_views=', '.join(GLASS_VIEWS)))
        if view == "frame":
            return self.frame(alpha, order, translucent_last, depth_write, additive, intersecting, camera, blending)
        if view == "weighted OIT":
            return self.oit(alpha, intersecting, camera)
        _img, ref = self.reference(alpha, intersecting, camera)
        if view == "reference":
            return to_uint8(ref)
        img = self.frame(alpha, order, translucent_last, depth_write, additive, intersecting, camera, blending)
        return images.heat(error_map(img, ref), 48.0, inside=True)

    def wrong_pixels(self, threshold=8.0, **settings) -> int:
        """How many pixels are more than threshold/255 away from the sorted reference."""
        alpha, inter, cam = settings.get("alpha", 0.5), settings.get("intersecting", False), settings.get("camera")
        _img, ref = self.reference(alpha, inter, cam)
        if settings.pop("oit", False):
            img = self.oit(alpha, inter, cam)
        else:
            img = self.frame(**settings)
        return int((error_map(img, ref) > threshold).sum())


def short_name(factor_name: str) -> str:
    """A factor's name short enough to label a row or a column: ONE_MINUS_ as 1-, CONSTANT as CONST."""
    return factor_name.replace("ONE_MINUS_", "1-").replace("CONSTANT", "CONST").replace("_SATURATE", "_SAT")


class ExplorerFigure:
    """The blend explorer: every source × destination factor pair as one labelled image grid, drawn by the GPU.

    One cell is picked (pick_src, pick_dst): it is outlined, and the caption reads out its centre texel, S, D,
    both factors and the equation with the numbers, next to what the GPU stored there.
    """

    title = "glBlendFunc(row, column) for every pair"
    main = "src_alpha"
    camera = None
    LABELS_FROM = 12     # cells smaller than this (pixels) are too small to label

    def __init__(self, cell=32, gap=2, factors=FACTORS):
        self.cell, self.gap, self.factors = int(cell), int(gap), tuple(factors)
        self.compositor = compositor()       # the module's shared compositor: not this figure's to release
        self._last = None                    # (values, grid) of the last frame, for the caption

    def controls(self) -> list:
        """The blend equation, the source's alpha, the blend colour (glBlendColor) and its alpha, the picked cell."""
        return [controls.choice("equation", list(EQUATIONS), "ADD"),
                controls.slider("src_alpha", 0.0, 1.0, 0.6, 0.02, label="source alpha"),
                controls.color("constant", "#4d99e6", label="blend colour (RGB)"),
                controls.slider("constant_alpha", 0.0, 1.0, 0.5, 0.05, label="blend colour alpha"),
                controls.choice("pick_src", list(self.factors), self._default("SRC_ALPHA"), label="picked row"),
                controls.choice("pick_dst", list(self.factors), self._default("ONE_MINUS_SRC_ALPHA"),
                              label="picked column")]

    def _default(self, name):
        return name if name in self.factors else self.factors[0]

    @staticmethod
    def disabled(equation="ADD", **_values) -> dict:
        """MIN and MAX ignore the factors, so the blend colour (a factor's input) changes nothing."""
        if enums.canonical("blend equation", equation) not in ("MIN", "MAX"):
            return {}
        return dict.fromkeys(("constant", "constant_alpha"),
                             _("GL_MIN and GL_MAX ignore the factors, so the blend colour (a factor) changes nothing"))

    def close(self) -> None:
        """Nothing to release: the grid is drawn by the module's shared compositor."""

    def images(self, src_alpha=0.6):
        return explorer_images(self.cell, src_alpha)

    def grid(self, equation="ADD", src_alpha=0.6, constant=(0.3, 0.6, 0.9), constant_alpha=0.5) -> np.ndarray:
        """The bare grid: row = source factor, column = destination factor (uint8), as the GPU drew it."""
        src, dst = self.images(src_alpha)
        return self.compositor.grid(src, dst, self.factors, self.factors, equation=equation,
                                    constant=(*constant, constant_alpha), gap=self.gap,
                                    background=(1.0, 1.0, 1.0, 1.0))

    @checked
    def render(self, equation="ADD", src_alpha=0.6, constant=(0.3, 0.6, 0.9), constant_alpha=0.5,
               pick_src="SRC_ALPHA", pick_dst="ONE_MINUS_SRC_ALPHA", camera=None) -> np.ndarray:
        """The labelled grid with the picked cell outlined (uint8); rows are source factors, columns destination."""
        grid = self.grid(equation, src_alpha, constant, constant_alpha)
        self._last = (dict(equation=equation, src_alpha=src_alpha, constant=(*constant, constant_alpha),
                           pick_src=pick_src, pick_dst=pick_dst), grid)
        out = grid.copy()
        y, x = self._origin(pick_src, pick_dst)
        g, c = self.gap, self.cell
        if g:
            ring = np.zeros((c + 2 * g, c + 2 * g), bool)
            ring[:g], ring[-g:], ring[:, :g], ring[:, -g:] = True, True, True, True
            out[y - g:y + c + g, x - g:x + c + g][ring] = (230, 20, 20, 255)
        if self.cell < self.LABELS_FROM:
            return out
        names = [short_name(f) for f in self.factors]
        return images.grid_labels(out, names, names, first=g + c / 2, step=c + g, row_title=_("source"),
                                  col_title=_("destination"))

    def _origin(self, src_factor, dst_factor):
        i = self.factors.index(enums.canonical("blend factor", src_factor))
        j = self.factors.index(enums.canonical("blend factor", dst_factor))
        return self.gap + i * (self.cell + self.gap), self.gap + j * (self.cell + self.gap)

    def cell_at(self, grid, src_factor, dst_factor) -> np.ndarray:
        """The cell of one factor pair, in the bare grid or in the labelled frame render() returns."""
        y, x = self._origin(src_factor, dst_factor)
        n = len(self.factors) * (self.cell + self.gap) + self.gap
        dy, dx = grid.shape[0] - n, grid.shape[1] - n          # the label margins, 0 for the bare grid
        return grid[dy + y:dy + y + self.cell, dx + x:dx + x + self.cell]

    def readout(self) -> dict:
        """The picked cell's centre texel in the last frame: S, D, both factors, blend()'s result and the GPU's."""
        if self._last is None:
            raise ValueError(_("nothing rendered yet: call render() first"))
        v, grid = self._last
        src, dst = self.images(v["src_alpha"])
        k = self.cell // 2
        s, d = src[k, k], quantize(dst[k, k])
        fs, fd = (enums.canonical("blend factor", v[n]) for n in ("pick_src", "pick_dst"))
        return {"S": s, "D": d, "src_factor": fs, "dst_factor": fd, "equation": enums.canonical("blend equation",
                                                                                                   v["equation"]),
                "Bs": factor(fs, s, d, v["constant"]), "Bd": factor(fd, s, d, v["constant"]),
                "blend": blend(s, d, fs, fd, equation=v["equation"], constant=v["constant"]),
                "gpu": self.cell_at(grid, fs, fd)[k, k].copy()}

    def caption(self) -> str:
        """The picked cell's numbers, as HTML: the equation with S, D and the factors filled in."""
        r = self.readout()
        f = lambda a: "(" + ", ".join(f"{x:.3f}" for x in a) + ")"  # noqa: E731
        eq = r["equation"]
        ignored = _("(factors ignored)")
        formula = {"ADD": "B_s·S + B_d·D", "SUBTRACT": "B_s·S − B_d·D", "REVERSE_SUBTRACT": "B_d·D − B_s·S",
                   "MIN": f"min(S, D) {ignored}", "MAX": f"max(S, D) {ignored}"}[eq]
        gpu = ", ".join(str(int(x)) for x in r["gpu"])
        return _("<b>glBlendFunc({src}, {dst})</b>, glBlendEquation({equation}); the cell's centre texel:<br>"
                 "S = {S}, D = {D}<br>B_s = {Bs}, B_d = {Bd}<br>{formula} = {blend} (clamped); "
                 "the GPU stored ({gpu}) / 255").format(src=r["src_factor"], dst=r["dst_factor"], equation=eq,
                                                        S=f(r["S"]), D=f(r["D"]), Bs=f(r["Bs"]), Bd=f(r["Bd"]),
                                                        formula=formula, blend=f(r["blend"]), gpu=gpu)


class BillboardFigure(RendererFigure):
    """Tree billboards over the floor: alpha test, blending, or both; drawing order and depth writes as switches."""

    title = "Billboards: alpha test or blending"
    main = "opacity"

    def __init__(self, size=(512, 512), n=7):
        super().__init__(size)
        self.gs = glass_scene()
        self.camera = self.gs.camera
        self.texture = tree_texture(128)
        self.n = n

    @staticmethod
    def controls() -> list:
        """Alpha test, blending or both; the drawing order; depth writes; the alpha test's threshold."""
        return [controls.choice("mode", list(BILLBOARD_MODES), "blend"),
                controls.choice("order", list(ORDERS), "front to back"),
                controls.toggle("depth_write", True, label="depth writes"),
                controls.slider("threshold", 0.05, 0.95, 0.5, 0.05, label="alpha test threshold"),
                controls.slider("opacity", 0.02, 1.0, 1.0, 0.02, label="tree opacity (material alpha)")]

    @staticmethod
    def disabled(mode="blend", **_values) -> dict:
        """Blending alone has no alpha test, so its threshold changes nothing."""
        return {"threshold": _("blending alone has no alpha test: its threshold is not used")} if mode == "blend" else {}

    @checked
    def render(self, mode="blend", order="front to back", depth_write=True, threshold=0.5, opacity=1.0, camera=None):
        """One frame (uint8): the texture's alpha times opacity is what the alpha test and the blend read."""
        cam = camera or self.gs.camera
        boards = forest(cam, self.texture, self.n, float(opacity))
        draw_billboards(self.renderer, self.gs.opaque[0], boards, cam, self.gs.lights, mode=mode, order=order,
                        threshold=threshold, depth_write=depth_write)
        return self.renderer.read()
