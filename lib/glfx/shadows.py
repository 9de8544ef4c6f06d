"""Planar projected shadows ("ombres portées"): the object drawn a second time, flattened onto the floor.

The slide's idea: a cast shadow is the trace of the object through a projection. Draw every object twice, once
as itself and once through a matrix that squashes it onto the plane along the light's rays, in a dark flat
colour blended over the floor. This module holds the matrix (``shadow_matrix``), the shadow pass with each of
its tricks as a switch (``switches.Switches``, ``draw_shadows``, ``draw_frame``), and CPU references that predict
which pixels the shadow covers (``predict_footprint``, ``rasterize``) so the GPU can be checked against them.

Conventions: a plane is ``(a, b, c, d)`` for ``ax + by + cz + d = 0``; its normal (a, b, c) points to the
front, the side where the objects and the camera are. A light is ``L = (x, y, z, w)`` as OpenGL's GL_POSITION
(the Red Book, Kilgard's dinoshade.c): ``w = 1`` a point light at (x, y, z); ``w = 0`` a directional light lying in
direction (x, y, z) from the scene, its rays travelling along ``D = -(x, y, z)``. The slide writes the ray through a
point S as S + alpha*D: D = -L for a directional light, D = S - L for a point light.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from . import images, meshes, scene, stencil_state, transforms as T, controls as V
from .figures import RendererFigure
from .i18n import N_, _
from .switches import STYLES, ZFIGHT_FIXES, Switches

_EPS = 1e-9


# ---------------------------------------------------------------------------------------------------------------
# Checking input
# ---------------------------------------------------------------------------------------------------------------
def level(plane, light) -> bool:
    """Is n . L zero (relative test): a sun's rays parallel to the plane, or a point light lying on it? No shadow then."""
    n, L = T.check_plane(plane), T.check_light(light)
    return abs(float(n @ L)) <= _EPS * np.linalg.norm(n) * np.linalg.norm(L)


def check_projectable(plane, light) -> None:
    """The figures' check: ValueError, as shadow_matrix gives it, when the light is level with the plane (a sun's
    rays parallel to it, elevation 0, or a point light lying on it): no projection exists, no shadow to draw."""
    light = light.vector if isinstance(light, scene.Light) else light
    _dot(T.check_plane(plane), T.check_light(light))


def _dot(plane, light):
    """n . L, refused when it is zero: the light parallel to the plane (w = 0) or lying on it (w != 0)."""
    nl = float(plane @ light)
    if level(plane, light):
        if light[3] == 0:
            raise ValueError(_("the light's rays {direction} are parallel to the plane {plane}: they never reach "
                               "it, so there is no shadow to project").format(
                direction=light[:3].tolist(), plane=plane.tolist()))
        raise ValueError(_("the point light {position} lies on the plane {plane}: every ray from it grazes the "
                           "plane; move the light off the plane").format(
            position=(light[:3] / light[3]).tolist(), plane=plane.tolist()))
    return nl


# ---------------------------------------------------------------------------------------------------------------
# The matrix
# ---------------------------------------------------------------------------------------------------------------
def slide_matrix(plane, direction) -> np.ndarray:
    """The slide's matrix P, as printed: projection onto ax + by + cz + d = 0 along the rays' direction D, w = n.D.

    With D = -L (L the GL_POSITION w = 0 vector towards the sun), P = -shadow_matrix(plane, L) when the sun is
    in front of the plane: the same projection, but w = n.D < 0 on the lit side.
    """
    a, b, c, d = T.check_plane(plane)
    v = np.asarray(direction, np.float64).reshape(-1)
    if v.shape == (4,) and v[3] == 0:
        v = v[:3]
    if v.shape != (3,):
        raise ValueError(_("the slide's matrix needs a direction (dx, dy, dz), got {direction!r}").format(
            direction=direction))
    dx, dy, dz = T.check_light((*v, 0.0))[:3]
    return np.array([
        [b * dy + c * dz, -b * dx, -c * dx, -d * dx],
        [-a * dy, a * dx + c * dz, -c * dy, -d * dy],
        [-a * dz, -b * dz, a * dx + b * dy, -d * dz],
        [0.0, 0.0, 0.0, a * dx + b * dy + c * dz],
    ])


def raw_shadow_matrix(plane, light) -> np.ndarray:
    """dinoshade's (n.L) I - L n^T: the projection from any light L, unscaled; w < 0 for the lit side when n.L < 0."""
    n, L = T.check_plane(plane), T.check_light(light)
    _dot(n, L)
    return T.planar_projection(n, L)


def unscaled_matrix(plane, light) -> np.ndarray:
    """The matrix with fix_w off, as the slide writes it: its P with D = -L for a sun (w = n.D, < 0 on the lit side);
    dinoshade's unscaled (n.L) I - L n^T for a point light (w = h(L) - h(S), < 0 when the lamp is behind the plane)."""
    m = raw_shadow_matrix(plane, light)
    return -m if T.check_light(light)[3] == 0 else m


