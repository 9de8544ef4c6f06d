"""make test-hub: the class hub of deploy/ serves four students at once, each with their own live figure.

The hub (deploy/jupyterhub_config.py in test mode: a shared password, SimpleLocalProcessSpawner with homes in a
temporary folder, the real configurable-http-proxy from deploy/node_modules) runs on 127.0.0.1. Each student logs
in through the hub's REST API, starts their server, runs chapter 00 in their own kernel through the proxy (REST +
kernel WebSocket), moves the figure's main control with the front end's comm message, and reads the viewport's PNG
back from the widget's comm. It must equal the figure's direct render of that student's value: the same parameters
give the same pixels (both frames are lossless PNG of the same GPU read-back), so the tolerance is 0 levels.
Not collected by `make test` (it lives outside tests/); `make test-hub` runs it.
"""
from __future__ import annotations

import json
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

import classhub  # noqa: E402

STUDENTS = ("ada", "bruno", "chloe", "driss")
LATECOMER = "emile"            # on the roster too: the student whose server is stopped mid-computation
CHAPTER = "glfx-course/00_introduction.ipynb"
MEM_LIMIT = "1536M"            # the cap every process of a student's server gets (RLIMIT_DATA)
MEM_BYTES = 1536 * 1024 ** 2
THREADS = 1                    # LP_NUM_THREADS per student

# make test-hub's time-out sends SIGTERM: stop pytest the way that still runs the fixtures' teardown (the hub's stop)
signal.signal(signal.SIGTERM, lambda *_: pytest.exit("SIGTERM: stopping the hub and its servers", returncode=143))


@pytest.fixture(scope="module")
def hub():
    h = classhub.Hub(STUDENTS + (LATECOMER,), mem_limit=MEM_LIMIT, threads=THREADS)
    try:
        yield h
    finally:
        started = {p.pid for p in h.processes()}
        leftovers = h.close()
        alive = [pid for pid in started if _alive(pid)]
    assert not leftovers, f"the hub left processes running after it stopped (killed now): {leftovers}"
    assert not alive, f"processes of the hub are still alive: {alive}"


def _alive(pid):
    import psutil

    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


@pytest.fixture(scope="module")
def class_session(hub):
    """Every student logged in, their server started (all at once, as a class does), the chapter run."""
    students = [hub.login(name) for name in STUDENTS]
    for s in students:                               # ask for all four servers before waiting for any
        status, _ = s.hub_api("POST", f"/users/{s.name}/server")
        assert status in (201, 202), f"{s.name}: the hub answered {status} to a server request"
    servers = {s.name: s.start_server() for s in students}
    kernels = {}
    try:
        for s in students:
            k = s.open_notebook(CHAPTER)
            kernels[s.name] = k
            cells = k.run_notebook(CHAPTER)
            assert cells >= 5, f"{CHAPTER} has only {cells} code cells"
        yield students, servers, kernels
    finally:
        for k in kernels.values():
            k.close()


def test_the_hub_refuses_a_wrong_password_and_a_name_not_on_the_roster(hub):
    with pytest.raises(RuntimeError, match="HTTP 403"):
        hub.login("ada", password="not the class password")
    with pytest.raises(RuntimeError, match="HTTP 403"):
        hub.login("mallory")


def test_each_student_has_a_server_a_home_and_the_course(hub, class_session):
    students, servers, kernels = class_session
    assert {n: srv["url"] for n, srv in servers.items()} == {n: f"/user/{n}/" for n in STUDENTS}
    facts = {s.name: kernels[s.name].value("""
        import os, sys
        _out = dict(home=os.environ["HOME"], cwd=os.getcwd(), pid=os.getpid(), prefix=sys.prefix,
                    user=os.environ.get("JUPYTERHUB_USER"))
    """) for s in students}
    for name, f in facts.items():
        home = pathlib.Path(f["home"])
        assert home == hub.homes / name, f"{name}'s kernel runs with HOME={home}"
        assert pathlib.Path(f["cwd"]) == home / "glfx-course", f"{name}'s chapter kernel runs in {f['cwd']}"
        assert f["user"] == name
        assert pathlib.Path(f["prefix"]) == pathlib.Path(sys.prefix), "the kernel is not the course's own Python"
        listed = {c["name"] for c in students[STUDENTS.index(name)].api("GET", "/contents/glfx-course")["content"]}
        repo = {p.name for p in (classhub.ROOT / "notebooks").glob("*.ipynb")}
        assert repo <= listed, f"{name}'s home misses {sorted(repo - listed)}"
    assert len({f["pid"] for f in facts.values()}) == len(STUDENTS), "two students share a kernel"


