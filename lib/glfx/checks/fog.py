"""Chapter 01's exercise checks: GL_EXP2 in numpy, the half-way distance, the radial distance, a fogged pixel."""
from __future__ import annotations

import math

import numpy as np

from .. import fog, meshes, scene, transforms as T
from ..i18n import _
from . import core
from .core import Mistake

TOLERANCE = 1 / 255 + 1e-9          # one step of the 8-bit framebuffer


def _fog_words(mine, want) -> str:
    return _("more fog than the GPU shows (f too small)") if mine < want else \
        _("less fog than the GPU shows (f too large)")


def _exp2_mistakes(z, density):
    z = np.asarray(z, float)
    return (Mistake("missing", _("the square is missing: this is GL_EXP's equation"), np.exp(-density * z)),
            Mistake("missing", _("only z is squared, not the product density·z"), np.exp(-density * z ** 2)),
            Mistake("sign", _("the minus sign of the exponent is missing"), np.clip(np.exp((density * z) ** 2), 0, 1)),
            Mistake("complement", _("1 − f, the share of the fog colour, instead of f"),
                    1 - np.exp(-(density * z) ** 2)),
            Mistake("factor", _("density squared but not z"), np.exp(-(density ** 2) * z)))


@core.contained
def exp2(my_exp2):
    """Exercise 1: my_exp2(z, density) against the GPU's GL_EXP2 fog on a white floor, and at a few distances."""
    check = core.Check("my_exp2", my_exp2, forbid=(fog.fog_factor, fog.fog_image, fog.fogged_color),
                       forbid_hint=_("write e to the power −(density·z)² with numpy (np.exp)"))
    hint = _("EXP2 squares the whole product density·z, then takes e to the power minus that")
    r = core.renderer((96, 96))
    cam = scene.Camera(eye=(0, 1.5, 3), target=(0, 0.3, -10), fovy=60, near=0.1, far=100)
    ground = [scene.Object(meshes.floor(80.0, 8), T.translate(0, 0, -30))]
    for density in (0.06, 0.02):
        with check.case(_("the GPU's floor under GL_EXP2 fog of density {density}").format(density=density)) as case:
            gpu_f = fog.gpu_fog_factor(r, ground, cam, scene.Fog("GL_EXP2", density=density))
            eye_z = fog.fog_coordinate(fog.eye_from_depth(r.target.read_depth(), cam), "eye")
            seen = np.isfinite(gpu_f)
            z = eye_z[seen]
            mine = case.array(case.call(z, density), "my_exp2(z, density)", z.shape,
                              hint=_("return one f per distance: an array of the same shape as z"))
            off = np.abs(mine - gpu_f[seen])
            if off.max() > TOLERANCE:
                k = int(np.argmax(off))
                case.compare(mine, gpu_f[seen], atol=1.5 / 255, rtol=0, mistakes=_exp2_mistakes(z, density),
                             came_out=_("at z = {z:.2f} my_exp2 gives f = {mine:.4f}, {words}").format(
                                 z=z[k], mine=mine[k], words=_fog_words(mine[k], gpu_f[seen][k])), hint=hint)
    for density, z in ((0.5, np.array([0.0, 0.5, 1.0, 2.0, 4.0, 1e3])), (3.0, np.array([[0.0, 0.1], [0.3, 50.0]]))):
        with check.case(_("density {density} at the distances {z}").format(density=density, z=core.show(z))) as case:
            want = fog.fog_factor(z, "exp2", density=density)
            mine = case.array(case.call(z, density), "my_exp2(z, density)", z.shape,
                              hint=_("return one f per distance: an array of the same shape as z"))
            case.compare(mine, want, atol=1e-6, rtol=1e-6, mistakes=_exp2_mistakes(z, density),
                         came_out=_("my_exp2 gives {mine}").format(mine=core.show(mine)), hint=hint)
    return check.verdict()


