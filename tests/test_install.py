"""Each role its own install (issue 27.2), checked on the installs themselves.

- What each make target installs, read from the Makefile's own pip commands (make -n -B) and followed through
  the installed packages' requirements: the students' `make venv`, the browser tests' and the hub's installs have
  no nbgrader; the instructor's `make instructor` has it.
- A real JupyterLab started as `make lab` and `make lab LANG=fr` start it (the command of make's dry run, on a
  free port, with user-level Jupyter folders of its own): the course's overrides turn JupyterLab's "official
  Jupyter news" question off, and in the students' install the log holds no error, no warning and no nbgrader.
- On the instructor's route, the course directory the README describes (tools/nbgrader_config.py and
  source/<assignment>/) opens in nbgrader's formgrader with nothing logged above INFO.

Run in both installs: `make test` on each route, and CI runs `make test-install` in the students' .venv after its
`make test` on the instructor's route.
"""
from __future__ import annotations

import importlib.metadata as md
import importlib.util
import json
import os
import re
import shlex
import shutil
import signal
import subprocess
import sys
import time
import urllib.error
import urllib.request
import uuid
from pathlib import Path

import pytest
from packaging.requirements import Requirement

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "browser"))
import lab  # noqa: E402  (free_port)

HAS_NBGRADER = importlib.util.find_spec("nbgrader") is not None
# the instructor's route leaves its mark in the environment (the Makefile's stamp of make instructor); any other
# environment is a student's, whatever it holds
INSTRUCTOR = (Path(sys.prefix) / ".glfx-grading-installed").exists()
NOTIFICATION = "@jupyterlab/apputils-extension:notification"
# the only lines above INFO a clean start and stop logs: the server saying it received make's or our SIGTERM
EXPECTED = re.compile(r"received signal \d+, stopping")


# ---------------------------------------------------------------------------------------------------------------
# What each make target installs
# ---------------------------------------------------------------------------------------------------------------
def make_extras(target: str) -> set:
    """The extras of glfx that `make <target>` installs, from the pip commands of its dry run (every recipe)."""
    out = subprocess.run(["make", "-n", "-B", "-C", str(ROOT), target], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    found = re.findall(r"pip install [^\n]*-e '\.\[([\w,-]+)\]'", out.stdout)
    assert found, f"make -n {target} runs no pip install -e '.[...]':\n{out.stdout}"
    return {extra for group in found for extra in group.split(",")}


def closure(extras) -> set:
    """Every distribution that installing glfx with these extras brings in (normalised names), as installed."""
    def norm(name):
        return re.sub(r"[-_.]+", "-", name).lower()

    seen, todo = set(), [("glfx", {""} | set(extras))]
    while todo:
        name, wanted = todo.pop()
        for text in md.requires(name) or []:
            req = Requirement(text)
            if req.marker is not None and not any(req.marker.evaluate({"extra": e}) for e in wanted):
                continue
            if norm(req.name) not in seen:
                seen.add(norm(req.name))
                try:
                    md.distribution(req.name)
                except md.PackageNotFoundError:
                    continue      # not installed here (another platform's, or an extra this install skips)
                todo.append((req.name, {""} | set(req.extras)))
    return seen


@pytest.mark.parametrize("target", ["venv", "test-browser", "hub-deps"])
def test_the_students_installs_have_no_nbgrader(target):
    extras = make_extras(target)
    assert "grading" not in extras, f"make {target} installs the grading extra: {sorted(extras)}"
    assert "nbgrader" not in closure(extras), f"make {target} brings nbgrader in through {sorted(extras)}"


def test_the_instructors_route_adds_nbgrader():
    extras = make_extras("instructor")
    assert make_extras("venv") < extras and "grading" in extras
    assert "nbgrader" in closure(extras)


# ---------------------------------------------------------------------------------------------------------------
# A JupyterLab as make lab starts it
# ---------------------------------------------------------------------------------------------------------------
class Lab:
    """`jupyter lab` from a command line, with user-level Jupyter folders (settings, runtime) in tmp and a token;
    stop() ends it and returns its whole log."""

    def __init__(self, cmd: list, cwd: Path, tmp: Path, env: dict | None = None, timeout: float = 120):
        self.token = uuid.uuid4().hex
        full_env = {k: v for k, v in os.environ.items() if not k.startswith(("JUPYTER", "JPY_"))}
        for var in ("JUPYTER_CONFIG_DIR", "JUPYTER_DATA_DIR", "JUPYTER_RUNTIME_DIR", "JUPYTERLAB_SETTINGS_DIR",
                    "JUPYTERLAB_WORKSPACES_DIR", "IPYTHONDIR"):
            (tmp / var).mkdir(parents=True, exist_ok=True)
            full_env[var] = str(tmp / var)
        full_env.update(env or {}, JUPYTER_TOKEN=self.token)
        self.port = next(int(a.split("=", 1)[1]) for a in cmd if a.startswith("--port="))
        self.url = f"http://127.0.0.1:{self.port}"
        self.log_path = tmp / "lab.log"
        with open(self.log_path, "w") as log:
            self.proc = subprocess.Popen(cmd, cwd=cwd, env=full_env, stdout=log, stderr=subprocess.STDOUT,
                                         start_new_session=True)
        try:
            self._wait_up(timeout)
        except BaseException:
            self.stop()
            raise

    def _wait_up(self, timeout):
        t_end = time.time() + timeout
        while time.time() < t_end:
            if self.proc.poll() is not None:
                raise RuntimeError(f"JupyterLab exited early:\n{self.log_path.read_text()[-4000:]}")
            try:
                self.get("/api/status")
                return
            except OSError:
                time.sleep(0.3)
        raise RuntimeError(f"JupyterLab did not answer within {timeout:.0f} s:\n{self.log_path.read_text()[-4000:]}")

    def get(self, path: str):
        """(status, body) of a GET with the token; a JSON body parsed, a page as text."""
        req = urllib.request.Request(self.url + path, headers={"Authorization": f"token {self.token}"})
        try:
            with urllib.request.urlopen(req, timeout=60) as r:
                body = r.read().decode("utf-8", "replace")
                return r.status, json.loads(body) if body[:1] in ("[", "{") else body     # the formgrader's API
                # answers JSON as text/html
        except urllib.error.HTTPError as e:
            return e.code, e.read().decode("utf-8", "replace")

    def stop(self) -> str:
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGTERM)
            try:
                self.proc.wait(30)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(10)
        return self.log_path.read_text()


