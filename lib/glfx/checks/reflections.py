"""Chapter 04's exercise checks: the mirror matrix, the front face through a matrix, where a reflection lands, and
the light's path through a mirror."""
from __future__ import annotations

import numpy as np

from .. import meshes, reflections, scene, transforms as T
from ..i18n import _
from . import core
from .core import Mistake

MIRROR_FUNCTIONS = (reflections.reflection_matrix, reflections.mirror_points, reflections.path_length, T.mirror)


def _mirror_mistakes(plane):
    a, b, c, d = plane
    n = np.array([a, b, c])
    nn = n @ n

    def matrix(lin, trans):
        m = np.eye(4)
        m[:3, :3] -= lin
        m[:3, 3] = trans
        return m
    right = matrix(2 * np.outer(n, n) / nn, -2 * d * n / nn)
    return (Mistake("missing", _("the normal taken as unit length: the division by n·n is missing"),
                    matrix(2 * np.outer(n, n), -2 * d * n)),
            Mistake("missing", _("d is missing: the mirror through the origin"), matrix(2 * np.outer(n, n) / nn, 0)),
            Mistake("factor", _("the factor 2 is missing: this projects onto the plane"),
                    matrix(np.outer(n, n) / nn, -d * n / nn)),
            Mistake("sign", _("the translation's sign"), matrix(2 * np.outer(n, n) / nn, 2 * d * n / nn)),
            Mistake("order", _("the matrix transposed: the translation ended in the bottom row"), right.T),
            Mistake("missing", _("d not divided by |n|: only the normal was normalised"),
                    matrix(2 * np.outer(n, n) / nn, -2 * d * n / np.sqrt(nn))))


@core.contained
def mirror_matrix(my_reflection):
    """Exercise 1: my_reflection(plane), the 4x4 mirror, on the floor, on planes off the origin and on random planes."""
    check = core.Check("my_reflection", my_reflection, forbid=MIRROR_FUNCTIONS,
                       forbid_hint=_("build the matrix from p' = p − 2(n·p + d)/(n·n)·n with numpy"))
    rng = np.random.default_rng(4)
    groups = [(_("the floor y = 0"), [np.array([0.0, 1.0, 0.0, 0.0])]),
              (_("the plane 3y − 1.5 = 0 (a normal of length 3)"), [np.array([0.0, 3.0, 0.0, -1.5])]),
              (_("a unit normal off the origin, (0.6, 0, 0.8, 2)"), [np.array([0.6, 0.0, 0.8, 2.0])]),
              (_("20 random planes, none normalised"),
               [np.r_[rng.normal(size=3) * rng.uniform(0.2, 4), rng.normal() * 2] for _k in range(20)])]
    hint = _("is your normal unit length? Did you keep d, and the factor 2?")
    for label, planes in groups:
        with check.case(label) as case:
            for plane in planes:
                mine = case.array(case.call(plane.copy()), "my_reflection(plane)", (4, 4),
                                  hint=_("a 4×4 matrix"))
                want = reflections.reflection_matrix(plane)
                if not core.close(mine, want, atol=1e-9):
                    p = rng.normal(size=3)
                    q = mine @ np.r_[p, 1.0]
                    case.compare(mine, want, atol=1e-9, mistakes=_mirror_mistakes(plane),
                                 came_out=_("for the plane {plane} your matrix sends the point {p} to {q}").format(
                                     plane=core.show(plane, 3), p=core.show(p, 3),
                                     q=core.show(q[:3] / q[3] if q[3] else q, 3)), hint=hint)
    return check.verdict()


FLOOR_MIRROR = reflections.reflection_matrix((0, 1, 0, 0))
FACE_CASES = ((_("no mirror"), np.eye(4)), (_("the floor mirror"), FLOOR_MIRROR),
              (_("two mirrors"), FLOOR_MIRROR @ reflections.reflection_matrix((1, 0, 0, 2))),
              (_("a rotation after a mirror"), T.rotate(40, (1, 2, 3)) @ FLOOR_MIRROR),
              (_("a stretch"), T.scale(2, 3, 4)),
              (_("a point inversion"), T.scale(-1, -1, -1)),
              (_("a mirror after a translation"), reflections.reflection_matrix((0.3, 0.4, 0.5, 1)) @ T.translate(1, 2, 3)),
              (_("a translation after a mirror"), T.translate(0, -5, 0) @ FLOOR_MIRROR),
              (_("three mirrors"), FLOOR_MIRROR @ reflections.reflection_matrix((1, 0, 0, 0))
               @ reflections.reflection_matrix((0.2, 0.3, 1.0, -1.0))),
              (_("a mirror, scaled by 2"), T.scale(2) @ reflections.reflection_matrix((0.6, 0.0, 0.8, 0.0))),
              (_("a squash along y by −0.5"), T.scale(1, -0.5, 1)))


