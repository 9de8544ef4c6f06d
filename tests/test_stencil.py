"""Chapter 05: the stencil test and operation in numpy, against hand-worked values and against the GPU."""
import itertools
import operator

import numpy as np
import pytest

from glfx import scene as S
from glfx import images, stencil
from glfx import transforms as T
from glfx.stencil import FUNCTIONS, OPERATIONS, Face, stencil_op, stencil_test

# ------------------------------------------------------------------------------------------------------------
# stencil_test: hand-worked values
# ------------------------------------------------------------------------------------------------------------
# (func, ref, mask, value, passes?) -- worked on paper: compare (ref & mask) OP (value & mask)
HAND_TESTS = [
    ("NEVER", 0, 0xFF, 0, False), ("NEVER", 7, 0x00, 7, False),
    ("ALWAYS", 0, 0xFF, 255, True), ("ALWAYS", 200, 0x00, 3, True),
    ("LESS", 3, 0xFF, 4, True), ("LESS", 3, 0xFF, 3, False), ("LESS", 3, 0xFF, 2, False),
    ("LEQUAL", 3, 0xFF, 3, True), ("LEQUAL", 3, 0xFF, 2, False), ("LEQUAL", 0, 0xFF, 0, True),
    ("GREATER", 3, 0xFF, 2, True), ("GREATER", 3, 0xFF, 3, False), ("GREATER", 0, 0xFF, 255, False),
    ("GEQUAL", 3, 0xFF, 3, True), ("GEQUAL", 3, 0xFF, 4, False), ("GEQUAL", 255, 0xFF, 0, True),
    ("EQUAL", 1, 0xFF, 1, True), ("EQUAL", 1, 0xFF, 0, False), ("NOTEQUAL", 1, 0xFF, 0, True),
    ("NOTEQUAL", 1, 0xFF, 1, False),
    # the mask acts on both sides: 0x12 & 0x0F = 0x02 and 0x32 & 0x0F = 0x02
    ("EQUAL", 0x12, 0x0F, 0x32, True), ("NOTEQUAL", 0x12, 0x0F, 0x32, False),
    # 0x80 & 0x7F = 0 against 0x01 & 0x7F = 1: 0 < 1
    ("LESS", 0x80, 0x7F, 0x01, True), ("GREATER", 0x80, 0xFF, 0x01, True),
    # mask 0: every comparison is 0 OP 0
    ("EQUAL", 5, 0, 9, True), ("LESS", 5, 0, 9, False), ("LEQUAL", 5, 0, 9, True), ("GEQUAL", 250, 0, 3, True),
    # masks wider than the buffer are allowed (GLuint): only the buffer's bits matter
    ("EQUAL", 1, 0xFFFFFFFF, 1, True), ("LESS", 1, 0xFFFFFF00, 2, False),
]


@pytest.mark.parametrize("func, ref, mask, value, expected", HAND_TESTS)
def test_stencil_test_hand_worked(func, ref, mask, value, expected):
    got = stencil_test(func, ref, mask, value)
    assert isinstance(got, np.ndarray) and got.dtype == bool
    assert bool(got) is expected


def test_stencil_test_arrays_and_spelling():
    v = np.array([[0, 1, 2], [3, 4, 5]], np.uint8)
    assert stencil_test("gl_less", 2, 0xFF, v).tolist() == [[False, False, False], [True, True, True]]
    assert stencil_test("GL_EQUAL", 2, 0xFF, v).tolist() == [[False, False, True], [False, False, False]]
    assert stencil_test("NotEqual", 2, 0xFE, v).tolist() == [[True, True, False], [False, True, True]]


_PY = {"NEVER": lambda r, v: False, "ALWAYS": lambda r, v: True, "LESS": operator.lt, "LEQUAL": operator.le,
       "GREATER": operator.gt, "GEQUAL": operator.ge, "EQUAL": operator.eq, "NOTEQUAL": operator.ne}