def make_lab_command(lang: str, port: int) -> tuple[list, dict]:
    """The `jupyter lab` command of `make lab` (LANG=fr for the French one) and the variables make sets for it."""
    args = ["NO_BROWSER=1", f"PORT={port}"] + (["LANG=fr"] if lang == "fr" else [])
    out = subprocess.run(["make", "-n", "-s", "-C", str(ROOT), "lab", *args], capture_output=True, text=True,
                         timeout=60, env=dict(os.environ, LANG="en_US.UTF-8"))
    lines = [ln for ln in out.stdout.splitlines() if " lab " in ln and "/jupyter" in ln]
    assert out.returncode == 0 and len(lines) == 1, (out.stdout, out.stderr)
    words = shlex.split(lines[0])
    env = {}
    while "=" in words[0] and not words[0].startswith("-"):
        key, _, value = words.pop(0).partition("=")
        env[key] = value
    return words, env


def problems(log: str) -> list:
    """The lines of a server log above INFO (warnings, errors, criticals, in Jupyter's format or a logger's own) and
    tracebacks, but for the server saying it was stopped."""
    bad = re.compile(r"^\[(W|E|C) |Traceback|\| (WARNING|ERROR|CRITICAL)\]")
    return [ln for ln in log.splitlines() if bad.search(ln) and not EXPECTED.search(ln)]


@pytest.fixture(scope="module", params=["en", "fr"])
def make_lab(request, tmp_path_factory):
    """JupyterLab started as `make lab` (or `make lab LANG=fr`) starts it, asked for its page and its settings, then
    stopped: {"log": ..., "page": ..., "notification": ..., "nbgrader": installed here}."""
    tmp = tmp_path_factory.mktemp(f"lab-{request.param}")
    cmd, env = make_lab_command(request.param, lab.free_port())
    cmd[0] = str(ROOT / cmd[0]) if not os.path.isabs(cmd[0]) else cmd[0]
    for k, arg in enumerate(cmd):      # the French settings folder make copies into build/: a copy of our own
        if arg.startswith("--LabApp.user_settings_dir="):
            shutil.copytree(ROOT / "jupyter-config/lab/user-settings-fr", tmp / "user-settings-fr")
            cmd[k] = f"--LabApp.user_settings_dir={tmp / 'user-settings-fr'}"
    server = Lab(cmd, ROOT, tmp, env)
    try:
        page = server.get("/lab")
        notification = server.get(f"/lab/api/settings/{NOTIFICATION}")
        time.sleep(2)          # what an extension logs a moment after the page was served
    finally:
        log = server.stop()
    return {"lang": request.param, "log": log, "page": page, "notification": notification}


