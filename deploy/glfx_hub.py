"""The glfx class hub on one machine: settings read from GLFX_HUB_* variables, and the spawners it uses.

deploy/jupyterhub_config.py calls ``configure(c)``; nothing else of JupyterHub's configuration is spread around.
Two modes share every setting but who the students are:

- ``system`` (the default, for a real class): students are Unix accounts (PAM login); each single-user server runs
  as its student, in their home folder (``LocalProcessSpawner``, which needs the accounts to exist).
- ``test`` (``make test-hub`` and ``make bench-class``): a shared password and ``SimpleLocalProcessSpawner``, which
  runs every server as the hub's own user with a home folder of its own under ``GLFX_HUB_HOMES``. No isolation:
  never for students.

In both, each student gets their own server and kernel from the course's own environment (the hub's
``sys.prefix``), ``LP_NUM_THREADS`` llvmpipe threads, a memory limit that the kernel enforces (``RLIMIT_DATA`` on
every process of the student's server, set before it starts), and a copy of the course notebooks in their home on
first login (never overwritten afterwards: it is their work).

Students are kept apart (mode ``system``): the course folder is 0700 whatever the home's mode (made so at every
start), its copied files 0600; servers and kernels run with umask 077, so whatever a student saves is theirs alone;
the hub's state folder is 0700 and its database 0600. Stopping a server stops every process it started: kernels,
and whatever they started, even a kernel busy in a long computation.
"""
from __future__ import annotations

import asyncio
import os
import pathlib
import re
import resource
import shutil
import signal
import stat
import sys
from dataclasses import dataclass

from jupyterhub.spawner import LocalProcessSpawner, SimpleLocalProcessSpawner
from traitlets import Unicode

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
MODES = ("system", "test")
COURSE_DIR = "glfx-course"
PRIVATE_DIR, PRIVATE_FILE, UMASK = 0o700, 0o600, 0o077   # a student's course, their files; servers and kernels
DB_FILE = "jupyterhub.sqlite"
_UNITS = {"": 1, "K": 1024, "M": 1024 ** 2, "G": 1024 ** 3, "T": 1024 ** 4}
# variables the single-user servers inherit from the hub besides JupyterHub's own list: glfx's backend choice, and
# the OpenBLAS core type some processors need (older OpenBLAS builds crash without it)
KEEP_ENV = ("GLFX_BACKEND", "GLFX_EGL_DEVICE", "OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")


def parse_size(text: str, name: str = "size") -> int:
    """Bytes from '512M', '2G', '1.5G' or a plain number of bytes; ValueError naming the variable otherwise."""
    m = re.fullmatch(r"\s*(\d+(?:\.\d+)?)\s*([KMGT]?)i?B?\s*", str(text), re.I)
    if not m or float(m.group(1)) <= 0:
        raise ValueError(f"{name} must be a positive size such as 512M, 2G or 1.5G, got {text!r}")
    return int(float(m.group(1)) * _UNITS[m.group(2).upper()])


def _int(environ, name, default, low, high) -> int:
    raw = environ.get(name, str(default))
    try:
        value = int(raw)
    except ValueError:
        value = None
    if value is None or not low <= value <= high:
        raise ValueError(f"{name} must be a whole number from {low} to {high}, got {raw!r}")
    return value


def _names(environ, name) -> list[str]:
    raw = environ.get(name, "")
    names = [n.strip() for n in raw.replace("\n", ",").split(",") if n.strip()]
    bad = [n for n in names if not re.fullmatch(r"[a-z_][a-z0-9_.-]*", n)]
    if bad:
        raise ValueError(f"{name}: {', '.join(map(repr, bad))} are not valid user names "
                         "(lower-case letters, digits, '.', '_' and '-', starting with a letter or '_')")
    return names


