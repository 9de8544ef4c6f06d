"""The one headless OpenGL context of the process.

Linux: EGL (no X server needed; Mesa llvmpipe on a plain CPU, or a GPU's driver).
macOS and Windows: moderngl's native standalone context.
``GLFX_BACKEND`` overrides the choice: ``egl``, ``native`` or ``auto`` (the default).
``GLFX_EGL_DEVICE`` picks an EGL device by index (NVIDIA machines with several devices).
"""
from __future__ import annotations

import os
import sys
import threading
from .i18n import N_, _

BACKENDS = ("auto", "egl", "native")
REQUIRE = 330

_ctx = None
_backend = None
_owner = None          # the thread that made the context: every GL call must come from it
PYOPENGL_PLATFORMS = {"egl": ("egl",), "native": ("glx", "wgl", "darwin", "nt", "windows")}
_malloc_trim = None   # glibc's malloc_trim, looked up on first use (False where there is none)
_pending: list = []   # raw GL names of collected objects, deleted by collect() on the GL thread

INSTALL_HINTS = {
    "linux": N_(
        "Install Mesa's EGL and OpenGL drivers, which run OpenGL on the CPU when there is no GPU:\n"
        "  Debian/Ubuntu: sudo apt-get install libegl1 libegl-mesa0 libgl1 libgl1-mesa-dri libgbm1\n"
        "  Fedora:        sudo dnf install mesa-libEGL mesa-dri-drivers\n"
        "  conda:         conda install -c conda-forge mesa-libegl-cos7-x86_64 (or use the system packages)\n"
        "On a machine with an NVIDIA GPU, try GLFX_EGL_DEVICE=0, 1, ... to choose the EGL device."
    ),
    "darwin": N_("macOS ships OpenGL; check that Python is not running under an unsupported emulator, "
                 "and reinstall moderngl/glcontext with `pip install --force-reinstall moderngl glcontext`."),
    "win32": N_("Update the graphics driver, or install Mesa for Windows (opengl32.dll from the mesa-dist-win "
                "project) next to python.exe to run OpenGL on the CPU."),
}


class NoOpenGLError(RuntimeError):
    """No OpenGL context could be created; the message says what was tried and what to install."""


def _wanted_backend() -> str:
    name = os.environ.get("GLFX_BACKEND", "auto").strip().lower()
    if name not in BACKENDS:
        raise ValueError(_("GLFX_BACKEND={name!r} is not a backend; valid names: {value}").format(
                             name=name, value=', '.join(BACKENDS)))
    return name


def _attempts(name: str) -> list[str]:
    if name == "auto":
        return ["egl", "native"] if sys.platform.startswith("linux") else ["native"]
    return [name]


def _egl_device():
    raw = os.environ.get("GLFX_EGL_DEVICE")
    if raw is None or raw.strip() == "":
        return None
    try:
        device = int(raw)
    except ValueError:
        device = -1
    if device < 0:
        raise ValueError(_("GLFX_EGL_DEVICE={raw!r} is not an EGL device index; valid values are whole numbers 0, "
                           "1, 2, ... (0 is the first device), or leave it unset for the default device").format(
                             raw=raw))
    return device


def _check_pyopengl_platform(backend: str) -> None:
    """PyOpenGL (stencil, blend colour, clip distances) must talk to the same OpenGL as moderngl's context."""
    raw = os.environ.get("PYOPENGL_PLATFORM")
    valid = PYOPENGL_PLATFORMS[backend]
    if raw is not None and raw.strip().lower() not in valid:
        raise ValueError(
            _("PYOPENGL_PLATFORM={raw!r} makes PyOpenGL use another OpenGL than glfx's {backend} context (stencil "
              "readback would be all zeros); valid values with GLFX_BACKEND={backend}: {value}. Unset "
              "PYOPENGL_PLATFORM and glfx sets it itself.").format(
                raw=raw, backend=backend, value=', '.join(valid)))


