"""Chapter 05's exercise checks: the stencil test and the stencil operation written by hand, a mask for odd
counts, and counting hidden fragments."""
from __future__ import annotations

import numpy as np

from .. import enums, meshes, scene, stencil, stencil_state, transforms as T
from ..i18n import N_, _
from . import core
from .core import Mistake

BG = (0.10, 0.10, 0.13, 1.0)
LIBRARY_STENCIL = (stencil_state.stencil_test, stencil_state.stencil_op, stencil_state.simulate)
COMPARE = {"NEVER": lambda r, s: s < 0, "LESS": lambda r, s: r < s, "LEQUAL": lambda r, s: r <= s,
           "GREATER": lambda r, s: r > s, "GEQUAL": lambda r, s: r >= s, "EQUAL": lambda r, s: r == s,
           "NOTEQUAL": lambda r, s: r != s, "ALWAYS": lambda r, s: s >= 0}
TASK_TEST = ("LEQUAL", 6, 0x03)          # exercise 1's worked case: the mask keeps 2 of 6's bits


def _passes(answer):
    return np.asarray(answer).astype(bool) if np.asarray(answer).dtype != object else None


def _test_mistakes(func, ref, mask, stored):
    f = COMPARE[func]
    return (Mistake("missing", _("the mask applied to the reference only"), f(ref & mask, stored)),
            Mistake("missing", _("the mask applied to the stored value only"), f(ref, stored & mask)),
            Mistake("missing", _("no mask at all"), f(ref, stored)),
            Mistake("order", _("the comparison the wrong way round: the reference goes on the left"),
                    f(stored & mask, ref & mask)))


def _bool_array(case, value, what, shape):
    a = np.asarray(value)
    if a.shape != shape or a.dtype == object:
        case.fail("shape", came_out=_("{what} has shape {got}").format(what=what, got=a.shape),
                  hint=_("one True or False per stored value: shape {want}").format(want=shape))
    if a.dtype != bool and not np.all(np.isin(a, (0, 1))):
        case.fail("shape", came_out=_("{what} holds {values}").format(what=what, values=core.show(a)),
                  hint=_("True where the test passes, False elsewhere"))
    case.got(a.astype(float))
    return a.astype(bool)


@core.contained
def stencil_test(my_stencil_test):
    """Exercise 1: my_stencil_test(func, ref, mask, stored), the exercise's case on the GPU, then every function
    (part 1, mask 0xFF) and the mask (part 2, judged against your own unmasked test)."""
    part_f, part_m = _("the eight comparisons"), _("the mask")
    check = core.Check("my_stencil_test", my_stencil_test, forbid=LIBRARY_STENCIL, parts=(part_f, part_m),
                       forbid_hint=_("compare (ref & mask) with (stored & mask) yourself"))
    stored = np.arange(256)
    hint_f = _("LESS passes when the reference is less than the stored value: the reference is on the left")
    for func in stencil_state.FUNCTIONS:
        with check.case(_("{func} with the references 0, 5 and 255, mask 0xFF").format(func=func), part=part_f) as case:
            for ref in (0, 5, 255):
                mine = _bool_array(case, case.call(func, ref, 0xFF, stored.copy()),
                                   "my_stencil_test(...)", stored.shape)
                want = COMPARE[func](ref, stored)
                if not np.array_equal(mine, want):
                    wrong = stored[mine != want]
                    case.compare(mine, want, mistakes=(Mistake("order", _("the comparison the wrong way round"),
                                                               COMPARE[func](stored, ref)),),
                                 came_out=_("reference {ref}: wrong for {n} of the 256 stored values, e.g. {v}").format(
                                     ref=ref, n=wrong.size, v=int(wrong[0])), hint=hint_f)
    hint_m = _("the mask applies to both sides: (ref & mask) func (stored & mask)")
    small = np.arange(8)
    with check.case(_("glStencilFunc(GL_LEQUAL, 6, 0x03) on the stored values 0..7, on the GPU"), part=part_m) as case:
        mine = _bool_array(case, case.call(*TASK_TEST, small.copy()), "my_stencil_test(...)", small.shape)
        gpu = _gpu_columns(*TASK_TEST)
        if not np.array_equal(mine, gpu):
            case.compare(mine, gpu, mistakes=_test_mistakes(*TASK_TEST, small),
                         came_out=_("your test lets through the stored values {mine}").format(
                             mine=core.show(small[mine])), hint=hint_m)
    for func, ref, mask in (("EQUAL", 1, 0x01), ("GREATER", 0x30, 0xF0), ("NOTEQUAL", 0xA5, 0x0F)):
        with check.case(_("glStencilFunc(GL_{func}, {ref:#04x}, {mask:#04x}) on 0..255").format(
                func=func, ref=ref, mask=mask), part=part_m) as case:
            mine = _bool_array(case, case.call(func, ref, mask, stored.copy()), "my_stencil_test(...)", stored.shape)
            own = _bool_array(case, case.call(func, ref & mask, 0xFF, stored & mask), "my_stencil_test(...)",
                              stored.shape)        # your own comparison, the masking done for you
            if not np.array_equal(mine, own):
                case.compare(mine, own, mistakes=_test_mistakes(func, ref, mask, stored),
                             came_out=_("{n} stored values come out differently from your own test on the masked "
                                        "values").format(n=int((mine != own).sum())), hint=hint_m)
    return check.verdict()


