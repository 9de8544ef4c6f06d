"""Helpers for the exercise and student-edition tests: run a notebook in a kernel, read what each cell raised."""
from __future__ import annotations

import copy
import sys
from pathlib import Path

import nbformat

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
sys.path.insert(0, str(ROOT / "tools"))

import student  # noqa: E402


def errors(nb, cwd=NOTEBOOKS, timeout=900):
    """Execute the notebook with errors allowed; per cell (ename, evalue), or None where the cell ran."""
    from nbclient import NotebookClient

    NotebookClient(nb, timeout=timeout, allow_errors=True, kernel_name="python3",
                   resources={"metadata": {"path": str(cwd)}}).execute()
    out = []
    for c in nb.cells:
        err = None
        if c.cell_type == "code":
            err = next(((o.get("ename"), o.get("evalue", "")) for o in c.get("outputs", [])
                        if o.get("output_type") == "error"), None)
        out.append(err)
    return out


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


def trial_notebook(nb, wrong: dict):
    """The notebook with, before each exercise's own solution and check, every wrong answer followed by the check.

    Returns (notebook, trials): trials maps a cell index to ("wrong" | "right", exercise, answer name)."""
    nb = copy.deepcopy(nb)
    cells, trials, pending = [], {}, {}
    for cell in nb.cells:
        tags = student.tags(cell)
        ex = exercise_id(cell)
        if "solution" in tags and ex in wrong:
            pending[ex] = cell
            continue
        if "check" in tags and ex in pending:
            sol = pending.pop(ex)
            for name, answer in wrong[ex].items():
                bad = copy.deepcopy(sol)
                bad.source = with_answer(sol.source, answer)
                cells.append(bad)
                trials[len(cells)] = ("wrong-answer", ex, name)
                cells.append(copy.deepcopy(cell))
                trials[len(cells)] = ("wrong", ex, name)
            cells.append(sol)
            trials[len(cells)] = ("right-answer", ex, "reference")
            cells.append(cell)
            trials[len(cells)] = ("right", ex, "reference")
            continue
        cells.append(cell)
    # indices were recorded one past the cell (len after append): shift them onto the cell itself
    nb.cells = cells
    return nb, {i - 1: v for i, v in trials.items()}