def shadow_matrix(plane, light) -> np.ndarray:
    """The 4x4 shadow projection onto the plane (a, b, c, d) from the light (x, y, z, w), scaled so w > 0 on the lit side.

    dinoshade's (n.L) I - L n^T, negated when n.L < 0 (the light behind the plane). The w of a point S through
    it is n.L for a sun (one sign for every point) and h(L) - h(S) for a point light (h: the plane's equation),
    so w > 0 exactly for points below the lamp's level, and w < 0 for points beyond it (above its level).
    """
    n, L = T.check_plane(plane), T.check_light(light)
    nl = _dot(n, L)
    m = T.planar_projection(n, L)
    return m if nl > 0 else -m


def transform_with_w(points, matrix) -> tuple[np.ndarray, np.ndarray]:
    """(projected points (N, 3), their w (N,)): the points through a 4x4 matrix, divided by w."""
    p = np.asarray(points, np.float64).reshape(-1, 3)
    h = np.c_[p, np.ones(len(p))] @ np.asarray(matrix, np.float64).T
    with np.errstate(divide="ignore", invalid="ignore"):
        return h[:, :3] / h[:, 3:4], h[:, 3]


def ray_hits(points, plane, light) -> np.ndarray:
    """Where the light's ray through each point meets the plane: S + alpha*D solved for alpha (the reference)."""
    n, L = T.check_plane(plane), T.check_light(light)
    _dot(n, L)
    S = np.asarray(points, np.float64).reshape(-1, 3)
    D = np.broadcast_to(-L[:3], S.shape) if L[3] == 0 else S - L[:3] / L[3]  # along the rays, away from the light
    h = S @ n[:3] + n[3]
    nd = D @ n[:3]
    if np.any(np.abs(nd) <= _EPS * np.linalg.norm(n[:3]) * np.linalg.norm(D, axis=1)):
        raise ValueError(_("a ray through one of the points runs parallel to the plane (a point level with the light)"))
    alpha = -h / nd
    return S + alpha[:, None] * D


def light_side(plane, light) -> int:
    """+1 if the light shines on the plane's front (the side its normal points to), -1 if from behind."""
    n, L = T.check_plane(plane), T.check_light(light)
    nl = _dot(n, L)
    return 1 if nl * (L[3] or 1.0) > 0 else -1     # a sun: n.L; a point light: h(light) = n.L / w


def lit(points, plane, light) -> np.ndarray:
    """True for points on the lit side, strictly between the light and the plane: those whose shadow w is > 0."""
    _pts, w = transform_with_w(points, shadow_matrix(plane, light))
    return w > 0


def floor_plane(floor: scene.Object) -> np.ndarray:
    """The plane (a, b, c, d) of a flat floor object, normal along its first vertex normal, |(a, b, c)| = 1."""
    m = np.asarray(floor.model, np.float64)
    p = T.apply(m, floor.mesh.positions[:1].astype(np.float64))[0]
    nrm = T.normal_matrix(m) @ floor.mesh.normals[0].astype(np.float64)
    return T.plane(nrm, p)


# ---------------------------------------------------------------------------------------------------------------
# The shadow pass, every trick a switch (dinoshade-style)
# ---------------------------------------------------------------------------------------------------------------
#: Everything off: the naive shadow of the first slide, with all its artefacts.
NAIVE = Switches(fix_w=False, zfight="none", stencil=False, stencil_once=False, skip_behind=False, cull_back=False)


def shadow_extra(plane, light, switches: Switches | None = None) -> np.ndarray:
    """The extra matrix of the shadow pass: the projection, raised along the normal when zfight = "raise"."""
    s = switches or Switches()
    n = T.check_plane(plane)
    m = shadow_matrix(n, light) if s.fix_w else unscaled_matrix(n, light)
    if s.zfight == "raise" and s.lift:
        m = T.translate(s.lift * n[:3] / np.linalg.norm(n[:3])) @ m
    return m


def shadows_drawn(plane, light, switches: Switches | None = None) -> bool:
    """Whether the shadow pass runs: switched on, and the light in front of the plane unless skip_behind is off."""
    s = switches or Switches()
    return bool(s.shadows) and (not s.skip_behind or light_side(plane, light) > 0)


def transmittance(color) -> np.ndarray:
    """The light a translucent object of colour (r, g, b, a) lets through: (1 - a) * mix(white, rgb, a)."""
    c = np.asarray(color, np.float64)
    a = c[3]
    return (1 - a) * ((1 - a) + a * c[:3])


def shadow_filter(color, darkness, style="opaque") -> np.ndarray:
    """What the shadow multiplies the floor colour by: 1 - darkness (opaque) or tinted by the object (translucent)."""
    if style not in STYLES:
        raise ValueError(_("unknown shadow style {style!r}; valid: {styles}").format(
            style=style, styles=', '.join(STYLES)))
    if style == "opaque":
        return np.full(3, 1.0 - darkness)
    return (1.0 - darkness) + darkness * transmittance(color)


