"""Blending: blend() against hand-worked values, and real GPU blends against blend()."""
import numpy as np
import pytest

from glfx import blending as B
from glfx import scene

# Hand-worked inputs: S the fragment, D the framebuffer, C the blend colour (glBlendColor).
S = (0.8, 0.4, 0.2, 0.6)
D = (0.2, 0.5, 1.0, 0.7)
C = (0.1, 0.2, 0.3, 0.5)

# Each factor worked out by hand for S, D, C (RGB components, then the alpha component).
HAND_FACTORS = {
    "ZERO": (0, 0, 0, 0),
    "ONE": (1, 1, 1, 1),
    "SRC_COLOR": (0.8, 0.4, 0.2, 0.6),
    "ONE_MINUS_SRC_COLOR": (0.2, 0.6, 0.8, 0.4),
    "DST_COLOR": (0.2, 0.5, 1.0, 0.7),
    "ONE_MINUS_DST_COLOR": (0.8, 0.5, 0.0, 0.3),
    "SRC_ALPHA": (0.6, 0.6, 0.6, 0.6),
    "ONE_MINUS_SRC_ALPHA": (0.4, 0.4, 0.4, 0.4),
    "DST_ALPHA": (0.7, 0.7, 0.7, 0.7),
    "ONE_MINUS_DST_ALPHA": (0.3, 0.3, 0.3, 0.3),
    "CONSTANT_COLOR": (0.1, 0.2, 0.3, 0.5),
    "ONE_MINUS_CONSTANT_COLOR": (0.9, 0.8, 0.7, 0.5),
    "CONSTANT_ALPHA": (0.5, 0.5, 0.5, 0.5),
    "ONE_MINUS_CONSTANT_ALPHA": (0.5, 0.5, 0.5, 0.5),
    "SRC_ALPHA_SATURATE": (0.3, 0.3, 0.3, 1.0),  # min(As, 1 - Ad) = min(0.6, 0.3); alpha factor 1
}

# SRC_ALPHA, ONE_MINUS_SRC_ALPHA: S·0.6 = (0.48, 0.24, 0.12, 0.36), D·0.4 = (0.08, 0.2, 0.4, 0.28).
HAND_EQUATIONS = {
    "add": (0.56, 0.44, 0.52, 0.64),
    "subtract": (0.40, 0.04, 0.0, 0.08),          # 0.12 - 0.4 < 0 clamps to 0
    "reverse_subtract": (0.0, 0.0, 0.28, 0.0),
    "min": (0.2, 0.4, 0.2, 0.6),                  # factors ignored: min(S, D)
    "max": (0.8, 0.5, 1.0, 0.7),
}


def test_every_factor_covered_by_the_hand_table():
    assert set(HAND_FACTORS) == set(B.FACTORS) and len(B.FACTORS) == 15
    assert set(e.upper() for e in HAND_EQUATIONS) == set(B.EQUATIONS)


@pytest.mark.parametrize("name", list(HAND_FACTORS))
def test_factor_by_hand(name):
    f = np.array(HAND_FACTORS[name])
    assert np.allclose(B.factor(name, S, D, C), f)
    # As a source factor (dst ZERO): B_s·S; as a destination factor (src ZERO): B_d·D.
    assert np.allclose(B.blend(S, D, name, "ZERO", constant=C), np.clip(np.array(S) * f, 0, 1))
    assert np.allclose(B.blend(S, D, "ZERO", name, constant=C), np.clip(np.array(D) * f, 0, 1))


@pytest.mark.parametrize("equation", list(HAND_EQUATIONS))
def test_equation_by_hand(equation):
    out = B.blend(S, D, "SRC_ALPHA", "ONE_MINUS_SRC_ALPHA", equation=equation)
    assert np.allclose(out, HAND_EQUATIONS[equation])


@pytest.mark.parametrize("equation", ["min", "max"])
def test_min_max_ignore_the_factors(equation):
    for fs, fd in [("ZERO", "ZERO"), ("ONE", "ONE"), ("CONSTANT_COLOR", "DST_ALPHA")]:
        assert np.allclose(B.blend(S, D, fs, fd, equation=equation, constant=C), HAND_EQUATIONS[equation])