def _face_strategies():
    """What known wrong rules answer in every case of FACE_CASES: (kind, detail, answers)."""
    def rule(f):
        return [f(np.asarray(m, float)) for _l, m in FACE_CASES]
    det = lambda m: np.linalg.det(m[:3, :3])  # noqa: E731
    return ((Mistake("sign", _("the rule reversed: CW where the determinant is positive"),
                     rule(lambda m: "CW" if det(m) > 0 else "CCW"))),
            Mistake("wrong", _("the sign of the y entry, not of the determinant"),
                    rule(lambda m: "CW" if m[1, 1] < 0 else "CCW")),
            Mistake("wrong", _("CW whenever a diagonal entry is negative"),
                    rule(lambda m: "CW" if np.any(np.diag(m)[:3] < 0) else "CCW")),
            Mistake("hardcoded", _("CW for any matrix but the identity"),
                    rule(lambda m: "CCW" if np.allclose(m, np.eye(4)) else "CW")))


@core.contained
def front_face(my_front_face):
    """Exercise 2: my_front_face(matrix) for mirrors, products of mirrors, rotations, stretches and squashes."""
    check = core.Check("my_front_face", my_front_face, forbid=(reflections.front_face_for,),
                       forbid_hint=_("decide from the matrix itself: what does it do to a triangle's orientation?"))
    answers = []
    for label, m in FACE_CASES:
        with check.case(label) as case:
            got = case.call(np.array(m))
            if not isinstance(got, str) or got.strip().upper().removeprefix("GL_") not in ("CW", "CCW"):
                case.fail("shape", came_out=_("my_front_face returned {value}").format(value=core.show(got)),
                          hint=_("return the string \"CCW\" or \"CW\""))
            got = got.strip().upper().removeprefix("GL_")
            case.got(got)
            answers.append(got)
            if got != reflections.front_face_for(m):
                case.fail("wrong", came_out=_("you give {mine!r}").format(mine=got),
                          hint=_("what does each matrix do to the orientation of a triangle? Think of its "
                                 "determinant"))
    if len(answers) == len(FACE_CASES):
        m = next((s for s in _face_strategies() if s.value == answers), None)
        for f in check.failures if m else ():
            f.kind, f.detail = m.kind, m.detail
    return check.verdict()


MARK = np.array([0.8, 0.35, 0.3])
MARK_SIZE = 128


def marker_centre() -> tuple:
    """Where the GPU draws the centre of MARK's reflection in the floor mirror, in a 128x128 image of the scene's
    camera (x right, y down, pixel centres at .5)."""
    sc = reflections.reflection_scene()
    r = core.renderer((MARK_SIZE, MARK_SIZE))
    r.clear((0, 0, 0, 1))
    reflections.draw_reflection(r, [scene.Object(meshes.cube(0.08), T.translate(*MARK))],
                                reflections.Mirror.of(sc.floor), sc.camera, [],
                                state=scene.RenderState(cull="BACK", color_override=(1, 1, 1, 1)))
    ys, xs = np.nonzero(r.read()[..., 0] > 128)
    return float(xs.mean() + 0.5), float(ys.mean() + 0.5)


def _marker_mistakes():
    cam = reflections.reflection_scene().camera

    def px(point, divide=True, flip=True):
        clip = cam.projection(1.0) @ cam.view() @ np.r_[point, 1.0]
        ndc = clip[:3] / clip[3] if divide else clip[:3]
        return np.array([(ndc[0] + 1) * 64, ((1 - ndc[1]) if flip else (ndc[1] + 1)) * 64])
    mirrored = MARK * [1, -1, 1]
    right = px(mirrored)
    return (Mistake("missing", _("the marker itself: the point was not mirrored"), px(MARK)),
            Mistake("sign", _("y not flipped: image rows go down"), px(mirrored, flip=False)),
            Mistake("missing", _("no divide by w"), px(mirrored, divide=False)),
            Mistake("order", _("y first and x second"), right[::-1]),
            Mistake("wrong", _("x mirrored instead of y"), px(MARK * [-1, 1, 1])),
            Mistake("factor", _("the viewport's scale: ndc from −1..1 maps onto 0..128"), (right - 64) * 2 + 64))


@core.contained
def marker_pixel(my_pixel):
    """Exercise 3: the predicted pixel (x, y) of MARK's reflection, against the GPU's drawing of it."""
    check = core.Check("my_pixel", my_pixel, unanswered=_("your prediction"))
    with check.case(_("the marker at {mark}, in the 128×128 image of cam").format(mark=core.show(MARK))) as case:
        mine = case.array(my_pixel, "my_pixel", (2,), hint=_("two numbers, (x, y)"))
        gpu = np.array(marker_centre())
        if np.hypot(*(mine - gpu)) >= 1.0:
            case.compare(mine, gpu, atol=1.0, rtol=0, mistakes=_marker_mistakes(),
                         came_out=_("you predicted {mine}, more than a pixel from where the GPU drew it").format(
                             mine=core.show(mine, 4)),
                         hint=_("mirror the point first, then view, projection, divide by w and the viewport; "
                                "y grows downwards"))
    return check.verdict(_("The GPU drew the reflection there."))


