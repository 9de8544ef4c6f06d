"""Helpers for the exercise and student-edition tests: run a notebook in a kernel, read what each cell raised."""
from __future__ import annotations

import copy
import re
import sys
from pathlib import Path

import nbformat

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
sys.path.insert(0, str(ROOT / "tools"))

import student  # noqa: E402


TRANSLUCENT = "GLFX_TRANSLUCENT_PICTURE"
# Run first in the kernel: any picture matplotlib is given (imshow, set_data, imsave) that is an RGBA frame with
# alpha < 1 somewhere prints TRANSLUCENT: matplotlib would blend the page's white into it, a colour the
# framebuffer does not hold. The cell is taken out again after the run (cell indexes stay the notebook's).
SHOWN_PROBE = f"""
import sys as _sys, numpy as _np, matplotlib.image as _mimage, matplotlib.pyplot as _plt
def _glfx_translucent(a):
    a = _np.asarray(a)
    if a.ndim == 3 and a.shape[2] == 4 and a.size:
        top = 255 if a.dtype == _np.uint8 else 1.0
        if (a[..., 3] < top).any():
            print("{TRANSLUCENT}", a.shape, a.dtype, file=_sys.stderr)
def _glfx_wrap(f, at):
    def wrapped(*args, **kwargs):
        if len(args) > at:
            _glfx_translucent(args[at])
        return f(*args, **kwargs)
    return wrapped
_mimage._ImageBase.set_data = _glfx_wrap(_mimage._ImageBase.set_data, 1)
_mimage.imsave = _plt.imsave = _glfx_wrap(_mimage.imsave, 1)
"""


def errors(nb, cwd=NOTEBOOKS, timeout=900):
    """Execute the notebook with errors allowed; per cell (ename, evalue), or None where the cell ran.

    The outputs stay in nb (for shown_problems), run with SHOWN_PROBE first."""
    from nbclient import NotebookClient

    probe = nbformat.v4.new_code_cell(SHOWN_PROBE)
    nb.cells.insert(0, probe)
    try:
        NotebookClient(nb, timeout=timeout, allow_errors=True, kernel_name="python3",
                       resources={"metadata": {"path": str(cwd)}}).execute()
    finally:
        nb.cells.remove(probe)
    out = []
    for c in nb.cells:
        err = None
        if c.cell_type == "code":
            err = next(((o.get("ename"), o.get("evalue", "")) for o in c.get("outputs", [])
                        if o.get("output_type") == "error"), None)
        out.append(err)
    return out


def shown_problems(nb) -> list:
    """What an executed notebook shows that is not opaque: per cell, translucent pictures given to matplotlib
    (SHOWN_PROBE's reports) and PNG outputs with alpha < 255 (matplotlib figures, and each figure widget's PNG)."""
    import base64
    import io

    import numpy as np
    from PIL import Image

    found = []
    for i, c in enumerate(nb.cells):
        for o in c.get("outputs", []) if c.cell_type == "code" else []:
            if o.get("output_type") == "stream" and TRANSLUCENT in o.get("text", ""):
                found.append(f"cell {i} ({c.get('id')}): matplotlib was given a translucent RGBA frame")
            png = o.get("data", {}).get("image/png")
            if png:
                img = Image.open(io.BytesIO(base64.b64decode(png)))
                if "A" in img.getbands() and np.asarray(img.getchannel("A")).min() < 255:
                    found.append(f"cell {i} ({c.get('id')}): a PNG output with alpha < 255")
    return found


# numpy's repr of a scalar (numpy 2 prints np.float64(-0.0) inside a tuple or a list): a number shown as code
NUMPY_SCALAR = re.compile(r"\bnp\.(?:float|int|uint|bool|complex|str|bytes|longdouble|half|single|double)\w*\(|"
                          r"\bnp\.(?:True|False)_")


def numpy_reprs(outputs) -> list:
    """The lines of a cell's outputs (streams, text results) that print a numpy scalar's repr, np.float64(-0.0),
    where a student should read the number."""
    found = []
    for o in outputs:
        texts = [o.get("text", "")] + [(o.get("data") or {}).get(k, "") for k in ("text/plain", "text/html",
                                                                              "text/markdown")]
        for text in texts:
            text = "".join(text) if isinstance(text, list) else str(text)
            found += [line.strip() for line in text.splitlines() if NUMPY_SCALAR.search(line)]
    return found


def grade_id(cell) -> str | None:
    """nbgrader's grade_id of a solution or check cell."""
    return (cell.get("metadata", {}).get("nbgrader") or {}).get("grade_id")


def exercise_id(cell) -> str | None:
    """The exercise a solution or check cell belongs to: its grade_id without the _answer / _check suffix."""
    g = grade_id(cell)
    return g.rsplit("_", 1)[0] if g else None


def exercises_of(nb) -> list:
    """The exercises of a notebook (the grade_id stems of its check cells), in order."""
    return [exercise_id(c) for c in nb.cells if "check" in student.tags(c)]