@dataclass(frozen=True)
class Settings:
    """Everything the hub reads from the environment, checked."""

    mode: str
    ip: str
    port: int
    hub_port: int
    proxy_api_port: int
    state: pathlib.Path
    homes: pathlib.Path | None
    password: str | None
    users: tuple
    admins: tuple
    notebooks: pathlib.Path
    threads: int
    mem_limit: int
    idle_seconds: int
    proxy: str

    @classmethod
    def from_env(cls, environ=os.environ) -> "Settings":
        """Read and check the GLFX_HUB_* variables (README, 'A whole class')."""
        mode = environ.get("GLFX_HUB_MODE", "system")
        if mode not in MODES:
            raise ValueError(f"GLFX_HUB_MODE must be one of {', '.join(MODES)}, got {mode!r}")
        homes = environ.get("GLFX_HUB_HOMES")
        password = environ.get("GLFX_HUB_PASSWORD")
        if mode == "test":
            if not homes:
                raise ValueError("GLFX_HUB_MODE=test needs GLFX_HUB_HOMES, the folder that holds each student's home")
            if not password or len(password) < 8:
                raise ValueError("GLFX_HUB_MODE=test needs GLFX_HUB_PASSWORD, the shared password (8 characters or more)")
        notebooks = pathlib.Path(environ.get("GLFX_HUB_NOTEBOOKS", ROOT / "notebooks")).resolve()
        if not notebooks.is_dir() or not any(notebooks.glob("*.ipynb")):
            raise ValueError(f"GLFX_HUB_NOTEBOOKS={str(notebooks)!r} is not a folder of notebooks (*.ipynb)")
        local_proxy = HERE / "node_modules" / ".bin" / "configurable-http-proxy"
        return cls(
            mode=mode,
            ip=environ.get("GLFX_HUB_IP", "127.0.0.1"),
            port=_int(environ, "GLFX_HUB_PORT", 8000, 1, 65535),
            hub_port=_int(environ, "GLFX_HUB_HUB_PORT", 8081, 1, 65535),
            proxy_api_port=_int(environ, "GLFX_HUB_PROXY_API_PORT", 8001, 1, 65535),
            state=pathlib.Path(environ.get("GLFX_HUB_STATE", "/srv/glfx-hub")),
            homes=pathlib.Path(homes) if homes else None,
            password=password,
            users=tuple(_names(environ, "GLFX_HUB_USERS")),
            admins=tuple(_names(environ, "GLFX_HUB_ADMINS")),
            notebooks=notebooks,
            threads=_int(environ, "GLFX_HUB_THREADS", 1, 1, 256),
            mem_limit=parse_size(environ.get("GLFX_HUB_MEM_LIMIT", "2G"), "GLFX_HUB_MEM_LIMIT"),
            idle_seconds=_int(environ, "GLFX_HUB_IDLE_SECONDS", 3600, 0, 7 * 24 * 3600),
            proxy=environ.get("GLFX_HUB_PROXY") or (str(local_proxy) if local_proxy.exists()
                                                    else "configurable-http-proxy"),
        )


def copy_course(notebooks: pathlib.Path, home: pathlib.Path, uid: int | None = None, gid: int | None = None) -> bool:
    """Copy the course notebooks into home/glfx-course on first login; False (nothing touched) if it is there."""
    dest = pathlib.Path(home) / COURSE_DIR
    if dest.exists():
        return False
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp = dest.with_name(f".{COURSE_DIR}.partial")
    if tmp.is_symlink():
        tmp.unlink()          # the home is the student's: copy into nothing they could point elsewhere
    shutil.rmtree(tmp, ignore_errors=True)
    shutil.copytree(notebooks, tmp, ignore=shutil.ignore_patterns(".ipynb_checkpoints", "__pycache__"))
    for path in [tmp, *tmp.rglob("*")]:
        if not path.is_symlink():
            os.chmod(path, PRIVATE_DIR if path.is_dir() else PRIVATE_FILE)
        if uid is not None:
            os.chown(path, uid, gid, follow_symlinks=False)
    tmp.rename(dest)      # all or nothing: a half copy never passes for the student's work
    return True


def keep_private(folder: pathlib.Path, uid: int | None = None) -> bool:
    """Make a student's course folder 0700 (again, whatever its mode or the home's); True if it had to change.

    Never through a symlink, and only a folder the student owns (uid; None: the hub's own user): the home is theirs,
    and the hub, root, must not chmod what a link there points to."""
    try:
        fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW)
    except OSError:
        return False                  # gone, not a folder, or a symlink: not the course folder the hub made
    try:
        st = os.fstat(fd)
        if st.st_uid != (os.getuid() if uid is None else uid) or stat.S_IMODE(st.st_mode) == PRIVATE_DIR:
            return False
        os.fchmod(fd, PRIVATE_DIR)
        return True
    finally:
        os.close(fd)


def private_state(state: pathlib.Path) -> pathlib.Path:
    """The hub's state folder made 0700 and its database file 0600 (created empty if missing, which SQLite takes
    for a new database; its journals get the same mode); the database's path."""
    state.mkdir(parents=True, exist_ok=True)
    os.chmod(state, PRIVATE_DIR)
    db = state / DB_FILE
    os.close(os.open(db, os.O_CREAT | os.O_WRONLY | os.O_NOFOLLOW, PRIVATE_FILE))
    os.chmod(db, PRIVATE_FILE)
    return db


def limit_memory(nbytes: int) -> None:
    """Cap this process's private memory (RLIMIT_DATA: heap and private mappings); its children inherit the cap."""
    if nbytes:
        resource.setrlimit(resource.RLIMIT_DATA, (nbytes, nbytes))