def _create(backend: str):
    import moderngl

    if backend == "egl":
        # PyOpenGL must talk to the same EGL context as moderngl (stencil and the few calls moderngl lacks).
        _check_pyopengl_platform("egl")
        kwargs = {"backend": "egl", "require": REQUIRE}
        device = _egl_device()
        if device is not None:
            kwargs["device_index"] = device
        ctx = moderngl.create_standalone_context(**kwargs)
        os.environ.setdefault("PYOPENGL_PLATFORM", "egl")   # before PyOpenGL is first imported (rawgl)
        return ctx
    _check_pyopengl_platform("native")
    return moderngl.create_standalone_context(require=REQUIRE)


def owner_thread():
    """The thread that made the OpenGL context (None before the first context() call)."""
    return _owner


def check_thread(what: str = "OpenGL") -> None:
    """RuntimeError unless this is the thread that owns the context (GL calls elsewhere silently do nothing)."""
    here = threading.current_thread()
    if _owner is not None and here is not _owner:
        raise RuntimeError(_("{what} must run on the thread that owns the OpenGL context ({name}), not on {name2}: "
                             "OpenGL calls from another thread silently do nothing. Render in a notebook cell, or "
                             "hand the work to that thread (glfx.viewer.Figure.set does).").format(
                               what=what, name=_owner.name, name2=here.name))


def context():
    """The process's headless moderngl context (made on first use, then reused, on the thread that made it)."""
    global _ctx, _backend, _owner
    if _ctx is not None:
        check_thread()
        return _ctx
    name = _wanted_backend()
    errors = []
    for backend in _attempts(name):
        try:
            _ctx = _create(backend)
        except ValueError:  # a setting is wrong: say so, do not try the next backend
            raise
        except Exception as exc:  # glcontext raises bare Exceptions with terse messages
            errors.append(f"  {backend}: {type(exc).__name__}: {exc}")
            continue
        _backend, _owner = backend, threading.current_thread()
        _steady_heap()
        _ctx.gc_mode = "context_gc"   # a collected moderngl object is queued, and released by collect()
        return _ctx
    platform = "linux" if sys.platform.startswith("linux") else sys.platform
    raise NoOpenGLError(_("glfx could not create an OpenGL {version} context.\nTried:\n{errors}\n{hints}\n"
                          "Set GLFX_BACKEND to one of {backends} to force a backend.").format(
        version=f"{REQUIRE // 100}.{REQUIRE % 100 // 10}", errors="\n".join(errors),
        hints=_(INSTALL_HINTS.get(platform, INSTALL_HINTS["linux"])), backends=", ".join(BACKENDS)))


def info() -> dict:
    """Which OpenGL runs here: renderer, version, vendor and backend."""
    ctx = context()
    return {
        "renderer": ctx.info["GL_RENDERER"],
        "version": ctx.info["GL_VERSION"],
        "vendor": ctx.info["GL_VENDOR"],
        "backend": _backend,
    }


def is_software() -> bool:
    """True when OpenGL runs on the CPU (Mesa llvmpipe, softpipe or Microsoft's GDI renderer)."""
    r = info()["renderer"].lower()
    return any(word in r for word in ("llvmpipe", "softpipe", "swrast", "gdi generic"))


# ---------------------------------------------------------------------------------------------------------------
# GL objects: released when collected (on the GL thread), and counted
# ---------------------------------------------------------------------------------------------------------------
class Closable:
    """What owns GL objects: close() releases them once (again is a no-op), `with` closes, a closed one refuses use."""

    closed = False

    def close(self) -> None:
        """Release every GL object this made; using it afterwards raises RuntimeError."""
        if self.closed:
            return
        self.closed = True
        self._release_all()

    def _release_all(self) -> None:
        raise NotImplementedError

    def _check_open(self) -> None:
        if self.closed:
            name = type(self).__name__
            raise RuntimeError(_("this {name} was closed (its GL objects are released); make a new {name}").format(
                                   name=name))

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def defer_delete(kind: str, name: int) -> None:
    """Queue a raw GL name for deletion by the next collect() (safe from __del__, on any thread)."""
    if kind not in ("renderbuffers", "framebuffers"):
        raise ValueError(_("defer_delete takes renderbuffers or framebuffers, got {kind!r}").format(kind=kind))
    _pending.append((kind, int(name)))


