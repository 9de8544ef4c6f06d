"""Chapter 03's exercise checks: the sun's ray from a shadow, a point light's shadow without a matrix, a shadowed
pixel predicted, and the stencil state of a shadow pass."""
from __future__ import annotations

import numpy as np

from .. import blending, scene, shadows, stencil, transforms as T
from ..i18n import _
from ..switches import Switches
from . import core
from .core import Mistake

FLOOR = np.array([0.0, 1.0, 0.0, 0.0])
POLES = (((0.0, 1.0, 0.0), (0.8, 0.0, -0.3)), ((0.5, 2.0, 0.5), (-1.5, 0.0, 1.0)),
         ((-1.0, 0.3, 2.0), (-1.0, 0.0, 2.6)), ((2.0, 0.5, -1.0), (2.9, 0.0, -1.4)))


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def _ray_mistakes(tip, shadow):
    tip, shadow = np.asarray(tip, float), np.asarray(shadow, float)
    return (Mistake("sign", _("towards the sun, GL_POSITION's direction, not the way the rays travel"),
                    _unit(tip - shadow)),
            Mistake("factor", _("the ray from the tip to the shadow, not normalised"), shadow - tip),
            Mistake("missing", _("the horizontal part only"), _unit((shadow - tip) * [1, 0, 1])),
            Mistake("wrong", _("the shadow's position taken as a direction"), _unit(shadow)))


@core.contained
def sun_ray(sun_ray):
    """Exercise 1: sun_ray(tip, shadow), the unit direction D of the rays, sent back through the slide's matrix P."""
    check = core.Check("sun_ray", sun_ray)
    hint = _("D points from the tip towards its shadow, and has length 1")
    for tip, shadow in POLES:
        with check.case(_("a pole tip at {tip}, its shadow's tip at {shadow}").format(tip=tip, shadow=shadow)) as case:
            case.expect(_unit(np.subtract(shadow, tip)))
            D = case.array(case.call(tip, shadow), "sun_ray(tip, shadow)", (3,), hint=_("return a 3-vector"))
            m = core.recognise(D, _ray_mistakes(tip, shadow), atol=1e-9)
            if m:
                case.fail(m.kind, detail=m.detail, came_out=_("your D = {D}").format(D=core.show(D, 3)), hint=hint)
            if not np.isclose(np.linalg.norm(D), 1.0):
                case.fail("factor", came_out=_("|D| = {norm:.4f}").format(norm=np.linalg.norm(D)),
                          hint=_("divide the vector by its length"))
            if D[1] >= 0:
                case.fail("sign", came_out=_("your D = {D} goes up").format(D=core.show(D, 3)), hint=hint)
            q = shadows.slide_matrix(FLOOR, D) @ np.r_[tip, 1.0]
            landed = q[:3] / q[3]
            if not np.allclose(landed, shadow, atol=1e-9):
                case.fail("wrong", came_out=_("with your D = {D} the tip lands at {landed}").format(
                    D=core.show(D, 3), landed=core.show(landed, 3)), hint=hint)
    return check.verdict()


SHADOW_MATRICES = (shadows.shadow_matrix, shadows.raw_shadow_matrix, shadows.unscaled_matrix, shadows.slide_matrix,
                   shadows.ray_hits, shadows.transform_with_w, shadows.lit, T.planar_projection)
LAMPS = (((0.1, 1.0, 0.2, 0.3), (0.5, 4.0, -0.2)), ((0.0, 1.0, 0.0, 0.0), (1.0, 3.0, 2.0)),
         ((0.3, 0.8, -0.5, -1.2), (-2.0, 5.0, 1.0)))


def _point_mistakes(P, plane, light):
    n, d = np.asarray(plane[:3], float), float(plane[3])
    Dir = P - np.asarray(light, float)
    return (Mistake("missing", _("d is missing from α"), P - ((P @ n) / (Dir @ n))[:, None] * Dir),
            Mistake("sign", _("α with the wrong sign"), P + ((P @ n + d) / (Dir @ n))[:, None] * Dir),
            Mistake("wrong", _("the ray from the origin, not from the light"),
                    P - ((P @ n + d) / (P @ n))[:, None] * P),
            Mistake("wrong", _("the points dropped straight onto the plane, along its normal"),
                    P - ((P @ n + d) / (n @ n))[:, None] * n))