def _half_mistakes(mode, density, start, end):
    if mode == "linear":
        return (Mistake("missing", _("start is missing: the half-way point of a fog that starts at 0"), end / 2),
                Mistake("wrong", _("half of the fog's length, not where it lies"), (end - start) / 2),
                Mistake("wrong", _("the 1/255 cut-off instead of f = 1/2"), end - (end - start) / 255))
    half = math.log(2) if mode == "exp" else math.sqrt(math.log(2))
    cut = math.log(255) if mode == "exp" else math.sqrt(math.log(255))
    out = [Mistake("factor", _("density multiplies instead of dividing"), half * density),
           Mistake("wrong", _("the 1/255 cut-off instead of f = 1/2"), cut / density),
           Mistake("wrong", _("log of 1/2, negative: a sign error"), -half / density)]
    if mode == "exp2":
        out.append(Mistake("missing", _("the square root is missing: this is GL_EXP's answer"),
                           math.log(2) / density))
        out.append(Mistake("wrong", _("the square root of density too"), math.sqrt(math.log(2) / density)))
    else:
        out.append(Mistake("wrong", _("a square root: this is GL_EXP2's answer"), math.sqrt(math.log(2)) / density))
    return out


@core.contained
def half_distance(my_half_distance):
    """Exercise 2: my_half_distance(mode, density, start, end) put back into the equations; one part per mode."""
    names = {"linear": "GL_LINEAR", "exp": "GL_EXP", "exp2": "GL_EXP2"}
    check = core.Check("my_half_distance", my_half_distance, forbid=(fog.cutoff_distance, fog.fog_factor),
                       forbid_hint=_("solve f = 1/2 for z by hand, then write the formula"),
                       parts=tuple(names.values()))
    for mode, name in names.items():
        for density, start, end in ((0.01, 0.0, 10.0), (0.08, 2.0, 30.0), (2.0, 5.0, 6.0)):
            label = _("{mode}, density {density}, start {start}, end {end}").format(
                mode=name, density=density, start=start, end=end)
            with check.case(label, part=name) as case:
                z = float(case.array(case.call(mode, density, start, end), _("your distance"), (),
                                     hint=_("return one number, the distance z")))
                f = float(fog.fog_factor(z, mode, density=density, start=start, end=end))
                if not math.isclose(f, 0.5, rel_tol=1e-9):
                    want = z if f == 0.5 else _half_reference(mode, density, start, end)
                    case.compare(z, want, rtol=1e-9, mistakes=_half_mistakes(mode, density, start, end),
                                 came_out=_("at your z = {z:.4g} the fog factor is {f:.4g}, not 1/2").format(z=z, f=f),
                                 hint=_("write f = 1/2 with this mode's equation and solve it for z"))
    return check.verdict()


def _half_reference(mode, density, start, end) -> float:
    return fog.cutoff_distance(mode, density=density, start=start, end=end, threshold=0.5)


def _radial_mistakes(x, y, d, fovy, aspect):
    t, tr = math.tan(math.radians(fovy) / 2), math.tan(fovy / 2)
    return (Mistake("missing", _("the aspect ratio is missing: x spans a wider angle than y"),
                    d * np.sqrt((x * t) ** 2 + (y * t) ** 2 + 1)),
            Mistake("degrees", _("tan was given degrees"), d * np.sqrt((x * aspect * tr) ** 2 + (y * tr) ** 2 + 1)),
            Mistake("factor", _("the whole field of view, not half of it"),
                    d * np.sqrt((x * aspect * math.tan(math.radians(fovy))) ** 2
                                + (y * math.tan(math.radians(fovy))) ** 2 + 1)),
            Mistake("order", _("the aspect ratio on y instead of x"), d * np.sqrt((x * t) ** 2 + (y * aspect * t) ** 2 + 1)),
            Mistake("wrong", _("the eye-plane depth itself, not the radial distance"), d + 0 * x * y),
            Mistake("missing", _("the square root is missing: the squared distance"),
                    d ** 2 * ((x * aspect * t) ** 2 + (y * t) ** 2 + 1)),
            Mistake("factor", _("the aspect ratio divides instead of multiplying"),
                    d * np.sqrt((x / aspect * t) ** 2 + (y * t) ** 2 + 1)))