def shadow_state(switches: Switches | None = None, base: scene.RenderState | None = None,
                 color=(0.0, 0.0, 0.0, 1.0)) -> scene.RenderState:
    """The render state of the shadow pass: flat colour, darkening blend, polygon offset if chosen."""
    s = switches or Switches()
    base = base or scene.RenderState()
    if s.style == "opaque":
        # glBlendFunc(GL_ZERO, GL_SRC_ALPHA): floor * alpha, with alpha = 1 - darkness; keep the frame's alpha
        blend = scene.Blend("ZERO", "SRC_ALPHA", src_alpha="ZERO", dst_alpha="ONE")
        override = (0.0, 0.0, 0.0, 1.0 - s.darkness)
    else:
        # floor * filter, the filter tinted by the object's colour: glBlendFunc(GL_ZERO, GL_SRC_COLOR)
        blend = scene.Blend("ZERO", "SRC_COLOR", src_alpha="ZERO", dst_alpha="ONE")
        override = (*np.clip(shadow_filter(color, s.darkness, "translucent"), 0, 1), 1.0)
    return base.but(blend=blend, color_override=tuple(float(c) for c in override), lighting=False,
                    depth_write=False, cull="BACK" if s.cull_back else None,
                    polygon_offset=s.offset if s.zfight == "offset" else (0.0, 0.0))


def _stencil_for(s: Switches, floor_ref: int):
    if s.stencil and s.stencil_once:
        return stencil_state.state("EQUAL", floor_ref, zpass="INCR")         # 1 -> 2: the pixel is now taken
    if s.stencil:
        return stencil_state.state("EQUAL", floor_ref, zpass="KEEP")
    if s.stencil_once:
        return stencil_state.state("GREATER", floor_ref + 1, zpass="REPLACE")  # any pixel below ref + 1, once
    return stencil_state.disabled()


def draw_shadows(renderer: scene.Renderer, objects, camera: scene.Camera, plane, light,
                 switches: Switches | None = None, *, base: scene.RenderState | None = None,
                 floor_ref: int = 1) -> bool:
    """The shadow pass: the objects drawn again through the shadow matrix, blended over a floor already drawn."""
    s = switches or Switches()
    if not shadows_drawn(plane, light, s):
        return False
    extra = shadow_extra(plane, light, s)
    with _stencil_for(s, floor_ref):
        if s.style == "opaque":
            renderer.draw(objects, camera, (), extra=extra, state=shadow_state(s, base), label=_("shadows"))
        else:
            for obj in objects:  # one draw per object: each has its own tint
                renderer.draw([obj], camera, (), extra=extra, state=shadow_state(s, base, obj.material.color),
                              label=_("shadow of {name}").format(name=obj.name))
    return True


def draw_floor(renderer: scene.Renderer, floor: scene.Object, camera: scene.Camera, lights=(), *,
               base: scene.RenderState | None = None, ref: int = 1) -> None:
    """The floor, writing ref into the stencil where it is seen (glStencilFunc(GL_ALWAYS, 1), GL_REPLACE).

    Seen from below (the eye behind its plane) it is drawn through the mirror across its own plane: the same
    points, the normal turned down, so its underside is lit by what lies below it (a sun above leaves it ambient).
    """
    plane = floor_plane(floor)
    under = T.side_of(plane, camera.eye) < 0
    with stencil_state.state("ALWAYS", ref, zpass="REPLACE"):
        renderer.draw([floor], camera, lights, state=base, extra=T.mirror(plane) if under else None,
                      label=_("floor underside -> stencil 1") if under else _("floor -> stencil 1"))


def _as_light(light) -> scene.Light:
    return light if isinstance(light, scene.Light) else scene.Light(tuple(T.check_light(light)))


def draw_frame(renderer: scene.Renderer, floor: scene.Object, objects, camera: scene.Camera, light,
               switches: Switches | None = None, *, lights=None, plane=None,
               background=(0.78, 0.82, 0.88, 1.0), draw_objects: bool = True, draw_floor_pass: bool = True,
               base: scene.RenderState | None = None) -> dict:
    """A whole shadowed frame: clear, floor into colour and stencil, shadows, objects; returns what was drawn.

    No shadow pass when the eye is below the floor (the shadow lies on the top face, hidden by the floor) or when
    the light is level with it (no projection exists): "why" in the result says which.
    """
    s = switches or Switches()
    light = _as_light(light)
    lights = [light] if lights is None else list(lights)
    plane = floor_plane(floor) if plane is None else T.check_plane(plane)
    renderer.clear(background, stencil=0)
    if draw_floor_pass:
        draw_floor(renderer, floor, camera, lights, base=base)
    why = (_("the eye is below the floor") if T.side_of(plane, camera.eye) < 0 else
           _("the light is level with the floor") if level(plane, light) else None)
    drawn = why is None and draw_shadows(renderer, objects, camera, plane, light, s, base=base)
    if draw_objects:
        renderer.draw(objects, camera, lights, state=base, label=_("objects"))
    return {"shadows": drawn, "plane": plane, "passes": list(renderer.log), "why": why}


def render_frame(renderer, floor, objects, camera, light, switches=None, **kw) -> np.ndarray:
    """draw_frame, then the frame read back as a top-down (H, W, 4) uint8 image."""
    draw_frame(renderer, floor, objects, camera, light, switches, **kw)
    return renderer.read()