def with_answer(source: str, answer: str) -> str:
    """The solution cell with its BEGIN/END SOLUTION region replaced by another answer, at the same indentation."""
    lines, out, inside = source.splitlines(), [], False
    for line in lines:
        s = line.strip()
        if s == student.BEGIN:
            inside = True
            indent = line[: len(line) - len(line.lstrip())]
            out += [indent + a if a.strip() else a for a in answer.strip("\n").splitlines()]
        elif s == student.END:
            inside = False
        elif not inside:
            out.append(line)
    return "\n".join(out) + "\n"


def read(name):
    """A chapter notebook by file name."""
    return nbformat.read(NOTEBOOKS / name, as_version=4)


def chapters():
    """The chapter notebooks' file names."""
    return sorted(p.name for p in NOTEBOOKS.glob("*.ipynb"))


RECORD = "GLFX_CHECK_RECORD "
# Run after each trial's check cell: what glfx.checks' core recorded for that check, printed as one JSON line, then
# cleared: the points, each failure's text, and the numbers of its text that are an expected value of its case
# ("leaks": equal to it at the precision printed) without being one of the answer's own inputs or outputs. Prints
# nothing where glfx has no checks (an older checkout).
RECORD_CELL = f"""
import json as _json, re as _re
import numpy as _np
try:
    from glfx.checks import core as _core
except ImportError:
    _core = None


def _glfx_shown(token, values):
    x = float(token)
    places = len(token.split(".")[1].split("e")[0]) if "." in token else 0
    return any(_np.any(_np.isclose(_np.round(v, places), x, rtol=0, atol=1e-9 + 1e-3 * 10.0 ** -places)) for v in values
               if v.size)


def _glfx_leaks(failure):
    found = []
    words = " ".join((failure["came_out"], failure["hint"], failure["detail"]))
    for token in _re.findall(r"-?\\d+(?:\\.\\d+)?(?:e-?\\d+)?", words):
        x = float(token)
        if x in (0.0, 1.0, 2.0, 0.5, 255.0, -1.0) or (x == int(x) and abs(x) < 10):
            continue
        if _glfx_shown(token, failure["expected"]) and not _glfx_shown(
                token, failure["inputs"] + failure["outputs"] + [_np.array(_re.findall(r"-?\\d+\\.?\\d*", failure["case"]),
                                                                             float)]):
            found.append(token)
    return found


if _core is not None:
    _r = _core.RECORD[-1] if _core.RECORD else None
    if _r is not None:
        _r = {{"answer": _r["answer"], "earned": _r["earned"], "points": _r["points"],
              "failures": [{{k: f[k] for k in ("case", "kind", "came_out", "hint", "detail")}} | {{"leaks": _glfx_leaks(f)}}
                           for f in _r["failures"]]}}
    print("{RECORD}" + _json.dumps(_r))
    _core.RECORD.clear()
"""


def trial_notebook(nb, wrong: dict, right: dict | None = None):
    """The notebook with, before each exercise's own solution and check, every wrong answer (and every other right
    answer) followed by the check and a RECORD_CELL.

    Returns (notebook, trials): trials maps a cell index to (kind, exercise, answer name), kind one of
    "wrong-answer", "wrong", "right-answer", "right", "record" (the record of the check cell just before)."""
    nb = copy.deepcopy(nb)
    right = right or {}
    cells, trials, pending = [], {}, {}

    def add(cell, kind, ex, name):
        cells.append(cell)
        trials[len(cells) - 1] = (kind, ex, name)

    for cell in nb.cells:
        tags = student.tags(cell)
        ex = exercise_id(cell)
        if "solution" in tags and (ex in wrong or ex in right):
            pending[ex] = cell
            continue
        if "check" in tags and ex in pending:
            sol = pending.pop(ex)
            tried = [("wrong", n, a) for n, a in wrong.get(ex, {}).items()] + \
                    [("right", n, a) for n, a in right.get(ex, {}).items()]
            for kind, name, answer in tried:
                bad = copy.deepcopy(sol)
                bad.source = with_answer(sol.source, answer)
                add(bad, f"{kind}-answer", ex, name)
                add(copy.deepcopy(cell), kind, ex, name)
                add(nbformat.v4.new_code_cell(RECORD_CELL), "record", ex, name)
            add(sol, "right-answer", ex, "reference")
            add(cell, "right", ex, "reference")
            add(nbformat.v4.new_code_cell(RECORD_CELL), "record", ex, "reference")
            continue
        cells.append(cell)
    nb.cells = cells
    return nb, trials


def record_of(cell):
    """The record a RECORD_CELL printed (None when the check made none, or glfx has no checks)."""
    import json
    for o in cell.get("outputs", []):
        if o.get("output_type") == "stream" and RECORD in o.get("text", ""):
            return json.loads(o["text"].split(RECORD, 1)[1].splitlines()[0])
    return None


def text_of(cell) -> str:
    """Everything a code cell showed: its streams, results and error, as one text."""
    out = []
    for o in cell.get("outputs", []):
        if o.get("output_type") == "stream":
            out.append(o.get("text", ""))
        elif o.get("output_type") in ("execute_result", "display_data"):
            out.append(o.get("data", {}).get("text/plain", ""))
        elif o.get("output_type") == "error":
            out.append(f"{o.get('ename')}: {o.get('evalue')}")
    return "\n".join(out)