def test_make_lab_serves_jupyterlab_on_the_course(make_lab):
    status, page = make_lab["page"]
    assert status == 200 and "jupyter-config-data" in page, f"/lab answered {status}"
    folder = "notebooks/fr" if make_lab["lang"] == "fr" else "notebooks"
    assert f"Serving notebooks from local directory: {ROOT / folder}" in make_lab["log"]


def test_make_lab_asks_nothing_about_jupyter_news(make_lab):
    """JupyterLab's default for fetchNews is "none", which asks every new user whether to fetch official Jupyter
    news from the web; the course's overrides (jupyter-config/lab/settings/overrides.d/glfx.json) say "false"."""
    status, got = make_lab["notification"]
    assert status == 200, got
    assert "fetchNews" not in got["settings"], "the user settings of this test's own folder should be empty"
    assert got["schema"]["properties"]["fetchNews"]["default"] == "false", got["schema"]["properties"]["fetchNews"]


@pytest.mark.skipif(INSTRUCTOR, reason="this is the instructor's install (make instructor); a student's make lab is "
                                       "checked in the students' .venv (make test-install)")
def test_a_students_make_lab_logs_no_error_and_no_nbgrader(make_lab):
    assert not problems(make_lab["log"]), "make lab logged:\n" + "\n".join(problems(make_lab["log"]))
    assert "nbgrader" not in make_lab["log"], "a student's JupyterLab loads nbgrader's server extensions"
    status, page = make_lab["page"]
    config = json.loads(re.search(r'<script id="jupyter-config-data" type="application/json">(.*?)</script>',
                                  page, re.S).group(1))
    names = [e["name"] for e in config.get("federated_extensions", [])]
    assert names and not [n for n in names if "nbgrader" in n], f"JupyterLab extensions: {names}"


# ---------------------------------------------------------------------------------------------------------------
# The instructor's route: nbgrader's formgrader on the README's course directory
# ---------------------------------------------------------------------------------------------------------------
@pytest.mark.skipif(not HAS_NBGRADER, reason="nbgrader is the instructor's route: make instructor installs it")
def test_the_readme_course_directory_opens_in_the_formgrader(tmp_path):
    course = tmp_path / "my-course"
    (course / "source" / "ch00").mkdir(parents=True)
    shutil.copy(ROOT / "tools" / "nbgrader_config.py", course)                  # README, "Grading with nbgrader"
    shutil.copy(ROOT / "notebooks" / "00_introduction.ipynb", course / "source" / "ch00")
    path = os.pathsep.join(p for p in os.environ.get("PATH", "").split(os.pathsep)
                           if Path(p).resolve() != Path(sys.executable).parent.resolve())   # not activated
    jupyter = str(Path(sys.executable).with_name("jupyter"))
    server = Lab([jupyter, "lab", "--no-browser", "--ip=127.0.0.1", f"--port={lab.free_port()}", "--allow-root"],
                 course, tmp_path / "jupyter", {"PATH": path})
    try:
        pages = {p: server.get(p) for p in ("/formgrader", "/formgrader/manage_assignments",
                                            "/formgrader/manage_students", "/formgrader/gradebook")}
        assignments = server.get("/formgrader/api/assignments")
        time.sleep(1)
    finally:
        log = server.stop()
    for p, (status, body) in pages.items():
        assert status == 200 and "nbgrader" in body, f"{p} answered {status}"
    assert "Manage Assignments" in pages["/formgrader"][1]
    status, listed = assignments
    assert status == 200 and [a["name"] for a in listed] == ["ch00"], (status, listed)
    assert "formgrader | extension was successfully loaded" in log
    assert not problems(log), "the formgrader logged:\n" + "\n".join(problems(log))
