"""Pictures: the buffers as images, frame differences, heat maps, rows of panels, and the notebooks' show().

Everything here takes and returns top-down uint8 images (H, W, 4) except ``diff`` (numbers per pixel) and the
matplotlib helpers (``show_buffers``, ``stencil_legend``, ``panels``, ``show``), which draw figures.
No GL: pictures of what ``Target.read()``, ``read_depth()`` and ``read_stencil()`` returned.
"""
from __future__ import annotations

import functools
import textwrap

import numpy as np

from .encode import shown
from .stencil_state import _ints
from .i18n import N_, _


# ---------------------------------------------------------------------------------------------------------------
# Buffers as pictures: stencil values, depth
# ---------------------------------------------------------------------------------------------------------------
EMPTY_RGB = (38, 38, 46)  # value 0: "nothing written here"


_PALETTES: dict = {}


def palette(vmax: int, cmap: str = "viridis") -> np.ndarray:
    """(vmax + 1, 4) uint8 colours: 0 a dark grey, 1 .. vmax along a matplotlib colour map."""
    vmax = int(_ints("vmax", vmax, 1, 0xFFFFFFFF)[()])
    key = (vmax, cmap)
    if key not in _PALETTES:
        from matplotlib import colormaps

        try:
            cm = colormaps[cmap]
        except KeyError:
            raise ValueError(_("unknown colour map {cmap!r}; try viridis, magma, plasma, turbo").format(
                cmap=cmap)) from None
        t = np.linspace(0.25, 1.0, vmax) if vmax > 1 else np.array([1.0])
        rgba = np.vstack([[*(np.array(EMPTY_RGB) / 255), 1.0], cm(t)])
        if len(_PALETTES) > 64:
            _PALETTES.clear()
        _PALETTES[key] = (rgba * 255).round().astype(np.uint8)
    return _PALETTES[key].copy()


def stencil_image(values, *, vmax: int | None = None, cmap: str = "viridis") -> np.ndarray:
    """The stencil buffer (H, W) as an (H, W, 4) uint8 image: one colour per integer, 0 dark, vmax brightest."""
    v = np.asarray(values)
    if v.ndim != 2:
        raise ValueError(_("a stencil buffer is a 2-D array (H, W), got shape {shape}").format(shape=v.shape))
    if v.dtype != np.uint8:
        v = _ints("buffer", v, 0, 0xFFFFFFFF)
    if vmax is None:
        vmax = max(int(v.max(initial=0)), 1)
    pal = palette(vmax, cmap)
    if v.dtype == np.uint8:  # a 256-entry table looked up as one 32-bit word a pixel
        table = np.empty((256, 4), np.uint8)
        table[: vmax + 1] = pal[:256]
        table[vmax + 1:] = pal[-1]
        return np.ascontiguousarray(table).view(np.uint32).reshape(256)[v].view(np.uint8).reshape(*v.shape, 4)
    return pal[np.minimum(v, vmax)]


def stencil_legend(ax, vmax: int, *, cmap: str = "viridis", label: str = N_("stencil value"), ticks=None):
    """A matplotlib colour bar beside ax with one step per stencil value 0 .. vmax (matches stencil_image)."""
    import matplotlib.pyplot as plt
    from matplotlib.colors import BoundaryNorm, ListedColormap

    pal = palette(vmax, cmap) / 255
    norm = BoundaryNorm(np.arange(-0.5, vmax + 1.5), vmax + 1)
    sm = plt.cm.ScalarMappable(norm=norm, cmap=ListedColormap(pal))
    if ticks is None:
        ticks = range(vmax + 1) if vmax <= 16 else np.linspace(0, vmax, 9).round().astype(int)
    bar = ax.figure.colorbar(sm, ax=ax, ticks=list(ticks), fraction=0.046, pad=0.04)
    bar.set_label(_(label))
    return bar


def depth_image(depth) -> np.ndarray:
    """The depth buffer (H, W) in [0, 1] as an (H, W, 4) grey image: near bright, far dark, cleared (1.0) black."""
    d = np.asarray(depth, np.float64)
    if d.ndim != 2:
        raise ValueError(_("a depth buffer is a 2-D array (H, W), got shape {shape}").format(shape=d.shape))
    drawn = d < 1.0
    g = np.zeros(d.shape)
    if drawn.any():
        lo, hi = d[drawn].min(), d[drawn].max()
        g[drawn] = 1.0 - 0.8 * (d[drawn] - lo) / max(hi - lo, 1e-12)
    g8 = (g * 255).round().astype(np.uint8)
    return np.dstack([g8, g8, g8, np.full(d.shape, 255, np.uint8)])