@core.contained
def point_shadow(point_shadow):
    """Exercise 2: point_shadow(points, plane, light_pos) by solving for alpha, with the library's matrices unavailable."""
    check = core.Check("point_shadow", point_shadow, forbid=SHADOW_MATRICES,
                       forbid_hint=_("the task asks for α solved by hand: n·(P + α·D) + d = 0, no matrix"))
    rng = np.random.default_rng(3)
    hint = _("the ray starts at the light and goes through the point; solve n·(P + α·D) + d = 0 for α")
    for plane, lamp in LAMPS:
        pts = rng.uniform(-1, 1, size=(40, 3)) + [0, 1.5, 0]
        want, w = shadows.transform_with_w(pts, shadows.shadow_matrix(plane, (*lamp, 1.0)))
        label = _("the plane {plane} and a lamp at {lamp}").format(plane=plane, lamp=lamp)
        with check.case(label) as case:
            mine = case.array(case.call(pts.copy(), np.array(plane), np.array(lamp)), "point_shadow(...)",
                              pts.shape, hint=_("one shadow point per point: an (N, 3) array"))
            off = np.linalg.norm(mine - want, axis=1)
            if off.max() >= 1e-9:
                k = int(off.argmax())
                n, d = np.asarray(plane[:3], float), plane[3]
                gap = float(mine[k] @ n + d)
                ray = np.cross(mine[k] - lamp, pts[k] - lamp)
                where = _("{gap:.3g} off the plane").format(gap=gap) if abs(gap) > 1e-9 else \
                    _("on the plane, but not on the ray from the light") if np.linalg.norm(ray) > 1e-9 else \
                    _("on the ray from the light, but not on the plane")
                case.compare(mine, want, atol=1e-9, mistakes=_point_mistakes(pts, plane, lamp),
                             came_out=_("the point {p} goes to {mine}, {where}").format(
                                 p=core.show(pts[k], 3), mine=core.show(mine[k], 3), where=where), hint=hint)
    return check.verdict()


def _shadow_frame(r, demo, light, darkness):
    s = Switches(darkness=darkness)
    return shadows.render_frame(r, demo.floor, demo.objects, demo.camera, light, s, draw_objects=False)


def _shadowed_mistakes(rgb, darkness):
    rgb = np.asarray(rgb, float)
    return (Mistake("complement", _("the darkness and the alpha swapped: dst = SRC_ALPHA keeps α = 1 − darkness"),
                    np.round(rgb * darkness)),
            Mistake("wrong", _("the darkness subtracted, not multiplied"), np.round(rgb - 255 * darkness)),
            Mistake("factor", _("the colour in 0..1, not in 0..255"), rgb / 255 * (1 - darkness)),
            Mistake("factor", _("darkened twice, by α²"), np.round(rgb * (1 - darkness) ** 2)))


@core.contained
def shadowed(predict_shadowed):
    """Exercise 3: predict_shadowed(floor_rgb, darkness) against every shadow pixel the GPU drew, three darknesses."""
    check = core.Check("predict_shadowed", predict_shadowed, forbid=(blending.blend, blending.gpu_blend,
                                                                      shadows.shadow_filter),
                       forbid_hint=_("write C = 0·S + α·D with numpy, α = 1 − darkness"))
    demo = scene.demo_scene()
    light = shadows.steered_light("directional", -30, 55)
    r = core.renderer((256, 256))
    ref = _shadow_frame(r, demo, light, 0.0)
    for darkness in (0.35, 0.7, 0.1):
        with check.case(_("a shadow of darkness {darkness} over the checkered floor").format(darkness=darkness)) as case:
            got = _shadow_frame(r, demo, light, darkness)
            px = shadows.darkened(got, ref, threshold=2)
            floor_rgb = ref[px][:, :3].astype(int)
            mine = case.array(case.call(floor_rgb.copy(), darkness), "predict_shadowed(floor_rgb, darkness)",
                              floor_rgb.shape, hint=_("one RGB per floor colour: the shape of floor_rgb"))
            gpu = got[px][:, :3].astype(float)
            diff = np.abs(mine - gpu).max(axis=-1)
            if diff.max() > 1:
                k = int(diff.argmax())
                case.compare(mine, gpu, atol=1.01, rtol=0, mistakes=_shadowed_mistakes(floor_rgb, darkness),
                             came_out=_("{n} of {total} shadow pixels off by more than 1/255; for the floor colour "
                                        "{floor} you predict {mine}").format(
                                 n=int((diff > 1).sum()), total=diff.size, floor=core.show(floor_rgb[k]),
                                 mine=core.show(mine[k], 4)),
                             hint=_("which fraction of the floor does dst = SRC_ALPHA keep? The framebuffer rounds "
                                    "to whole 0..255 steps"))
    return check.verdict()


