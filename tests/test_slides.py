"""Instructor editions: offline reveal.js decks (tools/slides.py), flipbooks (glfx.flipbook), student editions.

Decks are built for small notebooks generated here, in temporary folders; one test builds the real
00_introduction deck when that chapter exists. The browser test opens a deck from file:// in headless Chromium
inside a network namespace with no network at all, and fails (never skips) when Chromium is missing; those
tests carry the `browser` marker, so `make test` leaves them to `make test-browser` (which CI runs).
"""
import base64
import io
import json
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import nbformat
import numpy as np
import pytest
from PIL import Image

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

import slides  # noqa: E402
import student  # noqa: E402

from glfx import flipbook, viewer  # noqa: E402

CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--no-first-run", "--hide-scrollbars",
                  "--window-size=1024,768", "--virtual-time-budget=30000"]


# ---------------------------------------------------------------------------------------------------------------
# Helpers
# ---------------------------------------------------------------------------------------------------------------
def _cell(kind, src, slide_type="-", tags=()):
    c = nbformat.v4.new_markdown_cell(src) if kind == "md" else nbformat.v4.new_code_cell(src)
    c.metadata["slideshow"] = {"slide_type": slide_type}
    if tags:
        c.metadata["tags"] = list(tags)
    return c


RENDER = (
    "def render(t, mode, camera=None):\n"
    "    img = np.zeros((96, 128, 4), np.uint8); img[..., 3] = 255\n"
    "    img[:, : int(t * 127) + 1, 0] = 250\n"
    "    img[..., 2] = 200 if mode == 'b' else 0\n"
    "    return img\n"
    "fig = viewer.Figure(render, [viewer.slider('t', 0, 1, 0.5), viewer.choice('mode', ['a', 'b'])],\n"
    "                    title='Sweep of t', main='t')\n"
    "fig"
)

SOLUTION = 'def double(x):\n    """Twice x."""\n    return 2 * x\nanswer = double(21)\n'
CHECK = "assert double(3) == 6\nassert answer == 42\n"


def tiny_notebook():
    """Every convention at once: title, setup, notes, equations, a fragment, a figure, a skip, an exercise."""
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        _cell("md", "# Tiny chapter\nMade for the deck test.", "slide"),
        _cell("code", "import numpy as np\nfrom glfx import viewer\nanswer = 42  # an old value\nprint('SETUP-RAN')",
              "-", ["setup"]),
        _cell("md", "SPEAKER-NOTE: greet the room.", "notes"),
        _cell("md", "## The fog blend\n$$C = f\\,C_s + (1 - f)\\,C_{fog}$$", "slide"),
        _cell("md", "Inline too: $f = e^{-(d z)^2}$.", "fragment"),
        _cell("code", RENDER, "subslide"),
        _cell("md", "SKIPPED-CELL", "skip"),
        _cell("code", "import matplotlib\nmatplotlib.use('Agg')\nimport matplotlib.pyplot as plt\n"
                      "from IPython.display import display\nf, ax = plt.subplots(figsize=(2, 2)); ax.plot([0, 1]);\n"
                      "display(f); plt.close(f)", "slide"),
        _cell("md", "## Exercise\nWrite `double(x)`.", "slide"),
        _cell("code", SOLUTION, "-", ["solution"]),
        _cell("code", CHECK, "-", ["check"]),
    ]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    return nb


def starts(nb):
    return [i for i, c in enumerate(nb.cells) if slides.slide_type(c) in ("slide", "subslide")]


def flipbook_data(text):
    return [(count, data) for count, data, _, _ in slides.flipbooks(text)]


def decode(uri):
    assert uri.startswith("data:image/jpeg;base64,"), uri[:40]
    return np.asarray(Image.open(io.BytesIO(base64.b64decode(uri.split(",", 1)[1]))).convert("RGB"))


def run_notebook(nb, cwd):
    """Execute with errors allowed; the error name of every cell (None where it ran)."""
    from nbclient import NotebookClient

    NotebookClient(nb, timeout=300, allow_errors=True, kernel_name="python3",
                   resources={"metadata": {"path": str(cwd)}}).execute()
    return [next((o.get("ename") for o in c.get("outputs", []) if o.get("output_type") == "error"), None)
            if c.cell_type == "code" else None for c in nb.cells]


def chromium():
    exe = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
    if exe is None:
        pytest.fail("headless Chromium is needed to check that decks open offline and is not installed: "
                    "apt-get install -y chromium (.ci/run installs it with the browser tests)")
    return exe


def offline_prefix():
    """A command prefix that takes the network away: a fresh network namespace (unshare -n) as root."""
    if shutil.which("unshare") and subprocess.run(["unshare", "-n", "true"], capture_output=True).returncode == 0:
        return ["unshare", "-n"], []
    # No namespaces here: send every request to a dead proxy and resolve no host name.
    return [], ["--proxy-server=127.0.0.1:9", "--host-resolver-rules=MAP * ~NOTFOUND"]


def dump_dom(url):
    exe = chromium()
    prefix, extra = offline_prefix()
    with tempfile.TemporaryDirectory() as profile:
        res = subprocess.run(prefix + [exe, *CHROMIUM_FLAGS, *extra, f"--user-data-dir={profile}", "--dump-dom", url],
                             capture_output=True, text=True, timeout=180)
    assert res.returncode == 0, res.stderr[-2000:]
    return res.stdout