def test_the_slides_worked_examples():
    first, second = (0.0, 0.0, 1.0, 1.0), (1.0, 0.0, 0.0)
    # Two images at 50 %: src = dst = SRC_ALPHA with alpha 0.5.
    assert np.allclose(B.blend((*second, 0.5), first, "SRC_ALPHA", "SRC_ALPHA")[:3], (0.5, 0.0, 0.5))
    # 75/25 %: SRC_ALPHA, ONE_MINUS_SRC_ALPHA with alpha 0.25 keeps 75 % of the first image.
    assert np.allclose(B.blend((*second, 0.25), first, "SRC_ALPHA", "ONE_MINUS_SRC_ALPHA")[:3], (0.25, 0.0, 0.75))


def test_separate_alpha_factors_and_equation():
    out = B.blend(S, D, "SRC_ALPHA", "ONE_MINUS_SRC_ALPHA", src_alpha="ONE", dst_alpha="ZERO")
    assert np.allclose(out, (0.56, 0.44, 0.52, 0.6))
    out = B.blend(S, D, "ONE", "ONE", equation="add", equation_alpha="min")
    assert np.allclose(out, (1.0, 0.9, 1.0, 0.6))


def test_rgb_buffer_reads_destination_alpha_as_one():
    out = B.blend(S, D, "DST_ALPHA", "ONE_MINUS_DST_ALPHA", dst_has_alpha=False)
    assert np.allclose(out, (0.8, 0.4, 0.2, 1.0))


def test_additive_and_premultiplied():
    assert np.allclose(B.blend(S, D, "SRC_ALPHA", "ONE"), (0.68, 0.74, 1.0, 1.0))
    straight = B.blend(S, D, "SRC_ALPHA", "ONE_MINUS_SRC_ALPHA")
    pre = B.blend(B.premultiply(S), D, "ONE", "ONE_MINUS_SRC_ALPHA")
    assert np.allclose(pre[:3], straight[:3])
    assert np.allclose(pre[3], 0.6 + 0.7 * 0.4)  # premultiplied alpha also composes alpha "over"


def test_arrays_broadcast():
    src = np.tile(S, (3, 5, 1))
    out = B.blend(src, D, "SRC_ALPHA", "ONE_MINUS_SRC_ALPHA")
    assert out.shape == (3, 5, 4) and np.allclose(out, HAND_EQUATIONS["add"])


@pytest.mark.parametrize("kwargs, words", [
    (dict(src_factor="SRC_ALPHA_PLUS"), "blend factor"),
    (dict(dst_factor="HALF"), "ONE_MINUS_SRC_ALPHA"),
    (dict(equation="multiply"), "REVERSE_SUBTRACT"),
    (dict(src=(0.5, 0.5, 0.5, 1.5)), "alpha"),
    (dict(dst=(0.5, 0.5, 0.5, -0.1)), "alpha"),
    (dict(src=(0.5, 0.5, 0.5)), "shape"),
    (dict(dst=np.zeros((4, 3))), "shape"),
    (dict(src=(2.0, 0.5, 0.5, 1.0)), "[0, 1]"),
    (dict(src=(np.nan, 0.5, 0.5, 1.0)), "finite"),
    (dict(constant=(0.5, 0.5)), "shape"),
])
def test_bad_input_gives_clear_errors(kwargs, words):
    args = dict(src=S, dst=D, src_factor="SRC_ALPHA", dst_factor="ONE_MINUS_SRC_ALPHA")
    args.update(kwargs)
    rest = {k: args.pop(k) for k in ("equation", "constant") if k in args}
    with pytest.raises(ValueError, match=None) as err:
        B.blend(args["src"], args["dst"], args["src_factor"], args["dst_factor"], **rest)
    assert words in str(err.value)


def test_mismatched_shapes_are_refused():
    with pytest.raises(ValueError):
        B.blend(np.zeros((2, 4)), np.zeros((3, 4)), "ONE", "ZERO")


# ---------------------------------------------------------------------------------------------------------------
# The GPU: real blended draws into an 8-bit framebuffer
# ---------------------------------------------------------------------------------------------------------------
def _images(rng, n=4):
    """Random colours on the 8-bit grid (the framebuffer converts src to 8 bits too), with alpha 0 and 1 cases."""
    src, dst = rng.random((n, n, 4)), rng.random((n, n, 4))
    src[0, 0, 3], src[0, 1, 3], dst[0, 2, 3], dst[0, 3, 3] = 0.0, 1.0, 0.0, 1.0
    return B.quantize(src), B.quantize(dst)