SUNS = ((60, 22), (-150, 35))
SHADOW_PASS = scene.RenderState(cull=None, depth_write=False, lighting=False, polygon_offset=(-1.0, -2.0),
                                blend=scene.Blend("ZERO", "SRC_ALPHA"), color_override=(0, 0, 0, 0.5))
BANDS = (0, 1, 2, 3, 4)        # what "the other passes of the frame" left in the stencil, in bands of 8 columns


def _stencil_state(case, value):
    if not isinstance(value, dict):
        case.fail("shape", came_out=_("MY_STENCIL is {value}").format(value=core.show(value)),
                  hint=_("a dict of stencil.state's arguments, e.g. dict(func=\"ALWAYS\", ref=0)"))
    try:
        return stencil.Face(**{k: v for k, v in value.items()})
    except TypeError as e:
        case.fail("shape", came_out=str(e)[:160], hint=_("the keys are stencil.state's arguments: func, ref, mask, "
                                                          "fail, zfail, zpass, writemask"))
    except ValueError as e:
        case.fail("shape", came_out=str(e)[:200], hint=_("the functions and operations are OpenGL's names"))


@core.contained
def stencil_once(MY_STENCIL):
    """Exercise 4: MY_STENCIL for the shadow pass, under two suns, over a stencil where other passes left 1..4."""
    check = core.Check("MY_STENCIL", MY_STENCIL, unanswered=_("the stencil state"))
    demo = scene.demo_scene()
    plane = shadows.floor_plane(demo.floor)
    r = core.renderer((256, 256))
    columns = np.repeat(np.resize(BANDS, r.size[0] // 8 + 1), 8)[:r.size[0]]
    for az, el in SUNS:
        sun = shadows.steered_light("directional", az, el)
        with check.case(_("a sun at azimuth {az}°, elevation {el}°").format(az=az, el=el)) as case:
            face = _stencil_state(case, MY_STENCIL)
            r.clear((0.78, 0.82, 0.88, 1), stencil=0)
            stencil.clear_columns(r.target, columns)
            with stencil.state("ALWAYS", 5, zpass="REPLACE"):
                r.draw([demo.floor], demo.camera, [sun])
            lit, on_floor = r.read(), r.target.read_stencil() == 5
            extra = shadows.shadow_matrix(plane, sun)
            with stencil.state(face.func, face.ref, face.mask, face.fail, face.zfail, face.zpass,
                               writemask=face.writemask):
                r.draw(demo.objects, demo.camera, (), extra=extra, state=SHADOW_PASS)
            img, after = r.read(), r.target.read_stencil()
            r.clear((0, 0, 0, 1))
            with stencil.disabled():
                r.draw(demo.objects, demo.camera, (), extra=extra,
                       state=scene.RenderState(cull=None, lighting=False, color_override=(1, 1, 1, 1)))
            footprint = (r.read()[..., 0] > 127) & on_floor
            dk = shadows.darkened(img, lit)
            twice = dk & np.all(img[..., :3] < lit[..., :3] * 0.5 - 3, axis=-1)
            off = dk & ~on_floor
            if off.any():
                banded = bool(np.any(off & (columns != 0)[None, :]))
                case.fail("wrong", detail=_("the test also passes where other passes left 1 to 4") if banded else "",
                          came_out=_("{n} shadow pixels off the floor").format(n=int(off.sum())),
                          hint=_("the test must pass only where the floor wrote its value 5"))
            if dk.sum() < 0.98 * footprint.sum():
                case.fail("wrong", came_out=_("only {n} of the {total} pixels under the shadow on the floor are "
                                              "darkened").format(n=int(dk.sum()), total=int(footprint.sum())),
                          hint=_("does your test pass where the floor is?"))
            if twice.any():
                case.fail("missing", detail=_("no guard against double blending"),
                          came_out=_("{n} pixels darkened twice").format(n=int(twice.sum())),
                          hint=_("after the first shadow fragment, the stencil must make the next one fail"))
            ends = np.unique(after[dk])
            if np.any(ends != 0):
                case.fail("wrong", came_out=_("darkened pixels end with stencil values {values}").format(
                    values=core.show(ends[:8])), hint=_("the operation of a fragment that passes both tests must "
                                                        "leave 0, the value the next pass reads as \"shadow done\""))
    return check.verdict()