def lighting_darkness(plane, light, ambient: float = 0.2, at=None) -> float:
    """The darkness that matches the lighting: the share cos / (ambient + cos) of the lit floor that is lost.

    The lit floor is (ambient + cos) * base with cos = N.L (L towards the light); the shadowed floor keeps only
    ambient * base. A point light's cos is taken at the floor point ``at`` (required: it varies over the floor).
    """
    n, L = T.check_plane(plane), T.check_light(light)
    if L[3] != 0 and at is None:
        raise ValueError(_("a point light's angle varies over the floor: give at=, the floor point to take it at"))
    to = L[:3] if L[3] == 0 else L[:3] / L[3] - T.vector(at, _("at (a floor point)"), 3)
    nn = n[:3] / np.linalg.norm(n[:3])
    cos = max(0.0, float(nn @ to) / max(float(np.linalg.norm(to)), _EPS))   # N.L, L towards the light
    return cos / (ambient + cos) if ambient + cos > 0 else 0.0


# ---------------------------------------------------------------------------------------------------------------
# CPU references: where the shadow lands on screen
# ---------------------------------------------------------------------------------------------------------------
def world_triangles(objects) -> np.ndarray:
    """Every triangle of the objects in world space, (K, 3, 3)."""
    tris = []
    for obj in objects:
        p = T.apply(obj.model, obj.mesh.positions.astype(np.float64))
        tris.append(p[obj.mesh.indices.astype(np.int64)])
    return np.concatenate(tris) if tris else np.zeros((0, 3, 3))


def shadow_triangles(objects, extra) -> np.ndarray:
    """The objects' triangles through the shadow pass's extra matrix, (K, 3, 3); triangles with w <= 0 dropped."""
    tris = world_triangles(objects)
    p, w = transform_with_w(tris.reshape(-1, 3), extra)
    keep = np.all(w.reshape(-1, 3) > 0, axis=1)
    return p.reshape(-1, 3, 3)[keep]


def rasterize(triangles, size, *, count: bool = False, cull_back: bool = False,
              budget: int = 4_000_000) -> np.ndarray:
    """Pixel centres covered by 2D triangles (K, 3, 2) in top-down pixels: bool (H, W), or coverage counts."""
    w_px, h_px = int(size[0]), int(size[1])
    tri = np.asarray(triangles, np.float64).reshape(-1, 3, 2)
    out = np.zeros(h_px * w_px, np.int32)
    if len(tri):
        e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
        area = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
        if cull_back:  # counter-clockwise on screen (y up) is negative area in y-down pixels: keep those
            area = np.where(area < 0, area, 0.0)
        tri = tri[np.isfinite(area) & (np.abs(area) > 1e-12)]
        area = area[np.isfinite(area) & (np.abs(area) > 1e-12)]
        tri = np.where((area < 0)[:, None, None], tri[:, ::-1], tri)  # one winding for all
        x0 = np.clip(np.ceil(tri[..., 0].min(1) - 0.5), 0, w_px).astype(np.int64)
        x1 = np.clip(np.floor(tri[..., 0].max(1) - 0.5), -1, w_px - 1).astype(np.int64)
        y0 = np.clip(np.ceil(tri[..., 1].min(1) - 0.5), 0, h_px).astype(np.int64)
        y1 = np.clip(np.floor(tri[..., 1].max(1) - 0.5), -1, h_px - 1).astype(np.int64)
        bw, bh = x1 - x0 + 1, y1 - y0 + 1
        ok = (bw > 0) & (bh > 0)
        tri, x0, y0, bw, bh = tri[ok], x0[ok], y0[ok], bw[ok], bh[ok]
        order = np.argsort(bw * bh, kind="stable")
        i = 0
        while i < len(order):
            # a chunk of triangles whose largest box times their number fits the budget
            j = i + 1
            mw, mh = bw[order[i]], bh[order[i]]
            while j < len(order):
                nw, nh = max(mw, bw[order[j]]), max(mh, bh[order[j]])
                if (j - i + 1) * nw * nh > budget:
                    break
                mw, mh, j = nw, nh, j + 1
            idx = order[i:j]
            i = j
            xs = x0[idx, None, None] + np.arange(mw)[None, None, :]
            ys = y0[idx, None, None] + np.arange(mh)[None, :, None]
            inside = (xs < x0[idx, None, None] + bw[idx, None, None]) & (ys < y0[idx, None, None] + bh[idx, None, None])
            px, py = xs + 0.5, ys + 0.5
            t = tri[idx]
            for k in range(3):
                a, b = t[:, k], t[:, (k + 1) % 3]
                ex, ey = (b[:, 0] - a[:, 0])[:, None, None], (b[:, 1] - a[:, 1])[:, None, None]
                e = ex * (py - a[:, 1, None, None]) - ey * (px - a[:, 0, None, None])
                # top-left fill rule (in y-down pixels with this winding): ties belong to one triangle only
                tie = (ey < 0) | ((ey == 0) & (ex > 0))
                inside &= (e > 0) | ((e == 0) & tie)
            lin = (np.broadcast_to(ys, inside.shape)[inside] * w_px + np.broadcast_to(xs, inside.shape)[inside])
            out += np.bincount(lin, minlength=h_px * w_px).astype(np.int32)
    out = out.reshape(h_px, w_px)
    return out if count else out > 0


