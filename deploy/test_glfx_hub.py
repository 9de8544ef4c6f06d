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
