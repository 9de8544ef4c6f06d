"""An offscreen framebuffer: RGBA8 (or RGB8) colour, 24-bit depth, 8-bit stencil, read back top-down.

With ``samples=4`` the framebuffer is multisampled (antialiased edges, for the pictures students look at): it is
drawn into as usual, and every read-back first resolves it (glBlitFramebuffer into a single-sample framebuffer of
the same size: colour averaged over the samples; depth and stencil one sample each). Pixel-exact work (numpy
references, stencil and artefact pixel counts, exercise checks) uses the default single-sample framebuffer.
"""
from __future__ import annotations

import numpy as np

from . import gpu, rawgl, transforms as T
from .i18n import _


MAX_SIDE = 8192


def _check_size(size) -> tuple[int, int]:
    """(width, height) as two ints from 1 to MAX_SIDE; '64', (64,), (64.5, 64) or (True, 64) are refused."""
    message = _("size must be (width, height): two whole numbers of pixels from 1 to {max}, got {size!r}").format(
        max=MAX_SIDE, size=size)
    try:
        if isinstance(size, (str, bytes)) or np.ndim(size) != 1 or len(size) != 2:
            raise ValueError(message)
        return tuple(T.whole(v, "size", 1, MAX_SIDE) for v in size)
    except (TypeError, ValueError):
        raise ValueError(message) from None


SAMPLES = (0, 2, 4)     # 0: single-sample; 2 or 4 samples per pixel (llvmpipe's GL_MAX_SAMPLES is 4)


def _check_samples(samples) -> int:
    if samples not in SAMPLES or isinstance(samples, bool):
        raise ValueError(_("samples must be one of {valid} (0 = single-sample), got {samples!r}").format(
            valid=SAMPLES, samples=samples))
    return int(samples)


_DEFAULT_FRAMEBUFFERS: dict = {}


def _no_framebuffer(ctx):
    """moderngl's wrapper of framebuffer 0 (none of ours) for this context, made once: what to bind before ours go."""
    fbo = _DEFAULT_FRAMEBUFFERS.get(id(ctx))
    if fbo is None:
        fbo = _DEFAULT_FRAMEBUFFERS[id(ctx)] = ctx.detect_framebuffer(0)
    return fbo


def unbind(ctx) -> None:
    """Bind framebuffer 0 (none of ours) through moderngl, before deleting a framebuffer that may be bound (a
    framebuffer deleted while moderngl still remembers it bound would be bound again: see Target.close)."""
    _no_framebuffer(ctx).use()