def _gpu_columns(func, ref, mask) -> np.ndarray:
    """Which of the stored values 0..7 the GPU's glStencilFunc(func, ref, mask) lets through (eight columns)."""
    r = core.renderer((256, 256))
    cam = stencil.chapter_scene().camera
    r.clear(BG, stencil=0)
    no_colour = scene.RenderState(lighting=False, depth_test=False, color_mask=(False,) * 4)
    for v in range(8):
        with stencil_state.state("ALWAYS", v, zpass="REPLACE"):
            r.draw([stencil.screen_rect(32 * v, 0, 32 * v + 32, 256, r.size, cam)], cam, state=no_colour)
    with stencil_state.state(func, ref, mask):
        r.draw([stencil.screen_rect(0, 0, 256, 256, r.size, cam)], cam,
               state=scene.RenderState(lighting=False, depth_test=False, color_override=(1, 1, 1, 1)))
    return np.array([bool(r.read()[128, 32 * v + 16, 0] > 128) for v in range(8)])


def _op_mistakes(op, v, ref):
    v = v.astype(np.int64)
    known = {"INCR": (Mistake("wrong", _("INCR wraps: only the _WRAP operations wrap, INCR stops at 255"),
                              (v + 1) % 256),),
             "DECR": (Mistake("wrong", _("DECR wraps: only the _WRAP operations wrap, DECR stops at 0"),
                              (v - 1) % 256),),
             "INCR_WRAP": (Mistake("wrong", _("INCR_WRAP clamps: it wraps from 255 to 0"), np.minimum(v + 1, 255)),),
             "DECR_WRAP": (Mistake("wrong", _("DECR_WRAP clamps: it wraps from 0 to 255"), np.maximum(v - 1, 0)),),
             "REPLACE": (Mistake("wrong", _("REPLACE keeps the stored value: it writes the reference"), v),),
             "INVERT": (Mistake("sign", _("INVERT negates: it flips the 8 bits, 255 − v"), (-v) % 256),)}
    return known.get(op, ())


def _stencil_values(case, value, what, shape):
    a = np.asarray(value)
    if a.shape != shape or a.dtype.kind not in "iub":
        if a.dtype.kind == "f" and a.shape == shape and np.all(a == np.round(a)):
            a = a.astype(np.int64)
        else:
            case.fail("shape", came_out=_("{what} has shape {shape} and dtype {dtype}").format(
                what=what, shape=a.shape, dtype=a.dtype), hint=_("return integers 0..255, one per value: shape "
                                                                 "{want}").format(want=shape))
    case.got(a)
    return a.astype(np.int64) & 0xFF