CONST = tuple(B.quantize((0.3, 0.6, 0.9, 0.4)))
TOL = 1.5  # in 1/255 steps


@pytest.mark.parametrize("equation", B.EQUATIONS)
def test_gpu_matches_blend_for_every_factor_pair(ctx, rng, equation):
    src, dst = _images(rng)
    gpu = B.compositor().grid(src, dst, equation=equation, constant=CONST, gap=1).astype(float)
    ref = B.reference_grid(src, dst, equation=equation, constant=CONST, gap=1).astype(float)
    assert gpu.shape == ref.shape == (15 * 5 + 1, 15 * 5 + 1, 4)
    assert np.abs(gpu - ref).max() <= TOL


def test_gpu_separate_factors(ctx, rng):
    src, dst = _images(rng)
    kw = dict(src_alpha="ONE", dst_alpha="ZERO", equation_alpha="MAX")
    gpu = B.compositor().grid(src, dst, B.SLIDE_FACTORS, B.SLIDE_FACTORS, **kw).astype(float)
    ref = B.reference_grid(src, dst, B.SLIDE_FACTORS, B.SLIDE_FACTORS, **kw).astype(float)
    assert np.abs(gpu - ref).max() <= TOL


def test_gpu_rgb_target_has_no_destination_alpha(ctx, rng):
    src, dst = _images(rng)
    gpu = B.compositor().grid(src, dst, B.SLIDE_FACTORS, B.SLIDE_FACTORS, alpha=False).astype(float)
    ref = B.reference_grid(src, dst, B.SLIDE_FACTORS, B.SLIDE_FACTORS, alpha=False).astype(float)
    assert np.abs(gpu - ref).max() <= TOL
    rgba = B.compositor().grid(src, dst, B.SLIDE_FACTORS, B.SLIDE_FACTORS).astype(float)
    assert np.abs(rgba - gpu)[..., :3].max() > 20  # the DST_ALPHA rows and columns differ


# ---------------------------------------------------------------------------------------------------------------
# Translucent objects in a scene
# ---------------------------------------------------------------------------------------------------------------
SIZE = (96, 96)


@pytest.fixture(scope="module")
def glass(ctx):
    r = scene.Renderer(SIZE)
    gs = B.glass_scene(0.5)
    return r, gs, B.layers(r, gs)


def _frame(r, gs, **kw):
    B.draw_glass(r, gs, **kw)
    return r.read().astype(int)


def test_draw_order_matters_exactly_where_translucent_objects_overlap(glass):
    r, gs, ls = glass
    overlap = ls.count >= 2
    assert overlap.sum() > 100
    a, b = _frame(r, gs, order="back to front"), _frame(r, gs, order="front to back")
    differ = np.abs(a - b)[..., :3].max(axis=-1)
    assert not differ[~overlap].any()                       # a single surface: the order is irrelevant
    assert (differ[overlap] > 8).mean() > 0.9               # two or more: the colour depends on the order


def test_blending_off_makes_alpha_irrelevant(ctx):
    demo = B.GlassFigure(SIZE)
    off = [demo.frame(alpha=a, blending=False) for a in (0.2, 0.9)]
    on = [demo.frame(alpha=a) for a in (0.2, 0.9)]
    # Without blending the alpha is stored in the framebuffer but changes no colour.
    assert np.array_equal(off[0][..., :3], off[1][..., :3]) and not np.array_equal(on[0][..., :3], on[1][..., :3])
    demo.cache_opaque = False
    assert np.array_equal(demo.frame(alpha=0.2), on[0])  # the cached opaque pass changes no pixel


def test_additive_blending_does_not_depend_on_order(glass):
    r, gs, _ = glass
    a = _frame(r, gs, order="back to front", blend=B.ADDITIVE)
    b = _frame(r, gs, order="front to back", blend=B.ADDITIVE)
    assert np.array_equal(a, b)


def test_depth_writes_hide_translucent_objects_behind(glass):
    r, gs, ls = glass
    overlap = ls.count >= 2
    ro = _frame(r, gs, order="front to back", depth_write=False)
    rw = _frame(r, gs, order="front to back", depth_write=True)
    differ = np.abs(ro - rw)[..., :3].max(axis=-1)
    assert not differ[~overlap].any() and (differ[overlap] > 8).mean() > 0.9
    # Back to front, a depth write never hides anything: each pane arrives after the ones behind it.
    assert np.array_equal(_frame(r, gs, depth_write=True), _frame(r, gs, depth_write=False))


