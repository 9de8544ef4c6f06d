"""Drive JupyterLab in headless Chromium as a student would: open a notebook, run it, move a figure's slider.

Everything here is shared by the browser tests (browser/test_browser.py) and the latency benchmark
(browser/bench_browser.py). The server runs on a free loopback port with a throwaway configuration (no token,
no news, no autosave into the repository: the notebooks are copied to a temporary folder first). Chromium is
Debian's (/usr/bin/chromium), started through Playwright without any browser download. The kernel behind a
notebook is also reached directly, with a second jupyter_client, to ask it for figure values and direct
renders while the page shows what a student sees.
"""
from __future__ import annotations

import base64
import contextlib
import glob
import hashlib
import io
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import textwrap
import time
import urllib.request
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
FIXTURE = Path(__file__).resolve().parent / "fixtures" / "fixture_figure.ipynb"
CHROMIUM = os.environ.get("GLFX_CHROMIUM", "/usr/bin/chromium")
# wide enough for a 1134 px frame (render and plot side by side) with its control panel beside it
# (GLFX_VIEWPORT=1280x800 to try another window size)
VIEWPORT = dict(zip(("width", "height"), (int(v) for v in os.environ.get("GLFX_VIEWPORT", "2200x1300").split("x"))))
CHROMIUM_FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
                  "--disable-sync", "--no-first-run", "--disable-dev-shm-usage"]


def chapter_notebooks() -> list[Path]:
    """The chapter notebooks present now (notebooks/*.ipynb), in chapter order."""
    return [Path(p) for p in sorted(glob.glob(str(ROOT / "notebooks" / "*.ipynb")))]


