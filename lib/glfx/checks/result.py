"""Chapter 06's exercise checks: a pixel darkened twice, the stencil guard by hand, the mirrored light, the fog of
a reflection, and the lab itself (the three stencil passes of the final frame, a point each)."""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from .. import blending, fog, reflections, result, scene, stencil, stencil_state, transforms as T
from ..i18n import _
from . import core
from .core import Mistake


def _twice_mistakes(D, a):
    D = np.asarray(D, float)
    return (Mistake("missing", _("one rounding only, after both blends: the framebuffer rounds after each one"),
                    np.round(D * a * a)),
            Mistake("wrong", _("truncated, not rounded"), np.floor(np.floor(D * a) * a)),
            Mistake("missing", _("darkened once only"), np.round(D * a)),
            Mistake("factor", _("the colour left in 0..1"), D / 255 * a * a))


@core.contained
def darkened_twice(darkened_twice):
    """Exercise 1: darkened_twice(D, a) on every 8-bit level for two alphas, then on a pixel of the final scene."""
    check = core.Check("darkened_twice", darkened_twice, forbid=(blending.blend, blending.gpu_blend),
                       forbid_hint=_("write the two blends with numpy: C = α·D, rounded to 8 bits, twice"))
    levels = np.arange(256)
    hint = _("the framebuffer stores 8 bits after *each* blend: round after the first blend, then again")
    for a in (0.45, 0.6):
        with check.case(_("alpha {a} on the 256 levels of a grey floor").format(a=a)) as case:
            ref = np.stack([levels / 255] * 3 + [np.ones(256)], axis=-1)
            for _k in range(2):
                ref = blending.quantize(blending.blend(np.broadcast_to(np.r_[0, 0, 0, a], ref.shape), ref,
                                                       "ZERO", "SRC_ALPHA"))
            want = np.round(ref[:, :3] * 255)
            D = np.stack([levels] * 3, axis=-1)
            mine = case.array(case.call(D.copy(), a), "darkened_twice(D, a)", D.shape,
                              hint=_("one RGB per floor colour: the shape of D"))
            tie = lambda x: np.abs(x - np.floor(x) - 0.5) < 1e-6  # noqa: E731 -- .5 may round either way on a GPU
            clear = ~(tie(levels * a) | tie(np.round(levels * a) * a))
            bad = np.nonzero(np.any(mine != want, axis=-1) & clear)[0]
            if bad.size:
                case.compare(mine[clear], want[clear], mistakes=tuple(
                    Mistake(m.kind, m.detail, m.value[clear]) for m in _twice_mistakes(D, a)),
                    came_out=_("{n} of {total} levels wrong; the level {level} ends at {mine}").format(
                        n=bad.size, total=int(clear.sum()), level=int(bad[0]), mine=core.show(mine[bad[0], 0])),
                    hint=hint)
    with check.case(_("a shadow pixel of the final scene darkened twice on the GPU")) as case:
        r = core.renderer((256, 256))
        sc = result.final_scene()
        lit = result.final_frame(r, sc, shadows=False, shadow_alpha=0.5)
        twice = result.final_frame(r, sc, stencil_once=False, shadow_alpha=0.5)
        visible = (twice.image != lit.image).any(-1)
        y, x = np.argwhere(twice.masks["shadow_twice"] & twice.masks["floor"] & visible)[0]
        mine = case.array(case.call(lit.image[y, x, :3].copy(), 0.5), "darkened_twice(D, a)", (3,))
        if np.abs(mine - twice.image[y, x, :3]).max() > 1:
            case.compare(mine, twice.image[y, x, :3].astype(float), atol=1.01, rtol=0,
                         mistakes=_twice_mistakes(lit.image[y, x, :3], 0.5),
                         came_out=_("the floor colour {floor} becomes {mine}").format(
                             floor=core.show(lit.image[y, x, :3]), mine=core.show(mine)), hint=hint)
    return check.verdict()