def screen_triangles(triangles, camera: scene.Camera, size) -> np.ndarray:
    """World triangles (K, 3, 3) as top-down pixel triangles (K, 3, 2); those reaching behind the eye dropped."""
    t = np.asarray(triangles, np.float64).reshape(-1, 3, 3)
    px, w = T.to_screen(t.reshape(-1, 3), camera, size)
    keep = np.all(w.reshape(-1, 3) > camera.near * 1e-3, axis=1)
    return px.reshape(-1, 3, 2)[keep]


def predict_footprint(objects, plane, light, camera: scene.Camera, size, switches: Switches | None = None,
                      *, count: bool = False) -> np.ndarray:
    """The shadow's pixels predicted on the CPU: vertices through the matrix, then rasterised with the camera."""
    s = switches or Switches()
    tris = shadow_triangles(objects, shadow_extra(plane, light, s))
    return rasterize(screen_triangles(tris, camera, size), size, count=count, cull_back=s.cull_back)


def predict_coverage(objects, camera: scene.Camera, size) -> np.ndarray:
    """The pixels objects (a floor) cover on screen, predicted on the CPU, bool (H, W)."""
    return rasterize(screen_triangles(world_triangles(objects), camera, size), size)


def darkened(frame, reference, threshold: int = 8) -> np.ndarray:
    """Pixels of frame darker than reference by more than threshold (out of 255) in any channel: shadow pixels."""
    return images.diff(frame, reference, darker=True) > threshold


def iou(a, b) -> float:
    """Intersection over union of two boolean masks (1.0 when both are empty)."""
    a, b = np.asarray(a, bool), np.asarray(b, bool)
    union = np.logical_or(a, b).sum()
    return 1.0 if union == 0 else float(np.logical_and(a, b).sum() / union)


def count_artefacts(renderer: scene.Renderer, floor: scene.Object, objects, camera: scene.Camera, light,
                    switches: Switches | None = None, *, threshold: int = 8) -> dict:
    """Each shadow artefact counted in pixels: spill off the floor, double blending, holes (z-fight, w < 0), anti-shadows."""
    s = switches or Switches()
    size = renderer.size
    plane = floor_plane(floor)
    img = render_frame(renderer, floor, objects, camera, light, s, draw_objects=False)
    ref = render_frame(renderer, floor, objects, camera, light, s.but(shadows=False), draw_objects=False)
    dk = darkened(img, ref, threshold)
    on_floor = predict_coverage([floor], camera, size)
    front = light_side(plane, light) > 0
    expected = (predict_footprint(objects, plane, light, camera, size, s.but(fix_w=True)) & on_floor
                if front and s.shadows else np.zeros(dk.shape, bool))
    once = np.zeros(dk.shape, bool)
    if s.style == "opaque":
        # darker than floor * (1 - darkness) by more than rounding: blended a second time
        once_value = ref[..., :3].astype(np.float64) * (1.0 - s.darkness)
        once = dk & np.all(img[..., :3] < once_value - 3, axis=-1)
    # the keys are the code's (tests and notebooks index them) and catalogue messages: show them through _()
    return {
        N_("shadow pixels"): int(dk.sum()),
        N_("expected"): int(expected.sum()),
        N_("spill off the floor"): int((dk & ~on_floor).sum()),
        N_("darkened twice"): int(once.sum()),
        N_("holes (z-fight, w<0)"): int((expected & ~dk).sum()),
        N_("anti-shadow"): int(dk.sum()) if not front else 0,
    }


def artefact_table(rows, width: int = 22) -> str:
    """count_artefacts' counts as a printed table: one row per (label, counts), its columns named in the course's
    language (the counts' keys stay the code's)."""
    rows = [(str(label), dict(counts)) for label, counts in rows]
    if not rows:
        return ""
    keys = list(rows[0][1])
    first = max(len(label) for label, _c in rows) + 2
    lines = ["".ljust(first) + "".join(_(k).rjust(width) for k in keys)]
    lines += [label.ljust(first) + "".join(str(c[k]).rjust(width) for k in keys) for label, c in rows]
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------------------------
# The chapter's interactive figure (shared by notebooks/03_shadows.ipynb and bench/bench_shadows.py)
# ---------------------------------------------------------------------------------------------------------------
LIGHT_KINDS = ("directional", "point")


def steered_light(kind: str = "directional", azimuth: float = -30.0, elevation: float = 55.0,
                  distance: float = 4.0, target=(0.0, 0.0, 0.0)) -> scene.Light:
    """A light steered by angles: sunlight coming from (azimuth, elevation), or a point light at that spot."""
    if kind not in LIGHT_KINDS:
        raise ValueError(_("unknown light kind {kind!r}; valid: {light_kinds}").format(
            kind=kind, light_kinds=', '.join(LIGHT_KINDS)))
    pos = T.orbit_eye(azimuth, elevation, distance, target)
    if kind == "directional":
        return scene.Light.directional((pos - np.asarray(target, np.float64)) / distance)   # unit, towards the light
    return scene.Light.point(pos)