def body_attrs(dom):
    body = re.search(r"<body([^>]*)>", dom).group(1)
    return dict(re.findall(r'(data-glfx-[\w-]+)="([^"]*)"', body))


# ---------------------------------------------------------------------------------------------------------------
# Flipbooks
# ---------------------------------------------------------------------------------------------------------------
def _figure(controls, main=None):
    def render(camera=None, **values):
        img = np.zeros((64, 80, 4), np.uint8)
        img[..., 3] = 255
        for k, (name, v) in enumerate(sorted(values.items())):
            if isinstance(v, tuple):
                v = v[0]
            img[..., k % 3] = int(round(sum(map(ord, v)) if isinstance(v, str) else float(v) * 20)) % 251
        return img
    return viewer.Figure(render, controls, main=main)


@pytest.mark.parametrize("controls, main, expected", [
    # no step given: viewer's widget steps by range/200 = 0.01; 21 frames, 0.1 apart, through the value 0.5
    ([viewer.slider("density", 0.0, 2.0, 0.5)], None, [round(0.1 * k, 10) for k in range(21)]),
    ([viewer.int_slider("steps", 0, 5, 2), viewer.slider("x", 0, 1)], "steps", [0, 1, 2, 3, 4, 5]),
    ([viewer.slider("d", 0.0, 1.0, 0.3, step=0.1)], None, [round(0.1 * k, 10) for k in range(11)]),
    ([viewer.choice("mode", ["linear", "exp", "exp2"], "exp")], None, ["linear", "exp", "exp2"]),
    ([viewer.toggle("fog", True), viewer.slider("x", 0, 1)], "fog", [False, True]),
])
def test_flipbook_holds_a_frame_for_every_value_it_shows(controls, main, expected):
    fig = _figure(controls, main)
    text = flipbook.html(fig)
    (count, data), = flipbook_data(text)
    assert count == len(data["frames"]) == len(data["values"]) == len(expected)
    assert [round(v, 10) if isinstance(v, float) else v for v in data["values"]] == expected
    for uri, v in zip(data["frames"], data["values"]):
        frame = fig.render_direct(**{fig.main: v})
        got = decode(uri).astype(int)
        assert got.shape == frame[..., :3].shape
        # JPEG is lossy: flat test frames come back within 6 levels on average
        assert np.abs(got - frame[..., :3]).mean() < 6
    # the still shown before the slider moves is the frame of the notebook's value, exactly
    (_, _, start, still), = slides.flipbooks(text)
    assert still == data["frames"][start]
    assert data["values"][start] == fig.values[fig.main]
    assert "http:" not in text and "https:" not in text


@pytest.mark.parametrize("spec", [
    viewer.slider("density", 0.0, 2.0, 0.37, step=0.01),
    viewer.slider("elevation", 10, 80, 55, step=1),
    viewer.slider("t", 0.0, 1.0, 0.0),
    viewer.slider("t", -1.0, 1.0, 1.0, step=0.25),
    viewer.int_slider("k", 0, 100, 37),
    viewer.int_slider("k", 0, 9, 6, step=3),
])
def test_flipbook_values_follow_the_slider_step_and_hold_the_notebook_value(spec):
    fig = _figure([spec])
    values = flipbook.sweep_values(fig, 24)
    step = spec["step"] or (spec["max"] - spec["min"]) / 200
    assert 2 <= len(values) <= 24
    assert values == sorted(values) and len(set(values)) == len(values)
    assert values[0] == spec["min"] and values[-1] <= spec["max"]
    assert spec["value"] in values
    for v in values:  # every value is a position the notebook's own slider can take
        k = (v - spec["min"]) / step
        assert abs(k - round(k)) < 1e-6, f"{v} is not min + a whole number of steps of {step}"
        assert isinstance(v, int) == (spec["type"] == "int")
    (_, data, start, _), = slides.flipbooks(flipbook.html(fig))
    assert data["values"][start] == spec["value"]


def test_flipbook_text_is_sized_in_px_not_relative_to_the_page():
    text = flipbook.html(_figure([viewer.slider("t", 0, 1), viewer.slider("x", 0, 1)]))
    sizes = [float(v) for v in re.findall(r"font-size:\s*(\d+(?:\.\d+)?)px", text)]
    assert not re.search(r"font-size:\s*\d+%", text)
    assert len(sizes) == 2 and min(sizes) >= 14


def test_flipbook_fits_its_budget_by_quality_then_size_never_by_frames():
    rng = np.random.default_rng(7)
    noise = rng.integers(0, 256, (256, 256, 4), dtype=np.uint8)
    fig = viewer.Figure(lambda t, camera=None: np.roll(noise, int(t * 50), axis=1), [viewer.slider("t", 0, 1)])
    big = flipbook.html(fig, 8, budget=50_000_000)
    small = flipbook.html(fig, 8, budget=200_000)
    (nb_, d_big), = flipbook_data(big)
    (ns_, d_small), = flipbook_data(small)
    assert nb_ == ns_ == 8
    assert len(small) < len(big)
    assert sum(len(u) for u in d_small["frames"]) <= 200_000 or decode(d_small["frames"][0]).shape[0] == 192


def test_flipbook_refuses_bad_settings(monkeypatch):
    fig = _figure([viewer.slider("t", 0, 1)])
    with pytest.raises(ValueError, match="at least 2 frames"):
        flipbook.html(fig, 1)
    monkeypatch.setenv("GLFX_FLIPBOOK_FRAMES", "many")
    with pytest.raises(ValueError, match="GLFX_FLIPBOOK_FRAMES"):
        flipbook.html(fig)


