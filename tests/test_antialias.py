"""Antialiased pictures (issue 14.5): chapter figures draw into a multisampled framebuffer resolved on read-back;
the pixel-exact paths (numpy references, stencil and artefact counts, exercise checks) stay single-sample."""
from __future__ import annotations

import numpy as np
import pytest

from glfx import figures, intro, meshes, scene, target, stencil
from glfx import transforms as T

SIZE = (96, 96)
CAMERA = scene.Camera(eye=(0.0, 0.0, 3.0), target=(0.0, 0.0, 0.0), fovy=45.0)
WHITE_FLAT = scene.RenderState(lighting=False, color_override=(1.0, 1.0, 1.0, 1.0))
# a resolved 4-sample pixel is the mean of 4 samples of 0 or 255: k * 255 / 4, rounded either way
FOUR_SAMPLE_LEVELS = np.array([0, 63.75, 127.5, 191.25, 255])


def tilted_square(samples: int):
    """A white square turned 17 degrees on black (no lighting): every edge crosses pixels at all offsets."""
    obj = scene.Object(meshes.quad(1.4, 1.4), T.rotate(17.0, (0, 0, 1)))
    with scene.Renderer(SIZE, samples=samples) as r:
        frame = r.render([obj], CAMERA, (), background=(0, 0, 0, 1), state=WHITE_FLAT)
        st = r.target.read_stencil()
    return frame, st


def test_an_antialiased_edge_has_intermediate_values_where_single_sample_has_two_colours():
    single, _ = tilted_square(0)
    multi, _ = tilted_square(4)
    assert set(np.unique(single[..., :3])) == {0, 255}, "single-sample: each pixel is in or out"
    grey = multi[..., 0]
    between = (grey > 0) & (grey < 255)
    inside, outside = single[..., 0] == 255, single[..., 0] == 0
    edge = inside & ~np.roll(inside, 1, 0) | inside & ~np.roll(inside, 1, 1) | outside & ~np.roll(outside, 1, 0)
    assert between.sum() >= 0.5 * edge.sum() > 40, (between.sum(), edge.sum())
    off = np.abs(grey[between][:, None] - FOUR_SAMPLE_LEVELS[None, :]).min(axis=1)
    assert off.max() <= 1.0, "every edge value is a mean of 4 samples (k/4 of white, within rounding)"
    far_in = inside & np.roll(inside, 2, 0) & np.roll(inside, -2, 0) & np.roll(inside, 2, 1) & np.roll(inside, -2, 1)
    assert np.all(grey[far_in] == 255) and multi[..., :3].max(axis=-1)[outside].max() < 255


def test_the_depth_and_stencil_of_a_multisampled_target_read_back_resolved():
    obj = scene.Object(meshes.quad(1.4, 1.4), T.rotate(17.0, (0, 0, 1)))
    with scene.Renderer(SIZE, samples=4) as r:
        r.clear((0, 0, 0, 1))
        with stencil.state("ALWAYS", 1, zpass="REPLACE"):
            r.draw([obj], CAMERA, (), state=WHITE_FLAT)
        st, depth, frame = r.target.read_stencil(), r.target.read_depth(), r.read()
    assert set(np.unique(st)) == {0, 1} and set(np.unique(depth < 1)) == {False, True}
    assert np.array_equal(st == 1, depth < 1), "one sample per pixel for depth and stencil"
    covered = (frame[..., 0] == 255)
    assert np.all(st[covered] == 1), "fully covered pixels carry the stencil value"


def test_pixel_exact_paths_stay_single_sample():
    with scene.Renderer(SIZE) as r:
        assert r.target.samples == 0, "a Renderer is single-sample unless asked"
    assert figures.RendererFigure.samples == figures.DISPLAY_SAMPLES == 4
    from glfx import blending, result
    from glfx.stencil import _StencilFigure

    for cls in (blending.GlassFigure, result.ResultFigure, _StencilFigure):
        assert cls.samples == 0, f"{cls.__name__} measures its own frames pixel by pixel"
    with pytest.raises(ValueError, match=r"samples must be one of \(0, 2, 4\)"):
        target.Target(SIZE, samples=3)