def side_by_side(*images, gap: int = 4) -> np.ndarray:
    """Images of one height joined left to right with a gap, as one (H, W, 4) uint8 frame."""
    h = images[0].shape[0]
    if any(im.shape[0] != h for im in images):
        raise ValueError(_("side_by_side needs images of one height, got {value}").format(
                             value=[im.shape for im in images]))
    widths = [im.shape[1] for im in images]
    out = np.full((h, sum(widths) + gap * (len(images) - 1), 4), 255, np.uint8)   # the gaps white
    x = 0
    for im, w in zip(images, widths):
        out[:, x:x + w] = im
        x += w + gap
    return out


def show_buffers(color, depth, stencil, *, title: str | None = None, vmax: int | None = None, axes=None):
    """Colour, depth and stencil buffers side by side with matplotlib (the stencil with its legend)."""
    import matplotlib.pyplot as plt

    if axes is None:
        fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    else:
        fig = axes[0].figure
    s = np.asarray(stencil)
    vmax = vmax or max(int(s.max(initial=0)), 1)
    for ax, img, name in zip(axes, (shown(color), depth_image(depth), stencil_image(s, vmax=vmax)),
                             (N_("colour"), N_("depth"), N_("stencil"))):
        ax.imshow(img)
        ax.set_title(_(name))
        ax.set_xticks([])
        ax.set_yticks([])
    stencil_legend(axes[2], vmax)
    if title:
        fig.suptitle(title)
    return fig


# ---------------------------------------------------------------------------------------------------------------
# Frame differences and heat maps
# ---------------------------------------------------------------------------------------------------------------
def diff(a, b, *, darker: bool = False) -> np.ndarray:
    """Per-pixel colour difference in 1/255 steps, the largest over R, G, B: |a - b|, or with darker=True, b - a.

    uint8 frames are compared exactly (integers); float images (in [0, 1]) are scaled by 255 first. darker=True
    measures how much darker a is than b (a shadow over its unshadowed reference).
    """
    a, b = np.asarray(a), np.asarray(b)
    if a.shape[:-1] != b.shape[:-1] or a.shape[-1] < 3 or b.shape[-1] < 3:
        raise ValueError(_("frames must be (H, W, 3 or 4) of one size, got {shape} and {shape2}").format(
                             shape=a.shape, shape2=b.shape))
    if a.dtype.kind in "iu" and b.dtype.kind in "iu":
        d = b[..., :3].astype(np.int16) - a[..., :3].astype(np.int16)
    else:
        fa = a / 255.0 if a.dtype == np.uint8 else a.astype(np.float64)
        fb = b / 255.0 if b.dtype == np.uint8 else b.astype(np.float64)
        d = (fb[..., :3] - fa[..., :3]) * 255.0
    return (d if darker else np.abs(d)).max(axis=-1).astype(np.float64)


def _fire(t) -> np.ndarray:
    """black 0, through red and yellow, to white at 1 (floats in, RGB floats out)."""
    return np.stack([np.clip(3 * t, 0, 1), np.clip(3 * t - 1, 0, 1), np.clip(3 * t - 2, 0, 1)], axis=-1)


_LUTS: dict[str, np.ndarray] = {}
NAN_RGBA = (60, 60, 64, 255)  # where a heat map has no value (NaN): nothing was drawn there


def _lut(cmap: str) -> np.ndarray:
    lut = _LUTS.get(cmap)
    if lut is None:
        from matplotlib import colormaps

        try:
            cm = colormaps[cmap]
        except KeyError:
            raise ValueError(_("unknown colour map {cmap!r}; try fire, magma, viridis, inferno, turbo").format(
                                 cmap=cmap)) from None
        lut = _LUTS[cmap] = (cm(np.linspace(0, 1, 256)) * 255).round().astype(np.uint8)
    return lut


HEAT_LABEL = "difference (1/255)"
LEGEND_WIDTH = 110   # the colour-bar strip of heat(legend=True), in pixels