def _figure_controls() -> list:
    """Every control a shadow figure can show: the light, the objects' opacity, then one switch per trick."""
    return [
        V.choice("light", list(LIGHT_KINDS), "directional", label=N_("light (positional vs directional)")),
        V.slider("azimuth", -180.0, 180.0, -30.0, 1.0, label=N_("light azimuth")),
        V.slider("elevation", -60.0, 89.0, 35.0, 1.0, label=N_("light elevation (below 0: under the floor)")),
        V.slider("distance", 1.5, 8.0, 4.0, 0.1, label=N_("point light distance")),
        V.toggle("free_darkness", False, label=N_("set the darkness by hand (off: from the lighting)")),
        V.slider("darkness", 0.0, 1.0, 0.5, 0.01),
        V.slider("opacity", 0.1, 1.0, 1.0, 0.05, label=N_("objects' opacity (alpha)")),
        V.choice("style", list(STYLES), "opaque"),
        V.toggle("fix_w", True, label=N_("fix w < 0 (scale the matrix)")),
        V.choice("zfight", list(ZFIGHT_FIXES), "offset", label=N_("against z-fighting")),
        V.slider("factor", -0.01, 0.01, 0.0, 0.0005, label=N_("polygon offset factor")),
        V.slider("units", -3.0, 3.0, -2.0, 0.5, label=N_("polygon offset units")),
        V.slider("lift", 0.0, 0.1, 0.01, 0.001, label=N_("raise by")),
        V.toggle("stencil", True, label=N_("stencil: only on the floor")),
        V.toggle("stencil_once", True, label=N_("stencil: darken once")),
        V.toggle("skip_behind", True, label=N_("no shadow when the light is under the floor")),
        V.toggle("cull_back", False, label=N_("shadow of light-facing triangles only")),
        V.toggle("objects", True, label=N_("draw the objects")),
    ]


#: The chapter's main figure: the light, then every trick a switch. The offset's numbers (factor, units, lift) are
#: the z-fighting figure's, the objects' opacity and the shadow's style the translucency figure's.
FULL = ("light", "azimuth", "elevation", "distance", "free_darkness", "darkness", "fix_w", "zfight", "stencil",
        "stencil_once", "skip_behind", "cull_back", "objects")

#: The chapter's smaller figures, one a pitfall or a rule: the controls shown (``show``), their starting values
#: (``values``), labels (``labels``), values without a control (``fixed``), the title and the main control. Each
#: opens where every control it shows changes the picture (tests/test_controls.py sweeps them).
FIGURES = {
    "w": dict(show=["fix_w"], values={"fix_w": False}, labels={"fix_w": N_("scale the matrix so w > 0")},
              title=N_("w < 0: the fix as a toggle")),
    "translucent": dict(show=["opacity", "style"], values={"opacity": 0.45, "style": "translucent"},
                        title=N_("Opaque or translucent objects: the shadow's rule"), main="opacity"),
    "zfight": dict(show=["zfight", "units", "factor", "lift"], values={"factor": 0.0, "units": 0.0},
                   labels={"zfight": None, "factor": None, "units": None, "lift": None},
                   title=N_("Z-fighting: polygon offset units, then factor"), main="units"),
    "spill": dict(show=["stencil"], values={"stencil": False},
                  fixed={"elevation": 22.0, "azimuth": 60.0}, title=N_("Spill: limit the shadow to the floor")),
    "double": dict(show=["stencil_once", "cull_back"], values={"stencil_once": False, "cull_back": False},
                   labels={"cull_back": N_("light-facing triangles only")},
                   fixed={"elevation": 22.0, "azimuth": 60.0}, title=N_("Double blending")),
    "anti": dict(show=["skip_behind", "elevation"], values={"skip_behind": False, "elevation": -35.0},
                 labels={"skip_behind": N_("skip when the light is below"), "elevation": None},
                 fixed={"light": "point", "distance": 3.0, "free_darkness": True, "darkness": 0.85},
                 title=N_("Anti-shadows: the light under the floor")),
}


def switches_from(values: dict) -> Switches:
    """The Switches the figure's control values stand for (the light, the opacity and "objects" are not switches)."""
    names = set(Switches.names())
    sw = {k: v for k, v in values.items() if k in names}
    if "factor" in values or "units" in values:
        sw["offset"] = (values.get("factor", Switches().offset[0]), values.get("units", Switches().offset[1]))
    return Switches(**sw)