def test_translucent_before_opaque_loses_what_is_behind(glass):
    r, gs, ls = glass
    covered = ls.count >= 1
    good = _frame(r, gs)
    bad = _frame(r, gs, translucent_last=False, depth_write=True)
    differ = np.abs(good - bad)[..., :3].max(axis=-1)
    assert not differ[~covered].any()
    behind = covered & (np.abs(ls.opaque - np.array(gs.background)).max(axis=-1) > 0.02)  # opaque stuff behind
    assert (differ[behind] > 8).mean() > 0.9
    # With a read-only depth buffer, the opaque objects drawn afterwards simply paint over the glass.
    late = _frame(r, gs, translucent_last=False, depth_write=False)
    assert np.array_equal(late[~covered], good[~covered])


def test_sorted_drawing_matches_the_per_pixel_reference(glass):
    r, gs, ls = glass
    ref = B.sorted_reference(ls)
    assert B.error_map(_frame(r, gs).astype(np.uint8), ref).max() <= 2.0
    unsorted = B.error_map(_frame(r, gs, order="as listed").astype(np.uint8), ref)
    assert (unsorted > 8).sum() > 100 and not (unsorted[ls.count < 2] > 2).any()


def test_sorting_breaks_for_intersecting_objects(ctx):
    r = scene.Renderer(SIZE)
    gs = B.glass_scene(0.5, intersecting=True)
    ref = B.sorted_reference(B.layers(r, gs))
    best = min((B.error_map(_frame(r, gs, order=o).astype(np.uint8), ref) > 8).sum() for o in B.ORDERS)
    assert best > 20  # no object order is right on both sides of the crossing


def test_weighted_oit_gpu_matches_numpy_and_ignores_order(glass):
    r, gs, ls = glass
    oit = B.WeightedOIT(r)
    oit.draw(gs)
    a = r.read()
    assert np.percentile(B.error_map(a, B.wboit_reference(ls)), 99.9) <= 2.0
    reversed_gs = B.GlassScene(gs.opaque, gs.translucent[::-1], gs.camera, gs.lights, gs.background)
    oit.draw(reversed_gs)
    assert B.error_map(a, r.read()).max() <= 1.01  # half-float sums in another order: one step at most
    # Order-independent, but an approximation: the overlaps differ from the sorted reference.
    assert B.error_map(a, B.sorted_reference(ls))[ls.count >= 2].max() > 3


def test_wboit_reference_is_exact_for_a_single_layer(glass):
    _, _, ls = glass
    one = B.Layers(ls.opaque, ls.color[:1], ls.depth[:1], ls.eye_z[:1])
    assert B.error_map(B.wboit_reference(one), B.sorted_reference(one)).max() <= 1.01


def test_alpha_test_billboards_need_no_sorting_but_blended_ones_do(ctx):
    r = scene.Renderer(SIZE)
    gs = B.glass_scene()
    trees = B.forest(gs.camera)
    floor, cam, lights = gs.opaque[0], gs.camera, gs.lights

    def frame(**kw):
        B.draw_billboards(r, floor, trees, cam, lights, **kw)
        return r.read().astype(int)

    near_first = frame(mode="alpha test", order="front to back")
    assert np.array_equal(near_first, frame(mode="alpha test", order="back to front"))
    holes = np.abs(frame(mode="blend", order="front to back") - near_first)[..., :3].max(axis=-1)
    fixed = np.abs(frame(mode="blend", order="back to front") - near_first)[..., :3].max(axis=-1)
    assert (holes > 40).sum() > 5 * max((fixed > 40).sum(), 1)
    tex = B.tree_texture(64)
    assert tex.dtype == np.uint8 and set(np.unique(tex[..., 3])) <= {0, 255} and 0.2 < (tex[..., 3] > 0).mean() < 0.8