def heat(values, vmax=64.0, *, cmap: str = "fire", legend: bool = True, label: str = HEAT_LABEL,
         inside: bool = False) -> np.ndarray:
    """Values in [0, vmax] as an opaque RGBA uint8 heat map; "fire" (black, red, yellow, white) or a matplotlib map.

    An error map is read against its scale: by default a labelled colour bar (0 to vmax, `label`) is added on the
    right, LEGEND_WIDTH pixels wide; inside=True keeps the picture's size instead (a figure whose views share
    one viewport): the whole map scaled down beside the bar; legend=False gives the bare map. With a matplotlib
    map, NaN pixels are grey.
    """
    vmax = float(vmax)
    if not (np.isfinite(vmax) and vmax > 0):
        raise ValueError(_("vmax must be a positive number, got {vmax!r}").format(vmax=vmax))
    v = np.asarray(values, np.float64)
    if cmap == "fire":
        t = np.clip(v / vmax, 0, 1)
        rgb = np.concatenate([_fire(t), np.ones_like(t)[..., None]], axis=-1)
        img = (np.round(np.clip(rgb, 0, 1) * 255.0) / 255.0 * 255.0).round().astype(np.uint8)
    else:
        lut = _lut(cmap)
        idx = np.nan_to_num(v * (255.0 / vmax), nan=0.0, posinf=255.0, neginf=0.0)
        np.clip(idx, 0, 255, out=idx)
        img = np.take(lut, idx.astype(np.uint8), axis=0)
        img[~np.isfinite(v)] = NAN_RGBA
    if not legend:
        return img
    bar = _legend(img.shape[0], vmax, cmap, label)
    if inside and img.ndim == 3 and img.shape[1] >= 2 * LEGEND_WIDTH:
        return np.concatenate([_shrunk_to(img, img.shape[1] - LEGEND_WIDTH), bar], axis=1)
    return np.concatenate([img, bar], axis=1)


def _shrunk_to(img, width: int) -> np.ndarray:
    """The whole picture scaled down (nearest pixel, aspect kept) to `width` columns, centred on white rows."""
    from PIL import Image

    h, w = img.shape[:2]
    rows = max(1, round(h * width / w))
    small = np.asarray(Image.fromarray(np.ascontiguousarray(img)).resize((width, rows), Image.Resampling.NEAREST))
    out = np.full((h, width, img.shape[2]), 255, np.uint8)
    top = (h - rows) // 2
    out[top:top + rows] = small
    return out


def font():
    """The monospaced font drawn into pictures (DejaVu Sans Mono 12 from matplotlib, or PIL's default)."""
    return _font()


@functools.lru_cache(maxsize=1)
def _font():
    from matplotlib import font_manager
    from PIL import ImageFont

    try:
        return ImageFont.truetype(font_manager.findfont("DejaVu Sans Mono"), 12)
    except OSError:
        return ImageFont.load_default()