@core.contained
def stencil_op(my_stencil_op):
    """Exercise 2: my_stencil_op(op, value, ref, writemask); the 8 operations (part 1, write mask 0xFF, on int and
    on uint8 buffers) and the write mask (part 2, judged against your own unmasked operation)."""
    part_o, part_w = _("the eight operations"), _("the write mask")
    check = core.Check("my_stencil_op", my_stencil_op, forbid=LIBRARY_STENCIL, parts=(part_o, part_w),
                       forbid_hint=_("write each operation with numpy, then apply the write mask"))
    vals = np.arange(256)
    hint_o = _("INCR and DECR clamp at 255 and 0, the _WRAP ones wrap, INVERT flips the 8 bits, REPLACE writes "
               "the reference")
    for op in stencil_state.OPERATIONS:
        with check.case(_("{op} with the references 0, 1, 200 and 255").format(op=op), part=part_o) as case:
            for ref in (0, 1, 200, 255):
                mine = _stencil_values(case, case.call(op, vals.copy(), ref, 0xFF), "my_stencil_op(...)", vals.shape)
                want = stencil_state.stencil_op(op, vals, ref).astype(np.int64)
                if not np.array_equal(mine, want):
                    bad = np.nonzero(mine != want)[0]
                    case.compare(mine, want, mistakes=_op_mistakes(op, vals, ref),
                                 came_out=_("reference {ref}: wrong for {n} of the 256 values, e.g. stored {stored} "
                                            "becomes {mine}").format(ref=ref, n=bad.size, stored=int(bad[0]),
                                                             mine=int(mine[bad[0]])), hint=hint_o)
    buffer = np.arange(256, dtype=np.uint8)        # what read_stencil() gives: 8-bit integers
    with check.case(_("INCR, DECR, INVERT and DECR_WRAP on a uint8 buffer, as read_stencil() returns it"),
                    part=part_o) as case:
        for op in ("INCR", "DECR", "INVERT", "DECR_WRAP"):
            got = case.call(op, buffer.copy(), 3, 0xFF, error_hint=_(
                "a uint8 array holds 0..255 only, so 256 or −1 do not fit: work on np.asarray(value, np.int64)"))
            mine = _stencil_values(case, got, "my_stencil_op(...)", buffer.shape)
            want = stencil_state.stencil_op(op, buffer, 3).astype(np.int64)
            if not np.array_equal(mine, want):
                bad = np.nonzero(mine != want)[0]
                wrapped = np.asarray(got).dtype == np.uint8
                case.fail("shape" if wrapped else "wrong",
                          detail=_("uint8 arithmetic wraps: 255 + 1 is 0 and 0 − 1 is 255 before any clamp")
                          if wrapped else "",
                          came_out=_("{op}: stored {stored} becomes {mine}; your result has dtype {dtype}").format(
                              op=op, stored=int(bad[0]), mine=int(mine[bad[0]]), dtype=np.asarray(got).dtype),
                          hint=_("work on a wider integer type: np.asarray(value, np.int64), then return values "
                                 "0..255"))
    hint_w = _("the write mask keeps the old bits where it is 0 and takes the new bits where it is 1")
    for wm in (0x0F, 0xA5, 0x00):
        with check.case(_("the write mask {wm:#04x}, every operation").format(wm=wm), part=part_w) as case:
            for op in stencil_state.OPERATIONS:
                mine = _stencil_values(case, case.call(op, vals.copy(), 200, wm), "my_stencil_op(...)", vals.shape)
                full = _stencil_values(case, case.call(op, vals.copy(), 200, 0xFF), "my_stencil_op(...)",
                                       vals.shape)     # your own operation, unmasked
                want = (vals & ~wm) | (full & wm)
                if not np.array_equal(mine, want):
                    bad = np.nonzero(mine != want)[0]
                    case.compare(mine, want, mistakes=(
                        Mistake("missing", _("the write mask ignored"), full),
                        Mistake("missing", _("the old bits dropped: result & writemask alone"), full & wm),
                        Mistake("order", _("the mask the wrong way round"), (vals & wm) | (full & ~wm & 0xFF))),
                        came_out=_("{op}: stored {stored:#04x} becomes {mine:#04x}").format(
                            op=op, stored=int(bad[0]), mine=int(mine[bad[0]])), hint=hint_w)
    return check.verdict()


BARS = [(10, 30, 140, 230), (70, 50, 200, 210), (115, 75, 245, 185)]


def _odd_state(case, func, ref, mask):
    try:
        return stencil_state.Face(func, ref, mask)
    except (TypeError, ValueError) as e:
        case.fail("shape", came_out=str(e)[:200], hint=_("a function name (\"EQUAL\", ...), a reference 0..255 and "
                                                         "a mask"))


@core.contained
def odd_bars(func3, ref3, mask3):
    """Exercise 3: glStencilFunc(func3, ref3, mask3) over the bars pattern (0..3) and over columns of 0..7."""
    check = core.Check("func3, ref3, mask3", (func3, ref3, mask3),
                       unanswered=_("the function, the reference and the mask"))
    r = core.renderer((256, 256))
    cam = stencil.chapter_scene().camera
    full = stencil.screen_rect(0, 0, 256, 256, r.size, cam, material=scene.Material((1, 1, 1, 1)))
    flat = scene.RenderState(lighting=False, depth_test=False)
    hint = _("which bit do 1 and 3 share that 0 and 2 lack? One comparison is enough, on that bit")
    for label, prepare in ((_("the bars pattern, 0 to 3 bars per pixel"), "bars"),
                           (_("eight columns holding 0 to 7"), "columns")):
        with check.case(label) as case:
            face = _odd_state(case, func3, ref3, mask3)
            r.clear(BG, stencil=0)
            if prepare == "bars":
                with stencil_state.state("ALWAYS", 0, zpass="INCR"):
                    r.draw([stencil.screen_rect(*b, r.size, cam) for b in BARS], cam,
                           state=flat.but(color_mask=(False,) * 4))
            else:
                stencil_state.clear_columns(r.target, np.repeat(np.arange(8), 32))
            values = r.target.read_stencil().astype(int)
            with stencil_state.state(face.func, face.ref, face.mask):
                r.draw([full], cam, state=flat)
            drawn = r.read()[..., 0] > 128
            odd = values % 2 == 1
            case.got(drawn.astype(float)[::16, ::16])
            if not np.array_equal(drawn, odd):
                where = sorted(set(values[drawn].tolist()))
                case.fail("wrong", came_out=_("glStencilFunc({func}, {ref}, {mask:#x}) draws where the stencil holds "
                                              "{values}").format(func=face.func, ref=face.ref, mask=face.mask,
                                                                 values=where or _("nothing")), hint=hint)
    return check.verdict()