@core.contained
def radial(my_radial):
    """Exercise 3: my_radial(x, y, d, fovy, aspect) against the GPU's radial distance, for three cameras."""
    check = core.Check("my_radial", my_radial, forbid=(fog.fog_coordinate, fog.eye_from_depth, fog.world_from_eye),
                       forbid_hint=_("find the point in eye space from x, y and d, then its length, with numpy"))
    for fovy, size, depth in ((50, (120, 80), 7.0), (80, (60, 90), 3.0), (30, (128, 64), 12.0)):
        w, h = size
        aspect = w / h
        label = _("field of view {fovy}°, aspect {aspect:.3g}, depth {depth}").format(fovy=fovy, aspect=aspect,
                                                                                         depth=depth)
        with check.case(label) as case:
            cam = scene.Camera(eye=(0, 0, 0), target=(0, 0, -1), fovy=fovy, near=0.1, far=100)
            r = core.renderer(size)
            r.clear()
            r.draw([scene.Object(meshes.quad(400, 400), T.translate(0, 0, -depth))], cam, ())
            gpu = fog.fog_coordinate(fog.eye_from_depth(r.target.read_depth(), cam), "radial")
            xs = ((np.arange(w) + 0.5) / w * 2 - 1)[None, :]
            ys = (1 - (np.arange(h) + 0.5) / h * 2)[:, None]
            mine = case.array(case.call(xs, ys, depth, fovy, aspect), "my_radial(x, y, d, fovy, aspect)",
                              gpu.shape, hint=_("x is a row of {w} values and y a column of {h}: numpy broadcasts "
                                                "them to one distance per pixel, shape {shape}").format(
                                                    w=w, h=h, shape=gpu.shape))
            bad = ~np.isclose(mine, gpu, rtol=1e-3)
            if bad.any():
                yx = (0, w - 1)
                case.compare(mine, gpu, rtol=1e-3, atol=0, mistakes=_radial_mistakes(xs, ys, depth, fovy, aspect),
                             came_out=_("{n} of {total} pixels disagree; at the top-right corner you give {corner:.3f}, "
                                        "at the centre {centre:.3f}").format(
                                 n=int(bad.sum()), total=bad.size, corner=mine[yx], centre=mine[h // 2, w // 2]),
                             hint=_("the field of view is in degrees and spans the height; at depth d the top edge "
                                    "is at d·tan(fovy/2), the right edge aspect times farther"))
    return check.verdict()


SURFACE, FOG_COLOUR, DEPTH, DENSITY = (0.9, 0.2, 0.1), (0.5, 0.6, 0.7), 8.0, 0.1


def _pixel_mistakes():
    f, f2 = math.exp(-DENSITY * DEPTH), math.exp(-(DENSITY * DEPTH) ** 2)
    mix = lambda g: np.array([g * s + (1 - g) * c for s, c in zip(SURFACE, FOG_COLOUR)])  # noqa: E731
    return (Mistake("order", _("f and 1 − f swapped: f weighs the surface colour, 1 − f the fog's"), 255 * mix(1 - f)),
            Mistake("wrong", _("GL_EXP2's factor; the fog here is GL_EXP"), 255 * mix(f2)),
            Mistake("factor", _("the colour left in 0..1; the framebuffer stores 0..255"), mix(f)),
            Mistake("missing", _("the fog colour's term is missing"), 255 * f * np.array(SURFACE)),
            Mistake("missing", _("the surface's term is missing"), 255 * (1 - f) * np.array(FOG_COLOUR)))


@core.contained
def pixel(my_pixel):
    """Exercise 4: the predicted RGB (0..255) of a flat card at depth 8 under GL_EXP fog, against the GPU's pixel."""
    check = core.Check("my_pixel", my_pixel, unanswered=_("your prediction"))
    r = core.renderer((32, 32))
    cam = scene.Camera(eye=(0, 0, 0), target=(0, 0, -1), fovy=40, near=0.1, far=100)
    card = [scene.Object(meshes.quad(20, 20), T.translate(0, 0, -DEPTH))]
    r.clear((0, 0, 0, 1))
    r.draw(card, cam, (), state=scene.RenderState(lighting=False, color_override=(*SURFACE, 1),
                                                  fog=scene.Fog("exp", color=(*FOG_COLOUR, 1), density=DENSITY)))
    gpu = r.read()[16, 16, :3].astype(float)
    with check.case(_("the card at depth 8 under GL_EXP fog of density 0.1")) as case:
        mine = case.array(my_pixel, "my_pixel", (3,), hint=_("three numbers (R, G, B), each in 0..255"))
        if np.abs(mine - gpu).max() > 1:
            case.compare(mine, gpu, atol=1.01, rtol=0, mistakes=_pixel_mistakes(),
                         came_out=_("you predicted {mine}").format(mine=tuple(int(round(v)) for v in mine)),
                         hint=_("f = e^(−density·z) weighs the surface colour, 1 − f the fog colour, and the "
                                "framebuffer stores 0..255"))
    return check.verdict(_("The GPU agrees with your prediction."))