def test_figure_shows_a_flipbook_when_glfx_flipbook_is_set(monkeypatch):
    fig = _figure([viewer.slider("t", 0, 1)])
    monkeypatch.delenv("GLFX_FLIPBOOK", raising=False)
    assert "glfx-flipbook" not in fig._repr_mimebundle_().get("text/html", "")
    monkeypatch.setenv("GLFX_FLIPBOOK", "1")
    assert 'class="glfx-flipbook"' in fig._repr_mimebundle_()["text/html"]


# ---------------------------------------------------------------------------------------------------------------
# Decks
# ---------------------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def deck(tmp_path_factory):
    src = tmp_path_factory.mktemp("nb")
    nb = tiny_notebook()
    nbformat.write(nb, src / "tiny.ipynb")
    out = tmp_path_factory.mktemp("slides")
    log = io.StringIO()
    decks = slides.build([src / "tiny.ipynb"], out, stream=log)
    return {"nb": nb, "out": out, "info": decks[0], "html": (out / "tiny.html").read_text(), "log": log.getvalue()}


def test_deck_builds_with_an_index_and_a_progress_bar(deck):
    assert deck["info"]["path"].is_file()
    index = (deck["out"] / "index.html").read_text()
    assert 'href="tiny.html"' in index and "Tiny chapter" in index
    assert re.search(r"slides \[#+\] 1/1 decks", deck["log"]), deck["log"]


def test_deck_follows_the_notebook_order(deck):
    text, nb = deck["html"], deck["nb"]
    sections = [int(v) for v in re.findall(r'<section[^>]*data-glfx-cell="(\d+)"', text)]
    # a slide opens two nested <section>s (slide, then its first subslide); a subslide opens one
    seen = list(dict.fromkeys(sections))
    assert seen == starts(nb)
    marks = ["Tiny chapter", "The fog blend", "Inline too", "Sweep of t", "Exercise", "double"]
    positions = [text.index(m) for m in marks]
    assert positions == sorted(positions)
    assert re.search(r'<div class="fragment"[^>]*data-glfx-cell="4"', text)


def test_deck_hides_setup_and_skip_and_keeps_notes_for_the_speaker_view(deck):
    text = deck["html"]
    assert "SETUP-RAN" not in text and "an old value" not in text
    assert "SKIPPED-CELL" not in text
    notes = re.findall(r'<aside class="notes">(.*?)</aside>', text, re.S)
    assert len(notes) == 1 and "SPEAKER-NOTE" in notes[0]
    assert "SPEAKER-NOTE" not in re.sub(r'<aside class="notes">.*?</aside>', "", text, flags=re.S)
    assert re.search(r'<script src="_static/reveal.js/plugin/notes/notes.js">', text)
    assert (deck["out"] / "_static/reveal.js/plugin/notes/notes.js").is_file()


def test_deck_loads_nothing_from_the_network(deck):
    text = deck["html"]
    assert slides.check_deck(deck["info"]["path"]) == []
    for tag, attr, url in re.findall(r"<(script|link|img)\b[^>]*?\s(src|href)=\"([^\"]*)\"", text):
        assert not re.match(r"(https?:)?//", url), f"<{tag} {attr}={url}>"
    assert not re.search(r"url\(\s*['\"]?(https?:)?//", text)
    for banned in ("require.js", "jquery", "mermaid", "unpkg.com", "cdnjs", "cdn.jsdelivr", "fonts.googleapis"):
        assert banned not in text.lower(), banned
    # every image is embedded
    for src in re.findall(r'<img[^>]*\ssrc="([^"]*)"', text):
        assert src.startswith("data:image/"), src[:60]
    assert text.count("data:image/png;base64,") >= 1  # the matplotlib figure


def test_offline_check_catches_a_cdn(tmp_path):
    page = tmp_path / "cdn.html"
    page.write_text('<script src="https://unpkg.com/reveal.js@4.0.2/dist/reveal.js"></script>'
                    '<link rel="stylesheet" href="//cdn.example/x.css"><img src="missing.png">'
                    "<style>@import url(https://fonts.googleapis.com/css?family=X);</style>")
    problems = slides.check_deck(page)
    assert len([p for p in problems if p.startswith("remote URL")]) == 3
    assert "missing local file missing.png" in problems


def test_mathjax_is_local(deck):
    text = deck["html"]
    srcs = re.findall(r'<script[^>]*\ssrc="([^"]*MathJax[^"]*)"', text)
    assert srcs == ["_static/mathjax/MathJax.js?config=TeX-AMS-MML_HTMLorMML-full,Safe"]
    base = deck["out"] / "_static/mathjax"
    for part in ("MathJax.js", "config/TeX-AMS-MML_HTMLorMML-full.js", "config/Safe.js", "extensions/Safe.js",
                 "jax/output/HTML-CSS/fonts/STIX-Web/fontdata.js", "fonts/HTML-CSS/STIX-Web/woff"):
        assert (base / part).exists(), part
    assert r"$$C = f\,C_s + (1 - f)\,C_{fog}$$" in text


