"""glfx.images (frame differences, heat maps, panels) and glfx.encode (PNG, JPEG, the flipbook's budget)."""
import io

import matplotlib
import numpy as np
import pytest
from PIL import Image

from glfx import encode, images

matplotlib.use("Agg")


def _frames():
    rng = np.random.default_rng(3)
    a = rng.integers(0, 256, (6, 5, 4), dtype=np.uint8)
    b = rng.integers(0, 256, (6, 5, 4), dtype=np.uint8)
    return a, b


def test_diff_is_exact_on_uint8_frames_and_ignores_alpha():
    a, b = _frames()
    want = np.abs(a[..., :3].astype(int) - b[..., :3].astype(int)).max(axis=-1)
    assert np.array_equal(images.diff(a, b), want)
    b2 = b.copy()
    b2[..., 3] = 255 - b2[..., 3]
    assert np.array_equal(images.diff(a, b2), want), "alpha is not a colour"
    darker = (b[..., :3].astype(int) - a[..., :3].astype(int)).max(axis=-1)
    assert np.array_equal(images.diff(a, b, darker=True), darker)


def test_diff_of_float_images_in_steps_of_255():
    a = np.zeros((2, 2, 3))
    b = np.full((2, 2, 3), 0.5)
    assert np.allclose(images.diff(a, b), 127.5)
    with pytest.raises(ValueError, match="one size"):
        images.diff(np.zeros((2, 2, 3)), np.zeros((3, 2, 3)))


def test_fire_heat_map_runs_black_red_yellow_white():
    v = np.array([[0.0, 16.0, 32.0, 48.0, 99.0]])
    img = images.heat(v, 48, legend=False)
    assert img.dtype == np.uint8 and img.shape == (1, 5, 4)
    assert img[0, :, :3].tolist() == [[0, 0, 0], [255, 0, 0], [255, 255, 0], [255, 255, 255], [255, 255, 255]]
    assert np.all(img[..., 3] == 255)


def test_matplotlib_heat_map_greys_nan_and_adds_a_legend():
    v = np.array([[0.0, np.nan], [0.05, 0.1]])
    img = images.heat(v, 0.1, cmap="magma", legend=False)
    assert tuple(img[0, 1]) == images.NAN_RGBA
    lut = (matplotlib.colormaps["magma"](np.linspace(0, 1, 256)) * 255).round().astype(np.uint8)
    assert tuple(img[1, 1]) == tuple(lut[255]) and tuple(img[0, 0]) == tuple(lut[0])
    big = images.heat(np.zeros((60, 30)), 0.1, cmap="magma", legend=True, label="f")
    assert big.shape == (60, 30 + 110, 4)
    with pytest.raises(ValueError, match="positive"):
        images.heat(v, 0.0)
    with pytest.raises(ValueError, match="colour map"):
        images.heat(v, 1.0, cmap="no such map")


def test_panels_show_frames_opaque_in_a_row_or_a_grid():
    a, b = _frames()
    fig = images.panels(a, b, a[..., 0] > 128, titles=["a", "b"])
    shown = [ax.images[0].get_array() for ax in fig.axes]
    assert len(shown) == 3 and np.asarray(shown[0]).shape[-1] == 3, "frames are shown as their opaque RGB"
    assert np.array_equal(np.asarray(shown[0]), a[..., :3])
    assert [ax.get_title() for ax in fig.axes] == ["a", "b", ""]
    assert np.array_equal(a[..., 3], _frames()[0][..., 3]), "the caller's frame is not changed"
    grid = images.panels(a, b, a, titles="xyz", cols=2)
    assert len(grid.axes) == 4 and sum(bool(ax.images) for ax in grid.axes) == 3
    with pytest.raises(ValueError, match="at least one image"):
        images.show()


def test_png_is_lossless_and_jpeg_decodes_to_the_frame_size():
    a, _ = _frames()
    back = np.asarray(Image.open(io.BytesIO(encode.encode_png(a))))
    assert np.array_equal(back, a[..., :3]), "the PNG holds the frame's RGB exactly (and no alpha)"
    jpg = Image.open(io.BytesIO(encode.encode_jpeg(a, 90)))
    assert jpg.size == (5, 6) and jpg.format == "JPEG"


def test_flipbook_frames_fit_the_budget_by_quality_then_size():
    rng = np.random.default_rng(0)
    frames = [rng.integers(0, 256, (400, 400, 4), dtype=np.uint8) for _ in range(3)]
    blobs, q, (h, w) = encode.encode_frames(frames, budget=200_000)
    assert sum(len(b) for b in blobs) * 4 // 3 <= 200_000
    assert len(blobs) == 3 and max(h, w) < 400, "noise does not fit at full size: the frames were shrunk"
    assert encode.data_uri(blobs[0]).startswith("data:image/jpeg;base64,/9j/")
    with pytest.raises(ValueError, match="at least one frame"):
        encode.encode_frames([])