@functools.lru_cache(maxsize=64)
def _legend(h, vmax, cmap, label) -> np.ndarray:
    """The colour bar strip of heat() (kept: a slider that moves something else redraws the same one)."""
    from PIL import Image, ImageDraw

    if cmap == "fire":
        lut = (np.c_[_fire(np.linspace(0, 1, 256)), np.ones(256)] * 255).round().astype(np.uint8)
    else:
        lut = _lut(cmap)
    bar = np.full((h, LEGEND_WIDTH, 4), 255, np.uint8)
    m = min(20, h // 4)                 # margins for the end labels (a short map keeps a ramp)
    ramp = lut[np.linspace(255, 0, h - 2 * m).astype(np.intp)]
    bar[m:h - m, 8:30] = ramp[:, None, :]
    pil = Image.fromarray(bar)
    draw = ImageDraw.Draw(pil)
    draw.text((34, 14), f"{vmax:.3g}", fill=(0, 0, 0, 255), font=font())
    draw.text((34, h - 30), "0", fill=(0, 0, 0, 255), font=font())
    lines = [textwrap.fill(part, 11) for part in label.replace(" - ", "\n- ").split("\n")]
    draw.multiline_text((34, h // 2 - 14), "\n".join(lines), fill=(0, 0, 0, 255), font=font())
    out = np.asarray(pil).copy()
    out.flags.writeable = False     # shared between calls
    return out


# ---------------------------------------------------------------------------------------------------------------
# Words in pictures: titles over panels, labels beside the rows and columns of a grid
# ---------------------------------------------------------------------------------------------------------------
INK, PAPER = (20, 20, 24, 255), (255, 255, 255, 255)


def label(image, text: str) -> np.ndarray:
    """A copy of the image with a short text in a dark box at its top-left corner (same shape, uint8)."""
    out = np.array(image, np.uint8, copy=True)
    patch = _label_patch(text)
    h, w = min(patch.shape[0], out.shape[0]), min(patch.shape[1], out.shape[1])
    out[:h, :w] = patch[:h, :w]
    return out


@functools.lru_cache(maxsize=64)
def _label_patch(text: str) -> np.ndarray:
    """The dark box with the text in white, made once per text (a slider move redraws the same labels)."""
    from PIL import Image, ImageDraw

    probe = ImageDraw.Draw(Image.new("RGBA", (1, 1)))
    box = probe.textbbox((4, 3), text, font=font())
    pil = Image.new("RGBA", (box[2] + 4, box[3] + 3), (0, 0, 0, 255))
    ImageDraw.Draw(pil).text((4, 3), text, fill=PAPER, font=font())
    out = np.asarray(pil).copy()
    out.flags.writeable = False
    return out


def grid_labels(grid, rows, cols, *, first: float, step: float, row_title: str = "", col_title: str = "",
                margin: int = 104) -> np.ndarray:
    """A grid image with its row labels on the left and its column labels (read upwards) on top.

    first: the pixel centre of the first row and column; step: the distance between consecutive ones.
    """
    g = np.asarray(grid, np.uint8)
    upper, left = _grid_margins(tuple(rows), tuple(cols), g.shape[0], g.shape[1], float(first), float(step),
                                row_title, col_title, int(margin))
    return np.vstack([upper, np.hstack([left, g])])


@functools.lru_cache(maxsize=16)
def _grid_margins(rows, cols, h, w, first, step, row_title, col_title, margin):
    """The label strips of grid_labels: (the top strip with its corner, the left strip), made once per layout."""
    from PIL import Image, ImageDraw

    left = Image.new("RGBA", (margin, h), PAPER)
    draw = ImageDraw.Draw(left)
    for i, text in enumerate(rows):
        draw.text((margin - 4, first + i * step), text, fill=INK, font=font(), anchor="rm")
    columns = Image.new("RGBA", (margin, w), PAPER)          # drawn as rows, then turned a quarter left
    draw = ImageDraw.Draw(columns)
    for j, text in enumerate(cols):
        draw.text((4, first + j * step), text, fill=INK, font=font(), anchor="lm")
    corner = Image.new("RGBA", (margin, margin), PAPER)
    draw = ImageDraw.Draw(corner)
    draw.text((margin - 4, margin - 4), f"{col_title} →", fill=INK, font=font(), anchor="rd")
    draw.text((4, margin // 2), f"{row_title} ↓", fill=INK, font=font(), anchor="lm")
    upper = np.hstack([np.asarray(corner), np.asarray(columns.rotate(90, expand=True))])
    left = np.asarray(left).copy()
    upper.flags.writeable = left.flags.writeable = False
    return upper, left


# ---------------------------------------------------------------------------------------------------------------
# Rows of panels, for people to look at
# ---------------------------------------------------------------------------------------------------------------
def alpha_image(frame) -> np.ndarray:
    """A frame's destination alpha as its own opaque grey picture (H, W, 4) uint8: alpha 0 black, 1 white."""
    a = np.asarray(frame)
    if a.ndim != 3 or a.shape[2] != 4:
        raise ValueError(_("destination alpha needs an RGBA frame (H, W, 4), got shape {shape}").format(
            shape=a.shape))
    g = a[..., 3] if a.dtype == np.uint8 else (np.clip(a[..., 3], 0, 1) * 255).round().astype(np.uint8)
    return np.dstack([g, g, g, np.full(g.shape, 255, np.uint8)])


def _shown(im) -> np.ndarray:
    """What the screen shows: a colour frame's opaque RGB (the buffer's alpha is not a colour), other arrays as given."""
    a = np.asarray(im)
    if a.ndim == 3 and a.shape[2] == 4:
        a = shown(a)
    elif a.dtype == bool:
        a = a.astype(np.float64)
    return a


def panels(*images, titles=(), size: float = 3.4, cols: int | None = None, vmin=None, vmax=None, cmap: str = "gray"):
    """A matplotlib figure: images in a row (widths by aspect) or a grid of cols columns, each with its title.

    Colour frames are shown opaque; 2-D arrays (masks, stencil values, errors) through cmap between vmin and vmax.
    """
    import matplotlib.pyplot as plt

    if not images:
        raise ValueError(_("show() needs at least one image"))
    titles = list(titles) + [""] * (len(images) - len(titles))
    shown = [_shown(im) for im in images]
    if cols is None:
        ratios = [im.shape[1] / im.shape[0] for im in shown]
        fig, axes = plt.subplots(1, len(shown), figsize=(size * sum(ratios), size), squeeze=False,
                                 gridspec_kw={"width_ratios": ratios})
    else:
        rows = (len(shown) + cols - 1) // cols
        fig, axes = plt.subplots(rows, cols, figsize=(size * cols, size * rows), squeeze=False)
    for ax in axes.ravel():
        ax.axis("off")
    for ax, im, title in zip(axes.ravel(), shown, titles):
        ax.imshow(im, cmap=cmap, vmin=vmin, vmax=vmax, interpolation="nearest")
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return fig


def show(*images, titles=(), size: float = 3.4, cols: int | None = None, vmin=None, vmax=None, cmap: str = "gray"):
    """Show images side by side with titles (the notebooks' one show()); see panels() for the arguments."""
    import matplotlib.pyplot as plt

    panels(*images, titles=titles, size=size, cols=cols, vmin=vmin, vmax=vmax, cmap=cmap)
    plt.show()
