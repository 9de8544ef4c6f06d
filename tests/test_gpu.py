import os
import subprocess
import sys

import pytest

from glfx import gpu


def test_info_names_the_renderer():
    info = gpu.info()
    assert set(info) == {"renderer", "version", "vendor", "backend"}
    assert info["backend"] in ("egl", "native") and info["renderer"]
    major = int(info["version"].split()[0].split(".")[0])
    assert major >= 3


def _run(code, **env):
    e = {**os.environ, **env}
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=e, timeout=120)


def test_bad_backend_name_lists_valid_ones():
    p = _run("from glfx import gpu; gpu.context()", GLFX_BACKEND="vulkan")
    assert p.returncode != 0
    assert "ValueError" in p.stderr and "valid names: auto, egl, native" in p.stderr


def test_forced_egl_backend_works():
    p = _run("from glfx import gpu; print(gpu.info()['backend'])", GLFX_BACKEND="egl")
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "egl"


def test_no_opengl_error_says_what_was_tried_and_what_to_install(monkeypatch):
    def fail(backend):
        raise Exception(f"{backend}: eglGetDisplay failed")

    monkeypatch.setattr(gpu, "_ctx", None)
    monkeypatch.setattr(gpu, "_create", fail)
    monkeypatch.setenv("GLFX_BACKEND", "auto")
    with pytest.raises(gpu.NoOpenGLError) as err:
        gpu.context()
    msg = str(err.value)
    assert "Tried:" in msg and "egl: Exception: egl: eglGetDisplay failed" in msg
    if sys.platform.startswith("linux"):
        assert "libegl-mesa0" in msg and "libgl1-mesa-dri" in msg


@pytest.mark.parametrize("env, words", [
    ({"GLFX_EGL_DEVICE": "abc"}, ["GLFX_EGL_DEVICE='abc'", "valid values are whole numbers 0, 1, 2"]),
    ({"GLFX_EGL_DEVICE": "-1"}, ["GLFX_EGL_DEVICE='-1'", "valid values are whole numbers"]),
    ({"PYOPENGL_PLATFORM": "osmesa", "GLFX_BACKEND": "egl"}, ["PYOPENGL_PLATFORM='osmesa'", "valid values", "egl"]),
])
def test_bad_environment_variables_are_named_with_their_valid_values(env, words):
    p = _run("from glfx import gpu; gpu.context()", **env)
    assert p.returncode != 0
    last = p.stderr.strip().splitlines()[-1]
    assert last.startswith("ValueError"), p.stderr
    for w in words:
        assert w in last, last


def test_the_context_refuses_other_threads_with_the_thread_rule():
    import threading

    gpu.context()
    box = {}

    def worker():
        try:
            gpu.context()
        except RuntimeError as exc:
            box["msg"] = str(exc)

    t = threading.Thread(target=worker, name="worker-7")
    t.start()
    t.join()
    assert "worker-7" in box["msg"] and "owns the OpenGL context" in box["msg"] and "MainThread" in box["msg"]