def test_every_kernel_gets_its_thread_count_and_memory_cap_and_still_renders(class_session):
    students, _, kernels = class_session
    for s in students:
        f = kernels[s.name].value(f"""
            import os, resource
            from glfx import gpu
            try:
                bytearray({MEM_BYTES})              # as much as the whole cap: must be refused
                _refused = False
            except MemoryError:
                _refused = True
            _out = dict(threads=os.environ.get("LP_NUM_THREADS"), data=resource.getrlimit(resource.RLIMIT_DATA),
                        refused=_refused, renderer=gpu.info()["renderer"])
        """)
        assert f["threads"] == str(THREADS), f"{s.name}: LP_NUM_THREADS={f['threads']!r}"
        assert f["data"] == [MEM_BYTES, MEM_BYTES], f"{s.name}: RLIMIT_DATA is {f['data']}, expected {MEM_BYTES}"
        assert f["refused"], f"{s.name}: a {MEM_LIMIT} allocation went through the memory cap"
        assert "llvmpipe" in f["renderer"], f"{s.name}: renders with {f['renderer']!r}, expected Mesa's llvmpipe"


def test_each_students_moved_control_ends_on_a_direct_render_of_their_value(class_session):
    students, _, kernels = class_session
    frames = {}
    for k_student, s in enumerate(students):
        k = kernels[s.name]
        figures = [f for f in k.value(classhub.FIGURES) if f["type"] in ("float", "int") and f["route"] in ("viewport", "image")]
        assert figures, f"{CHAPTER} shows no figure with a slider as its main control"
        fig = figures[0]
        for comm in (fig["control"], fig["view"]):
            assert comm in k.models, f"{s.name}: the kernel never opened the comm of widget {comm} to the front end"
        initial = classhub.decode_rgb(k.image(fig["view"]))
        value = classhub.control_values(fig, len(students))[k_student]
        before = k.models[fig["view"]]["updates"]
        k.move(fig["control"], value)
        shown = classhub.decode_rgb(k.wait_png(fig["view"], before))
        direct = classhub.direct_render(k, fig["view"], value)
        assert direct["value"] == pytest.approx(value), f"{s.name}: the kernel holds {direct['value']}, sent {value}"
        assert direct["error"] is None, f"{s.name}: the figure refused {value}: {direct['error']}"
        expected = classhub.rgb_from(direct)
        assert shown.shape == expected.shape, f"{s.name}: viewport {shown.shape}, direct render {expected.shape}"
        off = np.abs(shown.astype(int) - expected.astype(int)).max(axis=-1)
        assert int((off > 0).sum()) == 0, (f"{s.name}, {fig['main']}={value}: {int((off > 0).sum())} pixels of the "
                                           f"viewport differ from the direct render (largest by {int(off.max())})")
        assert not np.array_equal(shown, initial), f"{s.name}: moving {fig['main']} to {value} changed nothing"
        frames[s.name] = shown
    names = list(frames)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            assert not np.array_equal(frames[a], frames[b]), f"{a} and {b} see the same frame for different values"


def test_every_process_of_the_hub_listens_on_loopback_only(hub, class_session):
    listening = []
    for p in hub.processes():
        for conn in p.net_connections(kind="inet"):
            if conn.status == "LISTEN":
                listening.append((p.name(), conn.laddr.ip, conn.laddr.port))
    assert any(port == hub.port for _, _, port in listening), f"nothing listens on the hub's port: {listening}"
    outside = [entry for entry in listening if entry[1] not in ("127.0.0.1", "::1")]
    assert not outside, f"listening beyond the loopback interface: {outside}"


