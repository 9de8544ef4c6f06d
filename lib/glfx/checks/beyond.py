"""Chapter 07's exercise checks: the z-fail stencil operations in one pass, the caps a volume needs, the map
coordinates through the light-space matrix, and the biased depth comparison.

The counts are judged on the GPU (the chapter's scene, the eye outside and inside a volume) against the watertight
z-fail counts, which tests/test_volumes.py checks against numpy; the numeric answers against the library's
references, which tests/test_shadowmaps.py checks against the GPU.
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from .. import beyond, scene, shadowmaps, stencil_state, volumes
from ..i18n import _
from . import core
from .core import Mistake

SIZE = (160, 160)
OPS = ("KEEP", "ZERO", "REPLACE", "INCR", "DECR", "INVERT", "INCR_WRAP", "DECR_WRAP")


def _views(sc):
    """(label, camera, light): the chapter's camera with a sun and with a lamp, and the eye inside the sphere's
    shadow volume (InsideFigure's walk, half-way), where z-pass goes wrong."""
    walker = SimpleNamespace(scene=sc, light=sc.lights[0])
    inside = beyond.InsideFigure.walk_camera(walker, 0.5)
    return ((_("the chapter's camera, a sun"), sc.camera, beyond.light_at("directional")),
            (_("the chapter's camera, a lamp"), sc.camera, beyond.light_at("point")),
            (_("the eye inside the sphere's shadow volume"), inside, sc.lights[0]))


def _counts(r, drawer, sc, cam, light, settings, faces=None):
    """The stencil after the stencil pass: the library's own passes (faces None) or one two-sided pass with the
    given (front, back) Faces, over the same depth pass."""
    fr = volumes.draw_frame(r, drawer, sc.everything, beyond.casters_of(sc), cam, light, settings)
    if faces is None:
        return r.target.read_stencil(), fr
    r.target.clear_stencil(0)
    spans = drawer.upload([v.homogeneous(settings.parts).reshape(-1, 4) for v in fr.volumes])
    with stencil_state.two_sided(*faces):
        for v, span in zip(fr.volumes, spans):
            drawer.draw(span, v.model, fr.camera, volumes.STENCIL_STATE.but(cull=None))
    return r.target.read_stencil(), fr


def _faces(case, answer):
    """MY_ZFAIL as two stencil Faces, or a failure saying what shape was expected."""
    how = _("a dict with the keys \"front\" and \"back\", each a pair (op on depth fail, op on depth pass): the last "
            "two arguments of glStencilOpSeparate for that face")
    if not isinstance(answer, dict) or set(answer) != {"front", "back"}:
        case.fail("shape", came_out=_("MY_ZFAIL is {value}").format(value=core.show(answer)), hint=how)
    faces = []
    for side in ("front", "back"):
        ops = answer[side]
        if not isinstance(ops, (tuple, list)) or len(ops) != 2 or not all(isinstance(o, str) for o in ops):
            case.fail("shape", came_out=_("MY_ZFAIL[{side!r}] is {value}").format(side=side, value=core.show(ops)),
                      hint=how)
        names = [o.upper().removeprefix("GL_") for o in ops]
        bad = [o for o in names if o not in OPS]
        if bad:
            case.fail("shape", came_out=_("{op!r} is not a stencil operation").format(op=bad[0]),
                      hint=_("the operations: {ops}").format(ops=", ".join(OPS)))
        faces.append(stencil_state.Face("ALWAYS", 0, 0xFF, "KEEP", *names))
    return faces, {side: (f.zfail, f.zpass) for side, f in zip(("front", "back"), faces)}


def _zfail_diagnosis(ops):
    """What a wrong MY_ZFAIL looks like, read from its operations (never from the expected counts)."""
    (ffail, fpass), (bfail, bpass) = ops["front"], ops["back"]
    inc, dec = ("INCR", "INCR_WRAP"), ("DECR", "DECR_WRAP")
    if fpass != "KEEP" or bpass != "KEEP":
        if ffail == "KEEP" and bfail == "KEEP":
            return "order", _("these count where the depth test passes: z-pass, not z-fail")
        return "wrong", _("z-fail changes the stencil only where the depth test fails")
    if ffail in inc and bfail in dec:
        return "sign", _("INCR and DECR swapped between the faces: every count comes out negated")
    if ffail == bfail:
        return "wrong", _("both faces do the same thing: a ray entering and leaving a volume must cancel")
    if "INCR" in (ffail, bfail) or "DECR" in (ffail, bfail):
        return "wrong", _("the saturating INCR / DECR in one pass: a DECR that comes first is lost at 0")
    return "wrong", ""


@core.contained
def zfail_ops(MY_ZFAIL):
    """Exercise 1: MY_ZFAIL, the z-fail operations of one two-sided pass, judged by the stencil counts it leaves."""
    check = core.Check("MY_ZFAIL", MY_ZFAIL, unanswered=_("the dict of operations"))
    sc = beyond.chapter_scene()
    r = core.renderer(SIZE)
    drawer = volumes.VolumeDrawer(r)
    right = volumes.Settings(method="zfail")
    try:
        for label, cam, light in _views(sc):
            with check.case(label) as case:
                faces, ops = _faces(case, MY_ZFAIL)
                want, _fr = _counts(r, drawer, sc, cam, light, right)
                got, _fr = _counts(r, drawer, sc, cam, light, right, faces)
                case.got(np.bincount(got.ravel(), minlength=256)[:8])
                wrong = got != want
                if wrong.any():
                    kind, detail = _zfail_diagnosis(ops)
                    shadow = (got != 0) != (want != 0)
                    case.fail(kind, detail=detail,
                              came_out=_("{n} pixels hold a wrong count, {s} of them shadowed wrongly").format(
                                  n=int(wrong.sum()), s=int(shadow.sum())),
                              hint=_("z-fail counts the volume faces behind the surface: what must a back face "
                                     "do there, and a front face? In one pass the order of the faces is "
                                     "arbitrary"))
    finally:
        drawer.close()
    return check.verdict()


PARTS = ("sides", "front_cap", "back_cap")


def _parts(case, answer, kind):
    how = _("a tuple of the parts drawn, among {parts}").format(parts=", ".join(map(repr, PARTS)))
    if not isinstance(answer, dict) or kind not in answer:
        case.fail("shape", came_out=_("MY_CAPS is {value}").format(value=core.show(answer)),
                  hint=_("a dict {{\"lamp\": (...), \"sun\": (...)}}, each {how}").format(how=how))
    parts = answer[kind]
    if isinstance(parts, str) or not isinstance(parts, (tuple, list, set, frozenset)):
        case.fail("shape", came_out=_("MY_CAPS[{kind!r}] is {value}").format(kind=kind, value=core.show(parts)),
                  hint=how)
    unknown = [p for p in parts if p not in PARTS]
    if unknown:
        case.fail("shape", came_out=_("{part!r} is not a part of a volume").format(part=unknown[0]), hint=how)
    return set(parts)


@core.contained
def caps(MY_CAPS):
    """Exercise 2: MY_CAPS, the parts z-fail must draw for a lamp and for a sun (one part each: half the points)."""
    check = core.Check("MY_CAPS", MY_CAPS, parts=(_("lamp"), _("sun")), unanswered=_("the dict of parts"))
    sc = beyond.chapter_scene()
    r = core.renderer(SIZE)
    drawer = volumes.VolumeDrawer(r)
    try:
        for kind, part in (("lamp", _("lamp")), ("sun", _("sun"))):
            light = beyond.light_at("point" if kind == "lamp" else "directional")
            for label, cam in ((_("the chapter's camera"), sc.camera),
                               (_("a camera low over the floor"), scene.Camera.orbit(-20, 8, 7.0,
                                                                                     target=(0.0, 0.6, 0.0)))):
                with check.case(_("{kind}, {view}").format(kind=part, view=label), part=part) as case:
                    parts = _parts(case, MY_CAPS, kind)
                    case.got(sorted(parts))
                    if "sides" not in parts:
                        case.fail("missing", detail=_("no sides"), came_out=_("the volume is drawn without its "
                                                                                "sides"),
                                  hint=_("the sides, swept from the silhouette, are the volume's walls"))
                    s = volumes.Settings(method="zfail", front_cap="front_cap" in parts,
                                         back_cap="back_cap" in parts)
                    want, _fr = _counts(r, drawer, sc, cam, light, volumes.Settings(method="zfail"))
                    got, _fr = _counts(r, drawer, sc, cam, light, s)
                    wrong = int((got != want).sum())
                    if wrong:
                        case.fail("missing", detail=_("a cap left out: the volume is open"),
                                  came_out=_("{n} pixels counted wrong: the counts leak through a hole").format(
                                      n=wrong),
                                  hint=_("z-fail counts the faces behind the surface, out to the volume's far end: "
                                         "which parts close it there, and at the caster?"))
    finally:
        drawer.close()
    return check.verdict()


def _light_views():
    sc = beyond.chapter_scene()
    centre, radius = shadowmaps.bounds(sc.everything)
    return [(_("a sun (orthographic box)"), shadowmaps.light_view(beyond.light_at("directional").vector, centre,
                                                                  radius)),
            (_("a lamp (perspective frustum)"), shadowmaps.light_view(beyond.light_at("point").vector, centre,
                                                                      radius)),
            (_("a low sun from the other side"), shadowmaps.light_view(beyond.light_at("directional", 160.0,
                                                                                       25.0).vector, centre,
                                                                       radius))]


def _map_mistakes(points, V, P):
    h = lambda M: np.c_[points, np.ones(len(points))] @ np.asarray(M, float).T    # noqa: E731
    div = lambda q: q[:, :3] / q[:, 3:4]                                           # noqa: E731
    return (Mistake("order", _("V @ P: the projection applied first, then the view"), div(h(V @ P)) * 0.5 + 0.5),
            Mistake("order", _("the points multiplied as rows, p @ S, which is Sᵀ p"),
                    (lambda q: q[:, :3] / q[:, 3:4] * 0.5 + 0.5)(np.c_[points, np.ones(len(points))] @ (P @ V))),
            Mistake("missing", _("no division by w"), h(P @ V)[:, :3] * 0.5 + 0.5),
            Mistake("missing", _("left in [-1, 1]: the 0.5 scale and offset to [0, 1] are missing"), div(h(P @ V))),
            Mistake("missing", _("the projection left out"), div(h(V)) * 0.5 + 0.5),
            Mistake("missing", _("the view left out"), div(h(P)) * 0.5 + 0.5))


@core.contained
def map_coordinates(my_map_coordinates):
    """Exercise 3: my_map_coordinates(points, view_matrix, proj_matrix), (u, v, depth) in [0, 1], written out."""
    check = core.Check("my_map_coordinates", my_map_coordinates,
                       forbid=(shadowmaps.map_coordinates, shadowmaps.light_space_matrix),
                       forbid_hint=_("write S x with numpy from the two matrices, then the division and the "
                                     "mapping to [0, 1]"))
    rng = np.random.default_rng(7)
    hint = _("which matrix meets the point first? After it: divide by w, then map [-1, 1] to [0, 1]")
    for label, view in _light_views():
        pts = rng.uniform(-2.5, 2.5, size=(30, 3)) * [1, 0.5, 1] + [0, 1.0, 0]
        V, P = np.array(view.view_matrix), np.array(view.proj_matrix)
        with check.case(label) as case:
            want = shadowmaps.map_coordinates(pts, P @ V)
            mine = case.array(case.call(pts.copy(), V.copy(), P.copy()), "my_map_coordinates(...)", pts.shape,
                              hint=_("one (u, v, depth) per point: an (N, 3) array"))
            off = np.linalg.norm(mine - want, axis=1)
            k = int(off.argmax())
            inside = np.all((mine >= 0) & (mine <= 1), axis=1).mean()
            case.compare(mine, want, atol=1e-7, rtol=1e-7, mistakes=_map_mistakes(pts, V, P),
                         came_out=_("the point {p} goes to {mine}; {share:.0%} of the points land in [0, 1]³").format(
                             p=core.show(pts[k], 3), mine=core.show(mine[k], 4), share=inside), hint=hint)
    return check.verdict()


def _lit_mistakes(z, stored, tan, res, c, s):
    b = (c + s * tan) / res
    return (Mistake("sign", _("the bias added to the fragment's depth: the wrong sign"), z + b <= stored),
            Mistake("order", _("the comparison reversed"), z - b >= stored),
            Mistake("factor", _("the bias left in texels, not divided by the resolution"), z - (c + s * tan) <= stored),
            Mistake("missing", _("the slope-scaled part left out"), z - c / res <= stored),
            Mistake("missing", _("the constant part left out"), z - s * tan / res <= stored),
            Mistake("missing", _("no bias at all"), z <= stored))


@core.contained
def lit(my_lit):
    """Exercise 4: my_lit(z, stored, tan_theta, resolution, constant, slope), the biased comparison, written out."""
    check = core.Check("my_lit", my_lit, forbid=(shadowmaps.compare_reference,),
                       forbid_hint=_("write the comparison with numpy: z, the bias in depth units, the stored depth"))
    rng = np.random.default_rng(11)
    hint = _("a fragment is lit when it is at most the bias behind the stored depth; c and s are in texels of "
             "depth, z and the map are not")
    for res, c, s in ((512, 1.0, 1.0), (64, 2.0, 0.0), (1024, 0.5, 3.0)):
        n = 400
        stored = rng.uniform(0.2, 0.9, n)
        tan = rng.uniform(0.0, 3.0, n)
        z = stored + rng.uniform(-6.0, 6.0, n) / res           # within a few texels of depth of the stored one
        with check.case(_("a {res}-texel map, bias {c} + {s} tan θ texels").format(res=res, c=c, s=s)) as case:
            want = z - (c + s * tan) / res <= stored
            mine = case.call(z.copy(), stored.copy(), tan.copy(), res, c, s)
            m = np.asarray(mine)
            if m.shape != want.shape or m.dtype.kind not in "bi":
                case.fail("shape", came_out=_("my_lit(...) is {value}").format(value=core.show(mine)),
                          hint=_("one True (lit) or False per fragment: a boolean array of z's shape"))
            m = case.got(m.astype(bool))
            case.expect(want)
            if not np.array_equal(m, want):
                hit = core.recognise(m, _lit_mistakes(z, stored, tan, res, c, s))
                wrong = int((m != want).sum())
                case.fail(hit.kind if hit else "wrong", detail=hit.detail if hit else "",
                          came_out=_("{n} of {total} fragments judged wrong; {dark} shadowed that should be "
                                     "lit").format(n=wrong, total=n, dark=int((want & ~m).sum())), hint=hint)
    return check.verdict()