class Target(gpu.Closable):
    """An offscreen framebuffer with colour, depth and stencil; reused across frames, resizable; close() frees it."""

    def __init__(self, size=(512, 512), *, alpha: bool = True, samples: int = 0):
        _check_size(size)
        self.alpha = T.boolean(alpha, "alpha")
        self.samples = _check_samples(samples)
        self.ctx = gpu.context()
        self._fbo_id = None
        self._ds_id = None
        self._color = None
        self._resolve = None      # (colour renderbuffer, depth-stencil id, framebuffer id) of a multisampled target
        self._frames = ()         # the moderngl wrappers: (multisampled, resolve) or (single-sample,)
        self.draft = False        # a multisampled target drawing single-sample for now (set_draft)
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
        self._color, self._ds_id, self._fbo_id = self._framebuffer(size, self.samples)
        self._frames = (self.ctx.detect_framebuffer(self._fbo_id),)
        if self.samples:
            self._resolve = self._framebuffer(size, 0)
            self._frames += (self.ctx.detect_framebuffer(self._resolve[2]),)
        self.fbo = self._frames[-1] if self.draft else self._frames[0]
        self.size = size
        self._rgba = np.empty((size[1], size[0], 4), np.uint8)
        self.use()

    def _framebuffer(self, size, samples) -> tuple:
        """A framebuffer with a colour and a depth-stencil renderbuffer: (colour, depth-stencil id, framebuffer id)."""
        gl = rawgl.GL()
        w, h = size
        color = self.ctx.renderbuffer(size, components=4 if self.alpha else 3, samples=samples)
        ds_id = int(gl.glGenRenderbuffers(1))
        gl.glBindRenderbuffer(gl.GL_RENDERBUFFER, ds_id)
        if samples:
            gl.glRenderbufferStorageMultisample(gl.GL_RENDERBUFFER, samples, gl.GL_DEPTH24_STENCIL8, w, h)
        else:
            gl.glRenderbufferStorage(gl.GL_RENDERBUFFER, gl.GL_DEPTH24_STENCIL8, w, h)
        fbo_id = int(gl.glGenFramebuffers(1))
        gl.glBindFramebuffer(gl.GL_FRAMEBUFFER, fbo_id)
        gl.glFramebufferRenderbuffer(gl.GL_FRAMEBUFFER, gl.GL_COLOR_ATTACHMENT0, gl.GL_RENDERBUFFER, color.glo)
        gl.glFramebufferRenderbuffer(gl.GL_FRAMEBUFFER, gl.GL_DEPTH_STENCIL_ATTACHMENT, gl.GL_RENDERBUFFER, ds_id)
        status = gl.glCheckFramebufferStatus(gl.GL_FRAMEBUFFER)
        if status != gl.GL_FRAMEBUFFER_COMPLETE:
            raise RuntimeError(_("offscreen framebuffer incomplete (status 0x{value:04x}, {samples} "
                                 "samples)").format(
                                value=int(status), samples=samples))
        return color, ds_id, fbo_id

    def set_draft(self, on: bool) -> None:
        """A multisampled target draws single-sample while on (straight into its resolve framebuffer, read back as
        it is): the quick frames of a control being dragged; the still frame is drawn antialiased again. No effect
        on a single-sample target. The framebuffer bound changes: call before a frame, not between its passes."""
        self._check_open()
        self.draft = bool(on) and self.samples > 0
        self.fbo = self._frames[-1] if self.draft else self._frames[0]

    def set_samples(self, samples: int) -> None:
        """Switch between single-sample (0) and multisampled (2, 4) storage; reallocates only on a change."""
        samples = _check_samples(samples)
        self._check_open()
        if samples != self.samples:
            size, self.samples = self.size, samples
            self.draft = self.draft and samples > 0
            self.release()
            self.resize(size)

    def release(self) -> None:
        """Free the GL objects (the Target can be resized again afterwards)."""
        if self.fbo is None:
            return
        gl = rawgl.GL()
        # moderngl remembers the framebuffer it bound last and binds it again after making a new one
        # (ctx.framebuffer(...)); deleted here with raw GL, that would be a name that no longer exists
        # (GL_INVALID_OPERATION, left for the next PyOpenGL call to raise). Bind the default one through moderngl first.
        _no_framebuffer(self.ctx).use()
        for fbo in self._frames:
            fbo.release()                   # the detected wrapper deletes the framebuffer (glDeleteFramebuffers)
        gl.glDeleteRenderbuffers(1, [self._ds_id])
        self._color.release()
        if self._resolve is not None:
            gl.glDeleteRenderbuffers(1, [self._resolve[1]])
            self._resolve[0].release()
        self.fbo = self._color = self._ds_id = self._fbo_id = self._resolve = None
        self._frames = ()

    def _release_all(self) -> None:  # close(): the framebuffer and its renderbuffers, for good
        self.release()

    def __del__(self):
        # Collected without close(): moderngl queues the colour renderbuffer itself (gc_mode "context_gc"), not
        # the framebuffer it only detected; the raw names are queued here. gpu.collect() frees them all.
        if getattr(self, "_ds_id", None) is not None and gpu is not None:   # (gpu is None at interpreter exit)
            gpu.defer_delete("renderbuffers", self._ds_id)
            gpu.defer_delete("framebuffers", self._fbo_id)
            if getattr(self, "_resolve", None) is not None:
                gpu.defer_delete("renderbuffers", self._resolve[1])
                gpu.defer_delete("framebuffers", self._resolve[2])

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
    def _resolved(self, bits) -> int:
        """The framebuffer to read from: this one, or (multisampled) its samples resolved into the single-sample one."""
        if not self.samples:
            return self._fbo_id
        if self.draft:
            return self._resolve[2]
        gl = rawgl.GL()
        w, h = self.size
        gl.glBindFramebuffer(gl.GL_READ_FRAMEBUFFER, self._fbo_id)
        gl.glBindFramebuffer(gl.GL_DRAW_FRAMEBUFFER, self._resolve[2])
        gl.glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, bits, gl.GL_NEAREST)
        return self._resolve[2]

    def read(self) -> np.ndarray:
        """The colour buffer as a top-down uint8 array of shape (H, W, 4) (alpha 255 on an RGB target)."""
        self._check_open()
        if self.samples and not self.draft:
            gl = rawgl.GL()
            fbo_id = self._resolved(gl.GL_COLOR_BUFFER_BIT)
            gl.glBindFramebuffer(gl.GL_READ_FRAMEBUFFER, fbo_id)
            gl.glPixelStorei(gl.GL_PACK_ALIGNMENT, 1)
            w, h = self.size
            gl.glReadPixels(0, 0, w, h, gl.GL_RGBA, gl.GL_UNSIGNED_BYTE, self._rgba)
            self.use()
        else:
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
        gl.glBindFramebuffer(gl.GL_READ_FRAMEBUFFER,
                             self._resolved(gl.GL_DEPTH_BUFFER_BIT | gl.GL_STENCIL_BUFFER_BIT))
        gl.glPixelStorei(gl.GL_PACK_ALIGNMENT, 1)
        data = gl.glReadPixels(0, 0, w, h, fmt, gl_type)
        self.use()
        return np.frombuffer(data, dtype).reshape(h, w)[::-1].copy()