def server_processes(pid: int) -> list:
    """Every process under a single-user server: its kernels (each in a session of its own, so outside the server's
    process group) and whatever they started, as psutil processes; [] when the server is gone."""
    import psutil

    try:
        return psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []


def orphans_of(pid: int, since: float, uid: int | None) -> list:
    """Processes a server with this pid started and left behind: jupyter_client gives each kernel
    JPY_PARENT_PID=<server pid>, and what a kernel starts inherits it (started after `since`, owned by uid)."""
    import psutil

    found = []
    for p in psutil.process_iter(["create_time", "uids"]):
        if p.info["create_time"] is None or p.info["create_time"] < since or \
                (uid is not None and p.info["uids"] is not None and p.info["uids"].real != uid):
            continue
        try:
            if p.environ().get("JPY_PARENT_PID") == str(pid):
                found.append(p)
        except (psutil.Error, OSError):
            pass                      # gone, a zombie, or not ours to read
    return found


def end_processes(procs, grace: float = 5.0) -> list:
    """SIGTERM the processes still running, SIGKILL those alive after grace seconds; 'pid (command)' of each one
    that had to be ended. (psutil checks each process's start time: a pid used again is never signalled.)"""
    import psutil

    alive, ended = [], []
    for p in {p.pid: p for p in procs}.values():
        try:
            if p.is_running() and p.status() != psutil.STATUS_ZOMBIE:
                ended.append(f"{p.pid} ({' '.join(p.cmdline()[:3]) or p.name()})")
                p.terminate()
                alive.append(p)
        except psutil.Error:
            pass
    _, still = psutil.wait_procs(alive, timeout=grace)
    for p in still:
        try:
            p.kill()
        except psutil.Error:
            pass
    psutil.wait_procs(still, timeout=grace)
    return ended


class _CourseSpawner:
    """What both modes' spawners add: the memory cap and umask 077 before the server starts, the notebooks in the
    home (a private folder), and a stop that leaves no kernel running."""

    def make_preexec_fn(self, name):
        switch_user = super().make_preexec_fn(name)
        nbytes = int(self.mem_limit or 0)

        def preexec():
            limit_memory(nbytes)   # before dropping privileges, so the student cannot raise it again
            os.umask(UMASK)        # the server and its kernels: what a student saves is theirs alone
            switch_user()

        return preexec

    def get_env(self):
        env = super().get_env()
        env.update({k: os.environ[k] for k in KEEP_ENV if k in os.environ})
        return env

    def course_home(self) -> tuple[pathlib.Path, int | None, int | None]:
        """The student's home, and the owner the copied notebooks need (None: the hub's own user)."""
        import pwd

        entry = pwd.getpwnam(self.user.name)
        return pathlib.Path(entry.pw_dir), entry.pw_uid, entry.pw_gid

    async def start(self):
        home, uid, gid = self.course_home()
        if copy_course(pathlib.Path(self.course_notebooks), home, uid, gid):
            self.log.info("copied the course notebooks into %s", home / COURSE_DIR)
        elif keep_private(home / COURSE_DIR, uid):
            self.log.info("made %s private again (mode 0700)", home / COURSE_DIR)
        return await super().start()

    async def _signal(self, sig):
        # LocalProcessSpawner.stop sends SIGINT first. A single-user server whose stdin is not a terminal (always,
        # under the hub) takes SIGINT as a KeyboardInterrupt and exits without shutting its kernels down; SIGTERM
        # makes it stop cleanly (each kernel asked, then ended): send that instead.
        return await super()._signal(signal.SIGTERM if sig == signal.SIGINT else sig)

    async def stop(self, now=False):
        """Stop the server; then end every process it started that is still running (a kernel the server could not
        shut down, what a kernel started), before the hub is told the server stopped."""
        import psutil

        pid = self.pid
        try:
            server = psutil.Process(pid) if pid else None
            since, uid = (server.create_time(), server.uids().real) if server else (0.0, None)
        except psutil.NoSuchProcess:
            server = None
        procs = server_processes(pid) if server else []
        await super().stop(now=now)
        if server is None:
            return
        loop = asyncio.get_running_loop()
        left = await loop.run_in_executor(None, lambda: end_processes(procs + orphans_of(pid, since, uid)))
        if left:
            self.log.warning("%s's server left %d process(es) running after it stopped; ended them: %s",
                             self.user.name, len(left), ", ".join(left))


_NOTEBOOKS_HELP = "The folder of course notebooks copied into each student's home on first login."


def unreachable_for_others(*paths) -> str | None:
    """The first folder (without o+x) or file (without o+r) on the way to these paths, symlinks followed, that other
    Unix accounts cannot pass; None when they all can. A student's server runs the hub's Python, its standard
    library and the course's package: a Python under /root (pyenv's, say) is out of every student's reach."""
    for path in paths:
        real = pathlib.Path(os.path.realpath(path))
        for part in [*reversed(real.parents), real]:
            if not part.stat().st_mode & (stat.S_IXOTH if part.is_dir() else stat.S_IROTH):
                return str(part)
    return None


