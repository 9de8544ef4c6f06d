"""What a student sees is the framebuffer's colour: every picture opaque, its RGB the frame's own RGB.

A browser (or matplotlib) composites a picture with alpha over the page behind it, so an RGBA frame with
destination alpha < 1 would show colours the framebuffer does not hold. These tests look at the bytes and pixels
that reach the student, composited over a white page as a browser does; the notebooks' pictures are checked in
test_exercises (nbrun.shown_problems) on the run it already makes.
"""
from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from glfx import blending, encode, images, viewer

WHITE_PAGE = 255.0
JPEG_MAX_ERR = 12      # of 255, at quality 85, on smooth pictures (measured: 3 to 6)
JPEG_MEAN_ERR = 2.0


def as_the_browser_shows(data: bytes) -> np.ndarray:
    """Decoded picture bytes composited over a white page: (H, W, 3) float in 0..255."""
    img = Image.open(io.BytesIO(data))
    rgba = np.asarray(img.convert("RGBA"), np.float64)
    a = rgba[..., 3:] / 255.0
    return rgba[..., :3] * a + WHITE_PAGE * (1.0 - a)


def translucent_frame(h=96, w=128) -> np.ndarray:
    """A smooth RGBA frame whose alpha runs from 0 to 1 (a framebuffer after blending with alpha writes)."""
    yy, xx = np.mgrid[0:h, 0:w]
    rgb = np.stack([40 + xx, 200 - yy, 90 + 0 * xx], axis=-1)
    alpha = np.round(255 * xx / (w - 1))
    return np.dstack([rgb, alpha]).astype(np.uint8)


def test_png_and_jpeg_of_one_translucent_frame_carry_the_same_rgb():
    frame = translucent_frame()
    png = as_the_browser_shows(encode.encode_png(frame))
    jpg = as_the_browser_shows(encode.encode_jpeg(frame, 85))
    assert np.array_equal(png, frame[..., :3]), "the PNG shows the framebuffer's RGB, not the page through it"
    err = np.abs(png - jpg)
    assert err.max() <= JPEG_MAX_ERR and err.mean() <= JPEG_MEAN_ERR, (err.max(), err.mean())


def test_shown_is_the_opaque_rgb_and_refuses_what_is_not_a_colour_frame():
    frame = translucent_frame(4, 5)
    out = encode.shown(frame)
    assert out.shape == (4, 5, 3) and out.flags.c_contiguous and np.array_equal(out, frame[..., :3])
    assert np.array_equal(encode.shown(frame[..., :3]), frame[..., :3])
    with pytest.raises(ValueError, match=r"\(H, W, 3\) or \(H, W, 4\)"):
        encode.shown(np.zeros((4, 5)))


@pytest.fixture(scope="module")
def explorer_grid():
    explorer = blending.ExplorerFigure(cell=32, gap=2)
    return explorer, explorer.render("ADD", 0.6)


def test_the_zero_zero_cell_of_the_blend_explorer_is_black_as_the_student_sees_it(explorer_grid):
    explorer, grid = explorer_grid
    cell = explorer.cell_at(grid, "ZERO", "ZERO")
    assert np.all(cell[..., :3] == 0) and np.all(cell[..., 3] == 0), "the framebuffer holds (0, 0, 0, 0) there"
    shown = as_the_browser_shows(encode.encode_png(grid))
    y, x = np.argwhere(np.all(grid == cell[0, 0], axis=-1) & (grid[..., 3] == 0))[0]
    assert np.all(shown[y:y + 32, x:x + 32] == 0), "ZERO, ZERO shows black, not the white page behind"
    fig = viewer.Figure(explorer)
    try:
        sent = as_the_browser_shows(bytes(fig.view.frame))
        assert np.array_equal(sent, fig.frame[..., :3]), "the viewport's PNG is the framebuffer's RGB"
        assert np.all(explorer.cell_at(sent, "ZERO", "ZERO") == 0)
    finally:
        fig.close()


def test_notebook_panels_show_the_rgb_and_destination_alpha_as_its_own_grey_picture(explorer_grid):
    _, grid = explorer_grid
    fig = images.panels(grid, images.alpha_image(grid), titles=("colour", "destination alpha"))
    colour, alpha = (np.asarray(ax.images[0].get_array()) for ax in fig.axes)
    assert colour.shape[-1] == 3 and np.array_equal(colour, grid[..., :3])
    assert np.array_equal(alpha[..., 0], grid[..., 3]), "alpha 0 black, 255 white"
    assert np.array_equal(alpha[..., 0], alpha[..., 2])
    with pytest.raises(ValueError, match="RGBA frame"):
        images.alpha_image(grid[..., :3])


def test_every_error_map_has_a_labelled_opaque_colour_scale():
    err = np.tile(np.linspace(0, 60, 300), (120, 1))
    bare = images.heat(err, 48, legend=False)
    shown = images.heat(err, 48)
    assert shown.shape == (120, 300 + images.LEGEND_WIDTH, 4) and np.all(shown[..., 3] == 255)
    bar = shown[:, 300:]
    ramp = bar[20:100, 8:30, :3].astype(int)
    assert ramp[0].sum() > ramp[-1].sum() + 300, "the bar runs from bright (vmax, top) to black (0, bottom)"
    text = bar[:, 34:, :3].min(axis=-1) < 128
    assert text[:, :].sum() > 100, "the bar carries its numbers and label"
    assert not np.array_equal(images.heat(err, 48, label="other words"), shown), "the label is drawn"
    inside = images.heat(err, 48, inside=True)
    assert inside.shape == bare.shape and np.array_equal(inside[:, -images.LEGEND_WIDTH:], bar)
    left = inside[:, :-images.LEGEND_WIDTH]
    assert left[60, 0, 0] == 0 and tuple(left[60, -1, :3]) == (255, 255, 255), "the whole map, 0 to past vmax"