GUARD = stencil_state.Face("EQUAL", 1, 0xFF, "KEEP", "KEEP", "INCR")
LIBRARY_STENCIL = (stencil_state.stencil_test, stencil_state.stencil_op, stencil_state.simulate)


def _gpu_guard(start, n):
    """The GPU's answer: n quads over one pixel under EQUAL 1 / INCR, each adding 1/255 of red when drawn."""
    probe = core.renderer((8, 8))
    cam = scene.Camera.orbit(0, 30, 5.0)
    quad = stencil.screen_rect(0, 0, 8, 8, (8, 8), cam)
    add = scene.RenderState(lighting=False, depth_test=False, color_override=(1 / 255, 0, 0, 1),
                            blend=scene.Blend("ONE", "ONE"))
    probe.clear((0, 0, 0, 1), stencil=start)
    drawn, values, red = [], [], 0
    for _k in range(n):
        with stencil_state.state(GUARD.func, GUARD.ref, GUARD.mask, GUARD.fail, GUARD.zfail, GUARD.zpass):
            probe.draw([quad], cam, (), state=add)
        now = int(probe.read()[4, 4, 0])
        drawn.append(now > red)
        values.append(int(probe.target.read_stencil()[4, 4]))
        red = now
    return drawn, values


def _guard_answer(case, answer, n):
    if not isinstance(answer, (tuple, list)) or len(answer) != 2:
        case.fail("shape", came_out=_("guard returned {value}").format(value=core.show(answer)),
                  hint=_("return a pair (drawn, values): two lists of n items"))
    drawn, values = answer
    try:
        drawn, values = [bool(v) for v in drawn], [int(v) for v in values]
    except (TypeError, ValueError):
        case.fail("shape", came_out=_("guard returned {value}").format(value=core.show(answer)),
                  hint=_("drawn is a list of booleans, values a list of integers"))
    if len(drawn) != n or len(values) != n:
        case.fail("shape", came_out=_("guard({n}) returned lists of {a} and {b} items").format(
            n=n, a=len(drawn), b=len(values)), hint=_("one boolean and one stencil value per fragment"))
    case.got([float(v) for v in drawn] + [float(v) for v in values])
    return drawn, values


@core.contained
def guard(guard):
    """Exercise 2: guard(n, start) -> (drawn, values) against the GPU, for three start values and 1, 3, 5 fragments;
    which fragments are drawn and the stencil values are graded apart."""
    part_d, part_v = _("which fragments are drawn"), _("the stencil after each fragment")
    check = core.Check("guard", guard, forbid=LIBRARY_STENCIL, parts=(part_d, part_v),
                       forbid_hint=_("follow the fragments one by one, by hand: the test, then the operation"))
    hint = _("a fragment that fails the test runs the fail operation (KEEP); one that passes runs zpass (INCR)")
    runs = {(start, n): _gpu_guard(start, n) for start in (1, 0, 2) for n in (1, 3, 5)}
    answers = {}
    for part, index in ((part_d, 0), (part_v, 1)):
        for start in (1, 0, 2):
            label = _("{part}, the stencil starting at {start}").format(part=part, start=start)
            with check.case(label, part=part) as case:
                for n in (1, 3, 5):
                    if (start, n) not in answers:
                        answers[(start, n)] = _guard_answer(case, case.call(n, start), n)
                    mine, want = answers[(start, n)][index], runs[(start, n)][index]
                    case.expect(want)
                    if mine != want:
                        case.fail("wrong", came_out=_("for n = {n} you say {mine}").format(n=n, mine=mine),
                                  hint=hint)
    return check.verdict()


LIGHT_FUNCTIONS = (reflections.reflection_matrix, reflections.mirror_points, reflections.transform_plane,
                   reflections.mirrored_lights, T.mirror, (scene.Light, "transformed"))