def test_deck_flipbooks_have_all_their_frames_and_the_deck_fits(deck):
    books = flipbook_data(deck["html"])
    assert len(books) == 1
    count, data = books[0]
    assert count == len(data["frames"]) == len(data["values"])
    assert 2 <= count <= flipbook.DEFAULT_FRAMES
    assert data["control"] == "t" and 0.5 in data["values"]
    first, last = decode(data["frames"][0]), decode(data["frames"][-1])
    assert first[:, 64:, 0].mean() < 30 and last[:, 64:, 0].mean() > 200  # t = 0 vs t = 1
    assert deck["info"]["bytes"] < slides.MAX_DECK_BYTES
    assert "application/vnd.jupyter.widget" not in deck["html"]


def test_shrink_keeps_every_frame(deck):
    text = deck["html"]
    smaller = slides.shrink(text, limit=len(text) // 2)
    assert len(smaller) < len(text)
    (count, data), = flipbook_data(smaller)
    (count_before, _), = flipbook_data(text)
    assert count == len(data["frames"]) == count_before and data["quality"] < 80
    (_, _, start, still), = slides.flipbooks(smaller)
    assert still == data["frames"][start]


@pytest.mark.browser
def test_deck_opens_offline_in_chromium_with_slides_notes_math_and_flipbooks(deck):
    out, nb = deck["out"], deck["nb"]
    text = deck["html"]
    # drive every flipbook's slider to its last frame once the page has loaded, and record what the image shows
    probe = text.replace("</body>", """<script>
window.addEventListener("load", function () {
  var ok = [];
  document.querySelectorAll(".glfx-flipbook").forEach(function (root) {
    var data = JSON.parse(root.querySelector(".glfx-flipbook-data").textContent);
    var range = root.querySelector("input"), player = root.glfxPlayer;
    range.value = String(data.frames.length - 1);
    range.dispatchEvent(new Event("input"));
    // the viewport's player (static/viewport.js) holds every frame and shows the slider's
    ok.push(player && player.state.cache.size === data.frames.length && player.state.current === data.frames.length - 1
            && root.querySelector("canvas.glfx-flipbook-view") ? "flipped" : "stuck");
  });
  document.body.setAttribute("data-glfx-flipbooks", ok.join(","));
});
</script></body>""")
    (out / "probe.html").write_text(probe)
    dom = dump_dom((out / "probe.html").as_uri())
    attrs = body_attrs(dom)
    assert attrs.get("data-glfx-reveal") == "ready", attrs
    assert int(attrs["data-glfx-slides"]) == len(starts(nb))
    assert "notes" in attrs["data-glfx-plugins"].split(",")
    assert attrs.get("data-glfx-mathjax") == "done", attrs
    assert attrs.get("data-glfx-mathjax-errors") == ""
    assert "data-glfx-errors" not in attrs, attrs
    assert attrs.get("data-glfx-flipbooks") == "flipped"
    # MathJax typeset both equations with its local STIX web fonts
    assert len(re.findall(r'class="MathJax(?:_Display)?"', dom)) >= 2
    assert "STIXMathJax_Main" in dom and "Math Processing Error" not in dom


SPEAKER_PROBE = """<script>
window.addEventListener("load", function () { setTimeout(function () {
  var log = [], open = window.open, popup = null;
  window.open = function () { popup = open.apply(window, arguments); return popup; };
  window.addEventListener("message", function (e) { log.push("in " + String(e.data)); });
  Reveal.getPlugin("notes").open();
  if (!popup) { document.body.setAttribute("data-glfx-speaker", "no window"); return; }
  var post = popup.postMessage.bind(popup);
  popup.postMessage = function (m, o) { log.push("out " + String(m)); return post(m, o); };
  setTimeout(function () {
    var connected = log.some(function (l) { return l.indexOf('"type":"connected"') >= 0; });
    var notes = log.filter(function (l) { return l.indexOf('"type":"state"') >= 0 && l.indexOf("SPEAKER-NOTE") >= 0; });
    document.body.setAttribute("data-glfx-speaker", (connected ? "connected" : "alone") + "," + notes.length);
  }, 1500);
}, 500); });
</script></html>"""

SERVE_AND_DUMP = """
import functools, http.server, subprocess, sys, threading
if sys.argv[4] == "lo-up":
    subprocess.run(["ip", "link", "set", "lo", "up"], check=True)
class Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *a):
        pass
srv = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(Quiet, directory=sys.argv[1]))
threading.Thread(target=srv.serve_forever, daemon=True).start()
url = "http://127.0.0.1:%d/%s" % (srv.server_address[1], sys.argv[2])
res = subprocess.run([sys.argv[3]] + sys.argv[5:] + ["--dump-dom", url], capture_output=True, text=True, timeout=170)
srv.shutdown()
sys.stdout.write(res.stdout)
sys.exit(res.returncode)
"""


@pytest.mark.browser
def test_speaker_view_gets_the_notes_over_the_loopback_server(deck, tmp_path):
    """make present: reveal's own speaker view connects and receives the slide's notes, with no network."""
    out = deck["out"]
    (out / "speaker.html").write_text(deck["html"].replace("</html>", SPEAKER_PROBE))
    (tmp_path / "serve.py").write_text(SERVE_AND_DUMP)
    exe = chromium()
    prefix, extra = offline_prefix()
    if prefix and not shutil.which("ip"):  # a namespace without `ip` cannot bring its loopback up
        prefix, extra = [], ["--proxy-server=127.0.0.1:9", "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1"]
    with tempfile.TemporaryDirectory() as profile:
        cmd = prefix + [sys.executable, str(tmp_path / "serve.py"), str(out), "speaker.html", exe,
                        "lo-up" if prefix else "-", *CHROMIUM_FLAGS, *extra, "--disable-popup-blocking",
                        f"--user-data-dir={profile}"]
        res = subprocess.run(cmd, capture_output=True, text=True, timeout=200)
    assert res.returncode == 0, res.stderr[-2000:]
    attrs = body_attrs(res.stdout)
    assert attrs.get("data-glfx-reveal") == "ready", attrs
    connected, notes = attrs["data-glfx-speaker"].split(",")
    assert connected == "connected" and int(notes) >= 1, attrs


@pytest.mark.browser
def test_from_disk_s_shows_the_notes_on_the_slide(deck):
    out = deck["out"]
    probe = deck["html"].replace("</html>", """<script>
window.addEventListener("load", function () { setTimeout(function () {
  Reveal.triggerKey(83);
  setTimeout(function () {
    var box = document.querySelector(".reveal .speaker-notes");
    document.body.setAttribute("data-glfx-onslide", box && box.textContent.indexOf("SPEAKER-NOTE") >= 0 ? "shown" : "absent");
  }, 300);
}, 500); });
</script></html>""")
    (out / "onslide.html").write_text(probe)
    attrs = body_attrs(dump_dom((out / "onslide.html").as_uri()))
    assert attrs.get("data-glfx-onslide") == "shown", attrs


# ---------------------------------------------------------------------------------------------------------------
# Student editions
# ---------------------------------------------------------------------------------------------------------------
def _solution_statements(source):
    """The solution's own lines: everything but def lines, docstrings, imports and blanks (with nbgrader's
    BEGIN/END SOLUTION markers, only the lines between them: the rest of the cell is given to the student)."""
    import ast

    if student.has_markers(source):
        inside, lines = False, set()
        for line in source.splitlines():
            if line.strip() in (student.BEGIN, student.END):
                inside = line.strip() == student.BEGIN
            elif inside and line.strip() and not line.strip().startswith("#"):
                lines.add(line.strip())
        return lines
    tree = ast.parse(source)
    keep = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body[1:] if student._docstring(node) else node.body
            for stmt in body:
                keep.add(ast.unparse(stmt).splitlines()[0])
        elif isinstance(node, (ast.Assign, ast.AnnAssign, ast.AugAssign)) and node in tree.body:
            keep.add(ast.unparse(node).splitlines()[0])
    return {k for k in keep if k.strip() and "NotImplementedError" not in k}


def test_stub_keeps_signatures_and_drops_every_answer():
    src = ('import numpy as np\n\n@np.vectorize\ndef fog_exp2(z, density=1.0):\n    """f for EXP2."""\n'
           '    # the formula: exp(-(d z)^2)\n    return np.exp(-(density * z) ** 2)\n\nfog_color, f_half = (0.5, 0.5, 0.5), 0.5\n')
    out = student.stub(src)
    compile(out, "stub", "exec")
    assert "def fog_exp2(z, density=1.0):" in out and "f for EXP2." in out and "import numpy as np" in out
    assert "np.exp" not in out and "formula" not in out and "0.5" not in out
    assert "fog_color = ..." in out and "f_half = ..." in out
    ns = {}
    with pytest.raises(NotImplementedError):
        exec(out, ns)
    with pytest.raises(NotImplementedError):
        ns["fog_exp2"](1.0)


def test_student_edition_fails_its_checks_and_the_original_passes(tmp_path):
    nb = tiny_notebook()
    nb.cells = [c for c in nb.cells if c.cell_type == "code" and "viewer.Figure" not in c.source]
    nbformat.write(nb, tmp_path / "ex.ipynb")
    written = student.build([tmp_path / "ex.ipynb"], tmp_path / "student")
    stud = nbformat.read(written[0], as_version=4)
    text = json.dumps(stud.cells)
    assert "return 2 * x" not in text and "double(21)" not in text
    assert [c.source for c in stud.cells if "check" in student.tags(c)] == [CHECK]
    assert not student.solution_cells(stud)

    errors_original = run_notebook(nbformat.read(tmp_path / "ex.ipynb", as_version=4), tmp_path)
    errors_student = run_notebook(stud, tmp_path)
    checks = [i for i, c in enumerate(stud.cells) if "check" in student.tags(c)]
    assert all(e is None for e in errors_original), errors_original
    # the setup cell already set answer = 42: the stub must not let that old value pass the check
    assert [errors_student[i] for i in checks] == ["NotImplementedError"]


REAL = sorted((ROOT / "notebooks").glob("*.ipynb"))


@pytest.mark.parametrize("path", REAL, ids=[p.name for p in REAL])
def test_student_edition_of_each_chapter_holds_no_solution(path, tmp_path):
    nb = nbformat.read(path, as_version=4)
    stud = student.student_edition(nb)
    nbformat.validate(stud)
    nb.cells = [c for c in nb.cells if not student.is_instructor_note(c)]   # the edition drops instructor notes
    assert len(stud.cells) == len(nb.cells)
    whole = "\n".join(c.source for c in stud.cells)
    for a, b in zip(nb.cells, stud.cells):
        if "solution" not in student.tags(a):
            continue
        assert a.source.strip() not in whole
        for line in _solution_statements(a.source):  # the same line may occur in other cells; not in the stub
            assert line not in b.source, f"{path.name}: solution line {line!r} is still in the student edition"
    for a, b in zip(nb.cells, stud.cells):
        if "check" in student.tags(a):
            assert a.source == b.source
        if "solution" in student.tags(a):
            compile(b.source, path.name, "exec")


FIRST = [p for p in REAL if p.name == "00_introduction.ipynb"]


@pytest.mark.parametrize("path", FIRST, ids=[p.name for p in FIRST])
def test_real_chapter_deck_builds_offline_and_its_student_checks_fail(path, tmp_path):
    decks = slides.build([path], tmp_path / "slides", stream=io.StringIO())
    info = decks[0]
    text = info["path"].read_text()
    nb = nbformat.read(path, as_version=4)
    assert slides.check_deck(info["path"]) == []
    assert info["bytes"] < slides.MAX_DECK_BYTES
    # the notebook's slides in its order; long ones go on over continuation slides (which start mid-slide)
    opened = list(dict.fromkeys(int(v) for v in re.findall(r'<section[^>]*data-glfx-cell="(\d+)"', text)))
    assert opened == sorted(opened) and set(starts(nb)) <= set(opened)
    assert info["slides"] == slides.count_slides(text) >= len(starts(nb))
    for count, data in flipbook_data(text):
        assert count == len(data["frames"]) >= 2
    attrs = body_attrs(dump_dom(info["path"].as_uri()))
    assert attrs.get("data-glfx-reveal") == "ready" and attrs.get("data-glfx-mathjax") == "done", attrs
    assert "data-glfx-errors" not in attrs, attrs

    if any("check" in student.tags(c) for c in nb.cells):
        stud = student.student_edition(nb)          # without the instructor notes: index its own cells
        checks = [i for i, c in enumerate(stud.cells) if "check" in student.tags(c)]
        errors = run_notebook(stud, path.parent)
        assert all(errors[i] is not None for i in checks), [(i, errors[i]) for i in checks]


# ---------------------------------------------------------------------------------------------------------------
# Fitting a projector (the browser walk of every real deck is tests/test_decks_browser.py)
# ---------------------------------------------------------------------------------------------------------------
def _prepared(cells):
    nb = nbformat.v4.new_notebook()
    nb.cells = cells
    return slides.prepare(nb)


def _slide_groups(nb):
    groups = []
    for c in nb.cells:
        st = c.metadata["slideshow"]["slide_type"]
        if st in ("notes", "skip"):
            continue
        if st in ("slide", "subslide") or not groups:
            groups.append([])
        groups[-1].append(c)
    return groups


def test_a_long_slide_is_split_into_slides_that_fit_and_nothing_is_lost():
    paragraphs = [f"Paragraph {k}: " + "words that fill a line of a slide " * 6 for k in range(30)]
    table = "| name | value |\n|---|---|\n" + "\n".join(f"| row {k} | {1000 + k} |" for k in range(40))
    code = "\n".join(f"x{k} = {k}" for k in range(10))
    nb = _prepared([
        _cell("md", "## A long slide\n\n" + "\n\n".join(paragraphs), "slide"),
        _cell("md", "NOTE", "notes"),
        _cell("md", table, "-"),
        _cell("code", code, "-"),
    ])
    nb.cells[3].outputs = [nbformat.v4.new_output("stream", name="stdout", text="".join(f"line {k}\n" for k in range(90)))]
    before = sum(slides.cell_height(c) for c in nb.cells)
    fitted = slides.fit_slides(copy_nb(nb))
    groups = _slide_groups(fitted)
    assert len(groups) >= 4
    for group in groups:  # each slide's cells fit the budget (a single uncuttable piece may be alone)
        assert len(group) == 1 or sum(slides.cell_height(c) for c in group) <= slides.BUDGET
        assert all(slides.cell_height(c) <= slides.BUDGET for c in group)
    text = "\n".join(c.source for c in fitted.cells if c.cell_type == "markdown")
    assert all(p in text for p in paragraphs) and "NOTE" in text
    assert all(f"| row {k} | {1000 + k} |" in text for k in range(40))
    assert text.count("| name | value |") >= 2  # a split table repeats its header
    printed = "".join(o["text"] for c in fitted.cells if c.cell_type == "code" for o in c.outputs)
    assert printed == "".join(f"line {k}\n" for k in range(90))
    shown = [c for c in fitted.cells if c.cell_type == "code" and not c.metadata.get("transient", {}).get("remove_source")]
    assert len(shown) == 1 and shown[0].source == code  # the source once, above its first outputs
    ids = [c.get("id") for c in fitted.cells]
    assert len(set(ids)) == len(ids)
    assert sum(slides.cell_height(c) for c in fitted.cells) >= before * 0.9


def copy_nb(nb):
    import copy

    return copy.deepcopy(nb)


def test_a_short_slide_is_left_alone():
    nb = _prepared([_cell("md", "# Title", "slide"), _cell("code", "x = 1", "-"), _cell("md", "End.", "fragment")])
    fitted = slides.fit_slides(copy_nb(nb))
    assert [c.metadata["slideshow"]["slide_type"] for c in fitted.cells] == ["slide", "-", "fragment"]


def test_a_wide_printed_table_becomes_an_html_table_and_a_narrow_one_stays_text():
    wide = ("            shadow pixels              expected   spill off the floor\n"
            "raw P (w < 0)                        0                 12384                     0\n"
            "scaled (w > 0)                   12385                 12384                     0\n")
    wide = wide.replace("expected", "expected" + " " * 90)
    nb = _prepared([_cell("code", "print(table)", "slide"), _cell("code", "print(small)", "-")])
    nb.cells[0].outputs = [nbformat.v4.new_output("stream", name="stdout", text=wide)]
    nb.cells[1].outputs = [nbformat.v4.new_output("stream", name="stdout", text="a  1\nb  2\n")]
    slides.wide_tables_as_html(nb)
    out = nb.cells[0].outputs[0]
    assert out["output_type"] == "display_data" and out["data"]["text/plain"] == wide
    html = out["data"]["text/html"]
    assert html.count("<tr>") == 3 and "<td>12384</td>" in html and "<th></th>" in html
    assert nb.cells[1].outputs[0]["output_type"] == "stream"
    assert slides.text_table("one line only\n") is None
    assert slides.text_table("a  1  2\nb  3\n") is None  # ragged: not a table


def test_a_table_the_kernel_flushed_row_by_row_is_one_printed_text():
    """The kernel flushes stdout as it likes: 02's French glass table arrived as one stream output a row, so no
    output held the table (each row wrapped on the slide, its last column on a line of its own). A cell's
    consecutive stdout outputs are one text on the slide."""
    rows = ["pixels covered by 1 pane: 20556\n", " " * 80 + "wrong px  outside overlaps  fragments dropped\n"]
    rows += [f"case {k}" + " " * 75 + f"{k}  {2 * k}  {3 * k}\n" for k in range(4)]
    cell = _cell("code", "print(table)", "slide")
    cell.outputs = [nbformat.v4.new_output("stream", name="stdout", text=r) for r in rows]
    cell.outputs.append(nbformat.v4.new_output("stream", name="stderr", text="a warning\n"))
    nb = _prepared([cell])
    outs = nb.cells[0].outputs
    assert [(o["output_type"], o.get("name")) for o in outs] == [("stream", "stdout"), ("stream", "stderr")], outs
    assert outs[0]["text"] == "".join(rows)


def test_a_wide_table_after_a_printed_sentence_becomes_an_html_table_below_it():
    """03 prints a sentence, then count_artefacts' table, in one output: the table wrapped on the slide."""
    sentence = "the point (0, 1, 0): w of P = -0.819, clip w = -5.80\n"
    table = ("            shadow pixels" + " " * 120 + "expected\n"
             "P (w < 0)              0                 12384\n"
             "M = -P (w > 0)     12385                 12384\n")
    nb = _prepared([_cell("code", "print(a); print(table)", "slide")])
    nb.cells[0].outputs = [nbformat.v4.new_output("stream", name="stdout", text=sentence + table)]
    slides.wide_tables_as_html(nb)
    first, second = nb.cells[0].outputs
    assert first["output_type"] == "stream" and first["text"] == sentence
    assert second["output_type"] == "display_data" and second["data"]["text/plain"] == table
    assert second["data"]["text/html"].count("<tr>") == 3 and "<td>12385</td>" in second["data"]["text/html"]


def test_count_slides_counts_vertical_slides():
    html = ("<section><section>a</section><section>b</section></section>"
            "<section>c</section><section><section>d</section></section>")
    assert slides.count_slides(html) == 4


def test_index_counts_every_slide_of_a_split_deck(tmp_path):
    nb = nbformat.v4.new_notebook()
    nb.cells = [_cell("md", "# Long\n\n" + "\n\n".join("A paragraph of a slide. " * 8 for _ in range(40)), "slide"),
                _cell("md", "## Next", "slide")]
    nbformat.write(nb, tmp_path / "long.ipynb")
    info, = slides.build([tmp_path / "long.ipynb"], tmp_path / "out", run=False, stream=io.StringIO())
    text = info["path"].read_text()
    assert info["slides"] == slides.count_slides(text) > 2
    index = (tmp_path / "out" / "index.html").read_text()
    assert f'{info["slides"]} slides' in index


# ---------------------------------------------------------------------------------------------------------------
# make present: the loopback server
# ---------------------------------------------------------------------------------------------------------------
@pytest.fixture
def served(deck):
    """`slides.py --serve` on the tiny deck's folder, on a free port, in its own process: yields its base URL.
    Whatever a test sends it, the server must not print a traceback."""
    proc = subprocess.Popen([sys.executable, "-u", str(ROOT / "tools" / "slides.py"), "--serve", "--port", "0",
                             "--out", str(deck["out"])], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        line = proc.stdout.readline()
        m = re.search(r"http://127\.0\.0\.1:(\d+)/", line)
        assert m, f"the server printed {line!r}"
        yield f"http://127.0.0.1:{m.group(1)}"
    finally:
        proc.terminate()
        rest = proc.communicate(timeout=10)[0]
    assert "Traceback" not in rest, f"the deck server printed a traceback:\n{rest}"


def _get(url, headers=None):
    import urllib.error
    import urllib.request

    try:
        with urllib.request.urlopen(urllib.request.Request(url, headers=headers or {}), timeout=10) as r:
            return r.status, r.read().decode("utf-8", "replace")
    except urllib.error.HTTPError as e:
        return e.code, e.read().decode("utf-8", "replace")


def _raw(base, path, host="127.0.0.1"):
    """One request with the path sent as given (no quoting) and this Host header (None: no Host at all)."""
    import http.client
    import urllib.parse

    port = urllib.parse.urlsplit(base).port
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    try:
        conn.putrequest("GET", path, skip_host=True, skip_accept_encoding=True)
        if host is not None:
            conn.putheader("Host", host)
        conn.endheaders()
        r = conn.getresponse()
        return r.status, r.read().decode("utf-8", "replace")
    finally:
        conn.close()


def test_present_serves_the_decks_but_lists_no_folder(served):
    status, body = _get(served + "/index.html")
    assert status == 200 and "tiny.html" in body
    assert _get(served + "/tiny.html")[0] == 200
    assert _get(served + "/_static/reveal.js/dist/reveal.js")[0] == 200
    for folder in ("/_static/", "/_static/mathjax/", "/_static/reveal.js/dist/"):
        status, body = _get(served + folder)
        assert status == 404, f"{folder} answered {status}"
        assert "Directory listing" not in body and "MathJax.js" not in body


def test_present_serves_nothing_a_symlink_leads_to_outside_the_decks(served, deck, tmp_path):
    secret = tmp_path / "outside"
    secret.mkdir()
    (secret / "secret.txt").write_text("not a deck")
    (secret / "index.html").write_text("not a deck either")
    links = {deck["out"] / "leak.txt": secret / "secret.txt", deck["out"] / "leak": secret,
             deck["out"] / "hostname": Path("/etc/hostname")}
    inside = deck["out"] / "_static" / "same.html"          # a link that stays inside is served
    try:
        for link, to in links.items():
            link.symlink_to(to)
        inside.symlink_to(deck["out"] / "tiny.html")
        for path in ("/leak.txt", "/leak/secret.txt", "/leak/", "/leak/index.html", "/hostname"):
            status, body = _get(served + path)
            assert status == 404 and "not a deck" not in body, f"{path} answered {status}: {body[:80]!r}"
        assert _get(served + "/_static/same.html") == _get(served + "/tiny.html")
    finally:
        for link in [*links, inside]:
            link.unlink(missing_ok=True)


@pytest.mark.parametrize("path", ["/%00", "/index.html%00", "/_static/%00/x", "/tiny.html%00.png"])
def test_present_answers_400_to_a_nul_byte_in_the_path(served, path):
    status, body = _raw(served, path)
    assert status == 400, f"{path} answered {status}"
    assert _get(served + "/index.html")[0] == 200, "the server stopped answering"


@pytest.mark.parametrize("host, allowed", [
    ("127.0.0.1", True), ("localhost", True), ("LOCALHOST:8000", True), ("[::1]:8000", True), ("127.0.0.2", True),
    ("evil.example", False), ("evil.example:8000", False), ("localhost.evil.example", False), ("0.0.0.0", False),
    ("192.168.1.10", False), ("", False), (None, False),
])
def test_present_answers_to_loopback_host_names_only(served, host, allowed):
    """A page elsewhere that points its own name at 127.0.0.1 (DNS rebinding) still sends that name: refused."""
    status, body = _raw(served, "/index.html", host=host)
    if allowed:
        assert status == 200 and "tiny.html" in body, f"Host {host!r} answered {status}"
    else:
        assert status in (400, 403) and "tiny.html" not in body, f"Host {host!r} answered {status}"


def test_present_on_a_port_in_use_says_so_and_how_to_pick_another(deck, capsys):
    import socket

    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen(1)
        port = busy.getsockname()[1]
        with pytest.raises(SystemExit) as exc:
            slides.main(["--serve", "--port", str(port), "--out", str(deck["out"])])
    message = str(exc.value)
    assert f"port {port}" in message and "in use" in message
    assert "PORT=" in message and "--port" in message


def test_make_present_passes_port_on():
    make = shutil.which("make")
    assert make, "make is needed to check the Makefile"
    run = lambda *args: subprocess.run([make, "-n", "present", *args], cwd=ROOT, capture_output=True, text=True).stdout
    assert "--port 8123" in run("PORT=8123")
    assert "--port 8000" in run()


def test_flipbook_leaves_out_a_value_whose_render_fails_but_not_the_notebook_value():
    def render(t, camera=None):
        if t == 0.0:
            raise ValueError("the light lies on the plane")
        return np.full((8, 8, 4), 200, np.uint8)

    fig = viewer.Figure(render, [viewer.slider("t", 0.0, 1.0, 0.5, step=0.25)])
    (_, data, start, _), = slides.flipbooks(flipbook.html(fig))
    assert data["values"] == [0.25, 0.5, 0.75, 1.0] and data["values"][start] == 0.5
    bad = viewer.Figure(lambda t, camera=None: np.full((8, 8, 4), 200, np.uint8), [viewer.slider("t", 0.0, 1.0, 0.5)])
    bad.render_fn = render
    bad.values["t"] = 0.0
    with pytest.raises(ValueError, match="lies on the plane"):
        flipbook.html(bad)


def test_a_code_source_taller_than_a_slide_is_shown_over_several():
    long = "\n".join(f"x{i} = {i}" + ("\n" if i % 7 == 6 else "") for i in range(90))
    cell = {"cell_type": "code", "id": "c1", "source": long, "metadata": {}, "outputs": [
        {"output_type": "stream", "name": "stdout", "text": "done\n"}]}
    budget = 600.0
    pieces = slides._pieces(cell, budget)
    assert len(pieces) >= 2
    assert all(slides.cell_height(p) <= budget for p in pieces), [slides.cell_height(p) for p in pieces]
    joined = "\n".join(p["source"] for p in pieces if not p.get("metadata", {}).get("transient", {}).get("remove_source"))
    assert [ln for ln in joined.split("\n") if ln.strip()] == [ln for ln in long.split("\n") if ln.strip()]
    assert [p["outputs"] for p in pieces[:-1]] == [[]] * (len(pieces) - 1) and pieces[-1]["outputs"]
    assert len({p["id"] for p in pieces}) == len(pieces)
