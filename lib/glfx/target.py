"""An offscreen framebuffer: RGBA8 (or RGB8) colour, 24-bit depth, 8-bit stencil, read back top-down."""
from __future__ import annotations

import numpy as np

from . import gpu, rawgl
from .i18n import _


def _check_size(size) -> tuple[int, int]:
    try:
        w, h = (int(size[0]), int(size[1]))
    except (TypeError, ValueError, IndexError):
        raise ValueError(_("size must be (width, height) in pixels, got {size!r}").format(size=size)) from None
    if w < 1 or h < 1 or w > 8192 or h > 8192:
        raise ValueError(_("size must be between (1, 1) and (8192, 8192) pixels, got {size!r}").format(size=size))
    return w, h


class Target(gpu.Closable):
    """An offscreen framebuffer with colour, depth and stencil; reused across frames, resizable; close() frees it."""

    def __init__(self, size=(512, 512), *, alpha: bool = True):
        self.ctx = gpu.context()
        self.alpha = bool(alpha)
        self._fbo_id = None
        self._ds_id = None
        self._color = None
        self.fbo = None
        self.resize(size)

    # -- allocation -----------------------------------------------------------------
    def resize(self, size) -> None:
        """Reallocate the attachments for a new (width, height); a no-op when the size is unchanged."""
        size = _check_size(size)
        self._check_open()
        if self.fbo is not None and size == self.size:
            return
        self.release()
        gpu.collect()
        gl = rawgl.GL()
        w, h = size
        self._color = self.ctx.renderbuffer(size, components=4 if self.alpha else 3)
        self._ds_id = int(gl.glGenRenderbuffers(1))
        gl.glBindRenderbuffer(gl.GL_RENDERBUFFER, self._ds_id)
        gl.glRenderbufferStorage(gl.GL_RENDERBUFFER, gl.GL_DEPTH24_STENCIL8, w, h)
        self._fbo_id = int(gl.glGenFramebuffers(1))
        gl.glBindFramebuffer(gl.GL_FRAMEBUFFER, self._fbo_id)
        gl.glFramebufferRenderbuffer(gl.GL_FRAMEBUFFER, gl.GL_COLOR_ATTACHMENT0, gl.GL_RENDERBUFFER, self._color.glo)
        gl.glFramebufferRenderbuffer(gl.GL_FRAMEBUFFER, gl.GL_DEPTH_STENCIL_ATTACHMENT, gl.GL_RENDERBUFFER, self._ds_id)
        status = gl.glCheckFramebufferStatus(gl.GL_FRAMEBUFFER)
        if status != gl.GL_FRAMEBUFFER_COMPLETE:
            raise RuntimeError(_("offscreen framebuffer incomplete (status 0x{value:04x})").format(
                                   value=int(status)))
        self.fbo = self.ctx.detect_framebuffer(self._fbo_id)
        self.size = size
        self._rgba = np.empty((h, w, 4), np.uint8)
        self.use()

    def release(self) -> None:
        """Free the GL objects (the Target can be resized again afterwards)."""
        if self.fbo is None:
            return
        gl = rawgl.GL()
        self.ctx.screen.use() if self.ctx.screen is not None else None
        self.fbo.release()                  # the detected wrapper deletes the framebuffer (glDeleteFramebuffers)
        gl.glDeleteRenderbuffers(1, [self._ds_id])
        self._color.release()
        self.fbo = self._color = self._ds_id = self._fbo_id = None

    def _release_all(self) -> None:  # close(): the framebuffer and its renderbuffers, for good
        self.release()

    def __del__(self):
        # Collected without close(): moderngl queues the colour renderbuffer itself (gc_mode "context_gc"), not
        # the framebuffer it only detected; the raw names are queued here. gpu.collect() frees them all.
        if getattr(self, "_ds_id", None) is not None and gpu is not None:   # (gpu is None at interpreter exit)
            gpu.defer_delete("renderbuffers", self._ds_id)
            gpu.defer_delete("framebuffers", self._fbo_id)

    # -- drawing --------------------------------------------------------------------
    def use(self) -> None:
        """Bind this framebuffer and its full-size viewport."""
        self._check_open()
        self.fbo.use()
        self.ctx.viewport = (0, 0, *self.size)

    def clear(self, color=(0.0, 0.0, 0.0, 1.0), *, depth: float = 1.0, stencil: int = 0) -> None:
        """glClear of colour, depth and stencil (glClearColor, glClearDepth, glClearStencil)."""
        color = tuple(float(c) for c in color) + (1.0,) * (4 - len(color))
        self.use()
        self.fbo.color_mask = (True, True, True, True)
        self.fbo.depth_mask = True
        self.fbo.clear(*color[:4], depth=depth)
        self.clear_stencil(stencil)

    def clear_stencil(self, value: int = 0) -> None:
        """glClearStencil(value); glClear(GL_STENCIL_BUFFER_BIT), whatever the stencil write mask."""
        gl = rawgl.GL()
        self.use()
        old_mask = int(gl.glGetIntegerv(gl.GL_STENCIL_WRITEMASK))
        gl.glStencilMask(0xFF)
        gl.glClearStencil(int(value))
        gl.glClear(gl.GL_STENCIL_BUFFER_BIT)
        gl.glStencilMask(old_mask)

    # -- readback -------------------------------------------------------------------
    def read(self) -> np.ndarray:
        """The colour buffer as a top-down uint8 array of shape (H, W, 4) (alpha 255 on an RGB target)."""
        self._check_open()
        self.fbo.read_into(self._rgba, components=4, alignment=1)
        return self._rgba[::-1].copy()

    def read_depth(self) -> np.ndarray:
        """The depth buffer as a top-down float32 array of shape (H, W), 0 near to 1 far."""
        gl = rawgl.GL()
        return self._read_plane(gl.GL_DEPTH_COMPONENT, gl.GL_FLOAT, np.float32)

    def read_stencil(self) -> np.ndarray:
        """The stencil buffer as a top-down uint8 array of shape (H, W)."""
        gl = rawgl.GL()
        return self._read_plane(gl.GL_STENCIL_INDEX, gl.GL_UNSIGNED_BYTE, np.uint8)

    def _read_plane(self, fmt, gl_type, dtype) -> np.ndarray:
        gl = rawgl.GL()
        self.use()
        w, h = self.size
        gl.glPixelStorei(gl.GL_PACK_ALIGNMENT, 1)
        data = gl.glReadPixels(0, 0, w, h, fmt, gl_type)
        return np.frombuffer(data, dtype).reshape(h, w)[::-1].copy()
