"""Chapter 02's exercise checks: a blended pixel predicted, premultiplied over, a multiplicative blend, sorting."""
from __future__ import annotations

import numpy as np

from .. import blending, enums, scene, transforms as T
from ..i18n import N_, _
from . import core
from .core import Mistake

PANES = (N_("green pane"), N_("blue pane"), N_("red pane"))     # blending.glass_scene's names, shown translated
LIBRARY_BLENDS = (blending.blend, blending.gpu_blend, blending.over, blending.factor, blending.reference_grid)
GPU_TOLERANCE = 1.5 / 255


def _over_mistakes(S, D):
    s, d, a, da = S[:3], D[:3], S[3], D[3]
    return (Mistake("order", _("the factors swapped: SRC_ALPHA weighs the source S"), (1 - a) * s + a * d),
            Mistake("missing", _("the destination's term is missing"), a * s),
            Mistake("wrong", _("the destination's alpha used as the factor"), np.clip(da * s + (1 - da) * d, 0, 1)),
            Mistake("missing", _("no factors at all: S + D, clamped"), np.clip(s + d, 0, 1)),
            Mistake("factor", _("alpha applied twice to the source"), a * a * s + (1 - a) * d),
            Mistake("missing", _("the source not weighted by alpha: this is the premultiplied blend"),
                    np.clip(s + (1 - a) * d, 0, 1)))


CASES_1 = (((0.9, 0.3, 0.1, 0.25), (0.2, 0.4, 0.8, 1.0)),       # the task's pixel, worked by hand first
           ((0.3, 0.8, 0.6, 0.7), (0.9, 0.1, 0.2, 0.4)),
           ((1.0, 0.5, 0.0, 0.0), (0.1, 0.6, 0.3, 1.0)),
           ((0.2, 0.1, 0.9, 1.0), (0.7, 0.7, 0.2, 0.5)))


@core.contained
def blend_pixel(predict_blend):
    """Exercise 1: predict_blend(S, D) for glBlendFunc(SRC_ALPHA, ONE_MINUS_SRC_ALPHA), against the GPU."""
    check = core.Check("predict_blend", predict_blend, forbid=LIBRARY_BLENDS,
                       forbid_hint=_("write the blend equation with numbers: B_s·S + B_d·D, channel by channel"))
    for S, D in CASES_1:
        with check.case(_("S = {S} over D = {D}").format(S=S, D=D)) as case:
            gpu = blending.gpu_blend(S, D, "SRC_ALPHA", "ONE_MINUS_SRC_ALPHA")[0, 0, :3]
            mine = case.array(case.call(np.array(S), np.array(D)), "predict_blend(S, D)", (3,),
                              hint=_("return the three numbers R, G, B in 0..1 (not the alpha)"))
            if np.abs(mine - gpu).max() > GPU_TOLERANCE:
                case.compare(mine, gpu, atol=GPU_TOLERANCE, rtol=0, mistakes=_over_mistakes(np.array(S), np.array(D)),
                             came_out=_("you predict {mine}").format(mine=core.show(mine, 3)),
                             hint=_("which of S and D does SRC_ALPHA weigh, and which ONE_MINUS_SRC_ALPHA? The "
                                    "factor is the source's alpha in both"))
    return check.verdict(_("The GPU stores the same colours."))


def _premultiplied_mistakes(s, d):
    a, da = s[..., 3:4], d[..., 3:4]
    return (Mistake("factor", _("the source weighted by alpha again: it is already premultiplied"),
                    np.clip(s * a + (1 - a) * d, 0, 1)),
            Mistake("wrong", _("the destination's alpha used as the factor"), np.clip(s + (1 - da) * d, 0, 1)),
            Mistake("missing", _("the factor (1 − α_src) is missing: S + D"), np.clip(s + d, 0, 1)),
            Mistake("order", _("the factors swapped"), np.clip((1 - a) * s + d, 0, 1)),
            Mistake("missing", _("the alpha channel left out of the blend"),
                    np.concatenate([np.clip(s[..., :3] + (1 - a) * d[..., :3], 0, 1), s[..., 3:]], axis=-1)))