def _hidden_scene():
    """Three convex objects one behind the other, and a camera looking along their row: up to two hidden
    fragments on a pixel."""
    objs = [scene.Object(meshes.sphere(0.45, 24, 48), T.translate(0.0, 0.5, 1.2), name=N_("sphere")),
            scene.Object(meshes.cube(0.8), T.translate(0.25, 0.5, 0.0) @ T.rotate(30, (0, 1, 0)), name=N_("cube")),
            scene.Object(meshes.sphere(0.7, 24, 48), T.translate(-0.3, 0.6, -1.3), name=N_("big sphere"))]
    return objs, scene.Camera(eye=(0.3, 1.2, 4.5), target=(0.0, 0.5, 0.0), fovy=40)


def _layer_depths(r, objects, camera):
    depth = []
    for o in objects:
        r.clear((0, 0, 0, 1))
        with stencil_state.disabled():
            r.draw([o], camera, (), state=scene.RenderState(cull="BACK", lighting=False))
        depth.append(np.array(r.target.read_depth(), copy=True))
    return depth


def _counts(depths):
    """Per pixel, in drawing order: fragments hidden (lost the depth test), fragments that passed, all fragments."""
    nearest = np.ones(depths[0].shape)
    hidden, passed, total = (np.zeros(depths[0].shape, int) for _k in range(3))
    for d in depths:
        there = d < 1
        total += there
        hidden += there & (d >= nearest)
        passed += there & (d < nearest)
        nearest = np.minimum(nearest, d)
    return hidden, passed, total


@core.contained
def hidden(hidden):
    """Exercise 4: hidden(renderer, objects, camera) for three objects in a row, in three drawing orders."""
    check = core.Check("hidden", hidden)
    r = core.renderer((128, 128))
    objs, cam = _hidden_scene()
    depth = dict(zip((o.name for o in objs), _layer_depths(r, objs, cam)))
    hint = _("fail, zfail and zpass run in different cases: which one is \"passed the stencil test, failed the "
             "depth test\"? And clear the stencil first")
    for order in ((0, 1, 2), (2, 1, 0), (1, 0, 2)):
        drawn = [objs[k] for k in order]
        names = ", ".join(_(o.name) for o in drawn)
        with check.case(_("drawn in the order {names}").format(names=names)) as case:
            want, passed, total = _counts([depth[o.name] for o in drawn])
            case.expect(want.sum(), (want != 0).sum())
            r.clear(BG, stencil=7)          # what an earlier pass left: the answer must clear it
            got = case.call(r, drawn, cam)
            a = np.asarray(got)
            if a.shape != want.shape:
                case.fail("shape", came_out=_("hidden returned shape {got}").format(got=a.shape),
                          hint=_("return the stencil buffer, renderer.target.read_stencil()"))
            mine = case.array(a, "hidden(...)", want.shape).astype(int)
            case.got(mine.sum())
            if not np.array_equal(mine, want):
                mistakes = (Mistake("wrong", _("zpass counts the fragments that passed, not the hidden ones"), passed),
                            Mistake("wrong", _("every fragment counted: the depth test is off"), total),
                            Mistake("missing", _("no count: a hidden fragment marks its pixel, a second one adds "
                                                 "nothing"), np.minimum(want, 1)),
                            Mistake("missing", _("the stencil not cleared: what an earlier pass left is still "
                                                 "there"), 7 + want),
                            Mistake("wrong", _("nothing counted"), 0 * want))
                more = _("more than the hidden fragments") if mine.sum() > want.sum() else \
                    _("fewer than the hidden fragments") if mine.sum() < want.sum() else \
                    _("as many as the hidden fragments, but not on the same pixels")
                case.compare(mine, want, mistakes=mistakes,
                             came_out=_("your buffer adds up to {mine}, {more}, and holds the values {values}").format(
                                 mine=int(mine.sum()), more=more, values=core.show(np.unique(mine)[:6])), hint=hint)
    return check.verdict()