def test_rgb_framebuffer_loses_the_keyhole(ctx):
    gs = B.glass_scene()
    frames = {}
    for alpha in (True, False):
        r = scene.Renderer(SIZE, alpha=alpha)
        B.keyhole(r, gs)
        frames[alpha] = r.read().astype(int)
    bg = np.round(np.array(gs.background[:3]) * 255)
    corner = (slice(0, 12), slice(0, 12))
    # RGBA: outside the disc, DST_ALPHA = 0 keeps the background. RGB: DST_ALPHA reads 1, the scene is everywhere.
    outside_scene = np.abs(frames[False][..., :3] - bg).max(axis=-1) > 10
    assert (np.abs(frames[True][..., :3] - bg).max(axis=-1) > 10).sum() < outside_scene.sum() / 2
    assert np.abs(frames[True][corner][..., :3] - bg).max() <= 1
    assert frames[False][..., 3].min() == 255


def test_bad_orders_and_modes():
    gs = B.glass_scene()
    with pytest.raises(ValueError, match="back to front"):
        B.sort_objects(gs.translucent, gs.camera, "random")
    with pytest.raises(ValueError, match="alpha test"):
        B.draw_billboards(None, None, [], gs.camera, [], mode="dither")
    with pytest.raises(ValueError, match="alpha"):
        gs.with_alpha(1.2)


# ---------------------------------------------------------------------------------------------------------------
# Issue 14: the factor list of OpenGL 3.3, depth writes on and off told apart, the explorer's labels and read-out
# ---------------------------------------------------------------------------------------------------------------
def test_gl33_names_nineteen_factors_and_refuses_the_dual_source_ones_clearly():
    assert len(B.GL33_FACTORS) == 19 and set(B.DUAL_SOURCE_FACTORS) == {
        "SRC1_COLOR", "ONE_MINUS_SRC1_COLOR", "SRC1_ALPHA", "ONE_MINUS_SRC1_ALPHA"}
    for name in B.DUAL_SOURCE_FACTORS:
        with pytest.raises(ValueError, match="dual-source.*valid names: ZERO, ONE"):
            B.blend(S, D, "ONE", name)
        with pytest.raises(ValueError, match="dual-source"):
            scene.Blend(name, "ZERO")
    with pytest.raises(ValueError, match="unknown blend factor 'SRC2_COLOR'; valid names: ZERO"):
        B.blend(S, D, "SRC2_COLOR", "ZERO")


def test_src_alpha_saturate_is_a_valid_destination_factor_in_gl33_core(ctx):
    """GL 3.3 core (ARB_blend_func_extended) allows SRC_ALPHA_SATURATE as the destination factor: the driver
    takes it without an error, and draws what blend() computes, (f, f, f, 1) with f = min(S_a, 1 - D_a)."""
    from glfx import rawgl
    gl = rawgl.GL()
    assert "SRC_ALPHA_SATURATE" in B.DESTINATION_FACTORS
    gl.glGetError()
    gl.glBlendFunc(gl.GL_ONE, gl.GL_SRC_ALPHA_SATURATE)
    err = gl.glGetError()
    gl.glBlendFunc(gl.GL_ONE, gl.GL_ZERO)
    assert err == gl.GL_NO_ERROR
    s, d = B.quantize((0.9, 0.2, 0.4, 0.3)), B.quantize((0.5, 0.8, 0.6, 0.4))
    want = B.blend(s, d, "ZERO", "SRC_ALPHA_SATURATE")
    assert np.allclose(want, (0.5 * 0.3, 0.8 * 0.3, 0.6 * 0.3, 0.4), atol=1e-2)   # f = min(0.3, 0.6)
    assert np.abs(B.gpu_blend(s, d, "ZERO", "SRC_ALPHA_SATURATE")[0, 0] - want).max() <= TOL / 255


def test_depth_writes_on_and_off_are_told_apart_by_the_fragments_they_drop(glass):
    r, gs, ls = glass
    order = B.order_indices(gs, gs.camera, "front to back")
    off = _frame(r, gs, order="front to back").astype(np.uint8)
    on = _frame(r, gs, order="front to back", depth_write=True).astype(np.uint8)
    sim_off, lost_off = B.draw_order_reference(ls, order, depth_write=False)
    sim_on, lost_on = B.draw_order_reference(ls, order, depth_write=True)
    assert B.error_map(off, sim_off).max() <= 2 and B.error_map(on, sim_on).max() <= 2   # the GPU does that
    assert lost_off.sum() == 0 and lost_on.sum() > 100
    assert not (lost_on > 0)[ls.count < 2].any()                              # only where panes overlap
    assert (B.error_map(on, off) > 8).sum() > 0.9 * (lost_on > 0).sum()       # the pictures differ there


