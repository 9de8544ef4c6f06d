"""Chapter 00's exercise checks: the depth-buffer value, the pixel a point lands on, the floor's share of the image."""
from __future__ import annotations

import numpy as np

from .. import meshes, scene, stencil, transforms as T
from ..i18n import _
from . import core
from .core import Mistake


def _depth_mistakes(z):
    z = np.asarray(z, float)
    return (Mistake("missing", _("z_ndc stored as it is: the map to [0, 1] is missing"), z),
            Mistake("missing", _("halved but not shifted"), z / 2),
            Mistake("factor", _("shifted but not halved"), z + 1),
            Mistake("order", _("near and far swapped"), (1 - z) / 2),
            Mistake("wrong", _("shifted by 1/2 after halving, not before"), z / 2 + 1))


@core.contained
def window_depth(window_depth):
    """Exercise 1: window_depth(z_ndc) against the depth buffer under a floor seen from three heights."""
    check = core.Check("window_depth", window_depth)
    hint = _("z_ndc = −1 (near plane) must give 0 and z_ndc = +1 (far plane) 1, along a straight line")
    r = core.renderer((32, 32))
    for height in (1.5, 4.0, 8.0):
        with check.case(_("a floor seen from {height} units up").format(height=height)) as case:
            top = scene.Camera(eye=(0, height, 1e-3), target=(0, 0, 0), up=(0, 0, -1), near=1.0, far=10.0)
            r.clear()
            r.draw([scene.Object(meshes.floor(16.0))], top, [])
            gpu = float(r.target.read_depth()[16, 16])
            clip = top.projection(1.0) @ top.view() @ np.array([0.0, 0.0, 0.0, 1.0])
            z = clip[2] / clip[3]
            mine = float(case.array(case.call(z), "window_depth(z_ndc)", (), hint=_("return one number")))
            if abs(mine - gpu) >= 1e-4:
                case.compare(mine, gpu, atol=1e-4, rtol=0, mistakes=_depth_mistakes(z),
                             came_out=_("for z_ndc = {z:.4f} window_depth gives {mine:.4f}").format(z=z, mine=mine),
                             hint=hint)
    z = np.array([[-1.0, -0.5], [0.25, 1.0]])
    with check.case(_("an array of depths {z}").format(z=core.show(z))) as case:
        mine = case.array(case.call(z), "window_depth(z_ndc)", z.shape,
                          hint=_("numpy arithmetic works on the whole array: return an array of the same shape"))
        case.compare(mine, (z + 1) / 2, atol=1e-9, mistakes=_depth_mistakes(z),
                     came_out=_("window_depth gives {mine}").format(mine=core.show(mine)), hint=hint)
    return check.verdict()


PROBES = ((0.7, 0.3, -0.4), (-0.4, 0.2, 0.3), (-0.6, 1.0, -0.2), (1.0, 0.2, 0.9))


def _pixel_mistakes(point, camera, size):
    w, h = size
    clip = camera.projection(w / h) @ camera.view() @ np.r_[point, 1.0]
    ndc = clip[:3] / clip[3]
    squeezed = camera.projection(h / w) @ camera.view() @ np.r_[point, 1.0]
    sq = squeezed[:3] / squeezed[3]
    row, col = (1 - ndc[1]) / 2 * h, (ndc[0] + 1) / 2 * w
    return (Mistake("missing", _("no divide by w"), (int((1 - clip[1]) / 2 * h), int((clip[0] + 1) / 2 * w))),
            Mistake("sign", _("y not flipped: the rows of a top-down image go down"), (int((ndc[1] + 1) / 2 * h),
                                                                                     int(col))),
            Mistake("order", _("the column first and the row second"), (int(col), int(row))),
            Mistake("order", _("width and height swapped in the aspect ratio"),
                    (int((1 - sq[1]) / 2 * h), int((sq[0] + 1) / 2 * w))))


def _where(rows, cols, r, c) -> str:
    up = _("above") if rows.mean() < r else _("below")
    left = _("left") if cols.mean() < c else _("right")
    return _("the GPU drew the point {up} and to the {left} of your pixel").format(up=up, left=left)


