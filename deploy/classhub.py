"""Drive the class hub as a class of browsers would: log in, start a server, open a chapter, move a figure.

Shared by deploy/test_hub.py (make test-hub) and bench/class_hub.py (make bench-class). ``Hub`` starts
deploy/jupyterhub_config.py in test mode on free loopback ports with a throwaway state folder, students' homes and a
random shared password, and stops every process it started when it closes, even after a failure. A ``Student`` logs
in through the hub's REST API (a token for their name and the password), starts their own server, and talks to it
through the hub's proxy only: the Jupyter Server REST API and the kernel WebSocket (the v1 binary protocol
JupyterLab uses). Widget comms are followed as the front end follows them: ``comm_open`` gives a model's state, each
``comm_msg`` ``update`` changes it, and a control is moved by sending the front end's own ``update``.
"""
from __future__ import annotations

import base64
import json
import os
import pathlib
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import textwrap
import time
import urllib.error
import urllib.request
import uuid

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
CONFIG = HERE / "jupyterhub_config.py"
from glfx_hub import COURSE_DIR  # noqa: E402,F401  (the folder the course is copied to in each home)

WS_PROTOCOL = "v1.kernel.websocket.jupyter.org"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _http(method: str, url: str, body=None, token: str | None = None, timeout: float = 60):
    """(status, parsed JSON or None) of one HTTP request; HTTP errors come back as their status."""
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(url, data=data, method=method)
    req.add_header("Content-Type", "application/json")
    if token:
        req.add_header("Authorization", f"token {token}")
    try:
        with urllib.request.urlopen(req, timeout=timeout) as r:
            raw = r.read()
            if "json" not in r.headers.get("Content-Type", ""):
                return r.status, raw.decode(errors="replace")     # a page, not an API answer
            return r.status, (json.loads(raw) if raw else None)
    except urllib.error.HTTPError as e:
        return e.code, None


def _terminate_on_sigterm():
    """Turn SIGTERM (make's or CI's time-out) into SystemExit, so that finally blocks stop the hub."""
    if signal.getsignal(signal.SIGTERM) in (signal.SIG_DFL, None):
        signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))