def figure_darkness(demo: scene.DemoScene, light, values: dict) -> float:
    """The shadow's darkness in a figure: the free slider's value, or by default the one the lighting gives
    (lighting_darkness for the floor's ambient, a point light's angle taken on the floor under the objects)."""
    if values.get("free_darkness", False):
        return float(values["darkness"])
    plane = floor_plane(demo.floor)
    centre = np.mean([np.asarray(o.model, np.float64)[:3, 3] for o in demo.objects], axis=0)
    under = centre - T.side_of(plane, centre) * plane[:3]
    return lighting_darkness(plane, light, demo.floor.material.ambient, at=under)


def ignored_controls(values: dict, plane=(0.0, 1.0, 0.0, 0.0)) -> dict:
    """The controls the values make irrelevant, each with the reason (a sentence for the student): the darkness
    slider under the lighting's darkness, the point light's distance for a sun, the offset's numbers unless offset
    is chosen, the lift unless raise is, the style for opaque objects, the anti-shadow guard while the light is
    above the floor (or lights nothing on it), back-face culling while the stencil darkens each pixel once (and a fix
    against z-fighting is on). plane: the floor's (the demo scene's y = 0 by default)."""
    v = {**ShadowFigure.defaults(), **values}
    off = {}
    if not v["free_darkness"]:
        off["darkness"] = _("the darkness comes from the lighting: tick “set the darkness by hand” to move it")
    if v["light"] == "directional":
        off["distance"] = _("a directional light (the sun) is infinitely far: only a point light has a distance")
    if v["zfight"] != "offset":
        off["factor"] = off["units"] = _("polygon offset is not the fix chosen against z-fighting")
    if v["zfight"] != "raise":
        off["lift"] = _("raising the shadow is not the fix chosen against z-fighting")
    if float(v["opacity"]) >= 1.0:
        off["style"] = _("the objects are opaque (opacity 1): both rules give the same shadow")
    light = steered_light(v["light"], v["azimuth"], v["elevation"], v["distance"])
    if level(plane, light):
        off["skip_behind"] = _("the light is level with the floor: there is no shadow at all")
    elif light_side(plane, light) > 0:
        off["skip_behind"] = _("the light is above the floor: there is no anti-shadow to skip")
    elif not v["free_darkness"]:
        off["skip_behind"] = _("a light under the floor lights nothing on it, so the darkness from the lighting is 0 "
                               "and the anti-shadow darkens nothing: set the darkness by hand to see it")
    if v["stencil_once"] and v["zfight"] != "none":
        # (with z-fighting left in, the back faces give each pixel a second chance at the depth test: culling them
        # changes the holes)
        off["cull_back"] = _("the stencil already darkens each pixel once: culling the back faces only saves work")
    return off


def _why_caption(why) -> str:
    return _("<b>No shadow pass</b>: {why}.").format(why=why) if why else ""


#: Objects drawn see-through (opacity < 1): blended over what is behind them, no depth writes, back faces culled.
SEE_THROUGH = scene.RenderState(blend=scene.Blend("SRC_ALPHA", "ONE_MINUS_SRC_ALPHA"), depth_write=False,
                                cull="BACK")


def with_opacity(objects, opacity: float) -> list:
    """The objects with their material's alpha set to opacity (glass of the same colours)."""
    return [scene.Object(o.mesh, o.model, replace(o.material, color=(*o.material.color[:3], float(opacity))),
                         name=o.name) for o in objects]