def test_the_real_class_configuration_starts_with_pam_and_system_accounts():
    """GLFX_HUB_MODE=system (PAM logins, servers run as the students' Unix accounts) is the same file: it starts."""
    with classhub.Hub(["nosuchstudent"], mode="system") as real:
        status, page = classhub._http("GET", f"{real.url}/hub/login")
        assert status == 200 and "password" in page, f"the login page answered {status}"
        with pytest.raises(RuntimeError, match="HTTP 403"):
            real.login("nosuchstudent", password="no such account here")
        log = real.log_tail(100_000)
    assert "Using Authenticator: jupyterhub.auth.PAMAuthenticator" in log, "the real class does not log in with PAM"
    assert "Using Spawner: glfx_hub.StudentSpawner" in log, "the real class does not spawn as the students' accounts"


def _running(p) -> bool:
    import psutil

    try:
        return p.is_running() and p.status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def test_a_stopped_server_leaves_no_kernel_and_nothing_it_started_running(hub):
    """The hub stops a student's server while a cell runs: once the hub says the server is stopped, its kernel is
    gone, and so is a program the kernel started in a session of its own (a student's background helper).

    Deterministic: the cell holds the GIL for ever (a regular expression that backtracks without end), so the kernel
    answers nothing and ipykernel's own watch for a vanished parent never runs; a server that exits without
    stopping its kernels (SIGINT, which LocalProcessSpawner sends first, does that) leaves it running every time.
    """
    import psutil

    s = hub.login(LATECOMER)
    s.start_server()
    k = s.open_notebook(CHAPTER)
    pids = k.value("""
        import os, subprocess, sys
        _helper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(600)"], start_new_session=True)
        _out = [os.getpid(), _helper.pid]
    """)
    procs = [psutil.Process(pid) for pid in pids]
    try:
        k.send("shell", "execute_request", {"code": "import re\nre.fullmatch(r'(a+)+', 'a' * 64 + 'b')",
                                            "silent": False, "store_history": True, "user_expressions": {},
                                            "allow_stdin": False, "stop_on_error": True})
        time.sleep(1.0)                                  # the cell is running, the kernel deaf to everything
        s.stop_server()
        left = {p.pid: p.name() for p in procs if _running(p)}
        assert not left, f"the hub says {LATECOMER}'s server stopped, and these still run: {left}"
    finally:
        k.close()
        for p in procs:
            if _running(p):
                p.kill()
    ended = [ln for ln in hub.log_tail(200_000).splitlines() if "running after it stopped; ended them" in ln]
    assert ended and f" {pids[1]} (" in ended[-1], f"the spawner did not end the detached helper: {ended}"


# ---------------------------------------------------------------------------------------------------------------
# The real class: two Unix accounts this test makes and removes, PAM logins, servers run as the students
# ---------------------------------------------------------------------------------------------------------------
ACCOUNTS = {"glfxt-ana": "-K HOME_MODE=0700",    # the README's recipe: a private home
            "glfxt-ben": ""}                     # Debian's default: a home anyone may list (0755)
MARK = "glfx make test-hub account"               # the accounts' comment (GECOS): only these are ever removed


def _account(name):
    import pwd

    try:
        return pwd.getpwnam(name)
    except KeyError:
        return None


def _remove_account(name):
    """End whatever still runs as the account (all started by this test, through the hub), then userdel -r it."""
    import psutil

    entry = _account(name)
    if entry is None:
        return
    assert entry.pw_gecos == MARK, f"the account {name} exists and was not made by this test: not touching it"
    mine = [p for p in psutil.process_iter(["uids"]) if p.info["uids"] and p.info["uids"].real == entry.pw_uid]
    for p in mine:
        p.kill()
    psutil.wait_procs(mine, timeout=10)
    subprocess.run(["userdel", "-r", name], capture_output=True, timeout=60)
    assert _account(name) is None, f"userdel could not remove the test account {name}"