def test_stencil_test_every_function_ref_mask_value():
    values = np.arange(256)
    for func in FUNCTIONS:
        for ref in (0, 1, 2, 7, 8, 127, 128, 200, 254, 255):
            for mask in (0x00, 0x01, 0x0F, 0xF0, 0x7F, 0x80, 0xAA, 0xFF):
                expected = [_PY[func](ref & mask, v & mask) for v in range(256)]
                assert stencil_test(func, ref, mask, values).tolist() == expected, (func, ref, mask)


def test_stencil_test_other_bit_counts():
    assert stencil_test("LESS", 1000, 0xFFFF, 1001, bits=16)
    assert bool(stencil_test("EQUAL", 3, 0xFF, 3, bits=2))
    with pytest.raises(ValueError, match="of 1 bits"):
        stencil_test("EQUAL", 2, 0xFF, 1, bits=1)


# ------------------------------------------------------------------------------------------------------------
# stencil_op: hand-worked values
# ------------------------------------------------------------------------------------------------------------
# (op, value, ref, bits, writemask, new)
HAND_OPS = [
    ("KEEP", 7, 3, 8, 0xFF, 7), ("ZERO", 7, 3, 8, 0xFF, 0), ("REPLACE", 7, 3, 8, 0xFF, 3),
    ("INCR", 7, 3, 8, 0xFF, 8), ("INCR", 255, 0, 8, 0xFF, 255), ("DECR", 7, 3, 8, 0xFF, 6), ("DECR", 0, 0, 8, 0xFF, 0),
    ("INVERT", 0b00001111, 0, 8, 0xFF, 0b11110000), ("INVERT", 0, 0, 8, 0xFF, 255),
    ("INCR_WRAP", 255, 0, 8, 0xFF, 0), ("INCR_WRAP", 4, 0, 8, 0xFF, 5),
    ("DECR_WRAP", 0, 0, 8, 0xFF, 255), ("DECR_WRAP", 4, 0, 8, 0xFF, 3),
    # other bit counts: saturation and wrap at 2**bits - 1
    ("INCR", 15, 0, 4, 0xFF, 15), ("INCR_WRAP", 15, 0, 4, 0xFF, 0), ("DECR_WRAP", 0, 0, 4, 0xFF, 15),
    ("INVERT", 0b0101, 0, 4, 0xFF, 0b1010), ("INCR", 1, 0, 1, 0xFF, 1), ("DECR_WRAP", 0, 0, 1, 0xFF, 1),
    ("INCR", 65535, 0, 16, 0xFFFF, 65535), ("INCR", 255, 0, 16, 0xFFFF, 256), ("DECR_WRAP", 0, 0, 16, 0xFFFF, 65535),
    # the write mask: new = (old & ~wm) | (result & wm)
    ("REPLACE", 0b10100000, 0b00001111, 8, 0x0F, 0b10101111), ("ZERO", 0xFF, 0, 8, 0xF0, 0x0F),
    ("INVERT", 0b10101010, 0, 8, 0x0F, 0b10100101), ("INCR", 0x0F, 0, 8, 0x0F, 0x00),
    ("DECR", 0x10, 0, 8, 0x0F, 0x1F), ("INCR_WRAP", 0xFF, 0, 8, 0x01, 0xFE), ("REPLACE", 9, 200, 8, 0x00, 9),
    ("INCR", 255, 0, 16, 0xFF, 0),  # an explicit 0xFF on a 16-bit buffer keeps the high byte: 0x00FF -> 0x0000
]


@pytest.mark.parametrize("op, value, ref, bits, writemask, new", HAND_OPS)
def test_stencil_op_hand_worked(op, value, ref, bits, writemask, new):
    got = stencil_op(op, value, ref, bits=bits, writemask=writemask)
    assert isinstance(got, np.ndarray) and int(got) == new


def test_stencil_op_default_writemask_is_every_bit():
    assert int(stencil_op("INVERT", 0, 0)) == 0xFF
    assert int(stencil_op("INVERT", 0, 0, bits=16)) == 0xFFFF
    assert int(stencil_op("DECR_WRAP", 0, 0, bits=12)) == 4095
    assert stencil_op("INCR", [0, 1], 0).dtype == np.uint8
    assert stencil_op("INCR", [0, 1], 0, bits=16).dtype == np.uint16


