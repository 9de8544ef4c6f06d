"""The course's Jupyter set-up, as installed: a real JupyterLab server started from this environment sets
TCP_NODELAY on its kernel WebSockets (glfx.jupyter), and JupyterLab sends widget messages to the kernel's main
shell (commsOverSubshells "disabled"). Both come from files the install puts in the environment, not from flags.
"""
import asyncio
import json
import sys
import urllib.error
import uuid
from pathlib import Path

import pytest

from glfx import jupyter as gj

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "browser"))
import lab  # noqa: E402
PREFIX = Path(sys.prefix)
SHIPPED = {  # repository file -> where the install puts it
    ROOT / "jupyter-config/jupyter_server_config.d/glfx.json": PREFIX / "etc/jupyter/jupyter_server_config.d/glfx.json",
    ROOT / "jupyter-config/lab/settings/overrides.d/glfx.json": PREFIX / "share/jupyter/lab/settings/overrides.d/glfx.json",
}
KERNELS_SETTINGS = "@jupyterlab/apputils-extension:kernels-settings"


def kernel_websockets(srv) -> list:
    """Start a kernel, open its WebSocket as JupyterLab does, and return what the server reports for it."""
    from tornado.httpclient import HTTPRequest
    from tornado.websocket import websocket_connect

    kernel = srv.api("/api/kernels", "POST", {"name": "python3"})["id"]

    async def probe():
        req = HTTPRequest(f"ws://127.0.0.1:{srv.port}/api/kernels/{kernel}/channels?session_id={uuid.uuid4().hex}",
                          headers={"Authorization": f"token {srv.token}"})
        ws = await websocket_connect(req)
        try:
            for _ in range(100):  # the connection registers once the kernel's channels are open
                try:
                    listed = srv.api("/" + gj.API_PATH)
                except urllib.error.HTTPError as e:
                    raise AssertionError(f"GET /{gj.API_PATH} gave {e.code}: the glfx.jupyter server extension "
                                         f"is not loaded:\n{srv.server_log()}") from None
                found = [c for c in listed if c["kernel_id"] == kernel]
                if found:
                    return found
                await asyncio.sleep(0.1)
            raise AssertionError(f"the server lists no open WebSocket for kernel {kernel}:\n{srv.server_log()}")
        finally:
            ws.close()

    try:
        return asyncio.run(probe())
    finally:
        srv.api(f"/api/kernels/{kernel}", "DELETE")


def server(*args):
    """JupyterLab from this environment (browser/lab.py's server: user-level Jupyter files in a temporary
    folder, so only the environment's set-up applies), on a free loopback port, with a token."""
    return lab.LabServer([], args=args, token=uuid.uuid4().hex)


@pytest.fixture(scope="module")
def shipped():
    """The server as `make lab` starts it: nothing on the command line about glfx."""
    srv = server()
    yield srv
    srv.close()


def test_the_install_put_the_jupyter_setup_in_the_environment():
    for repo_file, installed in SHIPPED.items():
        assert installed.exists(), (f"{installed} is missing: the install (pip install -e .) did not copy "
                                    f"{repo_file.relative_to(ROOT)}; run make venv again")
        assert json.loads(installed.read_text()) == json.loads(repo_file.read_text()), \
            f"{installed} differs from {repo_file.relative_to(ROOT)}: re-run make venv"


def test_the_server_sets_tcp_nodelay_on_kernel_websockets(shipped):
    conns = kernel_websockets(shipped)
    assert [c["tcp_nodelay"] for c in conns] == [True], \
        f"expected TCP_NODELAY on the kernel WebSocket's server-side socket, the server reports {conns}"
    assert conns[0]["connection_class"].startswith("glfx.jupyter.NoDelay"), conns


def test_without_glfx_the_kernel_websocket_keeps_nagle():
    """The same server with the extension's switch off: jupyter_server alone leaves TCP_NODELAY unset, so the
    check above measures glfx's class, not a default."""
    srv = server("--GlfxServer.nodelay=False")
    try:
        conns = kernel_websockets(srv)
    finally:
        srv.close()
    assert [c["tcp_nodelay"] for c in conns] == [False], f"expected Nagle's algorithm left on, got {conns}"
    assert not conns[0]["connection_class"].startswith("glfx."), conns


def test_jupyterlab_sends_comms_to_the_main_shell(shipped):
    schema = json.loads((PREFIX / "share/jupyter/lab/schemas/@jupyterlab/apputils-extension/kernels-settings.json")
                        .read_text())
    assert schema["properties"]["commsOverSubshells"]["default"] != "disabled", \
        "JupyterLab's own default is already 'disabled': the override is no longer needed"
    got = shipped.api(f"/lab/api/settings/{KERNELS_SETTINGS}")
    # overrides become the defaults of the schema the server sends; the page composes them with the user's settings
    served = got["schema"]["properties"]["commsOverSubshells"]["default"]
    assert served == "disabled", f"expected the served default commsOverSubshells 'disabled', got {served!r}"
    assert "commsOverSubshells" not in got["settings"], f"a user setting decides instead: {got['settings']}"


def test_nodelay_class_wraps_a_connection_class_once():
    from jupyter_server.services.kernels.connection.channels import ZMQChannelsWebsocketConnection

    cls = gj.nodelay_class(ZMQChannelsWebsocketConnection)
    assert issubclass(cls, ZMQChannelsWebsocketConnection) and issubclass(cls, gj.NoDelayMixin)
    assert gj.nodelay_class(cls) is cls
    with pytest.raises(ValueError, match="BaseKernelWebsocketConnection"):
        gj.nodelay_class(dict)
    with pytest.raises(ValueError, match="BaseKernelWebsocketConnection"):
        gj.nodelay_class("jupyter_server.services.kernels.connection.channels.ZMQChannelsWebsocketConnection")