@core.contained
def over_premultiplied(over_premultiplied):
    """Exercise 2: over_premultiplied(src, dst) = glBlendFunc(ONE, ONE_MINUS_SRC_ALPHA) on every channel."""
    check = core.Check("over_premultiplied", over_premultiplied, forbid=LIBRARY_BLENDS,
                       forbid_hint=_("write src + (1 − α_src)·dst with numpy"))
    rng = np.random.default_rng(2)
    cases = [(_("64 random premultiplied colours"), blending.premultiply(rng.random((64, 4))),
              blending.premultiply(rng.random((64, 4)))),
             (_("an 8×8 image of premultiplied colours over a translucent one"),
              blending.premultiply(rng.random((8, 8, 4))), blending.premultiply(rng.random((8, 8, 4)) * [1, 1, 1, .5])),
             (_("an opaque source and an invisible one"), np.array([[0.2, 0.4, 0.6, 1.0], [0.0, 0.0, 0.0, 0.0]]),
              np.array([[0.5, 0.5, 0.5, 1.0], [0.3, 0.2, 0.1, 0.6]]))]
    hint = _("a premultiplied source is already weighted by its alpha; whose alpha weighs the destination?")
    for label, s, d in cases:
        with check.case(label) as case:
            mine = case.array(case.call(s.copy(), d.copy()), "over_premultiplied(src, dst)", s.shape,
                              hint=_("one RGBA colour per input colour: the shape of src"))
            want = blending.blend(s, d, "ONE", "ONE_MINUS_SRC_ALPHA")
            bad = np.abs(mine - want).max(axis=-1) > 1e-9
            if bad.any():
                k = np.unravel_index(int(np.argmax(bad)), bad.shape)
                case.compare(mine, want, atol=1e-9, mistakes=_premultiplied_mistakes(s, d),
                             came_out=_("{n} of {total} colours wrong; src {src} over dst {dst} gives {mine}").format(
                                 n=int(bad.sum()), total=bad.size, src=core.show(s[k], 3), dst=core.show(d[k], 3),
                                 mine=core.show(mine[k], 3)), hint=hint)
    straight = rng.random((64, 4))
    d = blending.premultiply(rng.random((64, 4)))
    with check.case(_("the same RGB as straight alpha with SRC_ALPHA, ONE_MINUS_SRC_ALPHA")) as case:
        mine = case.array(case.call(blending.premultiply(straight), d), "over_premultiplied(src, dst)", (64, 4),
                          hint=_("one RGBA colour per input colour: the shape of src"))
        want = blending.blend(straight, d, "SRC_ALPHA", "ONE_MINUS_SRC_ALPHA")[..., :3]
        case.compare(mine[..., :3], want, atol=1e-9, came_out=_("the RGB differs on {n} of 64 colours").format(
            n=int((np.abs(mine[..., :3] - want).max(axis=-1) > 1e-9).sum())), hint=hint)
    return check.verdict()


def _multiply_mistake(fs, fd):
    """(kind, detail) of a known wrong factor pair for C = S·D, or None."""
    known = {("ONE", "ONE"): ("missing", _("additive: both terms kept at full weight, C = S + D")),
             ("DST_COLOR", "SRC_COLOR"): ("factor", _("the product twice, C = 2·S·D: one term must vanish")),
             ("SRC_COLOR", "DST_COLOR"): ("order", _("each colour squared, S·S + D·D: the factors are swapped")),
             ("DST_COLOR", "ONE"): ("missing", _("the destination kept: C = S·D + D")),
             ("ONE", "SRC_COLOR"): ("missing", _("the source kept: C = S + S·D"))}
    if (fs, fd) in known:
        return known[(fs, fd)]
    if "ALPHA" in fs or "ALPHA" in fd:
        return ("factor", _("an alpha factor: it weighs by alpha, not by colour"))
    return None


def _factor_pair(case, value):
    if isinstance(value, str) or not isinstance(value, (tuple, list)) or len(value) != 2 \
            or not all(isinstance(v, str) for v in value):
        case.fail("shape", came_out=_("multiply_factors is {value}").format(value=core.show(value)),
                  hint=_("two factor names in a tuple, (src_factor, dst_factor), for example (\"ONE\", \"ZERO\")"))
    try:
        return tuple(enums.canonical("blend factor", v) for v in value)
    except ValueError as e:
        case.fail("shape", came_out=str(e)[:200], hint=_("use glBlendFunc's factor names, with or without GL_"))


