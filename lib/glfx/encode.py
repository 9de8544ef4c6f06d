"""Frames as bytes: JPEG while a control moves, PNG once still, and the flipbook's budgeted JPEG sweeps.

Shared by ``glfx.viewer`` (the live figure) and ``glfx.flipbook`` (its deck twin), so neither imports the other
for its encoders. Frames are top-down uint8 arrays (H, W, 3 or 4); what is encoded is opaque RGB (``shown``), the colour a
student sees.
"""
from __future__ import annotations

import base64
import io

import numpy as np
import simplejpeg
from PIL import Image
from .i18n import _

DEFAULT_BUDGET = 1_500_000
QUALITIES = (80, 70, 60, 50, 40)
SIDES = (None, 384, 256, 192)


def shown(frame) -> np.ndarray:
    """What a student sees of a frame: the framebuffer's RGB, opaque, as a C-contiguous (H, W, 3) array.

    The colour buffer's alpha is destination alpha, a number blending may read, not a transparency of the picture:
    an RGBA picture would let the page behind show through wherever alpha < 1. Every route that shows a frame
    (viewer, notebook pictures, flipbooks, exports) goes through here; a chapter that wants to show destination
    alpha shows it as its own grey picture. Float frames stay float, uint8 stay uint8; (H, W, 3) passes as it is.
    """
    a = np.asarray(frame)
    if a.ndim != 3 or a.shape[2] not in (3, 4):
        raise ValueError(_("a colour frame is an (H, W, 3) or (H, W, 4) array, got shape {shape}").format(
            shape=a.shape))
    return np.ascontiguousarray(a[..., :3])


def encode_jpeg(frame: np.ndarray, quality: int = 85, subsampling: str = "444") -> bytes:
    """A frame as JPEG bytes (libjpeg-turbo through simplejpeg): its opaque RGB, as shown(). ``subsampling``: the
    chroma's, "444" (full, the default), "422" or "420" (a quarter: smaller frames, colour edges a little soft)."""
    frame = np.asarray(frame)
    if frame.ndim == 3 and frame.shape[2] == 4 and frame.dtype == np.uint8 and frame.flags.c_contiguous:
        # RGBA as it comes from read(): libjpeg-turbo skips the 4th byte itself (same bytes, no RGB copy)
        return simplejpeg.encode_jpeg(frame, quality=quality, colorspace="RGBX", colorsubsampling=subsampling)
    return simplejpeg.encode_jpeg(shown(frame), quality=quality, colorspace="RGB", colorsubsampling=subsampling)


def encode_png(frame: np.ndarray) -> bytes:
    """A frame as lossless PNG bytes of its opaque RGB (shown()): the same colours as its JPEG, no alpha channel."""
    buf = io.BytesIO()
    Image.fromarray(shown(frame)).save(buf, format="PNG", compress_level=1)
    return buf.getvalue()


def _resize(frame: np.ndarray, side):
    """The frame shrunk (Lanczos) so that its longer side is at most `side` pixels; None keeps it."""
    if side is None or max(frame.shape[:2]) <= side:
        return frame
    h, w = frame.shape[:2]
    k = side / max(h, w)
    img = Image.fromarray(shown(frame)).resize((max(1, round(w * k)), max(1, round(h * k))),
                                                                      Image.Resampling.LANCZOS)
    return np.asarray(img)


def encode_frames(frames, budget: int = DEFAULT_BUDGET, quality: int | None = None) -> tuple:
    """JPEG-encode every frame, lowering quality then size until all of them fit the byte budget."""
    if not frames:
        raise ValueError(_("a flipbook needs at least one frame"))
    qualities = (quality,) if quality is not None else QUALITIES
    best = None
    for side in SIDES:
        small = [_resize(np.asarray(f), side) for f in frames]
        for q in qualities:
            blobs = [encode_jpeg(f, q) for f in small]
            total = sum(len(b) for b in blobs) * 4 // 3
            best = (blobs, q, small[0].shape[:2])
            if total <= budget:
                return best
    return best


def data_uri(jpeg: bytes) -> str:
    """JPEG bytes as a data: URI an <img> can show with no file and no network."""
    return "data:image/jpeg;base64," + base64.b64encode(jpeg).decode("ascii")