def _py_op(op, v, ref, bits, wm):
    top = (1 << bits) - 1
    res = {"KEEP": v, "ZERO": 0, "REPLACE": ref, "INCR": min(v + 1, top), "DECR": max(v - 1, 0),
           "INVERT": top - v, "INCR_WRAP": 0 if v == top else v + 1, "DECR_WRAP": top if v == 0 else v - 1}[op]
    return ((v & ~wm) | (res & wm)) & top


def test_stencil_op_every_operation_ref_writemask_bits():
    for bits in (1, 2, 3, 8):
        top = (1 << bits) - 1
        values = np.arange(top + 1)
        for op in OPERATIONS:
            for ref in sorted({0, 1, top // 2, top}):
                for wm in (0x00, 0x01, 0x0F, 0xF0, 0x55, 0xFF):
                    expected = [_py_op(op, int(v), ref, bits, wm) for v in values]
                    got = stencil_op(op, values, ref, bits=bits, writemask=wm)
                    assert got.tolist() == expected, (op, ref, wm, bits)


# ------------------------------------------------------------------------------------------------------------
# bad input
# ------------------------------------------------------------------------------------------------------------
def test_bad_input_gives_clear_errors():
    with pytest.raises(ValueError, match="unknown compare function 'SOMETIMES'.*NEVER.*ALWAYS"):
        stencil_test("SOMETIMES", 1, 0xFF, 1)
    with pytest.raises(ValueError, match="unknown stencil operation 'INCREMENT'.*INCR_WRAP"):
        stencil_op("INCREMENT", 1, 0)
    with pytest.raises(ValueError, match=r"reference must be in \[0, 255\] for a stencil buffer of 8 bits"):
        stencil_test("EQUAL", 256, 0xFF, 1)
    with pytest.raises(ValueError, match="reference"):
        stencil_test("EQUAL", -1, 0xFF, 1)
    with pytest.raises(ValueError, match="reference"):
        stencil_op("REPLACE", 0, 300)
    with pytest.raises(ValueError, match="reference"):
        stencil_op("REPLACE", 0, 16, bits=4)
    with pytest.raises(ValueError, match="value"):
        stencil_op("KEEP", 256, 0)
    with pytest.raises(ValueError, match="mask"):
        stencil_test("EQUAL", 1, -1, 1)
    with pytest.raises(ValueError, match="write mask"):
        stencil_op("KEEP", 1, 0, writemask=1 << 33)
    with pytest.raises(ValueError, match="whole numbers"):
        stencil_test("EQUAL", 1.5, 0xFF, 1)
    with pytest.raises(ValueError, match="bits"):
        stencil_op("KEEP", 1, 0, bits=0)
    with pytest.raises(ValueError, match="integers"):
        stencil_test("EQUAL", 1, 0xFF, "one")
    with pytest.raises(ValueError, match="reference"):
        Face("EQUAL", ref=256)


# ------------------------------------------------------------------------------------------------------------
# The GPU against the two functions
# ------------------------------------------------------------------------------------------------------------
SIZE = (64, 64)
CAM = S.Camera()
RED, GREEN = S.Material((1, 0, 0, 1)), S.Material((0, 1, 0, 1))
FLAT = S.RenderState(lighting=False)
A, B, C, D = (8, 8, 40, 40), (24, 24, 56, 56), (16, 32, 48, 62), (4, 4, 60, 60)


@pytest.fixture(scope="module")
def renderer():
    return S.Renderer(SIZE)


def _rect(r, **kw):
    return stencil.screen_rect(*r, SIZE, CAM, **kw)


def test_screen_rect_coverage_is_exact(renderer):
    renderer.clear((0, 0, 0, 1))
    renderer.draw([_rect((5, 9, 31, 50), material=RED)], CAM, state=FLAT)
    got = renderer.read()[..., 0] > 127
    assert np.array_equal(got, stencil.rect_coverage(5, 9, 31, 50, SIZE))


def _prefill(renderer):
    """Stencil 5 in A, then 255 in B (over A where they overlap); a near occluder C in the depth buffer."""
    renderer.clear((0, 0, 0, 1), stencil=0)
    with stencil.state("ALWAYS", 5, zpass="REPLACE"):
        renderer.draw([_rect(A)], CAM, state=FLAT.but(depth_write=False, color_mask=(False,) * 4))
    with stencil.state("ALWAYS", 255, zpass="REPLACE"):
        renderer.draw([_rect(B)], CAM, state=FLAT.but(depth_write=False, color_mask=(False,) * 4))
    with stencil.disabled():
        renderer.draw([_rect(C, z=-0.5, material=GREEN)], CAM, state=FLAT)
    s = np.zeros(SIZE[::-1], np.uint8)
    s = stencil.simulate(s, stencil.rect_coverage(*A, SIZE), Face("ALWAYS", 5, zpass="REPLACE"))[0]
    s = stencil.simulate(s, stencil.rect_coverage(*B, SIZE), Face("ALWAYS", 255, zpass="REPLACE"))[0]
    return s


@pytest.mark.parametrize("func", FUNCTIONS)
def test_gpu_stencil_matches_the_functions(renderer, func):
    """For every function and, across the loop, every operation in every slot (fail, zfail, zpass)."""
    cov_c, cov_d = stencil.rect_coverage(*C, SIZE), stencil.rect_coverage(*D, SIZE)
    for i, (ref, mask, wm) in zip(range(8), itertools.cycle([(5, 0xFF, 0xFF), (5, 0x0F, 0xFF), (254, 0xFF, 0x3C),
                                                             (0, 0xF0, 0xFF)])):
        fail, zfail, zpass = OPERATIONS[i], OPERATIONS[(i + 3) % 8], OPERATIONS[(i + 5) % 8]
        before = _prefill(renderer)
        assert np.array_equal(renderer.target.read_stencil(), before)
        face = Face(func, ref, mask, fail, zfail, zpass, wm)
        with stencil.state(func, ref, mask, fail, zfail, zpass, writemask=wm):
            renderer.draw([_rect(D, z=0.0, material=RED)], CAM, state=FLAT)
        expected, drawn = stencil.simulate(before, cov_d, face, depth_pass=~cov_c)
        got = renderer.target.read_stencil()
        assert np.array_equal(got, expected), (func, ref, mask, wm, fail, zfail, zpass,
                                               int((got != expected).sum()))
        red = renderer.read()[..., 0] > 127
        assert np.array_equal(red, drawn), (func, fail, zfail, zpass)


def test_gpu_front_and_back_faces_are_separate(renderer):
    front = Face("ALWAYS", 3, zpass="REPLACE")
    back = Face("EQUAL", 0, fail="INCR", zpass="INVERT")
    left, right = (4, 4, 32, 60), (32, 4, 60, 60)
    renderer.clear((0, 0, 0, 1), stencil=0)
    with stencil.state("ALWAYS", 9, zpass="REPLACE"):  # some 9s under the right half so both back ops happen
        renderer.draw([_rect((40, 10, 50, 20))], CAM, state=FLAT.but(color_mask=(False,) * 4, depth_write=False))
    before = renderer.target.read_stencil()
    with stencil.two_sided(front, back):
        renderer.draw([_rect(left), _rect(right, back_facing=True)], CAM, state=FLAT.but(depth_test=False))
        now = stencil.current()
        assert now["front"] == front and now["back"] == back
    got = renderer.target.read_stencil()
    cov_l, cov_r = stencil.rect_coverage(*left, SIZE), stencil.rect_coverage(*right, SIZE)
    expected, _ = stencil.simulate(before, cov_l | cov_r, front, back=back, front_facing=cov_l)
    assert np.array_equal(got, expected)
    assert set(np.unique(got[cov_r])) == {10, 255} and set(np.unique(got[cov_l])) == {3}
    assert stencil.current()["back"] != back  # restored on exit


def test_disabled_stencil_neither_tests_nor_writes(renderer):
    renderer.clear((0, 0, 0, 1), stencil=7)
    with stencil.state("NEVER", 1, fail="ZERO", enabled=False):
        renderer.draw([_rect(D, material=RED)], CAM, state=FLAT)
    assert np.all(renderer.target.read_stencil() == 7)
    assert np.array_equal(renderer.read()[..., 0] > 127, stencil.rect_coverage(*D, SIZE))


def test_clear_value_and_bit_count(renderer):
    stencil.clear(renderer.target, 42)
    assert np.all(renderer.target.read_stencil() == 42)
    assert stencil.stencil_bits(renderer.target) == stencil.BITS == 8
    with pytest.raises(ValueError, match="clear value"):
        stencil.clear(renderer.target, 256)


def test_overdraw_count_with_incr(renderer):
    renderer.clear((0, 0, 0, 1), stencil=0)
    rects = [A, B, C, D]
    with stencil.state("ALWAYS", 0, zpass="INCR"):
        renderer.draw([_rect(r) for r in rects], CAM, state=FLAT.but(depth_test=False))
    count = sum(stencil.rect_coverage(*r, SIZE).astype(int) for r in rects)
    assert np.array_equal(renderer.target.read_stencil(), count)


# ------------------------------------------------------------------------------------------------------------
# The five-step scenario
# ------------------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def scenario():
    return stencil.ScenarioFigure(size=(128, 128))


def test_step1_stencil_is_the_floor_footprint(scenario):
    shots = scenario.draw(1, snapshots=True)
    s = shots[0]["stencil"]
    assert set(np.unique(s)) == {0, 1}
    cov = scenario.floor_coverage()  # the same floor, drawn in colour without stencil
    assert cov.sum() > 1000
    assert np.array_equal(s == 1, cov)
    # and a CPU rasterisation: pixel centres inside the projected floor, ignoring pixels within 1 px of an edge
    w, h = scenario.renderer.size
    half = 1.5
    corners = np.array([[-half, 0, -half], [half, 0, -half], [half, 0, half], [-half, 0, half]])
    ndc = T.apply(scenario.camera.projection(w / h) @ scenario.camera.view(), corners)
    px = np.c_[(ndc[:, 0] + 1) / 2 * w, (1 - ndc[:, 1]) / 2 * h]
    yy, xx = np.mgrid[0:h, 0:w] + 0.5
    dists = []
    for a, b in zip(px, np.roll(px, -1, axis=0)):
        e = b - a
        dists.append(((xx - a[0]) * e[1] - (yy - a[1]) * e[0]) / np.hypot(*e))
    dists = np.array(dists)
    dists *= np.sign(dists.sum(axis=0)[h // 2, w // 2])  # inside is positive
    inside, sure = dists.min(axis=0) > 0, np.abs(dists).min(axis=0) > 1.0
    assert np.array_equal((s == 1)[sure], inside[sure])
    # colour untouched by step 1 (the colour mask replaces glDrawBuffer(GL_NONE))
    bg = np.round(np.array(scenario.BACKGROUND) * 255)
    assert np.all(shots[0]["color"] == bg)


def test_scenario_stencil_confines_reflections_and_shadows(scenario):
    shots = scenario.draw(4, snapshots=True)
    floor = shots[0]["stencil"] == 1
    bg = np.round(np.array(scenario.BACKGROUND) * 255)
    for shot in shots:
        assert np.all(shot["color"][~floor] == bg), shot["label"]
    assert np.array_equal(shots[3]["stencil"] >= 1, floor)
    assert (shots[3]["stencil"] == 2).sum() > 50  # shadows counted once each with INCR
    spill = scenario.draw(4, stencil=False, snapshots=True)[-1]["color"]
    assert np.any(np.any(spill[~floor] != bg, axis=-1))  # without the stencil they spill past the floor


def test_scenario_pitfalls_change_pixels(scenario):
    ok = scenario.draw(5, snapshots=True)[-1]["color"].astype(int)
    for kw in ({"color_mask": False}, {"plain_stencil_pass": False}, {"stencil_once": False}):
        bad = scenario.draw(5, snapshots=True, **kw)[-1]["color"].astype(int)
        assert (np.abs(bad - ok).max(axis=-1) > 8).sum() > 20, kw


def test_bad_scenario_and_pattern_input(scenario):
    with pytest.raises(ValueError, match="step number"):
        scenario.draw(6)
    ex = stencil.ExplorerFigure(size=(64, 64))
    with pytest.raises(ValueError, match="valid patterns"):
        ex.write_pattern("stars")


# ------------------------------------------------------------------------------------------------------------
# The stencil buffer as an image; the explorer
# ------------------------------------------------------------------------------------------------------------
def test_stencil_image_one_colour_per_value():
    v = np.array([[0, 1, 2], [3, 3, 9]], np.uint8)
    img = images.stencil_image(v, vmax=3)
    assert img.shape == (2, 3, 4) and img.dtype == np.uint8
    pal = images.palette(3)
    assert np.array_equal(img[0, 0], pal[0]) and tuple(pal[0, :3]) == images.EMPTY_RGB
    assert len({tuple(c) for c in img.reshape(-1, 4)[:4]}) == 4
    assert np.array_equal(img[1, 2], pal[3])  # above vmax: the top colour
    assert np.array_equal(images.stencil_image(v.astype(np.int32), vmax=3), img)
    with pytest.raises(ValueError, match="2-D"):
        images.stencil_image(np.zeros(3, np.uint8))


def test_explorer_frames_and_binoculars_mask():
    ex = stencil.ExplorerFigure(size=(96, 96))
    frame = ex.render(func="EQUAL", ref=1, pattern="binoculars", pick_x=0, pick_y=95)
    assert frame.shape == (96, 96 + 4 + 48, 4)  # colour | stencil after (top) over stencil before (bottom)
    before = images.stencil_image(ex.renderer.target.read_stencil()[::2, ::2], vmax=4)
    # EQUAL / KEEP leaves the mask as it was (away from the panel's label and the picked pixel's cross)
    assert np.array_equal(frame[48 + 24:-8, 100 + 8:], before[24:-8, 8:])
    ex.write_pattern("binoculars")
    s = ex.renderer.target.read_stencil()
    t = (np.arange(96) + 0.5) / 96
    x, y = np.meshgrid(t, t)
    d = np.minimum(np.hypot(x - 0.34, y - 0.5), np.hypot(x - 0.66, y - 0.5)) - 0.27
    sure = np.abs(d) > 2.0 / 96
    assert np.array_equal((s == 1)[sure], (d < 0)[sure])


def test_scenario_from_under_the_floor_draws_its_underside_and_skips_steps_2_and_4(scenario):
    """Orbit elevation -20: steps 2 and 4 are not drawn (stencil stays 1 on the floor, no INCR), and the floor's
    pixels (a numpy footprint, 1 px in from its edges) show the flat underside colour."""
    from glfx import result   # the numpy footprint of a DemoScene's floor (a test may use any module)

    below = S.Camera.orbit(20, -20, 5.6, target=(0.0, 0.3, 0.0))
    scenario.draw(5, camera=below)
    img, s = scenario.renderer.read(), scenario.renderer.target.read_stencil()
    fp = result.floor_footprint(scenario.scene, below, scenario.renderer.size)
    inner = fp.copy()
    inner[1:-1, 1:-1] &= fp[:-2, 1:-1] & fp[2:, 1:-1] & fp[1:-1, :-2] & fp[1:-1, 2:]
    assert inner.sum() > 1000
    assert set(np.unique(s[inner])) == {1}, "no shadow pass (its INCR would leave 2s)"
    want = np.round(np.array(S.UNDERSIDE[:3]) * 255)
    off = np.abs(img[inner][:, :3] - want).max(-1) > 1
    assert off.sum() == 0, f"{off.sum()} floor pixels seen from below are not the underside colour {want}"
    assert not any(label.startswith(("2 ", "4 ")) for label in scenario.renderer.log)


# ------------------------------------------------------------------------------------------------------------
# Issue 14: the explorer's zfail demo changes pixels, its read-out, its disabled controls, its main control
# ------------------------------------------------------------------------------------------------------------
def test_explorer_always_with_zfail_incr_counts_the_hidden_fragments():
    """The floor is drawn after the objects, so its fragments behind them fail the depth test: zfail INCR adds
    one exactly there (and wherever one object hides a part of another drawn later), never where nothing is hidden."""
    ex = stencil.ExplorerFigure(size=(128, 128))
    before = []
    ex.draw(func="ALWAYS", zfail="INCR", pattern="bars", before=before)
    after = ex.renderer.target.read_stencil().astype(int)
    gained = after - before[0].astype(int)
    assert set(np.unique(gained)) <= {0, 1, 2} and (gained > 0).sum() > 200
    r = ex.renderer                                   # the floor alone and the objects alone, as depth buffers
    depth = {}
    for name, objs in (("floor", [ex.scene.floor]), ("objects", ex.scene.objects)):
        r.clear((0, 0, 0, 1))
        with stencil.disabled():
            r.draw(objs, ex.camera, (), state=S.RenderState(cull="BACK", lighting=False))
        depth[name] = np.array(r.target.read_depth(), copy=True)
    hidden_floor = (depth["floor"] < 1) & (depth["objects"] < depth["floor"])
    assert hidden_floor.sum() > 100
    assert np.all(gained[hidden_floor] >= 1)          # every hidden floor pixel counted
    assert not gained[depth["objects"] >= 1].any()    # nothing counted where no object hides anything
    ex.draw(func="ALWAYS", zfail="KEEP", zpass="KEEP", pattern="bars", before=before)
    assert np.array_equal(ex.renderer.target.read_stencil(), before[-1])


def test_explorer_reads_out_the_picked_pixel():
    ex = stencil.ExplorerFigure(size=(128, 128))
    ex.render(func="LEQUAL", ref=40, pattern="ramp", zpass="INCR", pick_x=100, pick_y=64)
    r = ex.readout()
    assert r["before"] == stencil.ramp_values(128)[100] == 200
    assert r["passed"] is True and (r["left"], r["right"]) == (40, 200)
    assert r["after"] == int(ex.renderer.target.read_stencil()[64, 100])
    assert "(40 &amp; 0xff) LEQUAL (200 &amp; 0xff)" in ex.caption()
    ex.render(func="LEQUAL", ref=40, pattern="ramp", fail="ZERO", pick_x=5, pick_y=64)
    r = ex.readout()
    assert r["before"] == 10 and r["passed"] is False and r["candidates"]["fail"] == 0
    assert "fails" in ex.caption() and "fail (the stencil test failed): ZERO gives 0" in ex.caption()
    ex.render(enabled=False)
    assert "disabled" in ex.caption()


def test_ramp_pattern_holds_256_x_over_width():
    ex = stencil.ExplorerFigure(size=(100, 40))
    ex.write_pattern("ramp")
    s = ex.renderer.target.read_stencil()
    assert np.array_equal(s, np.broadcast_to((np.arange(100) * 256) // 100, s.shape))
    with pytest.raises(ValueError, match="one value per column"):
        stencil.clear_columns(ex.renderer.target, np.zeros(99, int))


def test_explorer_disables_what_the_values_make_irrelevant():
    def d(**values):
        return set(stencil.explorer_disabled(**values))

    assert d(enabled=False) >= {"func", "ref", "mask", "fail", "zfail", "zpass", "writemask"}
    assert d(func="ALWAYS", zpass="INCR") == {"mask", "fail", "ref"}
    assert d(func="ALWAYS", zpass="REPLACE") == {"mask", "fail"}     # ref is written
    assert d(func="NEVER", fail="INCR") == {"mask", "zfail", "zpass", "ref"}
    assert d(func="EQUAL") == {"writemask"}                             # every operation KEEP
    assert d(func="EQUAL", zpass="INCR", writemask=0) == {"fail", "zfail", "zpass"}
    assert d(func="LESS", zpass="INCR") == set()
    ex = stencil.ExplorerFigure(size=(32, 32))
    assert ex.disabled(func="ALWAYS", zpass="KEEP") == stencil.explorer_disabled(func="ALWAYS", zpass="KEEP")


def test_explorer_main_control_changes_the_frame_over_its_whole_range():
    ex = stencil.ExplorerFigure(size=(512, 512))
    spec = next(sp for sp in ex.controls() if sp["name"] == ex.main)
    frames = [ex.render(ref=int(v)).astype(int) for v in np.round(np.linspace(spec["min"], spec["max"], 50))]
    changed = [(np.abs(a - b) > 2).any(axis=-1).mean() > 0.001 for a, b in zip(frames, frames[1:])]
    assert sum(changed) >= 44, sum(changed)