def course_environment() -> tuple:
    """What every student's server must be able to read: the hub's Python, its standard library, glfx."""
    return sys.executable, os.__file__, ROOT / "lib" / "glfx" / "__init__.py"


class StudentSpawner(_CourseSpawner, LocalProcessSpawner):
    """One server per student, run as the student's Unix account in their home (mode 'system')."""

    course_notebooks = Unicode(str(ROOT / "notebooks"), help=_NOTEBOOKS_HELP).tag(config=True)

    async def start(self):
        blocked = unreachable_for_others(*course_environment())
        if blocked:
            raise RuntimeError(f"{self.user.name}'s server cannot run the course's environment: other accounts cannot "
                               f"enter {blocked}. Make the .venv from a Python every account can run, for example "
                               "sudo make hub-deps PYTHON=/usr/bin/python3 in a fresh checkout (README, 'A whole class')")
        return await super().start()


class SandboxSpawner(_CourseSpawner, SimpleLocalProcessSpawner):
    """One server per student, run as the hub's user in a home of its own under GLFX_HUB_HOMES (mode 'test')."""

    course_notebooks = Unicode(str(ROOT / "notebooks"), help=_NOTEBOOKS_HELP).tag(config=True)

    def course_home(self):
        return pathlib.Path(self.home_dir), None, None


def configure(c, environ=os.environ) -> Settings:
    """Fill JupyterHub's config object ``c`` for the glfx class (deploy/jupyterhub_config.py calls this)."""
    s = Settings.from_env(environ)
    db = private_state(s.state)                  # 0700, the database 0600: no student reads another's tokens
    c.JupyterHub.bind_url = f"http://{s.ip}:{s.port}"
    c.JupyterHub.hub_bind_url = f"http://127.0.0.1:{s.hub_port}"
    c.JupyterHub.db_url = f"sqlite:///{db}"
    c.JupyterHub.cookie_secret_file = str(s.state / "jupyterhub_cookie_secret")
    c.JupyterHub.cleanup_servers = True          # stopping the hub stops every student's server
    c.ConfigurableHTTPProxy.command = [s.proxy]
    c.ConfigurableHTTPProxy.api_url = f"http://127.0.0.1:{s.proxy_api_port}"
    c.ConfigurableHTTPProxy.pid_file = str(s.state / "jupyterhub-proxy.pid")

    c.Authenticator.admin_users = set(s.admins)
    if s.users:
        c.Authenticator.allowed_users = set(s.users)
    if s.mode == "test":
        c.JupyterHub.authenticator_class = "shared-password"
        c.SharedPasswordAuthenticator.user_password = s.password
        c.Authenticator.allow_all = not s.users
        c.JupyterHub.spawner_class = SandboxSpawner
        c.SandboxSpawner.home_dir_template = str(s.homes / "{username}")
    else:
        c.JupyterHub.authenticator_class = "pam"
        c.JupyterHub.spawner_class = StudentSpawner

    # the course's own Jupyter: the environment the hub runs from
    c.Spawner.cmd = [str(pathlib.Path(sys.prefix) / "bin" / "jupyterhub-singleuser")]
    c.Spawner.ip = "127.0.0.1"
    c.Spawner.default_url = f"/lab/tree/{COURSE_DIR}"
    c.Spawner.notebook_dir = "~"
    c.Spawner.start_timeout = 180                # a server and its first kernel on a busy small machine
    c.Spawner.http_timeout = 120
    c.Spawner.mem_limit = s.mem_limit
    c.Spawner.cpu_limit = float(s.threads)       # a hint for the notebook (CPU_LIMIT); llvmpipe is capped below
    c.Spawner.environment = {
        "LP_NUM_THREADS": str(s.threads),        # llvmpipe's rasteriser threads for this student
        "OMP_NUM_THREADS": str(s.threads),
        "OPENBLAS_NUM_THREADS": str(s.threads),
    }
    args = []
    if s.idle_seconds:
        # kernels nobody uses for a while are shut down, then the server that has none left
        args += [f"--MappingKernelManager.cull_idle_timeout={s.idle_seconds}",
                 "--MappingKernelManager.cull_interval=300",
                 f"--ServerApp.shutdown_no_activity_timeout={s.idle_seconds}"]
    if s.mode == "test" and os.getuid() == 0:
        args.append("--ServerApp.allow_root=True")   # test mode runs servers as the hub's user, root here
    c.Spawner.args = args
    c.StudentSpawner.course_notebooks = c.SandboxSpawner.course_notebooks = str(s.notebooks)
    return s