@pytest.fixture(scope="module")
def real_class():
    """The hub in system mode (PAM, servers run as the students' accounts) with two real accounts, removed after
    the tests whatever happens (the accounts, their homes and every process they still run)."""
    import glfx_hub
    import os
    import secrets

    if os.geteuid() != 0:
        pytest.skip("the real-class test makes Unix accounts: it needs root (CI runs as root)")
    blocked = glfx_hub.unreachable_for_others(*glfx_hub.course_environment())
    if blocked:
        pytest.skip(f"the students' accounts cannot enter {blocked}, on the way to this .venv's Python: make the "
                    ".venv from a Python every account can run (PYTHON=/usr/bin/python3; .ci/run does)")
    passwords = {}
    hub = None
    try:
        for name, options in ACCOUNTS.items():
            _remove_account(name)                            # a run killed before its clean-up left it behind
            subprocess.run(["useradd", "-m", "-c", MARK, *options.split(), name], check=True, capture_output=True,
                           timeout=60)
            passwords[name] = secrets.token_urlsafe(12)
            subprocess.run(["chpasswd"], input=f"{name}:{passwords[name]}\n", text=True, check=True, timeout=60)
        hub = classhub.Hub(list(ACCOUNTS), mode="system", mem_limit=MEM_LIMIT)
        yield hub, passwords
    finally:
        if hub is not None:
            hub.close()
        for name in ACCOUNTS:
            _remove_account(name)


READ_ATTEMPTS = """
import json, os
TARGETS = json.loads(TARGETS_JSON)
def _try(what, path):
    try:
        os.listdir(path) if what == "list" else open(path, "rb").read(1)
        return "allowed"
    except PermissionError:
        return "refused"
    except OSError as e:
        return type(e).__name__
_mask = os.umask(0)
os.umask(_mask)
_out = dict(uid=os.getuid(), umask=_mask, results={key: _try(what, path) for key, (what, path) in TARGETS.items()})
"""


def test_students_are_kept_apart_on_the_real_class_hub(real_class):
    """Ana's kernel can neither list Ben's course folder, nor read a notebook Ben saved (or the course notebooks
    copied for him), nor read the hub's database; Ben's home is Debian's 0755, the course folder in it is still
    private. The modes are those of the real-class hub."""
    import pwd
    import stat

    hub, passwords = real_class
    ana, ben = (hub.login(name, passwords[name]) for name in ACCOUNTS)
    for s in (ana, ben):
        s.start_server()
    saved = {"type": "notebook", "format": "json",
             "content": {"cells": [], "metadata": {}, "nbformat": 4, "nbformat_minor": 5}}
    ben.api("PUT", f"/contents/{classhub.COURSE_DIR}/my-answers.ipynb", saved)
    ben_home = pathlib.Path(pwd.getpwnam(ben.name).pw_dir)
    course = ben_home / classhub.COURSE_DIR
    targets = {"Ben's course folder": ("list", course), "the notebook Ben saved": ("read", course / "my-answers.ipynb"),
               "Ben's copy of chapter 00": ("read", course / "00_introduction.ipynb"),
               "the hub's database": ("read", hub.state / "jupyterhub.sqlite"), "the hub's state folder":
               ("list", hub.state), "Ana's own course folder": ("list", pathlib.Path(pwd.getpwnam(ana.name).pw_dir)
                                                                / classhub.COURSE_DIR)}
    k = ana.open_notebook(CHAPTER)
    try:
        got = k.value(f"TARGETS_JSON = {json.dumps({key: [w, str(p)] for key, (w, p) in targets.items()})!r}\n"
                      + READ_ATTEMPTS)
    finally:
        k.close()
    assert got["uid"] == pwd.getpwnam(ana.name).pw_uid, "Ana's kernel does not run as her account"
    expected = {key: "refused" for key in targets} | {"Ana's own course folder": "allowed"}
    assert got["results"] == expected, f"what Ana's kernel could do: {got['results']}"
    assert got["umask"] == 0o077, f"Ana's kernel runs with umask {got['umask']:03o}"
    modes = {what: f"{stat.S_IMODE(path.stat().st_mode):04o}" for what, path in
             {"Ben's home": ben_home, "Ben's course folder": course, "the notebook Ben saved": course / "my-answers.ipynb",
              "Ben's copy of chapter 00": course / "00_introduction.ipynb", "the hub's state folder": hub.state,
              "the hub's database": hub.state / "jupyterhub.sqlite",
              "Ana's home": pathlib.Path(pwd.getpwnam(ana.name).pw_dir)}.items()}
    print("modes on the real-class hub:", modes)
    assert modes == {"Ben's home": "0755", "Ben's course folder": "0700", "the notebook Ben saved": "0600",
                     "Ben's copy of chapter 00": "0600", "the hub's state folder": "0700",
                     "the hub's database": "0600", "Ana's home": "0700"}, modes