def _light_mistakes(v, p):
    n2 = p[:3] @ p[:3]
    k = (p[:3] @ v[:3] + p[3] * v[3]) / n2
    return (Mistake("missing", _("d is missing: mirrored across the plane through the origin"),
                    v - 2 * (p[:3] @ v[:3]) / n2 * np.r_[p[:3], 0.0]),
            Mistake("wrong", _("w mirrored too: a light's w stays as it is"), v - 2 * k * p),
            Mistake("missing", _("the normal taken as unit length"), v - 2 * (p[:3] @ v[:3] + p[3] * v[3]) * np.r_[p[:3], 0]),
            Mistake("factor", _("the factor 2 is missing: projected onto the plane, not mirrored"),
                    v - k * np.r_[p[:3], 0.0]))


@core.contained
def mirror_light(mirror_light):
    """Exercise 3: mirror_light(vector, plane) for suns and for point lights, graded apart, across random planes."""
    part_s, part_p = _("directional lights (w = 0)"), _("point lights (w = 1)")
    check = core.Check("mirror_light", mirror_light, forbid=LIGHT_FUNCTIONS, parts=(part_s, part_p),
                       forbid_hint=_("use v' = v − 2(π·v)/|n|²·(a, b, c, 0) with numpy"))
    rng = np.random.default_rng(6)
    planes = [np.array([0.0, 1.0, 0.0, 0.0]), np.array([0.0, 2.0, 0.0, -1.0])] + \
        [np.r_[rng.normal(size=3), rng.normal()] for _k in range(10)]
    hint = _("a direction (w = 0) does not feel d; a point (w = 1) does")
    for part, w in ((part_s, 0.0), (part_p, 1.0)):
        with check.case(_("{kind}, 12 planes").format(kind=part), part=part) as case:
            for plane in planes:
                light = np.r_[rng.normal(size=3), w]
                mine = case.array(case.call(light.copy(), plane.copy()), "mirror_light(vector, plane)", (4,),
                                  hint=_("a 4-vector (x, y, z, w)"))
                want = reflections.reflection_matrix(plane) @ light
                if not np.allclose(mine, want):
                    case.compare(mine, want, atol=1e-8, rtol=1e-8, mistakes=_light_mistakes(light, plane),
                                 came_out=_("the light {light} in the plane {plane} becomes {mine}").format(
                                     light=core.show(light, 3), plane=core.show(plane, 3), mine=core.show(mine, 3)),
                                 hint=hint)
    return check.verdict()


def _fog_mistakes(eye, point, density):
    eye, point = np.asarray(eye, float), np.asarray(point, float)
    image = point * [1, -1, 1]
    path = np.linalg.norm(image - eye)
    X = eye + eye[1] / (eye[1] - image[1]) * (image - eye)
    return (Mistake("wrong", _("the distance to the point itself, not along the reflected path"),
                    np.exp(-(density * np.linalg.norm(point - eye)) ** 2)),
            Mistake("wrong", _("GL_EXP's factor; the fog slide's mode here is GL_EXP2"), np.exp(-density * path)),
            Mistake("missing", _("only the way down to the floor"), np.exp(-(density * np.linalg.norm(X - eye)) ** 2)),
            Mistake("missing", _("only the eye-plane depth of the mirror image"),
                    np.exp(-(density * abs(eye[2] - image[2])) ** 2)),
            Mistake("missing", _("density is not squared with the distance"), np.exp(-density * path ** 2)))