def test_chapter_00_toggles_antialiasing():
    fig = intro.IntroFigure(size=(160, 160))
    try:
        assert any(c["name"] == "antialiased" and c["value"] is True for c in fig.controls())
        smooth = fig.render()
        assert fig.renderer.target.samples == 4
        jagged = fig.render(antialiased=False)
        assert fig.renderer.target.samples == 0
        with scene.Renderer((160, 160)) as plain:
            fig_plain = intro.IntroFigure.__new__(intro.IntroFigure)
            fig_plain.scene, fig_plain.camera, fig_plain.renderer = fig.scene, fig.camera, plain
            assert np.array_equal(jagged, fig_plain.render(antialiased=False)), "off = plain single-sample"
        changed = np.abs(smooth.astype(int) - jagged).max(axis=-1) > 2
        assert 50 < changed.sum() < 0.2 * changed.size, "the toggle changes the edges, not the whole picture"
        assert np.array_equal(fig.render(antialiased=True), smooth), "and back"
    finally:
        fig.close()


def test_a_dragged_frame_is_drafted_single_sample_and_the_frame_at_rest_is_antialiased():
    import asyncio

    from glfx import viewer

    async def drag_then_rest():
        fig = viewer.Figure(intro.IntroFigure(size=(128, 128)), cache=False)
        fig.controls["light_height"].value = 1.9          # one change, set from code: drawn in full at once
        first = fig.frame.copy()
        fig.controls["light_height"].value = 2.0          # the next within the settle time: a drag, drafted
        dragged, fmt = fig.frame.copy(), fig.view.frame_format
        await asyncio.sleep(fig.settle + 0.4)
        return fig, first, dragged, fmt, fig.frame.copy(), fig.view.frame_format

    fig, first, dragged, fmt, rest, rest_fmt = asyncio.run(drag_then_rest())
    ref = intro.IntroFigure(size=(128, 128))
    try:
        assert fmt == "jpeg" and rest_fmt == "png"
        assert np.array_equal(first, ref.render(light_height=1.9, antialiased=True)), "a lone change: in full"
        assert np.array_equal(dragged, ref.render(light_height=2.0, antialiased=False)), "drafted: single-sample"
        assert np.array_equal(rest, ref.render(light_height=2.0, antialiased=True)), "at rest: antialiased"
        assert fig.source.renderer.target.draft is False
    finally:
        fig.close()
        ref.close()


def test_a_drafted_multisampled_target_reads_exactly_like_a_single_sample_one():
    obj = scene.Object(meshes.quad(1.4, 1.4), T.rotate(17.0, (0, 0, 1)))
    single, st_single = tilted_square(0)
    with scene.Renderer(SIZE, samples=4) as r:
        r.target.set_draft(True)
        r.clear((0, 0, 0, 1))
        with stencil.state("ALWAYS", 1, zpass="REPLACE"):
            r.draw([obj], CAMERA, (), state=WHITE_FLAT)
        drafted, st = r.read(), r.target.read_stencil()
        r.target.set_draft(False)
        smooth = r.render([obj], CAMERA, (), background=(0, 0, 0, 1), state=WHITE_FLAT)
    assert np.array_equal(drafted, single) and np.array_equal(st, (single[..., 0] == 255).astype(np.uint8))
    assert len(np.unique(smooth[..., 0])) > 2