def free_port() -> int:
    """A free TCP port on the loopback interface."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


# ---------------------------------------------------------------------------------------------------------------
# The server
# ---------------------------------------------------------------------------------------------------------------
class LabServer:
    """A JupyterLab server on 127.0.0.1 with a temporary configuration (token-free by default), serving a copy of
    notebooks. The environment's own Jupyter set-up (glfx.jupyter, JupyterLab's overrides) applies, as for `make lab`.

    args: more command-line options (the benchmark's --GlfxServer.nodelay=False); token: require this token;
    settings: more JupyterLab settings {"plugin:name": {...}}; disabled: JupyterLab plugins to disable.
    """

    def __init__(self, notebooks, python=sys.executable, args=(), token="", settings=None, disabled=()):
        self.tmp = Path(tempfile.mkdtemp(prefix="glfx-browser-"))
        self.root = self.tmp / "work"
        self.root.mkdir()
        self.names = []
        for nb in notebooks:
            nb = Path(nb)
            # copy the notebook's folder content (data files beside it), never write into the repository
            for extra in nb.parent.iterdir():
                if extra.is_file() and not extra.suffix == ".ipynb" and not (self.root / extra.name).exists():
                    shutil.copy2(extra, self.root / extra.name)
            shutil.copy2(nb, self.root / nb.name)
            self.names.append(nb.name)
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        env = dict(os.environ)
        for var, sub in (("JUPYTER_CONFIG_DIR", "config"), ("JUPYTER_RUNTIME_DIR", "runtime"),
                         ("JUPYTERLAB_SETTINGS_DIR", "settings"), ("JUPYTERLAB_WORKSPACES_DIR", "workspaces"),
                         ("IPYTHONDIR", "ipython"), ("JUPYTER_DATA_DIR", "data")):
            (self.tmp / sub).mkdir()
            env[var] = str(self.tmp / sub)
        self.runtime = self.tmp / "runtime"
        self._write_settings(self.tmp / "settings", settings or {})
        if disabled:  # the user-level page config, as `jupyter labextension disable <plugin>` writes it
            (self.tmp / "config" / "labconfig").mkdir()
            (self.tmp / "config" / "labconfig" / "page_config.json").write_text(
                json.dumps({"disabledExtensions": {plugin: True for plugin in disabled}}))
        env.pop("JUPYTER_TOKEN", None)
        env["GLFX_BROWSER_TEST"] = "1"
        cmd = [python, "-m", "jupyterlab", "--no-browser", "--ip=127.0.0.1", f"--port={self.port}",
               "--port-retries=0", f"--ServerApp.root_dir={self.root}", f"--IdentityProvider.token={token}",
               "--ServerApp.password=", "--ServerApp.disable_check_xsrf=True", "--LabApp.expose_app_in_browser=True",
               "--ServerApp.open_browser=False", "--ServerApp.allow_root=True", "--LabApp.news_url=", *args]
        self.token = token
        self.log = open(self.tmp / "server.log", "w")
        self.proc = subprocess.Popen(cmd, env=env, stdout=self.log, stderr=subprocess.STDOUT, cwd=self.root)
        self._wait_up()

    @staticmethod
    def _write_settings(d: Path, extra: dict):
        def put(plugin, name, value):
            p = d / plugin
            p.mkdir(parents=True, exist_ok=True)
            (p / f"{name}.jupyterlab-settings").write_text(json.dumps(value))

        put("@jupyterlab/apputils-extension", "notification", {"fetchNews": "false", "checkForUpdates": False})
        put("@jupyterlab/docmanager-extension", "plugin", {"autosave": False})
        put("@jupyterlab/notebook-extension", "tracker", {"windowingMode": "none"})
        # GLFX_LAB_SETTINGS='{"@jupyterlab/statusbar-extension:plugin": {"visible": false}}': other JupyterLab
        # settings, to measure what a piece of JupyterLab's own interface costs (browser/README.md)
        for key, value in {**extra, **json.loads(os.environ.get("GLFX_LAB_SETTINGS") or "{}")}.items():
            plugin, _, name = key.partition(":")
            put(plugin, name, value)

    def _wait_up(self, timeout=90):
        t0 = time.time()
        while time.time() - t0 < timeout:
            if self.proc.poll() is not None:
                raise RuntimeError(f"JupyterLab exited early:\n{self.server_log()}")
            try:
                self.api("/api/status")
                return
            except OSError:
                time.sleep(0.3)
        raise RuntimeError(f"JupyterLab did not answer on {self.url} within {timeout}s:\n{self.server_log()}")

    def server_log(self) -> str:
        self.log.flush()
        return (self.tmp / "server.log").read_text()[-4000:]

    def api(self, path, method="GET", body=None):
        """A request to the server's REST API; the JSON answer (None when empty)."""
        headers = {"Content-Type": "application/json"}
        if self.token:
            headers["Authorization"] = f"token {self.token}"
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(f"{self.url}{path}", data=data, method=method, headers=headers)
        with urllib.request.urlopen(req, timeout=30) as r:
            return json.loads(r.read() or b"null")

    def kernel_id(self, notebook_name: str) -> str:
        """The id of the kernel behind an open notebook."""
        for s in self.api("/api/sessions"):
            if s.get("path") == notebook_name or s.get("path", "").endswith("/" + notebook_name):
                return s["kernel"]["id"]
        raise RuntimeError(f"no kernel session for {notebook_name}; sessions: {self.api('/api/sessions')}")

    def kernel(self, notebook_name: str) -> "Kernel":
        """A second client on the notebook's kernel (the page stays the first)."""
        kid = self.kernel_id(notebook_name)
        cf = self.runtime / f"kernel-{kid}.json"
        t0 = time.time()
        while not cf.exists() and time.time() - t0 < 20:
            time.sleep(0.2)
        return Kernel(cf)

    def close(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        self.log.close()
        shutil.rmtree(self.tmp, ignore_errors=True)


class Kernel:
    """A jupyter_client on a notebook's kernel: run code there and get back a JSON value.

    Results come back in the execute reply (user_expressions), not on iopub: iopub carries every widget update
    (ten thousand of them in the robustness test), which this client never needs to read.
    """

    def __init__(self, connection_file):
        from jupyter_client import BlockingKernelClient

        self.client = BlockingKernelClient(connection_file=str(connection_file))
        self.client.load_connection_file()
        self.client.start_channels(iopub=False, stdin=False, hb=False)
        self.client.kernel_info(reply=True, timeout=60)

    def run(self, code: str, timeout: float = 120):
        """Execute code in the kernel; the value bound to `_out` comes back through JSON."""
        reply = self.client.execute(textwrap.dedent(code), silent=True, store_history=False,
                                    user_expressions={"out": "__import__('json').dumps(_out)"},
                                    reply=True, timeout=timeout)
        content = reply["content"]
        if content["status"] != "ok":
            raise RuntimeError(f"kernel error: {content.get('ename')}: {content.get('evalue')}\n"
                               + "\n".join(content.get("traceback", [])))
        out = content["user_expressions"]["out"]
        if out.get("status") != "ok":
            raise RuntimeError(f"kernel error reading _out: {out.get('ename')}: {out.get('evalue')}")
        import ast

        return json.loads(ast.literal_eval(out["data"]["text/plain"]))

    def close(self):
        self.client.stop_channels()


# Kernel-side code: find every glfx.viewer.Figure alive in the kernel (gc, so no registry is needed), mark each
# figure's viewport and main control with a CSS class through ipywidgets' _dom_classes, describe them.
FIND_FIGURES = """
import gc as _gc, hashlib as _hl
import glfx.viewer as _gv
_figs = globals().setdefault('_glfx_figs', [])  # stable indexes: figures found later are appended
for _o in _gc.get_objects():
    if isinstance(_o, _gv.Figure) and not _o.closed and not any(_o is _g for _g in _figs):
        _figs.append(_o)
_out = []
for _k, _f in enumerate(_figs):
    if _f.closed:   # replaced by a re-run cell: its index stays, it is not shown any more
        continue
    _tag = f"glfx-fig-{_f.widget.model_id[:8]}"
    for _w, _suffix in ((_f.widget, ''), (_f.view, '-view'), (_f.controls[_f.main], '-main')):
        if _tag + _suffix not in _w._dom_classes:
            _w.add_class(_tag + _suffix)
    _s = _f.specs[_f.main]
    _out.append(dict(index=_k, tag=_tag, route=_f.route, main=_f.main, type=_s['type'], min=_s['min'] if 'min' in _s else None,
                     max=_s['max'] if 'max' in _s else None, step=_f.controls[_f.main].step if hasattr(_f.controls[_f.main], 'step') else None,
                     value=_f.values[_f.main], title=_f.title, shape=list(_f.frame.shape), model_id=_f.widget.model_id,
                     options=[str(o) for o in _s.get('options', [])]))
"""


def rgb_hash(arr) -> str:
    """sha1 of an image's RGB bytes (what both routes show; alpha is not displayed the same way)."""
    a = np.ascontiguousarray(np.asarray(arr)[..., :3], dtype=np.uint8)
    return hashlib.sha1(a.tobytes()).hexdigest()


def kernel_state(kernel: Kernel, index: int) -> dict:
    """The figure's main value, and hashes of its current frame and of a direct render of the current values."""
    return kernel.run(f"""
        _f = _glfx_figs[{index}]
        _d = _f.render_direct()
        import numpy as _np, hashlib as _hl
        def _h(a): return _hl.sha1(_np.ascontiguousarray(_np.asarray(a)[..., :3]).tobytes()).hexdigest()
        _out = dict(value=_f.values[_f.main], frame=_h(_f.frame), direct=_h(_d), error=_f.error,
                    frames=_f.frames_rendered)
    """)


# ---------------------------------------------------------------------------------------------------------------
# The browser
# ---------------------------------------------------------------------------------------------------------------
@contextlib.contextmanager
def chromium():
    """Debian's Chromium, headless, through Playwright, with a fresh user-data dir; yields a browser context."""
    from playwright.sync_api import sync_playwright

    if not os.path.exists(CHROMIUM):
        raise RuntimeError(f"{CHROMIUM} is missing: apt-get install chromium chromium-driver (or set GLFX_CHROMIUM)")
    profile = tempfile.mkdtemp(prefix="glfx-chromium-")
    with sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(profile, executable_path=CHROMIUM, headless=True,
                                                   args=CHROMIUM_FLAGS, viewport=VIEWPORT)
        try:
            yield ctx
        finally:
            ctx.close()
            shutil.rmtree(profile, ignore_errors=True)


# JavaScript helpers installed in the page.
PAGE_JS = r"""
window.glfx = window.glfx || {};
glfx.app = () => window.jupyterapp;
glfx.panel = () => glfx.app().shell.currentWidget;
glfx.nb = () => glfx.panel().content;
glfx.errors = () => {
  const out = [];
  glfx.nb().widgets.forEach((cell, i) => {
    if (cell.model.type !== 'code') return;
    const outs = cell.model.outputs;
    for (let k = 0; k < outs.length; k++) {
      const o = outs.get(k).toJSON();
      if (o.output_type === 'error') out.push({cell: i, ename: o.ename, evalue: o.evalue});
    }
    const node = cell.node.querySelector('.jp-OutputArea-output[data-mime-type="application/vnd.jupyter.stderr"]');
    if (node && /Traceback|Error/.test(node.textContent)) out.push({cell: i, ename: 'stderr', evalue: node.textContent.slice(0, 300)});
  });
  return out;
};
glfx.counts = () => {
  const c = [];
  glfx.nb().widgets.forEach((cell) => { if (cell.model.type === 'code') c.push(cell.model.executionCount); });
  return c;
};
glfx.viewImg = (tag) => {
  // what shows the frames: the viewport's <canvas> (glfx-viewport, the default route), the Image route's <img>;
  // jupyter_rfb's view (an anywidget) ignores _dom_classes, so take the first child of the figure's row
  let el = document.querySelector('.' + tag + '-view');
  if (!el) {
    const root = document.querySelector('.' + tag);
    const row = root && root.querySelector('.widget-hbox');
    el = row && row.firstElementChild;
  }
  if (!el) return null;
  if (el.tagName === 'IMG' || el.tagName === 'CANVAS') return el;
  return el.querySelector('canvas') || el.querySelector('img');
};
glfx.imgBytes = async (tag) => {
  const img = glfx.viewImg(tag);
  if (!img) return null;
  if (img.tagName === 'CANVAS') return img.toDataURL('image/png').split(',')[1];
  if (!img.src) return null;
  const buf = await (await fetch(img.src)).arrayBuffer();
  let s = '';
  const b = new Uint8Array(buf);
  for (let i = 0; i < b.length; i += 0x8000) s += String.fromCharCode.apply(null, b.subarray(i, i + 0x8000));
  return btoa(s);
};
// what the canvas shows: the format of the frame painted last (png, jpeg, or cache) and its key (the state it shows)
glfx.shown = (tag) => {
  const img = glfx.viewImg(tag);
  if (!img || img.tagName !== 'CANVAS') return null;
  return {format: img.dataset.format || null, key: img.dataset.key || null,
          painted: Number(img.dataset.painted || 0)};
};
// Every frame painted in a figure's viewport: a canvas paints (data-painted), or an <img> src changes and decodes;
// then the next animation frame.
glfx.watch = (tag) => {
  const img = glfx.viewImg(tag);
  const w = {tag, frames: [], inputs: [], srcs: 0};
  if (img && img.tagName === 'CANVAS') {
    w.observer = new MutationObserver(() => {
      w.srcs += 1;
      const tSrc = performance.now(), key = img.dataset.key, src = key + ':' + img.dataset.format;
      requestAnimationFrame(() => w.frames.push({t: performance.now(), tSrc, src, key}));
    });
    w.observer.observe(img, {attributes: true, attributeFilter: ['data-painted']});
  } else if (img) {
    const onSrc = () => {
      w.srcs += 1;
      const src = img.src, tSrc = performance.now();
      img.decode().catch(() => null).then(() => requestAnimationFrame(() => {
        w.frames.push({t: performance.now(), tSrc, src});
      }));
    };
    w.observer = new MutationObserver((muts) => { for (const m of muts) if (m.attributeName === 'src') onSrc(); });
    w.observer.observe(img, {attributes: true, attributeFilter: ['src']});
  } else {
    // a view without an image (the text round trip of the benchmark's floor): any change of its text
    const el = document.querySelector('.' + tag + '-view');
    w.observer = new MutationObserver(() => {
      w.srcs += 1;
      const tSrc = performance.now();
      requestAnimationFrame(() => w.frames.push({t: performance.now(), tSrc, src: el.textContent}));
    });
    w.observer.observe(el, {subtree: true, childList: true, characterData: true});
  }
  // the controls' input events: ipywidgets' noUiSlider follows a drag with mouse events on the whole document
  // (Chrome has no navigator.pointerEnabled), and keys on its handle; a checkbox's click, a drop-down's change.
  // Each input notes the state the widgets show once it is handled (the canvas's data-current): the frame of that
  // state (or of a later input's) is the picture that answers it
  const kinds = ['keydown', 'mousemove', 'mousedown', 'click', 'change'];
  const note = (e) => {
    const rec = {t: performance.now(), type: e.type, expect: null};
    w.inputs.push(rec);
    if (img && img.tagName === 'CANVAS') setTimeout(() => { rec.expect = img.dataset.current || null; }, 0);
  };
  for (const ev of kinds) document.addEventListener(ev, note, true);
  w.stop = () => { w.observer.disconnect(); for (const ev of kinds) document.removeEventListener(ev, note, true); };
  glfx.watches = glfx.watches || {};
  glfx.watches[tag] = w;
  return true;
};
// for each input of these kinds since the watch began: ms to the first frame painted that shows its state or a later
// input's (any frame after it for a view without states), or null when none came
glfx.answered = (tag, kinds) => {
  const w = glfx.watches[tag];
  const ins = w.inputs.filter((i) => kinds.includes(i.type));
  return ins.map((inp, k) => {
    const later = new Set(ins.slice(k).map((i) => i.expect));
    const f = w.frames.find((f) => f.t >= inp.t && (inp.expect === null || later.has(f.key)));
    return f ? f.t - inp.t : null;
  });
};
glfx.lastInput = (tag) => { const w = glfx.watches[tag]; return w.inputs.length ? w.inputs[w.inputs.length - 1].t : null; };
glfx.frameAfter = (tag, t) => { const f = glfx.watches[tag].frames.find(f => f.t > t); return f ? f.t : null; };
glfx.framesBetween = (tag, a, b) => glfx.watches[tag].frames.filter(f => f.t >= a && f.t <= b).length;
glfx.now = () => performance.now();
// A continuous drag paced in the page: mousemove events at exactly hz per second (the handle was pressed by a
// real mouse press), back and forth between x0 and x1, one sweep there and back every `period` events.
glfx.drive = (x0, x1, y, seconds, hz, period) => new Promise((resolve) => {
  const n = Math.round(seconds * hz);
  let i = 0;
  const t0 = performance.now();
  const step = () => {
    const k = (i % period) / period;
    const x = x0 + (x1 - x0) * (1 - Math.abs(2 * k - 1));
    const ev = new MouseEvent('mousemove', {clientX: x, clientY: y, screenX: x, screenY: y, buttons: 1,
      bubbles: true, cancelable: true, composed: true, view: window});
    (document.elementFromPoint(x, y) || document.body).dispatchEvent(ev);
    i += 1;
    if (i >= n) { resolve({n, t0, t1: performance.now()}); return; }
    setTimeout(step, Math.max(0, t0 + i * 1000 / hz - performance.now()));
  };
  step();
});
glfx.watched = (tag) => { const w = glfx.watches[tag]; return {frames: w.frames.map(f => ({t: f.t})), inputs: w.inputs.length, srcs: w.srcs}; };
glfx.nFrames = (tag) => glfx.watches[tag].frames.length;
glfx.readout = (tag) => {
  const el = document.querySelector('.' + tag + '-main .widget-readout');
  return el ? el.textContent.trim().replace(/\u2212/g, "-") : null;
};
"""


class Notebook:
    """One notebook open in JupyterLab in one page."""

    def __init__(self, server: LabServer, context, name: str):
        self.server, self.name = server, name
        self.page = context.new_page()
        self.page.set_default_timeout(60_000)
        self.console = []
        self.page.on("pageerror", lambda e: self.console.append(f"pageerror: {e}"))
        self.page.goto(f"{server.url}/lab/tree/{name}?reset")
        self.page.wait_for_function("() => window.jupyterapp && window.jupyterapp.shell.currentWidget "
                                    "&& window.jupyterapp.shell.currentWidget.sessionContext "
                                    "&& window.jupyterapp.shell.currentWidget.sessionContext.session "
                                    "&& window.jupyterapp.shell.currentWidget.sessionContext.session.kernel",
                                    timeout=120_000)
        self.page.add_script_tag(content=PAGE_JS)
        # the file browser closed, as a student would to give the notebook the width
        self.page.evaluate("() => { if (!jupyterapp.shell.leftCollapsed) jupyterapp.shell.collapseLeft(); }")
        self.wait_kernel_idle()
        self.kernel = None

    def wait_kernel_idle(self, timeout=300_000):
        self.page.wait_for_function("() => { const k = jupyterapp.shell.currentWidget.sessionContext.session.kernel;"
                                    " return k && k.status === 'idle'; }", timeout=timeout)

    def wait_all_ran(self, timeout):
        """Until every code cell has run, or a cell shows an error (Run All stops there) and the kernel rests."""
        self.page.wait_for_function("""() => {
            const k = jupyterapp.shell.currentWidget.sessionContext.session.kernel;
            const c = glfx.counts();
            return c.every(n => n !== null) || (k && k.status === 'idle' && glfx.errors().length > 0); }""",
                                    timeout=timeout, polling=500)
        self.wait_kernel_idle(timeout)

    def run_all(self, timeout=600_000):
        """Run > Run All Cells, through the menu bar as a student would, then wait until every cell has run."""
        self.page.locator(".jp-NotebookPanel").first.click(position={"x": 5, "y": 5})
        self.page.get_by_role("menuitem", name="Run", exact=True).click()
        self.page.get_by_role("menuitem", name="Run All Cells", exact=True).click()
        self.wait_all_ran(timeout)
        if self.kernel is None:
            self.kernel = self.server.kernel(self.name)

    def restart_and_run_all(self, timeout=600_000) -> tuple:
        """Kernel > Restart Kernel and Run All Cells, in the same server; (old, new) kernel process ids."""
        import re

        old = kernel_pid(self.kernel) if self.kernel is not None else None
        if self.kernel is not None:
            self.kernel.close()
            self.kernel = None
        self.page.evaluate("() => jupyterapp.commands.execute('notebook:clear-all-cell-outputs')")
        self.page.wait_for_function("() => glfx.counts().every(n => n === null)", timeout=30_000)
        self.page.locator(".jp-NotebookPanel").first.click(position={"x": 5, "y": 5})
        self.page.get_by_role("menuitem", name="Kernel", exact=True).click()
        self.page.get_by_role("menuitem", name=re.compile(r"^Restart Kernel and Run All Cells")).click()
        self.page.locator(".jp-Dialog .jp-mod-accept").click(timeout=30_000)
        self.wait_all_ran(timeout)
        self.kernel = self.server.kernel(self.name)
        return old, kernel_pid(self.kernel)

    def errors(self) -> list:
        return self.page.evaluate("() => glfx.errors()")

    def figures(self) -> list:
        """Figures alive in the kernel that are shown in this page, with CSS tags on their viewport and main control."""
        figs = self.kernel.run(FIND_FIGURES)
        ready = "(tags) => tags.map(t => { const i = document.querySelector('.' + t + '-main') && glfx.viewImg(t); " \
                "return !!(i && (i.tagName === 'CANVAS' ? Number(i.dataset.painted || 0) > 0 : i.src && i.complete)); })"
        tags = [f["tag"] for f in figs]
        with contextlib.suppress(Exception):  # a figure object that is never displayed (only used for sweep())
            self.page.wait_for_function(f"(tags) => ({ready})(tags).every(x => x)", arg=tags, timeout=10_000)
        present = self.page.evaluate(ready, tags)
        shown = [f for f, ok in zip(figs, present) if ok]
        return shown

    def own_figures(self) -> list:
        """The notebook's own figures: figures() without the twins (twin) and floor views (floor_views) that a
        benchmark or a test added in new cells."""
        return [f for f in self.figures() if "route]" not in (f["title"] or "")
                and not (f["title"] or "").startswith("floor [")]

    def append_cell(self, code: str, timeout=300_000, keep: bool = True):
        """Add a code cell at the end of the notebook and run it; its outputs as JSON (keep=False removes it after)."""
        n = self.page.evaluate("""(code) => {
            const nb = glfx.nb();
            nb.model.sharedModel.insertCell(nb.model.cells.length, {cell_type: 'code', source: code});
            nb.activeCellIndex = nb.model.cells.length - 1;
            return nb.model.cells.length - 1;
        }""", code)
        self.page.evaluate("() => jupyterapp.commands.execute('notebook:run-cell')")
        self.page.wait_for_function("(n) => glfx.nb().widgets[n].model.executionCount !== null", arg=n, timeout=timeout)
        self.wait_kernel_idle(timeout)
        outs = self.page.evaluate("(n) => glfx.nb().widgets[n].model.outputs.toJSON()", n)
        if not keep:
            self.page.evaluate("(n) => glfx.nb().model.sharedModel.deleteCell(n)", n)
        return outs

    def rerun_last_cell(self, timeout=300_000):
        """Run the notebook's last cell again (as Shift+Enter on it would), and wait for the kernel."""
        n = self.page.evaluate("""() => {
            const nb = glfx.nb();
            nb.activeCellIndex = nb.model.cells.length - 1;
            return [nb.model.cells.length - 1, nb.widgets[nb.model.cells.length - 1].model.executionCount];
        }""")
        self.page.evaluate("() => jupyterapp.commands.execute('notebook:run-cell')")
        self.page.wait_for_function("([n, c]) => glfx.nb().widgets[n].model.executionCount !== c", arg=n,
                                    timeout=timeout)
        self.wait_kernel_idle(timeout)

    # -- the figure's view and main control --------------------------------------------------------------------
    def scroll_to(self, fig):
        self.page.locator(f".{fig['tag']}").first.scroll_into_view_if_needed()

    def handle(self, fig):
        h = self.page.locator(f".{fig['tag']}-main .noUi-handle").first
        h.scroll_into_view_if_needed()
        box = h.bounding_box()
        vp = self.page.viewport_size
        if box is None or not (0 <= box["x"] < vp["width"] and 0 <= box["y"] < vp["height"]):
            raise AssertionError(f"figure {fig['title']!r}: its {fig['main']!r} slider is outside the "
                                 f"{vp['width']}x{vp['height']} window at {box}: a student could not reach it")
        return h

    def track_box(self, fig):
        return self.page.locator(f".{fig['tag']}-main .noUi-target").first.bounding_box()

    def image_bytes(self, fig) -> bytes:
        b64 = self.page.evaluate("(t) => glfx.imgBytes(t)", fig["tag"])
        if b64 is None:
            raise AssertionError(f"figure {fig['title']!r}: no image in its viewport")
        return base64.b64decode(b64)

    def image_array(self, fig) -> np.ndarray:
        from PIL import Image

        return np.asarray(Image.open(io.BytesIO(self.image_bytes(fig))).convert("RGB"))

    def image_format(self, fig) -> str:
        shown = self.page.evaluate("(t) => glfx.shown(t)", fig["tag"])
        if shown is not None:          # a canvas: what it painted last (png, jpeg, or a cached frame)
            return shown["format"] or "?"
        data = self.image_bytes(fig)
        return "png" if data[:4] == b"\x89PNG" else "jpeg" if data[:2] == b"\xff\xd8" else "?"

    def wait_lossless(self, fig, timeout=20.0) -> np.ndarray:
        """Wait until the viewport holds a lossless frame that no longer changes; return its pixels."""
        t0 = time.time()
        last = None
        while time.time() - t0 < timeout:
            time.sleep(0.4)
            data = self.image_bytes(fig)
            if self.image_format(fig) == "png" and data == last:
                return self.image_array(fig)
            last = data
        shown = self.page.evaluate("(t) => glfx.shown(t)", fig["tag"])
        kernel = self.kernel.run(f"_f = _glfx_figs[{fig['index']}]\n_out = dict(key=getattr(_f.view, 'frame_key', None), "
                                 f"value=_f.values[_f.main], seq=getattr(_f.view, 'frame_seq', None))")
        raise AssertionError(f"figure {fig['title']!r}: the viewport never settled on a lossless (PNG) frame "
                             f"(the page shows {shown}; the kernel sent {kernel})")

    def drag(self, fig, fractions, hz=60.0, hold_end=False):
        """Press the main slider's handle and move it through track fractions at hz events per second."""
        box = self.track_box(fig)
        h = self.handle(fig).bounding_box()
        y = h["y"] + h["height"] / 2
        self.page.mouse.move(h["x"] + h["width"] / 2, y)
        self.page.mouse.down()
        period = 1.0 / hz
        t_next = time.perf_counter()
        for fr in fractions:
            t_next += period
            self.page.mouse.move(box["x"] + float(np.clip(fr, 0, 1)) * box["width"], y)
            delay = t_next - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
        if not hold_end:
            self.page.mouse.up()

    def control(self, fig):
        """The main control's own input: the slider handle, the checkbox or the drop-down's <select>."""
        sel = {"toggle": "input[type=checkbox]", "choice": "select"}.get(fig["type"])
        if sel is None:
            return self.handle(fig)
        el = self.page.locator(f".{fig['tag']}-main {sel}").first
        el.scroll_into_view_if_needed()
        return el

    def keys(self, fig, key: str, n: int = 1):
        self.control(fig).focus()
        for _ in range(n):
            self.page.keyboard.press(key)

    def close(self):
        if self.kernel is not None:
            self.kernel.close()
        with contextlib.suppress(Exception):
            self.page.evaluate("() => jupyterapp.commands.execute('kernelmenu:shutdown')")
        with contextlib.suppress(Exception):
            self.page.close()


def kernel_pid(kernel: Kernel) -> int:
    return kernel.run("import os\n_out = os.getpid()")


def rss_mb(pid: int) -> float:
    import psutil

    return psutil.Process(pid).memory_info().rss / 2**20


# ---------------------------------------------------------------------------------------------------------------
# Measurements shared by the tests and the benchmark
# ---------------------------------------------------------------------------------------------------------------
def twin(nb: Notebook, fig: dict, route: str, cache: bool = True) -> dict:
    """Show, in a new cell, the same figure (same render function, controls and values) on another viewer route
    (or on the viewport route without its frame cache: cache=False, the round trip of every move).

    The twin wraps the figure's render function in viewer.Custom: a second Figure of the same chapter object
    would take that object over (and release the first figure's GL objects).
    """
    label = route if cache else f"{route}, no cache,"
    nb.append_cell(textwrap.dedent(f"""
        import glfx.viewer as _gv
        _s = _glfx_figs[{fig['index']}]
        _glfx_twin = _gv.Figure(_gv.Custom(_s.render_fn, [dict(sp, value=_s.values[n]) for n, sp in _s.specs.items()],
                                           camera=_s.camera, main=_s.main,
                                           title=(_s.title or 'figure') + ' [{label} route]'),
                                route={route!r}, quality=_s.quality, settle=_s.settle, cache={cache!r})
        _glfx_twin
    """))
    found = [f for f in nb.figures() if f["route"] == route and f["title"].endswith(f"[{label} route]")]
    if not found:
        raise AssertionError(f"the {route} twin of {fig['title']!r} is not shown")
    return found[-1]


def floor_views(nb: Notebook, fig: dict, precomputed: bool = True) -> list:
    """What the platform costs without glfx's rendering, beside a figure, in new cells of the same notebook.

    "precomputed": the same figure on the same route, but its render function returns one of 121 frames
    rendered beforehand (no OpenGL while the slider moves; JPEG encoding and the widget messages remain).
    "text": a plain ipywidgets slider whose kernel-side observer writes the value into an HTML widget: the
    smallest round trip JupyterLab and ipywidgets allow, with no image at all. precomputed=False: only the text
    one ([None, text]).
    """
    n = 120
    pre = f"""
_fvals = _np.linspace(_fspec['min'], _fspec['max'], {n + 1})
_fcache = [_fs.render_direct(**{{_fmain: int(round(v)) if _fspec['type'] == 'int' else float(v)}}) for v in _fvals]
def _flookup(**kw):
    return _fcache[int(_np.argmin(_np.abs(_fvals - kw[_fmain])))]
_glfx_floor = _gv.Figure(_gv.Custom(_flookup, [dict(_fspec, step=_fstep)], title='floor [precomputed]'),
                         route={fig['route']!r}, quality=_fs.quality, settle=_fs.settle)
display(_glfx_floor)
"""
    nb.append_cell(f"""
import numpy as _np, ipywidgets as _W, glfx.viewer as _gv
_fs = _glfx_figs[{fig['index']}]
_fmain, _fspec = _fs.main, _fs.specs[_fs.main]
_fstep = _fspec.get('step') if _fspec['type'] == 'int' else (_fspec['max'] - _fspec['min']) / {n}
{pre if precomputed else ''}
_ftext_s = _W.FloatSlider(value=_fspec['value'], min=_fspec['min'], max=_fspec['max'], step=_fstep, description='floor',
                          continuous_update=True, layout=_W.Layout(width='360px'))
_ftext_h = _W.HTML(value=str(_ftext_s.value))
_ftext_s.observe(lambda c: setattr(_ftext_h, 'value', f"{{c['new']:.5f}}"), names='value')
_ftext_box = _W.HBox([_ftext_h, _ftext_s])
for _w, _suffix in ((_ftext_box, ''), (_ftext_h, '-view'), (_ftext_s, '-main')):
    _w.add_class('glfx-floor-text' + _suffix)
display(_ftext_box)
""")
    text = dict(fig, tag="glfx-floor-text", title="floor [text]", route="text", index=None)
    if not precomputed:
        return [None, text]
    found = [f for f in nb.figures() if f["title"] == "floor [precomputed]"]
    if not found:
        raise AssertionError(f"the precomputed twin of {fig['title']!r} is not shown")
    return [found[-1], text]


def kernel_render_ms(nb: Notebook, fig: dict, n: int = 30) -> float:
    """Median time (ms) of one direct render of the figure in its kernel, at rest (no browser traffic)."""
    return nb.kernel.run(f"""
        import time as _t, numpy as _np
        _f = _glfx_figs[{fig['index']}]
        _ts = []
        for _i in range({n}):
            _a = _t.perf_counter(); _f.render_direct(); _ts.append((_t.perf_counter() - _a) * 1000)
        _out = float(_np.median(_ts))
    """)


def _positions(n: int, seed: int = 0):
    """Track fractions that alternate between the two halves, so that every move changes the value."""
    rng = np.random.default_rng(seed)
    u = rng.uniform(0.0, 1.0, n)
    return [0.08 + 0.34 * u[i] if i % 2 == 0 else 0.58 + 0.34 * u[i] for i in range(n)]


def _await_frame(nb: Notebook, tag: str, n0: int, timeout_ms: int):
    try:
        nb.page.wait_for_function("([t, n]) => glfx.nFrames(t) > n", arg=[tag, n0], timeout=timeout_ms, polling="raf")
        return True
    except Exception:
        return False


def step_latencies(nb: Notebook, fig: dict, n: int = 100, how: str = "mouse", timeout_ms: int = 5000):
    """Input-to-painted-frame latencies (ms) over n single moves of the main slider, by mouse drag or keyboard."""
    tag = fig["tag"]
    nb.scroll_to(fig)
    nb.page.evaluate("(t) => glfx.watch(t)", tag)
    out, missed = [], 0
    if how == "mouse":
        box = nb.track_box(fig)
        h = nb.handle(fig).bounding_box()
        y = h["y"] + h["height"] / 2
        nb.page.mouse.move(h["x"] + h["width"] / 2, y)
        nb.page.mouse.down()
        moves = [(box["x"] + fr * box["width"], y) for fr in _positions(n)]
    else:
        nb.handle(fig).focus()
        span = int(round((fig["max"] - fig["min"]) / (fig["step"] or 1)))
        reach = max(1, min(span, 20))
        moves = ["ArrowRight" if (i // reach) % 2 == 0 else "ArrowLeft" for i in range(n)]
        # start from an end so that the bounce never pushes against a limit
        nb.page.keyboard.press("Home")
        time.sleep(0.5)
    try:
        for m in moves:
            n0 = nb.page.evaluate("(t) => glfx.nFrames(t)", tag)
            if how == "mouse":
                nb.page.mouse.move(*m)
            else:
                nb.page.keyboard.press(m)
            if not _await_frame(nb, tag, n0, timeout_ms):
                missed += 1
                continue
            ms = nb.page.evaluate("""([t, n0]) => { const w = glfx.watches[t]; const f = w.frames[n0];
                const ins = w.inputs.filter(i => i.t <= f.t && i.type !== 'mousedown');
                return ins.length ? f.t - ins[ins.length - 1].t : null; }""", [tag, n0])
            if ms is not None:
                out.append(ms)
    finally:
        if how == "mouse":
            nb.page.mouse.up()
        nb.page.evaluate("(t) => glfx.watches[t].stop()", tag)
    return np.array(out), missed


def triangle(n: int, period: int = 120, lo: float = 0.05, hi: float = 0.95):
    """Track fractions of a back-and-forth drag: n samples, one full sweep there and back every period samples."""
    k = np.arange(n) % period / period
    return lo + (hi - lo) * (1 - np.abs(2 * k - 1))


def drag_fps(nb: Notebook, fig: dict, seconds: float = 5.0, hz: float = 60.0, paced_in_page: bool = True):
    """Frames painted per second while the main slider is dragged continuously at hz mouse events per second.

    paced_in_page: the moves are dispatched by a timer in the page (exactly hz a second, whatever the load);
    otherwise by Playwright's mouse, one round trip per move (a loaded machine then sends fewer than hz).
    Returns (frames per second, mouse move events per second actually delivered).
    """
    tag = fig["tag"]
    nb.scroll_to(fig)
    nb.page.evaluate("(t) => glfx.watch(t)", tag)
    t0 = nb.page.evaluate("() => glfx.now()")
    if paced_in_page:
        box = nb.track_box(fig)
        h = nb.handle(fig).bounding_box()
        y = h["y"] + h["height"] / 2
        nb.page.mouse.move(h["x"] + h["width"] / 2, y)
        nb.page.mouse.down()
        try:
            r = nb.page.evaluate("(a) => glfx.drive(...a)", [box["x"] + 0.05 * box["width"], box["x"] + 0.95 * box["width"],
                                                          y, seconds, hz, 120])
        finally:
            nb.page.mouse.up()
        t0, t1 = r["t0"], r["t1"]
    else:
        nb.drag(fig, triangle(int(seconds * hz)), hz=hz)
        t1 = nb.page.evaluate("() => glfx.now()")
    frames = nb.page.evaluate("([t, a, b]) => glfx.framesBetween(t, a, b)", [tag, t0, t1])
    events = nb.page.evaluate("([t, a, b]) => glfx.watches[t].inputs.filter(i => i.type === 'mousemove' && i.t >= a && i.t <= b).length",
                              [tag, t0, t1])
    nb.page.evaluate("(t) => glfx.watches[t].stop()", tag)
    dt = (t1 - t0) / 1000
    return frames / dt, events / dt


def final_check(nb: Notebook, fig: dict) -> dict:
    """After the controls rest: does the viewport show exactly a direct render of the kernel's current value?"""
    t0 = time.time()
    while True:
        # a PNG that held still for 0.4 s may still be an intermediate one on a loaded machine (the rest frame is
        # drawn again antialiased after a drag): the viewport must come to the direct render, within 15 s
        shown = nb.wait_lossless(fig)
        k = kernel_state(nb.kernel, fig["index"])
        if rgb_hash(shown) == k["direct"] or time.time() - t0 > 15.0:
            break
        time.sleep(0.5)
    readout = nb.page.evaluate("(t) => glfx.readout(t)", fig["tag"])
    return dict(k, shown=rgb_hash(shown), readout=readout,
                equal=(rgb_hash(shown) == k["direct"] == k["frame"]))


def cache_state(nb: Notebook, fig: dict) -> dict:
    """The kernel side of a figure's frame cache, through its public stats and state(): the plan number, frames the
    browser holds, bytes, frames planned, renders, whether it fills, and the last fill's times (seconds to the first
    frames and to the whole plan)."""
    return nb.kernel.run(f"""
        _f = _glfx_figs[{fig['index']}]
        _c = _f.cache
        _st, _sn = (_c.stats, _c.state()) if _c is not None else ({{}}, {{}})
        _held = set(_sn.get('held', []))
        _out = dict(plan=_st.get('plan'), sent=len(_held), bytes=_sn.get('bytes', 0),
                    missing=sum(_k not in _held for _k, _n, _v in _sn.get('plan', [])),
                    count=len(_sn.get('plan', [])), frames=_f.frames_rendered, filling=_sn.get('filling', False),
                    first_s=_st.get('first_s'), full_s=_st.get('full_s'), over_budget=_st.get('over_budget', 0), refused=_st.get('refused', 0),
                    quality=_st.get('quality'), subsampling=_st.get('subsampling'))
    """)


def wait_cache_full(nb: Notebook, fig: dict, timeout: float = 30.0) -> dict:
    """Wait until the figure rests with its fill done: the browser holds every planned state (or the byte budget)."""
    t0 = time.time()
    while time.time() - t0 < timeout:
        c = cache_state(nb, fig)
        if c["count"] and not c["filling"] and c["full_s"] is not None:
            return c
        time.sleep(0.2)
    raise AssertionError(f"figure {fig['title']!r}: the cache never filled: {cache_state(nb, fig)}")


def painted_formats(nb: Notebook, fig: dict) -> dict:
    """How many frames the watch saw painted, by format (cache: the browser's own frames; jpeg/png: the kernel's)."""
    srcs = nb.page.evaluate("(t) => glfx.watches[t].frames.map(f => f.src)", fig["tag"])
    out = {}
    for s in srcs:
        fmt = s.rsplit(":", 1)[-1]
        out[fmt] = out.get(fmt, 0) + 1
    return out