def collect() -> int:
    """Release the GL objects of garbage-collected glfx and moderngl objects; call on the GL thread. How many."""
    if _ctx is None:
        return 0
    count, queue = 0, _ctx.objects
    while queue:  # ctx.gc() as moderngl writes it, minus the objects released before they were collected
        obj = queue.popleft()
        if hasattr(obj, "release"):
            obj.release()
            count += 1
    if _pending:
        from OpenGL.raw.GL.VERSION import GL_3_0 as gl3

        while _pending:
            kind, name = _pending.pop()
            ids = (gl3.GLuint * 1)(name)
            (gl3.glDeleteRenderbuffers if kind == "renderbuffers" else gl3.glDeleteFramebuffers)(1, ids)
            count += 1
    if count:
        trim_heap()
    return count


def _steady_heap() -> None:
    """Large numpy arrays (a chapter's reference images, 100 MB in 02) are given their own pages and returned to the
    system when freed: glibc otherwise raises its mmap threshold after the first such free, and a re-run cell then
    leaves the kernel at its peak. M_MMAP_THRESHOLD = 1 MiB, fixed (glibc only; elsewhere nothing to do)."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6").mallopt(-3, 1 << 20)   # M_MMAP_THRESHOLD
    except (OSError, AttributeError):
        pass


def trim_heap() -> None:
    """Give freed heap memory back to the system (glibc's malloc_trim): llvmpipe's framebuffers and compiled
    shaders are large, and a re-run cell would otherwise leave the kernel's resident memory at its peak."""
    global _malloc_trim
    if _malloc_trim is None:
        try:
            import ctypes

            _malloc_trim = ctypes.CDLL("libc.so.6").malloc_trim
        except (OSError, AttributeError):  # not glibc (macOS, Windows, musl): nothing to do
            _malloc_trim = False
    if _malloc_trim:
        _malloc_trim(0)


def _gl_kinds():
    from OpenGL.raw.GL.VERSION import GL_1_1 as gl1, GL_1_5 as gl15, GL_2_0 as gl2, GL_3_0 as gl3

    return {  # kind: (is-a test, a fresh name, its deletion)
        "buffers": (gl15.glIsBuffer, gl15.glGenBuffers, gl15.glDeleteBuffers),
        "textures": (gl1.glIsTexture, gl1.glGenTextures, gl1.glDeleteTextures),
        "renderbuffers": (gl3.glIsRenderbuffer, gl3.glGenRenderbuffers, gl3.glDeleteRenderbuffers),
        "framebuffers": (gl3.glIsFramebuffer, gl3.glGenFramebuffers, gl3.glDeleteFramebuffers),
        "vertex arrays": (gl3.glIsVertexArray, gl3.glGenVertexArrays, gl3.glDeleteVertexArrays),
        "programs": (gl2.glIsProgram, None, None),
    }, gl3.GLuint, gl2


def live_objects() -> dict:
    """How many GL objects of each kind exist now in the context, asked of OpenGL itself (glIsBuffer, ...).

    Every name from 1 up to a freshly generated one is tested: drivers that hand out names above those in use
    (Mesa does) are counted exactly. Collected objects are released first (collect()).
    """
    context()
    collect()
    kinds, GLuint, gl2 = _gl_kinds()
    gl2.glUseProgram(0)  # a deleted program stays alive while it is the current one (moderngl binds its own per draw)
    out = {}
    for kind, (is_a, gen, delete) in kinds.items():
        if gen is None:          # programs share their names with shaders: a fresh shader name bounds both
            top = int(gl2.glCreateShader(0x8B31))   # GL_VERTEX_SHADER
            gl2.glDeleteShader(top)
        else:
            ids = (GLuint * 1)()
            gen(1, ids)
            top = int(ids[0])
            delete(1, ids)
        out[kind] = sum(1 for name in range(1, top) if is_a(name))
    return out