def test_blend_explorer_labels_outline_and_read_out_the_picked_cell(ctx):
    ex = B.ExplorerFigure(cell=16, gap=2)
    frame = ex.render("ADD", 0.6, pick_src="DST_COLOR", pick_dst="SRC_ALPHA_SATURATE")
    grid = ex.grid("ADD", 0.6)
    n = 15 * 18 + 2
    assert grid.shape[:2] == (n, n) and frame.shape[0] > n and frame.shape[1] > n   # margins for the labels
    assert np.array_equal(ex.cell_at(frame, "ZERO", "ONE"), ex.cell_at(grid, "ZERO", "ONE"))
    labels = frame[:frame.shape[0] - n, frame.shape[1] - n:]
    assert (labels[..., :3] < 100).any()                   # dark text above the columns
    for ps, pd, eq in (("DST_COLOR", "SRC_ALPHA_SATURATE", "ADD"), ("ZERO", "ZERO", "ADD"),
                       ("ONE", "ONE", "SUBTRACT"), ("SRC_ALPHA", "CONSTANT_COLOR", "MAX")):
        ex.render(eq, 0.6, pick_src=ps, pick_dst=pd)
        r = ex.readout()
        assert (r["src_factor"], r["dst_factor"]) == (ps, pd)
        assert np.abs(r["gpu"] / 255 - r["blend"]).max() <= TOL / 255, (ps, pd, eq)
        assert f"glBlendFunc({ps}, {pd})" in ex.caption()
    assert set(ex.disabled(equation="MIN")) == {"constant", "constant_alpha"} and ex.disabled(equation="ADD") == {}


MAIN_FIGURES = {"explorer": lambda: B.ExplorerFigure(cell=32, gap=2), "glass": lambda: B.GlassFigure((512, 512)),
                "billboards": lambda: B.BillboardFigure((512, 512))}


@pytest.mark.parametrize("name", list(MAIN_FIGURES))
def test_main_control_changes_the_frame_over_its_whole_range(ctx, name):
    """50 evenly spaced positions of the main slider (on its step grid), other controls at their defaults: at least
    44 of the 49 steps change more than 0.1 % of the pixels by more than 2/255."""
    fig = MAIN_FIGURES[name]()
    specs = {sp["name"]: sp for sp in fig.controls()}
    spec = specs[fig.main]
    assert spec["type"] == "float", f"{name}: the main control {fig.main!r} is not a slider"
    values = {n: sp["value"] for n, sp in specs.items() if sp["type"] != "color"}
    grid = np.round((np.linspace(spec["min"], spec["max"], 50) - spec["min"]) / spec["step"]) * spec["step"]
    frames = [fig.render(**{**values, fig.main: float(spec["min"] + v)}).astype(int) for v in grid]
    changed = [(np.abs(a - b) > 2).any(axis=-1).mean() > 0.001 for a, b in zip(frames, frames[1:])]
    assert sum(changed) >= 44, f"{name}: {sum(changed)} of 49 steps of {fig.main} change the frame"


def test_glass_and_billboards_disable_what_their_values_ignore():
    assert set(B.BillboardFigure.disabled(mode="blend")) == {"threshold"}
    assert B.BillboardFigure.disabled(mode="alpha test") == {}
    assert set(B.GlassFigure.disabled(view="frame", blending=False)) == {"additive"}
    assert "order" in B.GlassFigure.disabled(view="reference") and B.GlassFigure.disabled() == {}


def test_billboard_opacity_fades_blended_trees_and_cuts_alpha_tested_ones(ctx):
    trees = B.BillboardFigure((96, 96), n=3)
    sky = trees.render(mode="alpha test", opacity=0.3, threshold=0.5)     # alpha 0.3 < 0.5: every tree discarded
    empty = B.BillboardFigure((96, 96), n=0).render()
    assert np.array_equal(sky, empty)
    faint, full = trees.render(mode="blend", opacity=0.3), trees.render(mode="blend", opacity=1.0)
    assert (np.abs(faint.astype(int) - empty)[..., :3].max(axis=-1) > 8).sum() > 50      # still there, fainter
    assert (np.abs(faint.astype(int) - full)[..., :3].max(axis=-1) > 8).sum() > 50
    with pytest.raises(ValueError, match="opacity"):
        B.forest(trees.gs.camera, n=1, opacity=1.5)