def _mirrors(rng):
    groups = []
    for label, with_d, scale in ((_("10 mirrors through the origin"), False, 1.0),
                                 (_("10 mirrors off the origin (d ≠ 0)"), True, 1.0),
                                 (_("10 mirrors off the origin, normals of length 2 to 5"), True, 3.5)):
        cases = []
        for _k in range(10):
            n = rng.normal(size=3)
            n *= scale / np.linalg.norm(n) if scale != 1.0 else 1.0
            d = rng.normal() * 2 if with_d else 0.0
            plane = np.r_[n, d]
            e, q = rng.normal(size=(2, 3)) * 2
            nn = n @ n
            e = e + (2 * np.sqrt(nn) - (n @ e + d)) * n / nn      # both in front of the mirror
            q = q + (np.sqrt(nn) - (n @ q + d)) * n / nn
            cases.append((e, plane, q))
        groups.append((label, cases))
    return groups


def _x_mistakes(eye, plane, point):
    n, d = plane[:3], plane[3]
    image = point - 2 * (n @ point + d) / (n @ n) * n
    foot = point - (n @ point + d) / (n @ n) * n
    s_e, s_i = n @ eye, n @ image
    no_d = eye + s_e / (s_e - s_i) * (image - eye)
    return (Mistake("wrong", _("X is the foot of the point on the mirror"), foot),
            Mistake("missing", _("d is missing where the line eye → image meets the mirror"), no_d),
            Mistake("wrong", _("X is halfway between the eye and the mirror image"), (eye + image) / 2))


def _answer_pair(case, answer):
    if not isinstance(answer, (tuple, list)) or len(answer) != 2:
        case.fail("shape", came_out=_("my_path returned {value}").format(value=core.show(answer)),
                  hint=_("return a pair (length, X): a number, then a 3-vector"))
    first, second = (np.asarray(v) if not isinstance(v, (int, float)) else np.asarray(float(v)) for v in answer)
    if first.shape == (3,) and second.size == 1:
        case.fail("order", detail=_("X first and the length second"),
                  came_out=_("my_path returned a 3-vector, then a number"), hint=_("return (length, X): the length "
                                                                                  "first, then the point X"))
    if first.size != 1 or second.shape != (3,):
        case.fail("shape", came_out=_("my_path returned arrays of shapes {a} and {b}").format(
            a=first.shape, b=second.shape), hint=_("return (length, X): a number, then a 3-vector"))
    return float(first), second.astype(float)


@core.contained
def light_path(my_path):
    """Exercise 4: my_path(eye, plane, point) -> (length, X); X (on the mirror, angle in = angle out) and the length
    are graded apart, on mirrors through the origin and off it."""
    part_x, part_length = _("the point X"), _("the length")
    check = core.Check("my_path", my_path, forbid=(reflections.path_length,), parts=(part_x, part_length),
                       forbid_hint=_("find X first; the length is then the sum of two distances"))
    rng = np.random.default_rng(8)
    hint_x = _("X lies on the mirror and on the line from the eye to the mirror image of the point")
    for label, cases in _mirrors(rng):
        answers = []
        with check.case(_("{mirrors}: X").format(mirrors=label), part=part_x) as case:
            for e, plane, q in cases:
                n, d = plane[:3], plane[3]
                image = q - 2 * (n @ q + d) / (n @ n) * n
                case.expect(e + (n @ e + d) / ((n @ e + d) - (n @ image + d)) * (image - e))
                length, X = _answer_pair(case, case.call(e.copy(), plane.copy(), q.copy()))
                answers.append(length)
                case.got(X)
                n, d = plane[:3], plane[3]
                u_in, u_out = (X - q) / np.linalg.norm(X - q), (e - X) / np.linalg.norm(e - X)
                on = abs(n @ X + d) < 1e-9 * max(1.0, np.linalg.norm(X)) * np.linalg.norm(n)
                bounce = np.allclose(u_in - 2 * (n @ u_in) / (n @ n) * n, u_out, atol=1e-7)
                if not (on and bounce):
                    m = core.recognise(X, _x_mistakes(e, plane, q), atol=1e-7)
                    case.fail(m.kind if m else "wrong", detail=m.detail if m else "",
                              came_out=(_("your X = {X} is not on the mirror (n·X + d = {s:.3g})") if not on else
                                        _("at your X = {X} the angle in is not the angle out")).format(
                                  X=core.show(X, 3), s=float(n @ X + d)), hint=hint_x)
        with check.case(_("{mirrors}: the length").format(mirrors=label), part=part_length) as case:
            if len(answers) < len(cases):
                answers = [_answer_pair(case, case.call(e.copy(), p.copy(), q.copy()))[0] for e, p, q in cases]
            for (e, plane, q), length in zip(cases, answers):
                case.got(length)
                want = float(reflections.path_length(e, plane, q[None])[0])
                case.expect(want)
                if not np.isclose(length, want, rtol=1e-9):
                    straight = float(np.linalg.norm(q - e))
                    m = Mistake("wrong", _("the straight line from the eye to the point"), straight) \
                        if np.isclose(length, straight) else None
                    case.fail(m.kind if m else "wrong", detail=m.detail if m else "",
                              came_out=_("you give {mine:.6f}").format(mine=length),
                              hint=_("the path goes eye → X → point: two distances, added"))
    return check.verdict()