def test_a_far_checker_floor_is_filtered_to_its_mean_colour_not_aliased():
    """Multisampling does not reach inside a triangle: a checker texture seen far off is antialiased by its
    mipmaps (trilinear filtering), so a pixel covering many squares shows their mean, not one square's colour."""
    tex = scene.checker(64, 256, a=(0.9, 0.9, 0.9), b=(0.1, 0.1, 0.1))     # 230 and 26 in 8 bits
    flat = scene.RenderState(lighting=False, cull=None)
    white = scene.Material((1.0, 1.0, 1.0, 1.0))
    cam = scene.Camera(eye=(0.0, 1.5, 0.0), target=(0.0, 0.0, -8.0), fovy=60.0, far=200.0)
    floor = scene.Object(meshes.floor(40.0), T.translate(0, 0, -20), white, texture=tex)   # z from 0 to -40
    with scene.Renderer((64, 64)) as r:                     # single-sample: only the texture filters
        img = r.render([floor], cam, (), background=(1, 0, 0, 1), state=flat)[..., :3].astype(int)
    on_floor = img[..., 1] == img[..., 0]                   # grey, not the red background
    rows = np.nonzero(on_floor.any(axis=1))[0]
    far, near = img[rows[:4]][..., 0], img[rows[-4:]][..., 0]
    assert np.abs(far - 128).max() <= 8, f"far off, a pixel covers many squares: their mean 128, got {far}"
    assert near.max() - near.min() > 150, "close by, the squares stay sharp (magnified, not blurred)"
    cut = np.full((256, 256, 4), 255, np.uint8)
    cut[1::2, :, 3] = cut[:, 1::2, 3] = 0                   # a cut-out: a quarter of the texels opaque
    holes = scene.Object(meshes.floor(40.0), T.translate(0, 0, -20), white, texture=cut, alpha_test=0.5)
    with scene.Renderer((64, 64)) as r:
        kept = r.render([holes], cam, (), background=(1, 0, 0, 1), state=flat)[..., 1] > 0
    assert kept[rows[:4]].any(), "a cut-out is not mipmapped: averaged alpha (1/4) would drop it in the distance"


def test_a_renderer_lent_to_a_figure_draws_what_the_figures_own_draws():
    """One way to get a chapter renderer: figures.renderer(size), which a figure uses for its own; lent to a figure
    it gives the same antialiased frame, where a plain scene.Renderer (single-sample) does not."""
    from glfx import shadows

    own = shadows.ShadowFigure((128, 128))
    lent_r, plain_r = figures.renderer((128, 128)), scene.Renderer((128, 128))
    lent = shadows.ShadowFigure((128, 128), renderer=lent_r, demo=own.scene)
    plain = shadows.ShadowFigure((128, 128), renderer=plain_r, demo=own.scene)
    try:
        assert own.renderer.target.samples == lent_r.target.samples == figures.DISPLAY_SAMPLES
        assert np.array_equal(own.render(), lent.render())
        assert np.abs(own.render().astype(int) - plain.render()).max() > 40, "single-sample edges differ"
    finally:
        for f in (own, lent, plain):
            f.close()
        lent_r.close()
        plain_r.close()


def test_every_renderer_the_notebooks_lend_to_a_figure_is_a_chapter_renderer():
    """A notebook that lends a renderer to a figure makes it with figures.renderer (the figures that measure their
    own pixels, samples = 0, take a single-sample one)."""
    import re
    from pathlib import Path

    import nbformat

    from glfx import blending, reflections, result, shadows, stencil  # noqa: F401 (the classes named below)

    lent = 0
    for path in sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb")):
        code = "\n".join(c.source for c in nbformat.read(path, as_version=4).cells if c.cell_type == "code")
        made = dict(re.findall(r"^(\w+) = (\w+\.\w+)\(", code, re.M))
        for module, call, name in re.findall(r"\b(\w+)\.(\w+)\([^()]*\brenderer=(\w+)", code):
            obj = getattr(globals().get(module) or locals()[module], call)
            samples = getattr(obj, "samples", figures.DISPLAY_SAMPLES)
            want = "figures.renderer" if samples else "scene.Renderer"
            assert made.get(name) == want, f"{path.name}: {module}.{call}(renderer={name}) is lent {made.get(name)}" \
                                           f"(...), not {want}(...)"
            lent += 1
    assert lent >= 8, "03 lends its renderer to its figures, 06 to its own"