class Hub:
    """The glfx class hub on 127.0.0.1 (test mode unless told), with a roster; close() stops all it started."""

    def __init__(self, students, *, mem_limit: str = "2G", threads: int = 1, python: str = sys.executable,
                 timeout: float = 120, mode: str = "test"):
        _terminate_on_sigterm()
        self.tmp = pathlib.Path(tempfile.mkdtemp(prefix="glfx-hub-"))
        self.students = list(students)
        self.password = secrets.token_urlsafe(18)
        self.port = _free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.homes = self.tmp / "homes"
        self.env = {k: v for k, v in os.environ.items() if not k.startswith(("GLFX_HUB_", "JUPYTERHUB_"))}
        self.env.update({
            "GLFX_HUB_MODE": mode, "GLFX_HUB_IP": "127.0.0.1", "GLFX_HUB_PORT": str(self.port),
            "GLFX_HUB_HUB_PORT": str(_free_port()), "GLFX_HUB_PROXY_API_PORT": str(_free_port()),
            "GLFX_HUB_STATE": str(self.tmp / "state"), "GLFX_HUB_HOMES": str(self.homes),
            "GLFX_HUB_PASSWORD": self.password, "GLFX_HUB_USERS": ",".join(self.students),
            "GLFX_HUB_MEM_LIMIT": mem_limit, "GLFX_HUB_THREADS": str(threads),
        })
        self.mem_limit, self.threads = mem_limit, threads
        self.state = self.tmp / "state"
        self._known = set()
        self.log = open(os.open(self.tmp / "hub.log", os.O_CREAT | os.O_WRONLY | os.O_TRUNC, 0o600), "w")
        if mode == "system":
            # as /srv is above the real hub's /srv/glfx-hub: anyone may pass through to the state folder, so that
            # only the state folder's own mode keeps the students' accounts out of it
            os.chmod(self.tmp, 0o755)
        jupyterhub = pathlib.Path(python).with_name("jupyterhub")
        self.proc = subprocess.Popen([str(jupyterhub), "-f", str(CONFIG)], cwd=self.tmp, env=self.env,
                                     stdout=self.log, stderr=subprocess.STDOUT, start_new_session=True)
        try:
            self._wait_up(timeout)
        except BaseException:
            self.close()
            raise

    def _wait_up(self, timeout):
        t0 = time.time()
        while time.time() - t0 < timeout:
            if self.proc.poll() is not None:
                raise RuntimeError(f"the hub exited early (code {self.proc.returncode}):\n{self.log_tail()}")
            try:
                status, body = _http("GET", f"{self.url}/hub/api/", timeout=3)
                if status == 200 and body and "version" in body:
                    self.version = body["version"]
                    return
            except OSError:
                pass
            time.sleep(0.3)
        raise RuntimeError(f"the hub did not answer on {self.url} within {timeout:.0f} s:\n{self.log_tail()}")

    def log_tail(self, n: int = 6000) -> str:
        """The end of the hub's log (the hub, the proxy and every single-user server write there)."""
        self.log.flush()
        return (self.tmp / "hub.log").read_text(errors="replace")[-n:]

    def processes(self) -> list:
        """The hub and every process under it (proxy, single-user servers, kernels), as psutil processes."""
        import psutil

        try:
            hub = psutil.Process(self.proc.pid)
            found = [hub, *hub.children(recursive=True)]
        except psutil.NoSuchProcess:
            found = []
        self._known |= {(p.pid, p.create_time()) for p in found if p.is_running()}
        return found

    def login(self, name: str, password: str | None = None) -> "Student":
        """Log a student in through the hub's REST API (a token for name + password); RuntimeError if refused."""
        status, body = _http("POST", f"{self.url}/hub/api/users/{name}/tokens",
                             {"auth": {"username": name, "password": self.password if password is None else password},
                              "note": "glfx classhub", "expires_in": 3600})
        if status != 201:
            raise RuntimeError(f"the hub refused {name!r}'s login: HTTP {status}")
        return Student(self, name, body["token"])

    def close(self) -> list:
        """Stop the hub (which stops the servers and the proxy), then kill whatever is left; the pids killed."""
        import psutil

        self.processes()
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(30)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(10)
        leftovers = []
        for pid, created in self._known:
            try:
                p = psutil.Process(pid)
                if p.create_time() == created and p.is_running() and p.status() != psutil.STATUS_ZOMBIE:
                    leftovers.append(p)
            except psutil.NoSuchProcess:
                pass
        for p in leftovers:
            p.kill()
        psutil.wait_procs(leftovers, timeout=10)
        self.log.close()
        shutil.rmtree(self.tmp, ignore_errors=True)
        return [p.pid for p in leftovers]

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class Student:
    """One student's session: their token, their server behind the proxy, their notebooks' kernels."""

    def __init__(self, hub: Hub, name: str, token: str):
        self.hub, self.name, self.token = hub, name, token
        self.base = f"{hub.url}/user/{name}"

    def hub_api(self, method, path, body=None):
        """The hub's REST API with this student's token."""
        return _http(method, f"{self.hub.url}/hub/api{path}", body, self.token)

    def api(self, method, path, body=None, timeout: float = 60):
        """The student's Jupyter Server REST API, through the hub's proxy; the JSON body, or RuntimeError."""
        status, data = _http(method, f"{self.base}/api{path}", body, self.token, timeout)
        if status >= 400:
            raise RuntimeError(f"{method} {path} on {self.name}'s server: HTTP {status}")
        return data

    def start_server(self, timeout: float = 180) -> dict:
        """Ask the hub for this student's server and wait until it is ready; the hub's model of it."""
        status, _ = self.hub_api("POST", f"/users/{self.name}/server")
        if status not in (201, 202, 400):      # 400: already running
            raise RuntimeError(f"the hub would not start {self.name}'s server: HTTP {status}\n{self.hub.log_tail()}")
        t0 = time.time()
        while time.time() - t0 < timeout:
            status, user = self.hub_api("GET", f"/users/{self.name}")
            server = (user or {}).get("servers", {}).get("")
            if server and server.get("ready"):
                return server
            time.sleep(0.5)
        raise RuntimeError(f"{self.name}'s server was not ready within {timeout:.0f} s:\n{self.hub.log_tail()}")

    def stop_server(self, timeout: float = 120) -> int:
        """Ask the hub to stop this student's server and wait until the hub says it has none; the answer's status."""
        status = self.hub_api("DELETE", f"/users/{self.name}/server")[0]
        t_end = time.time() + timeout
        while time.time() < t_end:
            _, user = self.hub_api("GET", f"/users/{self.name}")
            if not (user or {}).get("servers", {}).get(""):
                return status
            time.sleep(0.1)
        raise RuntimeError(f"{self.name}'s server was still there {timeout:.0f} s after the hub was asked to stop it")

    def open_notebook(self, path: str) -> "KernelSocket":
        """Open a notebook as JupyterLab does (a session, a kernel) and connect to its kernel's WebSocket."""
        session = self.api("POST", "/sessions", {"path": path, "type": "notebook", "name": os.path.basename(path),
                                                 "kernel": {"name": "python3"}})
        return KernelSocket(self, session["kernel"]["id"])