@core.contained
def reflection_fog(reflection_fog_factor):
    """Exercise 4: reflection_fog_factor(eye, point, density) along camera -> floor -> point, three eyes, two fogs."""
    check = core.Check("reflection_fog_factor", reflection_fog_factor,
                       forbid=(reflections.path_length, reflections.mirror_points, reflections.reflection_matrix,
                               fog.fog_factor, T.mirror),
                       forbid_hint=_("mirror the point by hand, measure the distance, then write EXP2's formula"))
    hint = _("the path to the point's mirror image is as long as the path through the floor")
    eyes = (np.array(result.final_scene().camera.eye), np.array([2.0, 1.0, 3.5]), np.array([-1.0, 4.0, 0.5]))
    for eye in eyes:
        for density in (0.16, 0.4):
            with check.case(_("seen from {eye}, fog density {density}").format(eye=core.show(eye, 3),
                                                                           density=density)) as case:
                for point in (np.array([-1.1, 0.7, 0.2]), np.array([0.9, 0.3, -1.0])):
                    mine = float(case.array(case.call(eye.copy(), point.copy(), density), _("your fog factor"), (),
                                            hint=_("return one number, the factor f")))
                    path = reflections.path_length(eye, (0, 1, 0, 0), point[None])[0]
                    case.expect(path)
                    want = float(fog.fog_factor(path, "exp2", density=density))
                    if not np.isclose(mine, want):
                        case.compare(mine, want, mistakes=_fog_mistakes(eye, point, density),
                                     came_out=_("for the point {point} you give f = {mine:.4f}").format(
                                         point=core.show(point, 3), mine=mine), hint=hint)
    return check.verdict()


# ---------------------------------------------------------------------------------------------------------------
# Exercise 5, the lab: the three stencil passes of the final frame, judged by the picture and the stencil's meaning
# ---------------------------------------------------------------------------------------------------------------

class _Recorded:
    """The renderer the student's lab_frame draws into: it notes the stencil state of each draw, can set another
    one for chosen draws, and keeps the colour and stencil buffers after each draw."""

    def __init__(self, renderer, override=None):
        self._r, self.override = renderer, dict(override or {})
        self.states, self.after = [], []

    def __getattr__(self, name):
        return getattr(self._r, name)

    def draw(self, *args, **kwargs):
        k = len(self.states) + 1
        now = stencil_state.current()
        self.states.append(now)
        if k in self.override:
            stencil_state.apply(True, self.override[k])
        try:
            out = self._r.draw(*args, **kwargs)
        finally:
            if k in self.override:
                stencil_state.apply(now["enabled"], now["front"], now["back"], now["clear"])
        self.after.append((self._r.read().copy(), np.array(self._r.target.read_stencil(), copy=True)))
        return out


def _reference(v: int) -> dict:
    """The slides' three stencil states, for a floor marked with the value v."""
    return {1: stencil_state.Face("ALWAYS", v, zpass="REPLACE"), 2: stencil_state.Face("EQUAL", v),
            4: stencil_state.Face("EQUAL", v, zpass="INCR")}


def _run(case, lab_frame, r, sc, override=None):
    rec = _Recorded(r, override)
    case.call(rec, sc, 5)
    if len(rec.after) != 5:
        case.fail("shape", came_out=_("lab_frame drew {n} passes").format(n=len(rec.after)),
                  hint=_("keep the five passes of the given code; only the three stencil states are yours"))
    return rec


def _lab_scene(light):
    sc = result.final_scene()
    return replace(sc, lights=[light])


def _colour_off(a, b) -> np.ndarray:
    return np.abs(a[..., :3].astype(int) - b[..., :3]).max(axis=-1) > 1