@core.contained
def multiply(multiply_factors):
    """Exercise 3: a glBlendFunc pair giving C = S·D, tried in numpy and on the GPU on random colours."""
    check = core.Check("multiply_factors", multiply_factors, unanswered=_("two factors"))
    rng = np.random.default_rng(3)
    s3, d3 = blending.quantize(rng.random((8, 8, 4))), blending.quantize(rng.random((8, 8, 4)))
    hint = _("one term must be S times D, the other must vanish; alpha factors weigh by alpha, not by colour")
    for label, on_gpu in ((_("64 random colours, in numpy"), False), (_("the same colours, on the GPU"), True)):
        with check.case(label) as case:
            fs, fd = _factor_pair(case, multiply_factors)
            got = (blending.gpu_blend(s3, d3, fs, fd) if on_gpu else blending.blend(s3, d3, fs, fd))[..., :3]
            want = s3[..., :3] * d3[..., :3]
            if np.abs(got - want).max() > (GPU_TOLERANCE if on_gpu else 1e-9):
                kind, detail = _multiply_mistake(fs, fd) or ("wrong", "")
                case.fail(kind, detail=detail, came_out=_("glBlendFunc({fs}, {fd}) does not give S·D").format(
                    fs=fs, fd=fd), hint=hint)
    return check.verdict()


def _orders(objects, camera):
    def eye_z(o):
        lo, hi = o.mesh.bounds()
        return T.apply(camera.view() @ o.model, (lo + hi) / 2)[2]

    def world_z(o):
        lo, hi = o.mesh.bounds()
        return T.apply(o.model, (lo + hi) / 2)[2]
    near_first = [o.name for o in sorted(objects, key=eye_z, reverse=True)]
    return (Mistake("order", _("front to back: the nearest first"), near_first),
            Mistake("wrong", _("sorted by the world's z, not by the depth in eye space"),
                    [o.name for o in sorted(objects, key=world_z)]),
            Mistake("hardcoded", _("the order as listed"), [o.name for o in objects]))


def _objects(case, got) -> list:
    """The answer as a list of scene objects, or a failure saying that a list of them was expected."""
    if not isinstance(got, (list, tuple)) or not all(isinstance(o, scene.Object) for o in got):
        case.fail("shape", came_out=_("back_to_front returned {value}").format(value=core.show(got)),
                  hint=_("return the objects themselves, in a list"))
    return list(got)


@core.contained
def back_to_front(back_to_front):
    """Exercise 4: back_to_front(objects, camera) from eight cameras, then the glass drawn in that order."""
    check = core.Check("back_to_front", back_to_front,
                       forbid=(blending.sort_objects, blending.eye_depth, blending.order_indices),
                       forbid_hint=_("compute each centre's eye-space depth with camera.view(), obj.model and T.apply"))
    gs = blending.glass_scene(0.5)
    hint = _("measure the depth in eye space (camera.view()); the camera looks down −z, so farther is more negative")
    for az in (0, 90, 180, 270):
        for el in (20, 60):
            cam = scene.Camera.orbit(az, el, 5.0, target=(0, 0.5, 0))
            with check.case(_("camera at azimuth {az}°, elevation {el}°").format(az=az, el=el)) as case:
                mine = [o.name for o in _objects(case, case.call(list(gs.translucent), cam))]
                want = [o.name for o in blending.sort_objects(gs.translucent, cam, "back to front")]
                if mine != want:
                    m = core.recognise(mine, _orders(gs.translucent, cam))
                    case.fail(m.kind if m else "wrong", detail=m.detail if m else "",
                              came_out=_("you give {mine}").format(mine=", ".join(_(name) for name in mine)), hint=hint)
    with check.case(_("the glass scene drawn in your order, against the per-pixel reference")) as case:
        r = core.renderer((128, 128))
        reference = blending.sorted_reference(blending.layers(r, gs))
        order = _objects(case, case.call(list(gs.translucent), gs.camera))
        r.clear(gs.background)
        r.draw(gs.opaque, gs.camera, gs.lights, state=gs.opaque_state)
        r.draw(order, gs.camera, gs.lights, state=blending.translucent_state())
        wrong = int((blending.error_map(r.read(), reference) > 8).sum())
        if wrong:
            case.fail("order", came_out=_("{n} pixels differ from the reference by more than 8/255").format(n=wrong),
                      hint=hint)
    return check.verdict()