class KernelSocket:
    """A kernel's WebSocket through the hub's proxy, v1 protocol; follows the widget models' comms on the way."""

    def __init__(self, student: Student, kernel_id: str, timeout: float = 120):
        import websocket

        self.student, self.kernel_id = student, kernel_id
        self.session = uuid.uuid4().hex
        url = student.base.replace("http://", "ws://") + f"/api/kernels/{kernel_id}/channels?session_id={self.session}"
        self.ws = websocket.create_connection(url, header=[f"Authorization: token {student.token}"],
                                              subprotocols=[WS_PROTOCOL], timeout=timeout)
        if self.ws.getsubprotocol() != WS_PROTOCOL:
            raise RuntimeError(f"the server did not agree to {WS_PROTOCOL}: {self.ws.getsubprotocol()!r}")
        self.models = {}          # comm id -> {"state": {...}, "updates": n, "t": last update time}
        self.idle = set()         # msg ids whose handling has finished (iopub status idle)
        self.replies = {}
        self.outputs = {}
        self.request("kernel_info_request", {}, timeout=timeout)

    # -- the wire ---------------------------------------------------------------
    @staticmethod
    def pack(channel: str, parts: list) -> bytes:
        """A v1 WebSocket frame: offsets, then the channel name, then header, parent, metadata, content, buffers."""
        chunks = [channel.encode()] + list(parts)
        offsets = [8 * (2 + len(chunks))]
        for chunk in chunks:
            offsets.append(offsets[-1] + len(chunk))
        head = len(offsets).to_bytes(8, "little") + b"".join(o.to_bytes(8, "little") for o in offsets)
        return head + b"".join(chunks)

    @staticmethod
    def unpack(frame: bytes) -> tuple[str, dict]:
        """(channel, message with its buffers) from a v1 frame."""
        n = int.from_bytes(frame[:8], "little")
        offsets = [int.from_bytes(frame[8 * (i + 1):8 * (i + 2)], "little") for i in range(n)]   # starts, then the end
        chunks = [frame[offsets[i]:offsets[i + 1]] for i in range(n - 1)]
        channel = chunks[0].decode()
        header, parent, metadata, content = (json.loads(c) if c else {} for c in chunks[1:5])
        return channel, {"header": header, "parent_header": parent, "metadata": metadata, "content": content,
                         "msg_type": header.get("msg_type"), "buffers": chunks[5:]}

    def send(self, channel: str, msg_type: str, content: dict) -> str:
        """Send one message; its msg_id."""
        import websocket

        msg_id = uuid.uuid4().hex
        header = {"msg_id": msg_id, "msg_type": msg_type, "username": self.student.name, "session": self.session,
                  "date": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "version": "5.3"}
        parts = [json.dumps(x).encode() for x in (header, {}, {}, content)]
        self.ws.send(self.pack(channel, parts), opcode=websocket.ABNF.OPCODE_BINARY)
        return msg_id

    def pump(self, timeout: float) -> None:
        """Read and file one message (or return after timeout seconds with none)."""
        import websocket

        self.ws.settimeout(max(timeout, 0.001))
        try:
            frame = self.ws.recv()
        except websocket.WebSocketTimeoutException:
            return
        if isinstance(frame, str):
            raise RuntimeError("the server sent a text frame: it is not speaking the v1 kernel protocol")
        channel, msg = self.unpack(frame)
        parent = msg["parent_header"].get("msg_id")
        kind, content = msg["msg_type"], msg["content"]
        if channel == "shell":
            self.replies[parent] = msg
        elif kind == "status" and content.get("execution_state") == "idle":
            self.idle.add(parent)
        elif kind in ("comm_open", "comm_msg"):
            self._file_comm(kind, content, msg["buffers"])
        elif kind in ("stream", "error", "execute_result", "display_data"):
            self.outputs.setdefault(parent, []).append(msg)

    def _file_comm(self, kind, content, buffers):
        data = content.get("data", {})
        if kind == "comm_msg" and data.get("method") != "update":
            return                                            # echo_update, custom messages
        model = self.models.setdefault(content["comm_id"], {"state": {}, "updates": 0, "t": 0.0})
        state = dict(data.get("state", {}))
        for path, buf in zip(data.get("buffer_paths", []), buffers):
            if len(path) == 1:
                state[path[0]] = bytes(buf)
        model["state"].update(state)
        model["updates"] += 1
        model["t"] = time.perf_counter()

    def wait(self, done, timeout: float, what: str):
        """Pump messages until done() is true; TimeoutError naming what was awaited."""
        t_end = time.perf_counter() + timeout
        while not done():
            left = t_end - time.perf_counter()
            if left <= 0:
                raise TimeoutError(f"{self.student.name}'s kernel: no {what} within {timeout:.0f} s")
            self.pump(min(left, 1.0))

    def request(self, msg_type: str, content: dict, timeout: float = 120) -> dict:
        """A shell request; waits for its reply and for the kernel to be idle after it; the reply."""
        msg_id = self.send("shell", msg_type, content)
        self.wait(lambda: msg_id in self.replies and msg_id in self.idle, timeout, f"reply to {msg_type}")
        return self.replies.pop(msg_id)

    # -- what a notebook front end does -----------------------------------------
    def execute(self, code: str, timeout: float = 300, expressions: dict | None = None) -> dict:
        """Run a cell; RuntimeError with the traceback if it fails. The reply's content."""
        reply = self.request("execute_request", {"code": code, "silent": False, "store_history": True,
                                                 "user_expressions": expressions or {}, "allow_stdin": False,
                                                 "stop_on_error": True}, timeout)
        content = reply["content"]
        if content["status"] != "ok":
            raise RuntimeError(f"{self.student.name}'s kernel: {content.get('ename')}: {content.get('evalue')}\n"
                               + "\n".join(content.get("traceback", [])))
        return content

    def value(self, code: str, timeout: float = 120):
        """Run code that binds `_out`; its value back as JSON."""
        content = self.execute(textwrap.dedent(code), timeout,
                               {"out": "__import__('json').dumps(_out)"})
        out = content["user_expressions"]["out"]
        if out.get("status") != "ok":
            raise RuntimeError(f"{self.student.name}'s kernel could not give _out: {out.get('evalue')}")
        import ast

        return json.loads(ast.literal_eval(out["data"]["text/plain"]))

    def run_notebook(self, path: str, timeout: float = 300) -> int:
        """Fetch a notebook from the student's server and run every code cell in order, as Run All does."""
        nb = self.student.api("GET", f"/contents/{path}?content=1&type=notebook")["content"]
        cells = [c for c in nb["cells"] if c["cell_type"] == "code"]
        for k, cell in enumerate(cells):
            source = cell["source"] if isinstance(cell["source"], str) else "".join(cell["source"])
            try:
                self.execute(source, timeout)
            except RuntimeError as exc:
                raise RuntimeError(f"{path}, code cell {k} ({cell.get('id')}): {exc}") from None
        return len(cells)

    def move(self, comm_id: str, value, timeout: float = 60) -> str:
        """Move a control as the front end does: a comm 'update' of its value; waits until the kernel handled it."""
        msg_id = self.send("shell", "comm_msg", {"comm_id": comm_id, "data": {"method": "update",
                                                                              "state": {"value": value},
                                                                              "buffer_paths": []}})
        self.wait(lambda: msg_id in self.idle, timeout, "end of the control's update")
        self.idle.discard(msg_id)
        return msg_id

    def image(self, comm_id: str) -> bytes:
        """The frame a viewport shows, as its comms left it: the glfx viewport's `frame` (an Image route's `value`)."""
        state = self.models[comm_id]["state"]
        return state.get("frame") or state.get("value", b"")

    def wait_png(self, comm_id: str, after: int, timeout: float = 30) -> bytes:
        """The viewport's next PNG after `after` updates of its model (the still frame once a control rests)."""
        model = self.models[comm_id]
        self.wait(lambda: model["updates"] > after and self.image(comm_id).startswith(PNG_MAGIC), timeout,
                  "PNG frame in the viewport")
        return self.image(comm_id)

    def close(self):
        """Close the WebSocket (the kernel stays, as when a tab closes)."""
        self.ws.close()


