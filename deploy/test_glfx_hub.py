"""The hub's settings and helpers without a running hub (make test-hub runs these first)."""
from __future__ import annotations

import pathlib
import resource
import subprocess
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

import glfx_hub  # noqa: E402

TEST_ENV = {"GLFX_HUB_MODE": "test", "GLFX_HUB_HOMES": "/nonexistent/homes", "GLFX_HUB_PASSWORD": "eight chars"}


@pytest.mark.parametrize("text, expected", [("512M", 512 * 2 ** 20), ("2G", 2 * 2 ** 30), ("1.5g", 3 * 2 ** 29),
                                            ("4096", 4096), ("1GiB", 2 ** 30)])
def test_sizes_are_read_in_powers_of_1024(text, expected):
    assert glfx_hub.parse_size(text) == expected


@pytest.mark.parametrize("text", ["", "-1G", "0", "two gigs", "2P"])
def test_a_bad_size_names_the_variable_and_the_valid_forms(text):
    with pytest.raises(ValueError, match=r"GLFX_HUB_MEM_LIMIT must be a positive size such as 512M"):
        glfx_hub.parse_size(text, "GLFX_HUB_MEM_LIMIT")


def test_defaults_are_a_real_class_on_loopback():
    s = glfx_hub.Settings.from_env({})
    assert (s.mode, s.ip, s.port, s.threads, s.mem_limit) == ("system", "127.0.0.1", 8000, 1, 2 * 2 ** 30)
    assert s.notebooks == glfx_hub.ROOT / "notebooks"