@core.contained
def lab(lab_frame):
    """Exercise 5: lab_frame's three stencil passes, a point each. Each pass is judged on its own (after right
    passes, or after the reference's where yours are wrong), by the picture it leaves and by what the stencil means
    (the floor marked with one value, whichever), under two lights."""
    names = {1: _("step 1 (the floor into the stencil)"), 2: _("step 2 (the reflections)"),
             4: _("step 4 (the shadows)")}
    check = core.Check("lab_frame", lab_frame, parts=tuple(names.values()), points=3.0)
    r = core.renderer((192, 192))
    for az, el in ((result.LIGHT_AZIMUTH, result.LIGHT_ELEVATION), (200.0, 26.0)):
        sc = _lab_scene(result.light_from_angles(az, el))
        where = _("the sun at azimuth {az:.0f}°, elevation {el:.0f}°").format(az=az, el=el)
        label = lambda k: _("{step}, {where}").format(step=names[k], where=where)  # noqa: E731
        runs = {}
        with check.case(label(1), part=names[1]) as case:
            runs["mine"] = _run(case, lab_frame, r, sc)
            runs["ref"] = ref = _run(case, lab_frame, r, sc, _reference(1))
            if _colour_off(ref.after[4][0], result.final_frame(r, sc).image).any():
                runs["broken"] = True
                case.fail("wrong", came_out=_("with the slides' stencil states your lab_frame does not draw the "
                                              "final frame"),
                          hint=_("only the three stencil states are yours: restore the rest of the given code"))
            floor = ref.after[0][1] == 1
            marks = runs["mine"].after[0][1]
            on, off = np.unique(marks[floor]), np.unique(marks[~floor])
            if on.size != 1 or on[0] == 0 or np.any(off != 0):
                nothing = on.size == 1 and on[0] == 0
                case.fail("missing" if nothing else "wrong",
                          detail=_("nothing written: the stencil keeps 0") if nothing else "",
                          came_out=_("after step 1 the stencil holds {on} on the floor and {off} elsewhere").format(
                              on=core.show(on[:6]), off=core.show(off[:6])),
                          hint=_("step 1 must mark every floor pixel with one value, and no other pixel"))
        if "ref" not in runs or runs.get("broken"):
            continue
        ok1 = check.results[-1][1]
        mine, ref = runs["mine"], runs["ref"]
        floor = ref.after[0][1] == 1
        v = int(mine.after[0][1][floor][0]) if ok1 else 1
        with check.case(label(2), part=names[2]) as case:
            run = mine if ok1 else _run(case, lab_frame, r, sc, {1: _reference(1)[1]})
            colour, marks = run.after[1]
            _judge_picture(case, colour, ref.after[1][0], floor,
                           _("step 2 must draw the reflections where step 1 marked the floor, and nowhere else"))
            on = np.unique(marks[floor])
            if on.size != 1 or on[0] != v or np.any(marks[~floor] != 0):
                case.fail("wrong", came_out=_("after step 2 the floor's stencil holds {on}").format(on=core.show(on[:6])),
                          hint=_("step 2 may test the stencil, but must leave the floor's mark as step 1 wrote it: "
                                 "step 4 reads it"))
        ok2 = check.results[-1][1]
        with check.case(label(4), part=names[4]) as case:
            refs = _reference(v)
            fix = {} if ok1 else {1: refs[1]}
            fix.update({} if ok2 else {2: refs[2]})
            run = _run(case, lab_frame, r, sc, fix) if fix else mine
            _judge_picture(case, run.after[3][0], ref.after[3][0], floor,
                           _("step 4 must darken each floor pixel under a shadow once, and nothing off the floor"),
                           darker=True)
    return check.verdict()


def _judge_picture(case, colour, want, floor, hint, darker=False):
    """Fail unless the colour buffer is the reference's: where it differs, off the floor or on it (darker: a shadow
    pass, whose floor pixels can be darkened too often or not at all)."""
    off = _colour_off(colour, want)
    if not off.any():
        return
    spill = int((off & ~floor).sum())
    if darker:
        twice = int((off & floor & (colour[..., :3].astype(int).sum(-1) < want[..., :3].astype(int).sum(-1))).sum())
        missing = int((off & floor).sum()) - twice
        words = [_("the shadow falls off the floor on {n} pixels").format(n=spill) if spill else "",
                 _("{n} floor pixels are darkened more than once").format(n=twice) if twice else "",
                 _("{n} floor pixels miss their shadow").format(n=missing) if missing else ""]
    else:
        words = [_("the reflection spills off the floor on {n} pixels").format(n=spill) if spill else "",
                 _("the reflection is missing or wrong on {n} floor pixels").format(n=int((off & floor).sum()))
                 if (off & floor).any() else ""]
    case.fail("wrong", came_out="; ".join(w for w in words if w), hint=hint)