class ShadowFigure(RendererFigure):
    """The chapter's figure: a whole shadowed frame, the light steered by sliders, every trick a switch.

    ``show`` keeps only some controls (a pitfall's figure: its fix and that fix's parameters; FULL by default),
    ``values`` changes their starting values, ``labels`` their labels, ``fixed`` sets values without a control; the
    rest keep the defaults. ``shadows.figure(name)`` makes the chapter's smaller figures (FIGURES). A renderer and
    a scene given are borrowed (close() leaves them), the ones the figure makes are its own.
    """

    title = "Chapter 03: planar projected shadows"
    main = "azimuth"

    def __init__(self, size=(512, 512), *, renderer: scene.Renderer | None = None,
                 demo: scene.DemoScene | None = None, show=None, values=None, labels=None, fixed=None, title=None,
                 main=None):
        specs = _figure_controls()
        names = [sp["name"] for sp in specs]
        values, labels, fixed = dict(values or {}), dict(labels or {}), dict(fixed or {})
        for name in [*(show or ()), *values, *labels, *fixed]:
            if name not in names:
                raise ValueError(_("no shadow figure control named {name!r}; controls: {names}").format(
                    name=name, names=', '.join(names)))
        self._base = {**self.defaults(), **fixed}
        shown = list(FULL) if show is None else list(show)
        by_name = {sp["name"]: sp for sp in specs}
        self._specs = [dict(sp, value=values.get(n, sp["value"]), label=labels.get(n, sp["label"]))
                       for n, sp in ((n, by_name[n]) for n in shown)]      # in the order asked for
        if title is not None:
            self.title = title
        if show is not None or main is not None:
            self.main = main        # a pitfall's figure: its first slider, unless told
        super().__init__(size, renderer)
        self.scene = demo or scene.demo_scene()
        self.camera = self.scene.camera

    @staticmethod
    def defaults() -> dict:
        """Every control's default value, by name."""
        return {sp["name"]: sp["value"] for sp in _figure_controls()}

    def controls(self) -> list:
        """The control specs this figure shows."""
        return [dict(sp) for sp in self._specs]

    def render_controls(self) -> list:
        """Every control render() takes (a smaller figure shows only some): the shown ones, then the others."""
        shown = {sp["name"] for sp in self._specs}
        return self.controls() + [sp for sp in _figure_controls() if sp["name"] not in shown]

    @V.checked
    def render(self, camera=None, **values) -> np.ndarray:
        """A whole shadowed frame from the control values (the others from the defaults)."""
        v = {**self._base, **values}
        light = steered_light(v["light"], v["azimuth"], v["elevation"], v["distance"])
        check_projectable(floor_plane(self.scene.floor), light)
        v["darkness"] = figure_darkness(self.scene, light, v)
        opacity = float(v["opacity"])
        if not 0.0 < opacity <= 1.0:
            raise ValueError(_("opacity must be in (0, 1], got {opacity}").format(opacity=opacity))
        sc, cam = self.scene, camera or self.camera
        objects = sc.objects if opacity == 1.0 else with_opacity(sc.objects, opacity)
        self.last = draw_frame(self.renderer, sc.floor, objects, cam, light, switches_from(v),
                               draw_objects=v["objects"] and opacity == 1.0)
        if v["objects"] and opacity < 1.0:
            self.renderer.draw(objects, cam, [light], state=SEE_THROUGH, label=_("objects, see-through"))
        self.last["darkness"] = v["darkness"]
        return self.renderer.read()

    def disabled(self, **values) -> dict:
        """The shown controls that the current values make irrelevant, with the reason (greyed by the viewer)."""
        shown = {sp["name"] for sp in self._specs}
        off = ignored_controls({**self._base, **values}, floor_plane(self.scene.floor))
        return {k: why for k, why in off.items() if k in shown}

    def caption(self) -> str:
        """Why the last frame has no shadow pass, if it has none (eye below the floor, light level with it)."""
        return _why_caption(getattr(self, "last", {}).get("why"))


def figure(name: str, size=(512, 512), *, renderer: scene.Renderer | None = None,
           demo: scene.DemoScene | None = None) -> ShadowFigure:
    """One of the chapter's smaller figures (FIGURES: "w", "translucent", "zfight", "spill", "double", "anti")."""
    if name not in FIGURES:
        raise ValueError(_("no shadow figure named {name!r}; figures: {names}").format(
            name=name, names=', '.join(FIGURES)))
    return ShadowFigure(size, renderer=renderer, demo=demo, **FIGURES[name])


class LightDragFigure(RendererFigure):
    """Drag the picture to move the light: the mouse orbits the light (point or sun) about the floor's centre."""

    title = "Drag to move the light"
    main = "kind"   # the drag moves the light; of the controls, the kind of light changes the picture most

    def __init__(self, size=(512, 512), *, renderer: scene.Renderer | None = None,
                 demo: scene.DemoScene | None = None):
        super().__init__(size, renderer)
        self.scene = demo or scene.demo_scene()
        self.camera = scene.Camera.orbit(-30, 55, 3.0, (0.0, 0.0, 0.0))    # the light's handle, not the view
        self._bulb = meshes.sphere(0.07, 8, 16)

    @staticmethod
    def controls() -> list:
        """The kind of light and the shadow's darkness (from the lighting unless set by hand)."""
        return [V.choice("kind", ["point", "directional"]),
                V.toggle("free_darkness", False, label="set the darkness by hand (off: from the lighting)"),
                V.slider("darkness", 0, 1, 0.5, 0.01)]

    @staticmethod
    def disabled(**values) -> dict:
        """The darkness slider is ignored while the darkness comes from the lighting."""
        return {} if values.get("free_darkness", False) else {"darkness": ignored_controls({})["darkness"]}

    def caption(self) -> str:
        """Why the last frame has no shadow pass, if it has none."""
        return _why_caption(getattr(self, "last", {}).get("why"))

    @V.checked
    def render(self, kind="point", darkness=0.5, free_darkness=False, camera=None) -> np.ndarray:
        """The shadowed frame, seen from the scene's camera, with the light where the dragged handle is."""
        handle = camera or self.camera
        eye = np.asarray(handle.eye) - np.asarray(handle.target)
        dist = float(np.linalg.norm(eye))
        az, el = np.degrees(np.arctan2(eye[0], eye[2])), np.degrees(np.arcsin(eye[1] / dist))
        light = steered_light(kind, az, el, dist)
        sc, r = self.scene, self.renderer
        check_projectable(floor_plane(sc.floor), light)
        k = figure_darkness(sc, light, {"free_darkness": free_darkness, "darkness": darkness})
        self.last = draw_frame(r, sc.floor, sc.objects, sc.camera, light, Switches(darkness=k))
        if kind == "point":
            bulb = scene.Object(self._bulb, T.translate(*light.vector[:3]), scene.Material((1, 0.95, 0.6, 1)))
            r.draw([bulb], sc.camera, (), state=scene.RenderState(lighting=False))
        return r.read()