@pytest.mark.parametrize("env, message", [
    ({"GLFX_HUB_MODE": "docker"}, "GLFX_HUB_MODE must be one of system, test"),
    ({"GLFX_HUB_MODE": "test"}, "needs GLFX_HUB_HOMES"),
    ({**TEST_ENV, "GLFX_HUB_PASSWORD": "short"}, "8 characters or more"),
    ({"GLFX_HUB_THREADS": "0"}, "GLFX_HUB_THREADS must be a whole number from 1 to 256, got '0'"),
    ({"GLFX_HUB_PORT": "http"}, "GLFX_HUB_PORT must be a whole number"),
    ({"GLFX_HUB_USERS": "ada, Bob Smith"}, "'Bob Smith' are not valid user names"),
    ({"GLFX_HUB_NOTEBOOKS": "/"}, "is not a folder of notebooks"),
])
def test_bad_settings_say_what_is_wrong(env, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(")):
        glfx_hub.Settings.from_env(env)


def test_the_course_is_copied_once_and_a_students_work_is_never_overwritten(tmp_path):
    home = tmp_path / "ada"
    assert glfx_hub.copy_course(glfx_hub.ROOT / "notebooks", home)
    copied = home / glfx_hub.COURSE_DIR / "00_introduction.ipynb"
    assert copied.read_bytes() == (glfx_hub.ROOT / "notebooks" / "00_introduction.ipynb").read_bytes()
    copied.write_text("the student's own work")
    assert not glfx_hub.copy_course(glfx_hub.ROOT / "notebooks", home)
    assert copied.read_text() == "the student's own work"


def test_the_memory_cap_holds_in_a_child_process():
    code = ("import sys; sys.path.insert(0, %r); import glfx_hub, resource; glfx_hub.limit_memory(256 * 2 ** 20)\n"
            "try:\n    bytearray(300 * 2 ** 20)\nexcept MemoryError:\n    print('refused')\n"
            "print(resource.getrlimit(resource.RLIMIT_DATA)[0])" % str(glfx_hub.HERE))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.split() == ["refused", str(256 * 2 ** 20)], out.stderr
    assert resource.getrlimit(resource.RLIMIT_DATA)[0] != 256 * 2 ** 20   # this process is untouched


def test_configure_fills_jupyterhubs_config(tmp_path):
    from traitlets.config import Config

    c = Config()
    s = glfx_hub.configure(c, {**TEST_ENV, "GLFX_HUB_STATE": str(tmp_path), "GLFX_HUB_USERS": "ada,bruno",
                               "GLFX_HUB_MEM_LIMIT": "1G", "GLFX_HUB_THREADS": "2"})
    assert c.JupyterHub.bind_url == "http://127.0.0.1:8000"
    assert c.JupyterHub.spawner_class is glfx_hub.SandboxSpawner
    assert c.Authenticator.allowed_users == {"ada", "bruno"}
    assert c.Spawner.mem_limit == 2 ** 30 == s.mem_limit
    assert c.Spawner.environment["LP_NUM_THREADS"] == "2"
    assert c.Spawner.cmd == [str(pathlib.Path(sys.prefix) / "bin" / "jupyterhub-singleuser")]
    assert c.SandboxSpawner.home_dir_template == "/nonexistent/homes/{username}"


def test_copied_notebooks_get_the_students_owner(tmp_path):
    import os

    assert glfx_hub.copy_course(glfx_hub.ROOT / "notebooks", tmp_path, uid=os.getuid(), gid=os.getgid())
    owners = {(p.stat().st_uid, p.stat().st_gid) for p in (tmp_path / glfx_hub.COURSE_DIR).rglob("*")}
    assert owners == {(os.getuid(), os.getgid())}


def test_the_websocket_frames_agree_with_jupyter_servers_own_v1_codec():
    import json

    from jupyter_server.services.kernels.connection.base import deserialize_msg_from_ws_v1, serialize_msg_to_ws_v1

    import classhub

    parts = [json.dumps({"msg_id": "a", "msg_type": "comm_msg"}).encode(), b"{}", b"{}",
             json.dumps({"comm_id": "c", "data": {"method": "update"}}).encode(), b"\x89PNG raw buffer"]
    channel, back = deserialize_msg_from_ws_v1(classhub.KernelSocket.pack("iopub", parts))
    assert (channel, back) == ("iopub", parts)
    channel, msg = classhub.KernelSocket.unpack(serialize_msg_to_ws_v1(parts, "shell"))
    assert channel == "shell" and msg["msg_type"] == "comm_msg" and msg["buffers"] == [b"\x89PNG raw buffer"]
    assert msg["content"] == {"comm_id": "c", "data": {"method": "update"}}


@pytest.mark.parametrize("spec", [dict(type="float", min=0.0, max=360.0, step=1.0, value=30.0),
                                  dict(type="float", min=0.0, max=1.5, step=0.0075, value=0.0),
                                  dict(type="int", min=1, max=6, step=1, value=2)])
def test_each_student_gets_a_distinct_slider_value_inside_the_range(spec):
    import classhub

    values = classhub.control_values(spec, 4)
    assert len(set(values)) == 4 and spec["value"] not in values
    assert all(spec["min"] <= v <= spec["max"] for v in values)
    assert all(abs((v - spec["min"]) / spec["step"] - round((v - spec["min"]) / spec["step"])) < 1e-6 for v in values)


def _mode(path):
    import stat

    return stat.S_IMODE(pathlib.Path(path).stat().st_mode)


def test_the_copied_course_is_private_whatever_the_home(tmp_path):
    import os

    home = tmp_path / "ben"
    home.mkdir(mode=0o755)
    os.chmod(home, 0o755)
    assert glfx_hub.copy_course(glfx_hub.ROOT / "notebooks", home)
    course = home / glfx_hub.COURSE_DIR
    modes = {p.relative_to(course).as_posix(): _mode(p) for p in [course, *course.rglob("*")]}
    assert modes["."] == 0o700
    assert {m for name, m in modes.items() if (course / name).is_dir()} == {0o700}
    assert {m for name, m in modes.items() if (course / name).is_file()} == {0o600}, modes


def test_a_course_folder_made_public_is_private_again_but_a_symlink_is_never_followed(tmp_path):
    import os

    course = tmp_path / "glfx-course"
    course.mkdir()
    os.chmod(course, 0o755)
    assert glfx_hub.keep_private(course) and _mode(course) == 0o700
    assert not glfx_hub.keep_private(course), "already private: nothing to change"
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    os.chmod(elsewhere, 0o755)
    link = tmp_path / "home" / "glfx-course"
    link.parent.mkdir()
    link.symlink_to(elsewhere)
    assert not glfx_hub.keep_private(link) and _mode(elsewhere) == 0o755, "the hub chmod-ed through a symlink"
    assert not glfx_hub.keep_private(tmp_path / "missing")
    assert not glfx_hub.keep_private(course, uid=os.getuid() + 1), "a folder someone else owns is left alone"


def test_the_state_folder_and_database_are_private_even_when_they_existed(tmp_path):
    import os

    state = tmp_path / "state"
    db = glfx_hub.private_state(state)
    assert (_mode(state), _mode(db), db.stat().st_size) == (0o700, 0o600, 0)
    os.chmod(state, 0o755)
    os.chmod(db, 0o644)
    db.write_bytes(b"SQLite format 3\0 and the rest")
    assert glfx_hub.private_state(state) == db
    assert (_mode(state), _mode(db)) == (0o700, 0o600) and db.read_bytes().startswith(b"SQLite format 3")


def test_a_python_under_a_closed_folder_is_out_of_the_students_reach():
    import os
    import shutil
    import tempfile

    top = pathlib.Path(tempfile.mkdtemp(dir="/tmp"))       # /tmp is open to all; pytest's own folder is not
    try:
        os.chmod(top, 0o755)
        closed = top / "closed"
        (closed / "bin").mkdir(parents=True)
        python = closed / "bin" / "python"
        python.write_text("")
        os.chmod(python, 0o755)
        os.chmod(closed, 0o700)                             # as /root is above pyenv's Pythons
        assert glfx_hub.unreachable_for_others(python) == str(closed)
        os.chmod(closed, 0o755)
        assert glfx_hub.unreachable_for_others(python) is None
        os.chmod(python, 0o750)
        assert glfx_hub.unreachable_for_others(python) == str(python)
    finally:
        shutil.rmtree(top, ignore_errors=True)


def test_processes_left_behind_are_found_by_their_server_and_ended(tmp_path):
    import os
    import time

    import psutil

    # a program that ignores SIGTERM (it has to be killed), started as a kernel's helper: JPY_PARENT_PID is the server
    code = "import signal, time; signal.signal(signal.SIGTERM, signal.SIG_IGN); print('up', flush=True); time.sleep(600)"
    server_pid = os.getpid()
    proc = subprocess.Popen([sys.executable, "-c", code], env={**os.environ, "JPY_PARENT_PID": str(server_pid)},
                            stdout=subprocess.PIPE, text=True, start_new_session=True)
    try:
        assert proc.stdout.readline().strip() == "up"
        since = psutil.Process(server_pid).create_time()
        found = glfx_hub.orphans_of(server_pid, since, os.getuid())
        assert [p.pid for p in found] == [proc.pid]
        assert glfx_hub.orphans_of(server_pid, time.time() + 60, os.getuid()) == [], "started before the server"
        t0 = time.time()
        ended = glfx_hub.end_processes(found, grace=1.0)
        assert not psutil.pid_exists(proc.pid), "the helper still runs"
        assert 1.0 <= time.time() - t0 < 8, "it ignores SIGTERM: it had to be killed after the grace time"
        assert ended == [f"{proc.pid} ({sys.executable} -c {code})"]
        assert glfx_hub.end_processes(found) == [], "nothing left to end"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