# Kernel-side code: the chapter's figures (every glfx.viewer.Figure alive, found with gc, so no name is assumed),
# with the comm ids of their main control and viewport.
FIGURES = """
import gc as _gc
import glfx.viewer as _gv
_out = []
for _f in [_o for _o in _gc.get_objects() if isinstance(_o, _gv.Figure) and not _o.closed]:
    _s = _f.specs[_f.main]
    _out.append(dict(main=_f.main, type=_s["type"], min=_s.get("min"), max=_s.get("max"),
                     step=getattr(_f.controls[_f.main], "step", None), value=_f.values[_f.main],
                     control=_f.controls[_f.main].model_id, view=_f.view.model_id, route=_f.route,
                     title=_f.title, shape=list(_f.frame.shape)))
"""


def direct_render(kernel: KernelSocket, view_comm: str, value) -> dict:
    """The figure's own direct render of `value` for its main control (bypassing widgets), as RGB bytes."""
    return kernel.value(f"""
        import base64 as _b64, gc as _gc
        import numpy as _np
        import glfx.viewer as _gv
        _f = next(_o for _o in _gc.get_objects() if isinstance(_o, _gv.Figure) and not _o.closed and _o.view.model_id == {view_comm!r})
        _d = _np.ascontiguousarray(_f.render_direct(**{{_f.main: {value!r}}})[..., :3])
        _out = dict(shape=list(_d.shape), rgb=_b64.b64encode(_d.tobytes()).decode(), value=_f.values[_f.main],
                    error=_f.error)
    """)


def decode_rgb(png: bytes):
    """A PNG's pixels as an (H, W, 3) uint8 array."""
    import io

    import numpy as np
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))


def rgb_from(payload: dict):
    """The (H, W, 3) array of a direct_render() answer."""
    import numpy as np

    return np.frombuffer(base64.b64decode(payload["rgb"]), np.uint8).reshape(payload["shape"])


def control_values(spec: dict, n: int) -> list:
    """n distinct values of a slider spread inside its range, snapped to its step (one per student)."""
    lo, hi, step = spec["min"], spec["max"], spec.get("step") or 0
    out = []
    for k in range(n):
        v = lo + (hi - lo) * (k + 1) / (n + 1)
        if step:
            v = lo + round((v - lo) / step) * step
        v = int(round(v)) if spec["type"] == "int" else float(round(v, 9))
        if v == spec["value"] or v in out:
            v = v + (step or (hi - lo) / (4 * n + 4))
        out.append(min(max(v, lo), hi))
    return out
