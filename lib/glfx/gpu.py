"""The one headless OpenGL context of the process.

Linux: EGL (no X server needed; Mesa llvmpipe on a plain CPU, or a GPU's driver).
macOS and Windows: moderngl's native standalone context.
``GLFX_BACKEND`` overrides the choice: ``egl``, ``native`` or ``auto`` (the default).
``GLFX_EGL_DEVICE`` picks an EGL device by index (NVIDIA machines with several devices).
"""
from __future__ import annotations

import os
import sys

BACKENDS = ("auto", "egl", "native")
REQUIRE = 330

_ctx = None
_backend = None

INSTALL_HINTS = {
    "linux": (
        "Install Mesa's EGL and OpenGL drivers, which run OpenGL on the CPU when there is no GPU:\n"
        "  Debian/Ubuntu: sudo apt-get install libegl1 libegl-mesa0 libgl1 libgl1-mesa-dri libgbm1\n"
        "  Fedora:        sudo dnf install mesa-libEGL mesa-dri-drivers\n"
        "  conda:         conda install -c conda-forge mesa-libegl-cos7-x86_64 (or use the system packages)\n"
        "On a machine with an NVIDIA GPU, try GLFX_EGL_DEVICE=0, 1, ... to choose the EGL device."
    ),
    "darwin": "macOS ships OpenGL; check that Python is not running under an unsupported emulator, "
              "and reinstall moderngl/glcontext with `pip install --force-reinstall moderngl glcontext`.",
    "win32": "Update the graphics driver, or install Mesa for Windows (opengl32.dll from the mesa-dist-win "
             "project) next to python.exe to run OpenGL on the CPU.",
}


class NoOpenGLError(RuntimeError):
    """No OpenGL context could be created; the message says what was tried and what to install."""


def _wanted_backend() -> str:
    name = os.environ.get("GLFX_BACKEND", "auto").strip().lower()
    if name not in BACKENDS:
        raise ValueError(f"GLFX_BACKEND={name!r} is not a backend; valid names: {', '.join(BACKENDS)}")
    return name


def _attempts(name: str) -> list[str]:
    if name == "auto":
        return ["egl", "native"] if sys.platform.startswith("linux") else ["native"]
    return [name]


def _create(backend: str):
    import moderngl

    if backend == "egl":
        # PyOpenGL must talk to the same EGL context as moderngl (stencil and the few calls moderngl lacks).
        os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
        kwargs = {"backend": "egl", "require": REQUIRE}
        device = os.environ.get("GLFX_EGL_DEVICE")
        if device is not None:
            kwargs["device_index"] = int(device)
        return moderngl.create_standalone_context(**kwargs)
    return moderngl.create_standalone_context(require=REQUIRE)


def context():
    """The process's headless moderngl context (made on first use, then reused)."""
    global _ctx, _backend
    if _ctx is not None:
        return _ctx
    name = _wanted_backend()
    errors = []
    for backend in _attempts(name):
        try:
            _ctx = _create(backend)
        except Exception as exc:  # glcontext raises bare Exceptions with terse messages
            errors.append(f"  {backend}: {type(exc).__name__}: {exc}")
            continue
        _backend = backend
        return _ctx
    platform = "linux" if sys.platform.startswith("linux") else sys.platform
    raise NoOpenGLError(
        f"glfx could not create an OpenGL {REQUIRE // 100}.{REQUIRE % 100 // 10} context.\nTried:\n"
        + "\n".join(errors)
        + "\n" + INSTALL_HINTS.get(platform, INSTALL_HINTS["linux"])
        + "\nSet GLFX_BACKEND to one of " + ", ".join(BACKENDS) + " to force a backend."
    )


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
