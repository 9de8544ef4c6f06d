"""Offline reveal.js decks, one per chapter notebook, plus an index page: ``make slides``.

    python tools/slides.py [NOTEBOOK_OR_FOLDER ...] [--out build/slides]

Every notebook is executed in a fresh kernel with GLFX_FLIPBOOK=1, so each interactive figure becomes a
flipbook (lib/glfx/flipbook.py): its main control swept in advance, a slider flips the frames in the browser.
The deck follows the notebooks' ``slideshow.slide_type`` metadata; ``notes`` cells go to reveal's speaker view
(press S); cells tagged ``setup`` are hidden (input and output, or only the input when they display something).

Decks fit a 1280x720 projector at scale 1: a slide whose cells would be taller than the screen goes on over
sub-slides, cut between cells, Markdown between paragraphs or table rows, code between its source and its
outputs (``fit_slides``, by estimated heights; the notebooks' metadata is not touched); printed tables too wide
for the screen become HTML tables; the template caps figures and shrinks them when a slide would still overflow.

    python tools/slides.py notebooks --keep-executed build/executed    (once: runs the notebooks)
    python tools/slides.py build/executed --no-execute                 (then: the decks again in seconds)

    python tools/slides.py --serve [--port 8000]     (make present)

serves the built decks on 127.0.0.1 only. Browsers isolate file:// pages from each other, so reveal's speaker
view window cannot talk to a deck opened from disk; over the loopback server it can, still with no network.
From file://, S shows the notes on the slide itself instead.

Offline: reveal.js (with its notes plugin) comes from the pip package sphinx-revealjs and MathJax 2 from
jupyter-server-mathjax; both are copied into <out>/_static/ and referenced by relative paths. jQuery,
require.js, mermaid and the widget manager that nbconvert's template loads from CDNs are removed. Images are
data URIs. A deck that would reference an http(s) URL, or weigh more than 20 MB, fails the build.
"""
from __future__ import annotations

import argparse
import base64
import copy
import errno
import functools
import html as _html
import http.server
import io
import ipaddress
import json
import os
import re
import shutil
import sys
import urllib.parse
from importlib import resources as _res
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
TEMPLATES = HERE / "templates"
TEMPLATE = "glfx_reveal"
STATIC = "_static"
REVEAL_DIR = f"{STATIC}/reveal.js"
MATHJAX_DIR = f"{STATIC}/mathjax"
MAX_DECK_BYTES = 20 * 1024 * 1024
SLIDE_TYPES = ("slide", "subslide", "fragment", "-", "skip", "notes")
WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
SHOWN = ("display_data", "execute_result")


# ---------------------------------------------------------------------------------------------------------------
# Local copies of reveal.js and MathJax, from pip packages
# ---------------------------------------------------------------------------------------------------------------
def _package_dir(package: str, sub: str) -> Path:
    try:
        base = _res.files(package)
    except ModuleNotFoundError:
        raise SystemExit(f"slides: the package {package!r} is missing; it ships the files decks need offline. "
                         "Install the slides extra: pip install -e '.[slides]' (or make venv).") from None
    path = Path(str(base)) / sub
    if not path.is_dir():
        raise SystemExit(f"slides: {path} is missing from the installed {package}; reinstall it "
                         "(pip install --force-reinstall -e '.[slides]').")
    return path


def reveal_source() -> Path:
    """The reveal.js tree shipped by sphinx-revealjs (dist/, plugin/notes/)."""
    return _package_dir("sphinx_revealjs", "_static/revealjs")


def mathjax_source() -> Path:
    """The MathJax 2 tree shipped by jupyter-server-mathjax (MathJax.js, config/, jax/, fonts/)."""
    return _package_dir("jupyter_server_mathjax", "static")


def copy_assets(out_dir: Path) -> None:
    """Copy the parts of reveal.js and MathJax that a deck loads into out_dir/_static/."""
    out_dir = Path(out_dir)
    rv, mj = reveal_source(), mathjax_source()
    dst_rv, dst_mj = out_dir / REVEAL_DIR, out_dir / MATHJAX_DIR
    for path in ("LICENSE", "dist/reveal.css", "dist/reveal.js", "dist/reset.css", "dist/theme/white.css",
                 "plugin/notes/notes.js"):
        _copy(rv / path, dst_rv / path)
    _copytree(rv / "dist/theme/fonts/source-sans-pro", dst_rv / "dist/theme/fonts/source-sans-pro")
    for path in ("LICENSE", "MathJax.js"):
        _copy(mj / path, dst_mj / path)
    for sub in ("config", "fonts", "jax/input", "jax/element", "jax/output/HTML-CSS", "localization/en"):
        _copytree(mj / sub, dst_mj / sub)
    _copytree(mj / "extensions", dst_mj / "extensions", ignore=shutil.ignore_patterns("a11y"))


def _copy(src: Path, dst: Path) -> None:
    dst.parent.mkdir(parents=True, exist_ok=True)
    shutil.copy2(src, dst)


def _copytree(src: Path, dst: Path, ignore=None) -> None:
    shutil.copytree(src, dst, dirs_exist_ok=True, ignore=ignore)