@core.contained
def to_pixel(to_pixel):
    """Exercise 2: to_pixel(point, camera, size) against tiny white cubes drawn at known points, two image sizes."""
    check = core.Check("to_pixel", to_pixel, forbid=(T.to_screen,),
                       forbid_hint=_("chain the view, the projection, the divide by w and the viewport yourself"))
    demo = scene.demo_scene()
    for size, camera in (((96, 64), demo.camera), ((64, 96), scene.Camera.orbit(-40, 35, 6.5, (0, 0.4, 0)))):
        probe = core.renderer(size)
        for point in PROBES:
            label = _("the point {point} in a {w}×{h} image").format(point=point, w=size[0], h=size[1])
            with check.case(label) as case:
                probe.clear((0, 0, 0, 1))
                probe.draw([scene.Object(meshes.cube(0.05), T.translate(*point))], camera, [],
                           state=scene.RenderState(color_override=(1, 1, 1, 1)))
                rows, cols = np.nonzero(probe.read()[..., 0] > 128)
                case.expect(rows.mean(), cols.mean(), rows.min(), rows.max(), cols.min(), cols.max())
                got = case.call(point, camera, size)
                rc = case.array(got, "to_pixel(point, camera, size)", (2,),
                                hint=_("return two numbers, (row, column)"))
                r, c = rc
                inside = rows.min() - 1 <= r <= rows.max() + 1 and cols.min() - 1 <= c <= cols.max() + 1
                if not inside:
                    mine = (int(r), int(c))
                    m = core.recognise(mine, _pixel_mistakes(np.array(point), camera, size))
                    case.fail(m.kind if m else "wrong", detail=m.detail if m else "",
                              came_out=_("you predicted (row, column) = {rc}; {where}").format(
                                  rc=mine, where=_where(rows, cols, r, c)),
                              hint=_("view, projection, divide by w, then the viewport; the image's rows go down "
                                     "while y_ndc goes up"))
    return check.verdict()


def _floor_stencil(demo, size=(384, 384)):
    r = core.renderer(size)
    r.clear((0.1, 0.1, 0.12, 1.0))
    with stencil.state("ALWAYS", 1, zpass="REPLACE"):
        r.draw([demo.floor], demo.camera, demo.lights)
    return np.array(r.target.read_stencil(), copy=True)


@core.contained
def floor_fraction(floor_fraction):
    """Exercise 3: the floor's share of chapter 00's picture, against the floor drawn alone in white."""
    check = core.Check("floor_fraction", floor_fraction, unanswered=_("your answer"))
    demo = scene.demo_scene()
    st = _floor_stencil(demo)
    r = core.renderer((384, 384))
    r.clear((0, 0, 0, 1))
    r.draw([demo.floor], demo.camera, demo.lights, state=scene.RenderState(color_override=(1, 1, 1, 1)))
    coverage = float((r.read()[..., 0] == 255).mean())
    with check.case(_("the floor of chapter 00's picture")) as case:
        case.expect(coverage)
        mine = float(case.array(floor_fraction, "floor_fraction", (), hint=_("one number between 0 and 1")))
        if not 0.0 <= mine <= 1.0:
            case.fail("factor", detail=_("a fraction lies between 0 and 1"),
                      came_out=_("floor_fraction = {value:.6g}").format(value=mine),
                      hint=_("a fraction: the pixels where the stencil is 1, divided by all the pixels"))
        mistakes = (Mistake("complement", _("the part of the image without floor"), float((st == 0).mean())),
                    Mistake("wrong", _("one row of the image only"), float((st[st.shape[0] // 2] == 1).mean())),
                    Mistake("wrong", _("one column of the image only"), float((st[:, st.shape[1] // 2] == 1).mean())),
                    Mistake("factor", _("divided by the width only"), float((st == 1).sum() / st.shape[1])))
        if abs(mine - coverage) >= 1e-9:
            extra = _("close, but rounded: keep the exact fraction") if abs(mine - coverage) < 5e-3 else ""
            m = core.recognise(mine, mistakes, atol=1e-9, rtol=0)
            case.fail(m.kind if m else "wrong", detail=m.detail if m else extra,
                      came_out=_("you found {mine:.4f}").format(mine=mine),
                      hint=_("count the pixels whose stencil is 1 and divide by the number of pixels"))
    return check.verdict()