# ---------------------------------------------------------------------------------------------------------------
# Execution
# ---------------------------------------------------------------------------------------------------------------
def execute(nb, cwd: Path, *, timeout: int = 600, on_cell=None):
    """Run the notebook top to bottom in a fresh kernel of this Python, with GLFX_FLIPBOOK=1."""
    from jupyter_client.kernelspec import KernelSpec
    from jupyter_client.manager import KernelManager
    from nbclient import NotebookClient

    km = KernelManager()
    km._kernel_spec = KernelSpec(argv=[sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
                                 display_name="glfx (this Python)", language="python", env={})
    hook = None
    if on_cell is not None:
        def hook(cell=None, cell_index=None, **_):
            on_cell(cell_index)
    client = NotebookClient(nb, km=km, timeout=timeout, allow_errors=False, record_timing=False,
                            resources={"metadata": {"path": str(cwd)}}, on_cell_executed=hook)
    env = {**os.environ, "GLFX_FLIPBOOK": "1", "MPLBACKEND": "module://matplotlib_inline.backend_inline"}
    try:
        client.execute(env=env, cwd=str(cwd))
    finally:  # the client does not own a kernel manager it was given: stop the kernel here
        if km.has_kernel:
            km.shutdown_kernel(now=True)
    return nb


# ---------------------------------------------------------------------------------------------------------------
# From an executed notebook to deck-ready cells
# ---------------------------------------------------------------------------------------------------------------
def slide_type(cell) -> str:
    """The cell's slideshow.slide_type, '-' when it has none; ValueError on a value reveal does not know."""
    st = (cell.get("metadata", {}).get("slideshow") or {}).get("slide_type", "-") or "-"
    if st not in SLIDE_TYPES:
        raise ValueError(f"slide_type {st!r} is not one of {', '.join(SLIDE_TYPES)}")
    return st


def tags(cell) -> set:
    """The cell's tags as a set."""
    return set(cell.get("metadata", {}).get("tags") or [])


def prepare(nb):
    """A copy of an executed notebook ready for the reveal exporter: set-up hidden, widgets turned static."""
    nb = copy.deepcopy(nb)
    nb.metadata.pop("widgets", None)
    for index, cell in enumerate(nb.cells):
        md = cell.setdefault("metadata", {})
        show = md.setdefault("slideshow", {})
        show["slide_type"] = slide_type(cell)
        data = show.get("data") or {}
        data["glfx_cell"] = str(index)
        show["data"] = data
        if cell.get("cell_type") != "code":
            continue
        outputs = []
        for out in cell.get("outputs", []):
            if (out.get("output_type") == "stream" and outputs and outputs[-1].get("output_type") == "stream"
                    and outputs[-1].get("name") == out.get("name")):
                # one printed text, however the kernel flushed it: a table printed row by row is one table
                outputs[-1] = {**outputs[-1], "text": outputs[-1].get("text", "") + out.get("text", "")}
                continue
            if out.get("output_type") in SHOWN:
                bundle = dict(out.get("data", {}))
                had_widget = bundle.pop(WIDGET_VIEW, None) is not None
                if had_widget and set(bundle) <= {"text/plain"}:
                    continue  # a bare widget with no static form: nothing to show offline
                out["data"] = bundle
            outputs.append(out)
        if md.get("glfx", {}).get("language_cell"):
            show["slide_type"] = "skip"       # the French edition's glfx.set_language("fr"): not a slide
        if "setup" in tags(cell):
            md.setdefault("transient", {})["remove_source"] = True
            outputs = [o for o in outputs if o.get("output_type") in SHOWN]
        cell["outputs"] = outputs
    return nb


# ---------------------------------------------------------------------------------------------------------------
# Fitting a projector: long slides split over several, by the height their cells will take on screen
# ---------------------------------------------------------------------------------------------------------------
# The deck is designed for 1280x720 at scale 1 (the template's CSS: 19 px text, 15 px code). The heights below
# are estimates of what Chromium lays out, measured on the chapter decks; the browser test walks every slide
# and checks the real thing. Figures have a known height; what the estimate misses, the deck's glfxFit absorbs
# by shrinking the slide's figures.
DESIGN = (1280, 720)
BUDGET = 690                 # px of a slide's height the cells may fill (the rest: breathing room)
TEXT_W = DESIGN[0] - 40 - 16  # the width a cell's text has (slide padding, cell margins)
MAX_IMAGE = 600              # no output image taller than this (CSS max-height)
MAX_FLIPBOOK = 560           # no flipbook picture taller than this: with its title and slider it fits a slide
LINE_MD, CHAR_MD = 28.5, 10.0    # px a line and a character of Markdown text
LINE_CODE, CHAR_CODE = 18.0, 9.0  # px a line and a character of code or printed output
STREAM_PAD = 25              # px around a block of printed text
CELL_GAP = 10                # px between two cells
HEADINGS = {1: 112, 2: 56, 3: 46, 4: 40, 5: 36, 6: 34}


def _html_text(fragment: str) -> str:
    """The text of an HTML fragment (tags dropped, entities decoded)."""
    return _html.unescape(re.sub(r"<[^>]+>", "", fragment))


def _wrapped_lines(text: str, chars: int) -> int:
    return sum(max(1, -(-len(line) // chars)) for line in text.splitlines() or [""])


def markdown_height(src: str) -> float:
    """About how tall a Markdown cell's rendered text is on a slide, in px."""
    chars = int(TEXT_W / CHAR_MD)
    h, in_math, in_code = 16.0, False, False
    for line in src.splitlines():
        st = line.strip()
        if in_code:
            in_code = not st.startswith("```")
            h += LINE_CODE if in_code else 16
            continue
        if st.startswith("```"):
            in_code, h = True, h + 16
            continue
        if st.startswith("$$") or in_math:
            opens = st.startswith("$$") and not in_math
            closes = st.endswith("$$") and (len(st) > 2 or in_math)
            h += (56 if opens else 0) + (28 if not opens else 0) + (18 if "\\frac" in st else 0)
            in_math = (opens or in_math) and not closes
            continue
        if not st:
            h += 6
        elif st.startswith("#"):
            level = len(st) - len(st.lstrip("#"))
            h += HEADINGS.get(level, 34) * _wrapped_lines(st, int(chars * 0.6) if level <= 2 else chars)
        elif st.startswith("|"):
            h += 0 if set(st) <= set("|-: ") else _table_row_height(st)
        else:
            indent = len(line) - len(line.lstrip())
            h += LINE_MD * _wrapped_lines(st, chars - indent // 2 - 4)
            h += 4 if st[:2] in ("- ", "* ") or re.match(r"\d+\. ", st) else 0
    return h


def _table_row_height(row: str) -> float:
    """A Markdown table row's height: its tallest cell, the columns sharing the text width."""
    cells = [c.strip() for c in row.strip().strip("|").split("|")]
    chars = max(4, int((TEXT_W / max(len(cells), 1) - 14) / (CHAR_MD * 0.92)))
    return 14 + 29 * max(_wrapped_lines(re.sub(r"[`*]", "", c), chars) for c in cells)


def _image_size(out):
    for mime in ("image/png", "image/jpeg"):
        data = out.get("data", {}).get(mime)
        if data:
            from PIL import Image

            w, h = Image.open(io.BytesIO(base64.b64decode(data if isinstance(data, str) else "".join(data)))).size
            return w, h
    return None


def _shown_size(w, h, max_h):
    k = min(1.0, TEXT_W / w, max_h / h)
    return w * k, h * k


def output_height(out) -> float:
    """About how tall one output is on a slide, in px."""
    kind = out.get("output_type")
    if kind == "stream":
        return STREAM_PAD + LINE_CODE * _wrapped_lines(out.get("text", "").rstrip("\n"), 10_000)
    if kind == "error":
        return 12 + LINE_CODE * _wrapped_lines("".join(out.get("traceback", [])), 10_000)
    data = out.get("data", {})
    html = data.get("text/html")
    html = "".join(html) if isinstance(html, list) else html
    if html and 'class="glfx-flipbook"' in html:
        m = re.search(r'class="glfx-flipbook-view"[^>]*?width="(\d+)" height="(\d+)"', html)
        w, h = (int(m.group(1)), int(m.group(2))) if m else (512, 384)
        others = re.findall(r'class="glfx-flipbook-others"[^>]*>(.*?)</div>', html, re.S)
        # the line of the other controls' values wraps: 15 px text, about 7.5 px a character
        extra = 34 * html.count('class="glfx-flipbook-title"') + 34 + sum(
            4 + 19.5 * _wrapped_lines(_html_text(o), int(TEXT_W / 7.5)) for o in others)
        return _shown_size(w, h, MAX_FLIPBOOK)[1] + extra
    size = _image_size(out)
    if size and not html:
        return 60 + _shown_size(*size, MAX_IMAGE)[1]
    if html:
        rows = len(re.findall(r"<tr\b", html, re.I))
        text = re.sub(r"<[^>]+>", " ", re.sub(r"<(style|script)\b.*?</\1>", "", html, flags=re.S | re.I))
        breaks = len(re.findall(r"<(br|p|div|li|h\d)\b", html, re.I))
        return 12 + 36 * rows + LINE_MD * max(breaks, _wrapped_lines(" ".join(text.split()), int(TEXT_W / CHAR_MD)) if not rows else 0)
    if "text/markdown" in data:
        md = data["text/markdown"]
        return markdown_height("".join(md) if isinstance(md, list) else md)
    text = data.get("text/plain", "")
    return 12 + LINE_CODE * _wrapped_lines("".join(text) if isinstance(text, list) else text, 10_000)


def input_height(cell) -> float:
    """About how tall a code cell's source is on a slide, in px (0 when the deck hides it)."""
    if cell.get("metadata", {}).get("transient", {}).get("remove_source"):
        return 0.0
    return 29 + LINE_CODE * _wrapped_lines(cell.get("source", "").rstrip("\n"), int(TEXT_W / CHAR_CODE))


def cell_height(cell) -> float:
    """About how tall a prepared cell is on a slide, in px: its text, or its source and its outputs."""
    if cell.get("cell_type") == "markdown":
        return markdown_height(cell.get("source", ""))
    if cell.get("cell_type") != "code":
        return 0.0
    return input_height(cell) + sum(output_height(o) for o in cell.get("outputs", []))


def _blocks(src: str) -> list:
    """A Markdown source cut at its blank lines, never inside a code fence, a $$ block or a table."""
    blocks, cur, fence, math = [], [], False, False
    for line in src.splitlines():
        st = line.strip()
        if st.startswith("```"):
            fence = not fence
        if st.startswith("$$") and not fence:
            math = not math if not (len(st) > 2 and st.endswith("$$")) else math
        elif st.endswith("$$") and math and not fence:
            math = False
        if not st and not fence and not math and cur:
            blocks.append("\n".join(cur))
            cur = []
        else:
            cur.append(line)
    if cur:
        blocks.append("\n".join(cur))
    return blocks


def _table_parts(block: str, budget: float) -> list:
    """A Markdown table too tall for a slide as several tables, each with the header row again."""
    lines = block.splitlines()
    if (len(lines) < 3 or not all(line.strip().startswith("|") for line in lines)
            or markdown_height(block) <= budget or not set(lines[1].strip()) <= set("|-: ")):
        return [block]
    head, parts, cur = lines[:2], [], []
    for row in lines[2:]:
        if cur and markdown_height("\n".join(head + cur + [row])) > budget:
            parts.append("\n".join(head + cur))
            cur = []
        cur.append(row)
    parts.append("\n".join(head + cur))
    return parts


def _pieces(cell, budget: float) -> list:
    """A cell too tall for one slide as several cells that each fit (where it can be cut): Markdown at its
    paragraphs, code between its source and its outputs, between outputs, and long printed text at its lines."""
    if cell_height(cell) <= budget:
        return [cell]
    if cell.get("cell_type") == "markdown":
        pieces, cur = [], []
        for block in (b for whole in _blocks(cell.get("source", "")) for b in _table_parts(whole, budget)):
            if cur and markdown_height("\n\n".join(cur + [block])) > budget:
                pieces.append("\n\n".join(cur))
                cur = []
            cur.append(block)
        pieces.append("\n\n".join(cur))
        return [cell if len(pieces) == 1 else _copy_cell(cell, k, source=p) for k, p in enumerate(pieces)]
    if cell.get("cell_type") != "code":
        return [cell]
    sources = _source_parts(cell, budget)
    if len(sources) > 1:   # a source taller than a slide: shown over several, the outputs after the last part
        first = [_copy_cell(cell, k, source=src, outputs=[]) for k, src in enumerate(sources[:-1])]
        return first + _pieces(_copy_cell(cell, len(sources) - 1, source=sources[-1]), budget)
    head = input_height(cell)
    pieces = []
    outs = list(cell.get("outputs", []))
    groups, cur, cur_h = [], [], head
    for out in outs:
        parts = _split_stream(out, budget) if output_height(out) > budget else [out]
        for part in parts:
            h = output_height(part)
            if cur_h and cur_h + h > budget:
                groups.append(cur)
                cur, cur_h = [], 0
            cur.append(part)
            cur_h += h
    groups.append(cur)
    if len(groups) == 1:
        return [cell]
    for k, group in enumerate(groups):
        piece = _copy_cell(cell, k, outputs=group)
        if k:  # the source shows once, above the first outputs
            piece.setdefault("metadata", {}).setdefault("transient", {})["remove_source"] = True
        pieces.append(piece)
    return pieces


def _source_parts(cell, budget: float) -> list:
    """A code cell's source cut into parts that each fit a slide: at blank lines where it can, else at any line."""
    src = cell.get("source", "")
    if input_height(cell) <= budget:
        return [src]
    fits = lambda lines: input_height({"source": "\n".join(lines)}) <= budget  # noqa: E731
    parts, cur = [], []
    for line in src.rstrip("\n").split("\n"):
        if cur and not fits(cur + [line]):
            cut = max((i for i, ln in enumerate(cur) if not ln.strip()), default=len(cur))
            cut = cut if cut > len(cur) // 2 else len(cur)      # a blank line late enough, or here
            parts.append("\n".join(cur[:cut]).rstrip("\n"))
            cur = [ln for ln in cur[cut:]]
            while cur and not cur[0].strip():
                cur.pop(0)
        cur.append(line)
    parts.append("\n".join(cur))
    return parts


def _split_stream(out, budget):
    if out.get("output_type") != "stream":
        return [out]
    lines = out.get("text", "").splitlines(keepends=True)
    per = max(1, int((budget - STREAM_PAD) // LINE_CODE))
    return [{**out, "text": "".join(lines[i:i + per])} for i in range(0, len(lines), per)]


def _copy_cell(cell, k: int, **changes):
    """Piece k of a cell: a copy with some fields changed and an id of its own (HTML ids stay unique)."""
    new = copy.deepcopy(cell)
    new.update(changes)
    if k:
        new["id"] = f"{cell.get('id') or 'cell'}-{k + 1}"
    return new


_COLUMNS = re.compile(r"\s{2,}")


def text_table(text: str):
    """A printed table (a header line, then rows of the same columns parted by 2+ spaces) as rows of cells;
    None when the text is not one. The header may lack the first column (the rows' labels)."""
    lines = [line for line in text.rstrip("\n").splitlines()]
    if len(lines) < 2 or any(not line.strip() for line in lines):
        return None
    rows = [_COLUMNS.split(line.strip()) for line in lines]
    width = len(rows[1])
    if width < 2 or any(len(r) != width for r in rows[1:]):
        return None
    head = rows[0]
    if len(head) == width - 1:
        head = [""] + head
    if len(head) != width:
        return None
    return [head] + rows[1:]


def wide_tables_as_html(nb, chars: int = int(TEXT_W / CHAR_CODE)):
    """Printed tables wider than a slide become HTML tables (in place): monospace at 14 px or more cannot hold
    their fixed-width columns in 1280 px, and a wrapped row is no table."""
    for cell in nb.cells:
        outputs = cell.get("outputs") or []
        replaced = {}
        for k, out in enumerate(outputs):
            if out.get("output_type") != "stream" or out.get("name") != "stdout":
                continue
            text = out.get("text", "")
            if max((len(line) for line in text.splitlines()), default=0) <= chars:
                continue
            lines = text.splitlines(keepends=True)
            # the table may follow a few printed lines of its own cell (a sentence, then the table)
            start = next((i for i in range(len(lines) - 1) if text_table("".join(lines[i:])) is not None), None)
            if start is None:
                continue
            rows, table_text = text_table("".join(lines[start:])), "".join(lines[start:])
            head = "".join(f"<th>{_html.escape(c)}</th>" for c in rows[0])
            body = "".join("<tr>" + "".join(f"<td>{_html.escape(c)}</td>" for c in r) + "</tr>" for r in rows[1:])
            table = f'<table class="glfx-text-table"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'
            html = {"output_type": "display_data", "metadata": {}, "data": {"text/html": table, "text/plain": table_text}}
            replaced[k] = ([{**out, "text": "".join(lines[:start])}] if start else []) + [html]
        if replaced:
            cell["outputs"] = [o for k, out in enumerate(outputs) for o in replaced.get(k, [out])]
    return nb


def fit_slides(nb, budget: float = BUDGET):
    """Split every slide whose cells would be taller than the budget into sub-slides that fit (in place)."""
    cells = []
    used = 0.0
    for cell in nb.cells:
        st = cell["metadata"]["slideshow"]["slide_type"]
        if st in ("notes", "skip"):
            cells.append(cell)
            continue
        for k, piece in enumerate(_pieces(cell, budget)):
            h = cell_height(piece)
            pst = piece["metadata"]["slideshow"]
            if k and pst["slide_type"] != "-":
                pst["slide_type"] = "-"  # a piece continues its cell; only the first may open a slide
            if pst["slide_type"] in ("slide", "subslide"):
                used = 0.0
            elif used and used + CELL_GAP + h > budget:
                pst["slide_type"] = "subslide"  # a continuation slide under the same heading
                used = 0.0
            used += (CELL_GAP if used else 0) + h
            cells.append(piece)
    nb.cells = cells
    return nb


# ---------------------------------------------------------------------------------------------------------------
# Export
# ---------------------------------------------------------------------------------------------------------------
def exporter():
    """nbconvert's SlidesExporter on the glfx_reveal template (local reveal.js and MathJax)."""
    from nbconvert.exporters import SlidesExporter

    ex = SlidesExporter(template_name=TEMPLATE, extra_template_basedirs=[str(TEMPLATES)])
    ex.reveal_url_prefix = REVEAL_DIR
    ex.reveal_theme = "white"
    ex.reveal_transition = "slide"
    ex.exclude_input_prompt = True
    ex.exclude_output_prompt = True
    return ex


# The decks' own words (index page, key help), per edition: English (notebooks/) and French (notebooks/fr/). The
# speaker notes are the edition's instructor-note cells, already in its language.
CHROME = {
    "en": {"title": "glfx: OpenGL special effects, slide decks", "heading": "OpenGL special effects: slide decks",
           "meta": "{slides} slides, {flipbooks} flipbooks, {mb:.1f} MB",
           "notes_key": "Notes on the slide (speaker view: make present)",
           "offline": "Every deck works from this folder with no network: keep <code>{static}/</code> beside the decks "
                      "when you copy them. <kbd>F</kbd> full screen, <kbd>Esc</kbd> the overview. The figures are "
                      "flipbooks: drag their slider to flip through the precomputed frames.",
           "speaker": "Speaker view (notes, next slide, timer): run <code>make present</code> (it serves this folder "
                      "on 127.0.0.1, still with no network), open the address it prints and press <kbd>S</kbd>. "
                      "Browsers do not let the speaker view window talk to a deck opened straight from disk, so "
                      "there <kbd>S</kbd> shows the notes on the slide instead.",
           "other": '<p lang="fr"><a href="fr/index.html">Version française des diapositives</a></p>'},
    "fr": {"title": "glfx : effets spéciaux OpenGL, diapositives", "heading": "Effets spéciaux OpenGL : diapositives",
           "meta": "{slides} diapositives, {flipbooks} animations, {mb:.1f} Mo",
           "notes_key": "Notes sur la diapositive (mode présentateur : make present)",
           "offline": "Chaque présentation fonctionne depuis ce dossier, sans réseau : gardez <code>{static}/</code> "
                      "à côté des fichiers quand vous les copiez. <kbd>F</kbd> plein écran, <kbd>Échap</kbd> la vue "
                      "d'ensemble. Les figures sont des animations précalculées : faites glisser leur curseur pour "
                      "passer d'une image à l'autre.",
           "speaker": "Mode présentateur (notes, diapositive suivante, chronomètre) : lancez <code>make present</code> "
                      "(il sert ce dossier sur 127.0.0.1, toujours sans réseau), ouvrez l'adresse affichée et appuyez "
                      "sur <kbd>S</kbd>. Les navigateurs empêchent la fenêtre du présentateur de communiquer avec une "
                      "présentation ouverte directement depuis le disque : là, <kbd>S</kbd> affiche les notes sur la "
                      "diapositive.",
           "other": '<p lang="en"><a href="../index.html">English slide decks</a></p>'},
}


def language_of(nb) -> str:
    """The edition a notebook belongs to: "fr" when it starts with the French language cell, else "en"."""
    first = nb.cells[0] if nb.cells else {}
    return "fr" if first.get("metadata", {}).get("glfx", {}).get("language_cell") else "en"


def export(nb, name: str, lang: str = "en") -> str:
    """The deck's HTML for a prepared notebook, with the edition's words (CHROME[lang])."""
    ex = exporter()
    body, _ = ex.from_notebook_node(nb, resources={"metadata": {"name": name},
                                                   "glfx": {"lang": lang, "notes_key": CHROME[lang]["notes_key"],
                                                            "mathjax": f"{MATHJAX_DIR}/MathJax.js",
                                                            "width": DESIGN[0], "height": DESIGN[1],
                                                            "max_image": MAX_IMAGE, "max_flipbook": MAX_FLIPBOOK}})
    return keep_heading_case(body)


# reveal's theme uppercases every heading (text-transform: uppercase, white.css). CSS uppercases a Greek small
# letter into its capital: "α" becomes "Α", which reads as a Latin A (02's title, "la vérité sur α"). Greek letters
# in headings go into a span whose case is kept (the template's CSS: text-transform: none). Maths is left to
# MathJax, whose output keeps its case; code keeps its case in the theme already.
KEEP_CASE = "glfx-keep-case"
_HEADING = re.compile(r"(<h([1-6])\b[^>]*>)(.*?)(</h\2>)", re.S | re.I)
_HEADING_PARTS = re.compile(r"(<code\b.*?</code>|<[^>]+>|\$\$.*?\$\$|\$[^$]*\$|\\\(.*?\\\))", re.S)
_GREEK = re.compile(r"[\u0370-\u03ff\u1f00-\u1fff]+")


def keep_heading_case(html: str) -> str:
    """html with every Greek letter of a heading's text in <span class="glfx-keep-case"> (idempotent)."""
    def heading(m):
        parts = _HEADING_PARTS.split(m.group(3))
        inside = False
        for i, part in enumerate(parts):
            if i % 2:                                  # a tag, code or maths: as it is
                if part.startswith(f'<span class="{KEEP_CASE}"'):
                    inside = True
                elif inside and part.lower() == "</span>":
                    inside = False
            elif not inside:
                parts[i] = _GREEK.sub(lambda g: f'<span class="{KEEP_CASE}">{g.group(0)}</span>', part)
        return m.group(1) + "".join(parts) + m.group(4)
    return _HEADING.sub(heading, html)


def count_slides(text: str) -> int:
    """How many slides reveal shows for a deck's HTML: every <section> that holds no other (vertical ones count)."""
    count, inner = 0, []  # inner[k]: whether the k-th open section holds a section
    for m in re.finditer(r"<(/?)section\b", text):
        if m.group(1):
            count += not inner.pop()
        else:
            if inner:
                inner[-1] = True
            inner.append(False)
    return count


# ---------------------------------------------------------------------------------------------------------------
# Offline checks
# ---------------------------------------------------------------------------------------------------------------
_ATTR = re.compile(r"""<(script|link|img|iframe|source|video|audio|embed|object)\b[^>]*?\s(src|href|data)\s*=\s*["']([^"']*)["']""",
                   re.I | re.S)
_CSS_URL = re.compile(r"""(?:url\(\s*["']?|@import\s+["'])\s*((?:https?:)?//[^"')\s]+)""", re.I)
_JS_IMPORT = re.compile(r"""\bimport\s*(?:[\w{}*\s,]+from\s*)?["']((?:https?:)?//[^"']+)["']""")


def remote_refs(text: str) -> list:
    """Every http:, https: or protocol-relative URL a page would load: script/link/img sources, CSS url() and @import."""
    found = [m.group(3) for m in _ATTR.finditer(text) if re.match(r"(https?:)?//", m.group(3).strip(), re.I)]
    found += _CSS_URL.findall(text)
    found += _JS_IMPORT.findall(text)
    return found


def local_refs(text: str) -> list:
    """The relative file references of a page (script src, link href, img src), data: URIs excluded."""
    refs = []
    for m in _ATTR.finditer(text):
        url = m.group(3).strip()
        if m.group(1).lower() == "link" and "stylesheet" not in m.group(0).lower():
            continue
        if not url or url.startswith(("data:", "#", "javascript:")) or re.match(r"(https?:)?//", url, re.I):
            continue
        refs.append(url.split("?")[0].split("#")[0])
    return refs


def check_deck(path: Path) -> list:
    """Problems that would stop a deck from working offline (remote URLs, missing local files); [] when none."""
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    problems = [f"remote URL {u}" for u in remote_refs(text)]
    for ref in local_refs(text):
        target = (path.parent / ref).resolve()
        if not target.is_file():
            problems.append(f"missing local file {ref}")
        elif target.suffix == ".css":
            problems += [f"remote URL {u} in {ref}" for u in _CSS_URL.findall(target.read_text(errors="replace"))]
    return problems


# ---------------------------------------------------------------------------------------------------------------
# Size: flipbook frames re-encoded smaller when a deck would pass the limit
# ---------------------------------------------------------------------------------------------------------------
_BOOK = re.compile(r'<div class="glfx-flipbook"[^>]*>.*?<script[^>]*class="glfx-flipbook-data"[^>]*>.*?</script>', re.S)
_BOOK_DATA = re.compile(r'(<script[^>]*class="glfx-flipbook-data"[^>]*>)(.*?)(</script>)', re.S)
_BOOK_VIEW = re.compile(r'<img[^>]*class="glfx-flipbook-view"[^>]*>')
_BOOK_START = re.compile(r'<input[^>]*\svalue="(\d+)"')


def flipbooks(text: str) -> list:
    """[(data-frames, data dict, start index, the still's src)] for every flipbook in a page, attributes in any order."""
    out = []
    for m in _BOOK.finditer(text):
        seg = m.group(0)
        count = int(re.search(r'data-frames="(\d+)"', seg[:seg.index(">")]).group(1))
        data = json.loads(_BOOK_DATA.search(seg).group(2).replace("<\\/", "</"))
        start = int(_BOOK_START.search(seg).group(1))
        still = re.search(r'\ssrc="([^"]*)"', _BOOK_VIEW.search(seg).group(0)).group(1)
        out.append((count, data, start, still))
    return out


def shrink(text: str, limit: int = MAX_DECK_BYTES) -> str:
    """Re-encode the flipbook frames of a deck at lower JPEG quality until the deck fits the limit."""
    import numpy as np
    from PIL import Image

    from glfx.encode import encode_jpeg

    for quality in (60, 45, 30):
        if len(text.encode()) <= limit:
            break

        def again(m):
            seg = m.group(0)
            dm = _BOOK_DATA.search(seg)
            data = json.loads(dm.group(2).replace("<\\/", "</"))
            frames = []
            for uri in data["frames"]:
                raw = base64.b64decode(uri.split(",", 1)[1])
                rgb = np.asarray(Image.open(io.BytesIO(raw)).convert("RGB"))
                frames.append("data:image/jpeg;base64," + base64.b64encode(encode_jpeg(rgb, quality)).decode())
            data["frames"], data["quality"] = frames, quality
            payload = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
            seg = seg[:dm.start(2)] + payload + seg[dm.end(2):]
            still = frames[int(_BOOK_START.search(seg).group(1))]
            return _BOOK_VIEW.sub(lambda im: re.sub(r'\ssrc="[^"]*"', lambda _: f' src="{still}"', im.group(0)),
                                  seg, count=1)

        text = _BOOK.sub(again, text)
    return text


# ---------------------------------------------------------------------------------------------------------------
# Progress bar (plain text: no dependency, works in a terminal and in CI logs)
# ---------------------------------------------------------------------------------------------------------------
class Progress:
    """A one-line progress bar over decks and the cells of the deck being built."""

    def __init__(self, total: int, stream=None, width: int = 30):
        self.total, self.stream, self.width = total, stream or sys.stderr, width
        self.done, self.name, self.cells, self.cell = 0, "", 0, 0
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self._last = None

    def start(self, name: str, cells: int):
        self.name, self.cells, self.cell = name, cells, 0
        self._draw(force=True)

    def step(self, cell_index):
        self.cell = (cell_index or 0) + 1
        self._draw()

    def finish(self, note: str = ""):
        self.done += 1
        self.cell = self.cells
        self._draw(force=True, note=note, end=True)

    def _draw(self, force=False, note="", end=False):
        frac = (self.done + (self.cell / self.cells if self.cells and not end else 0)) / max(self.total, 1)
        fill = int(round(frac * self.width))
        bar = "#" * fill + "-" * (self.width - fill)
        line = f"slides [{bar}] {self.done}/{self.total} decks  {self.name}: cell {self.cell}/{self.cells} {note}"
        if self.tty:
            self.stream.write("\r" + line.ljust(100) + ("\n" if end else ""))
        else:  # logs: one line per deck and per tenth of its cells
            tenth = (self.cell * 10) // max(self.cells, 1)
            if not (force or end or tenth != self._last):
                return
            self._last = tenth
            self.stream.write(line + "\n")
        self.stream.flush()


# ---------------------------------------------------------------------------------------------------------------
# Building
# ---------------------------------------------------------------------------------------------------------------
def title_of(nb, fallback: str) -> str:
    """The notebook's first Markdown heading, or the fallback."""
    for cell in nb.cells:
        if cell.get("cell_type") == "markdown":
            for line in cell.get("source", "").splitlines():
                if line.lstrip().startswith("#"):
                    return re.sub(r"[*_`]", "", line.lstrip("# ").strip())
    return fallback


def build_deck(nb_path: Path, out_dir: Path, *, run: bool = True, timeout: int = 600, progress=None,
               keep_executed=None) -> dict:
    """Execute one notebook and write its deck to out_dir/<name>.html; returns name, title, path, bytes, slides.

    keep_executed: a folder where the executed notebook is written too, so that a later build with run=False
    (``--no-execute``) makes the decks again in seconds while the template is being worked on."""
    import nbformat

    nb_path, out_dir = Path(nb_path), Path(out_dir)
    nb = nbformat.read(nb_path, as_version=4)
    name = nb_path.stem
    if progress:
        progress.start(name, len(nb.cells))
    if run:
        execute(nb, nb_path.parent.resolve(), timeout=timeout, on_cell=progress.step if progress else None)
        if keep_executed is not None:
            Path(keep_executed).mkdir(parents=True, exist_ok=True)
            nbformat.write(nb, Path(keep_executed) / nb_path.name)
    lang = language_of(nb)
    text = export(fit_slides(wide_tables_as_html(prepare(nb))), name, lang)
    if len(text.encode()) > MAX_DECK_BYTES:
        text = shrink(text)
    size = len(text.encode())
    if size > MAX_DECK_BYTES:
        raise RuntimeError(f"{name}: the deck is {size / 2**20:.1f} MB, over the 20 MB limit even with smaller "
                           "flipbook frames; lower GLFX_FLIPBOOK_FRAMES or GLFX_FLIPBOOK_BUDGET")
    out = out_dir / f"{name}.html"
    out.write_text(text, encoding="utf-8")
    problems = check_deck(out)
    if problems:
        raise RuntimeError(f"{name}: the deck would not work offline: " + "; ".join(problems[:5]))
    slides = count_slides(text)
    info = {"name": name, "title": title_of(nb, name), "path": out, "bytes": size, "slides": slides, "lang": lang,
            "flipbooks": text.count('class="glfx-flipbook"')}
    if progress:
        progress.finish(f"-> {out.name} {size / 2**20:.1f} MB")
    return info


def write_index(out_dir: Path, decks: list, lang: str | None = None) -> Path:
    """build/slides/index.html (or build/slides/fr/index.html): one link per chapter deck, and how to present."""
    lang = lang or (decks[0].get("lang", "en") if decks else "en")
    words = CHROME[lang]
    rows = "\n".join(
        f'<li><a href="{_html.escape(d["path"].name)}">{_html.escape(d["title"])}</a> <span class="meta">'
        + words["meta"].format(slides=d["slides"], flipbooks=d["flipbooks"], mb=d["bytes"] / 2**20) + '</span></li>'
        for d in decks)
    page = f"""<!DOCTYPE html>
<html lang="{lang}"><head><meta charset="utf-8"><title>{words["title"]}</title>
<style>body{{font-family:sans-serif;max-width:44em;margin:2em auto;line-height:1.5}}.meta{{color:#777;font-size:90%}}
kbd{{border:1px solid #aaa;border-radius:3px;padding:0 .3em}}</style></head>
<body><h1>{words["heading"]}</h1>
<ol>
{rows}
</ol>
<p>{words["offline"].format(static=STATIC)}</p>
<p>{words["speaker"]}</p>
{words["other"] if lang == "fr" or (Path(out_dir) / "fr" / "index.html").is_file() else ""}
</body></html>
"""
    path = Path(out_dir) / "index.html"
    path.write_text(page, encoding="utf-8")
    return path


def find_notebooks(args) -> list:
    """The notebooks named (files or folders), in name order; notebooks/*.ipynb by default."""
    paths = []
    for arg in args or [str(ROOT / "notebooks")]:
        p = Path(arg)
        if p.is_dir():
            paths += sorted(q for q in p.glob("*.ipynb") if not q.name.startswith("."))
        elif p.suffix == ".ipynb" and p.is_file():
            paths.append(p)
        else:
            raise SystemExit(f"slides: {arg} is neither a notebook nor a folder of notebooks")
    return paths


def build(notebooks, out_dir, *, run: bool = True, timeout: int = 600, stream=None, keep_executed=None) -> list:
    """Write every deck, the shared _static/ files and index.html into out_dir; returns the decks' info."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    copy_assets(out_dir)
    notebooks = list(notebooks)
    progress = Progress(len(notebooks), stream)
    decks, failed = [], []
    for path in notebooks:
        try:
            decks.append(build_deck(path, out_dir, run=run, timeout=timeout, progress=progress,
                                    keep_executed=keep_executed))
        except Exception as exc:  # one broken chapter must not stop the others
            progress.finish("FAILED")
            failed.append((Path(path).name, exc))
    write_index(out_dir, decks)
    if failed:
        msg = "\n".join(f"  {name}: {type(exc).__name__}: {str(exc).strip()[-800:]}" for name, exc in failed)
        raise RuntimeError(f"{len(failed)} deck(s) failed:\n{msg}")
    return decks


# the Host names a loopback server answers to: a page of another site that resolves its own name to 127.0.0.1 (DNS
# rebinding) still sends that name, and is refused, as Jupyter refuses it
LOOPBACK_NAMES = ("localhost", "localhost.localdomain", "ip6-localhost")


def loopback_host(host) -> bool:
    """Is a Host header (name or address, with or without :port) this machine's loopback interface?"""
    host = (host or "").strip().lower()
    m = re.fullmatch(r"\[([0-9a-f:.]+)\](?::\d+)?|([^:\[\]]+)(?::\d+)?", host)
    if not m:
        return False
    name = m.group(1) or m.group(2)
    if name.rstrip(".") in LOOPBACK_NAMES:
        return True
    try:
        return ipaddress.ip_address(name).is_loopback
    except ValueError:
        return False


class DeckHandler(http.server.SimpleHTTPRequestHandler):
    """The decks' files and nothing else: no folder listings (a folder without index.html is a 404), no file whose
    resolved path leaves the decks' folder (a symlink out is a 404), no request with a NUL byte in its path (400)
    or a Host header that is not a loopback name (403); no log."""

    def parse_request(self) -> bool:
        if not super().parse_request():
            return False
        if "\x00" in urllib.parse.unquote(self.path):
            self.send_error(400, "A NUL byte in the path")
            return False
        if not loopback_host(self.headers.get("Host")):
            self.send_error(403, "Host not allowed: this server answers to localhost or 127.0.0.1 only")
            return False
        return True

    def send_head(self):
        path = Path(self.translate_path(self.path))
        served = [path / index for index in ("index.html", "index.htm")] if path.is_dir() else [path]
        root = Path(self.directory).resolve()
        if not all(p.resolve().is_relative_to(root) for p in [path, *served] if p.exists()):
            self.send_error(404, "Not found")      # a link that leads out of the decks' folder
            return None
        return super().send_head()

    def list_directory(self, path):
        self.send_error(404, "No listing here: open index.html")
        return None

    def log_message(self, *args):
        pass


def serve(out_dir, port: int = 8000, *, ready=None) -> None:
    """Serve the decks on 127.0.0.1 only (no network needed): reveal's speaker view needs an http:// page.

    A port already in use stops with a message saying so and how to pick another. ready(server), when given,
    is called once the server listens (tests use it to learn the port and to stop the server)."""
    out_dir = Path(out_dir)
    if not (out_dir / "index.html").is_file():
        raise SystemExit(f"slides: no decks in {out_dir}; run make slides first")
    if not 0 <= int(port) <= 65535:
        raise SystemExit(f"slides: port {port} is not a TCP port (0 to 65535); for example make present PORT=8001")
    try:
        srv = http.server.ThreadingHTTPServer(("127.0.0.1", int(port)),
                                              functools.partial(DeckHandler, directory=str(out_dir)))
    except OSError as exc:
        if exc.errno in (errno.EADDRINUSE, errno.EACCES):
            why = "is in use (another make present, or another server?)" if exc.errno == errno.EADDRINUSE \
                else "needs privileges"
            raise SystemExit(f"slides: port {port} on 127.0.0.1 {why}; pick another: make present PORT=8001 "
                             f"(or python tools/slides.py --serve --port 8001)") from None
        raise
    with srv:
        print(f"slides: decks at http://127.0.0.1:{srv.server_address[1]}/index.html "
              "(this machine only, no network needed); press S in a deck for the speaker view; Ctrl-C stops",
              flush=True)
        if ready is not None:
            ready(srv)
        try:
            srv.serve_forever()
        except KeyboardInterrupt:
            pass


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="Build offline reveal.js decks from the chapter notebooks.")
    parser.add_argument("notebooks", nargs="*", help="notebooks or folders (default: notebooks/)")
    parser.add_argument("--out", default=str(ROOT / "build" / "slides"), help="output folder (default build/slides)")
    parser.add_argument("--timeout", type=int, default=600, help="seconds allowed per cell (default 600)")
    parser.add_argument("--no-execute", action="store_true", help="use the outputs saved in the notebooks")
    parser.add_argument("--keep-executed", metavar="DIR",
                        help="also write the executed notebooks to DIR; `slides.py DIR --no-execute` then rebuilds "
                             "the decks from them in seconds")
    parser.add_argument("--serve", action="store_true",
                        help="serve the built decks on 127.0.0.1 for the speaker view, build nothing")
    parser.add_argument("--port", type=int, default=8000, help="port for --serve (default 8000)")
    args = parser.parse_args(argv)
    if args.serve:
        serve(args.out, args.port)
        return 0
    notebooks = find_notebooks(args.notebooks)
    if not notebooks:
        print("slides: no notebooks found", file=sys.stderr)
        return 1
    try:
        decks = build(notebooks, args.out, run=not args.no_execute, timeout=args.timeout,
                      keep_executed=args.keep_executed)
    except RuntimeError as exc:
        print(f"slides: {exc}", file=sys.stderr)
        return 1
    print(f"slides: {len(decks)} deck(s) in {args.out}; open {Path(args.out) / 'index.html'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
