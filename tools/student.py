"""Student editions of the chapter notebooks: ``make student``.

    python tools/student.py [NOTEBOOK_OR_FOLDER ...] [--out build/student]

What the student edition changes, cell by cell:

- **Instructor notes are dropped**: every cell marked ``metadata.glfx.instructor_note = true`` (and every cell
  whose ``slideshow.slide_type`` is ``notes``, the decks' speaker notes). ``tools/slides.py`` keeps them.
- **Solution cells** (tagged ``solution``) lose their answer. The answer is the region between the lines
  ``### BEGIN SOLUTION`` and ``### END SOLUTION`` (nbgrader's markers); it becomes ``# YOUR CODE HERE`` and
  ``raise NotImplementedError()`` at the same indentation, exactly what ``nbgrader generate_assignment`` writes
  (with tools/nbgrader_config.py). In the French edition (a notebook whose language cell sets "fr") the comment
  is ``# VOTRE CODE ICI``.
  Everything outside the markers is a *given* and stays: data the student needs, a function's signature and
  docstring, ``answer = ...`` placeholders that the check cell recognises as "not answered yet".
  A solution cell without markers (older notebooks) falls back to :func:`stub`, which keeps signatures and
  docstrings and removes every statement.
- **Check cells** (tagged ``check``) stay as they are: they fail until the student writes the answer.
- Outputs are cleared and the stub cell is tagged ``exercise`` instead of ``solution``.
"""
from __future__ import annotations

import argparse
import ast
import copy
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BEGIN, END = "### BEGIN SOLUTION", "### END SOLUTION"
# nbgrader's default code stub (ClearSolutions.code_stub["python"]) in each edition's language, so both routes give
# the same student cell (tools/nbgrader_config.py gives nbgrader the French one for the French edition)
CODE_STUBS = {"en": ("# YOUR CODE HERE", "raise NotImplementedError()"),
              "fr": ("# VOTRE CODE ICI", "raise NotImplementedError()")}
CODE_STUB = CODE_STUBS["en"]
MARKS = {"en": "# Exercise: replace every NotImplementedError and every ... below with your answer, then run the "
               "check cell.",
         "fr": "# Exercice : remplacez chaque NotImplementedError et chaque ... ci-dessous par votre réponse, puis "
               "lancez la cellule de vérification."}
MARK = MARKS["en"]
ANSWERS = {"en": ("# your answer", "write your answer here", "set ", ": write the body"),
           "fr": ("# votre réponse", "écrivez votre réponse ici", "donnez une valeur à ", " : écrivez le corps")}


def language(nb) -> str:
    """The notebook's language: "fr" when its language cell (tools/sync_fr.py) sets French, else "en"."""
    for cell in nb.get("cells", []):
        if (cell.get("metadata", {}).get("glfx") or {}).get("language_cell"):
            return "fr" if 'set_language("fr")' in cell.get("source", "") else "en"
    return "en"


def _docstring(node) -> str | None:
    body = getattr(node, "body", [])
    if body and isinstance(body[0], ast.Expr) and isinstance(getattr(body[0], "value", None), ast.Constant) \
            and isinstance(body[0].value.value, str):
        return body[0].value.value
    return None


def _raise(message: str) -> ast.stmt:
    return ast.Raise(exc=ast.Call(func=ast.Name("NotImplementedError", ast.Load()), args=[ast.Constant(message)],
                                  keywords=[]), cause=None)


def _targets(node) -> list:
    out = []
    targets = node.targets if isinstance(node, ast.Assign) else [node.target]
    for t in targets:
        for n in ast.walk(t):
            if isinstance(n, ast.Name) and n.id not in out:
                out.append(n.id)
    return out


def stub(source: str, lang: str = "en") -> str:
    """The student's version of a solution cell: signatures and docstrings kept, every answer removed."""
    mark, (yours, write, set_, body_) = MARKS[lang], ANSWERS[lang]
    try:
        tree = ast.parse(source)
    except SyntaxError:  # IPython magics or a broken cell: keep nothing of it
        return f"{mark}\nraise NotImplementedError({write!r})\n"
    body, names = [], []
    for node in tree.body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            body.append(node)
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            doc = _docstring(node)
            node.body = ([ast.Expr(ast.Constant(doc))] if doc else []) + [_raise(f"{node.name}{body_}")]
            body.append(node)
        elif isinstance(node, ast.ClassDef):
            names.append(node.name)
        elif isinstance(node, (ast.Assign, ast.AnnAssign, ast.AugAssign)):
            names += [n for n in _targets(node) if n not in names]
    lines = [mark]
    if body:
        lines.append(ast.unparse(ast.fix_missing_locations(ast.Module(body=body, type_ignores=[]))))
    for name in names:
        lines.append(f"{name} = ...  {yours}")
    if names or not body:
        lines.append(ast.unparse(_raise(set_ + ", ".join(names) if names else write)))
    return "\n".join(lines) + "\n"


def has_markers(source: str) -> bool:
    """Does the cell mark its answer with ### BEGIN SOLUTION / ### END SOLUTION?"""
    return any(line.strip() == BEGIN for line in source.splitlines())


def clear_solution(source: str, where: str = "cell", lang: str = "en") -> str:
    """The cell with every BEGIN/END SOLUTION region replaced by nbgrader's stub (in the notebook's language); the
    givens around it kept."""
    out, inside, indent = [], False, ""
    for n, line in enumerate(source.splitlines(), 1):
        s = line.strip()
        if s == BEGIN:
            if inside:
                raise ValueError(f"{where}, line {n}: {BEGIN} inside another solution region (close it with {END})")
            inside, indent = True, line[: len(line) - len(line.lstrip())]
            out += [indent + x for x in CODE_STUBS[lang]]
        elif s == END:
            if not inside:
                raise ValueError(f"{where}, line {n}: {END} without a {BEGIN} before it")
            inside = False
        elif not inside:
            out.append(line)
    if inside:
        raise ValueError(f"{where}: {BEGIN} is never closed by {END}")
    return "\n".join(out) + ("\n" if source.endswith("\n") else "")


def tags(cell) -> list:
    """The cell's tags as a list."""
    return list(cell.get("metadata", {}).get("tags") or [])


def is_instructor_note(cell) -> bool:
    """A cell for the instructor only: marked glfx.instructor_note, or a deck speaker note (slide_type notes)."""
    md = cell.get("metadata", {})
    return bool((md.get("glfx") or {}).get("instructor_note")) or \
        (md.get("slideshow") or {}).get("slide_type") == "notes"


def student_edition(nb):
    """A copy of the notebook for students: instructor notes dropped, answers stubbed, checks kept, no outputs."""
    nb = copy.deepcopy(nb)
    lang = language(nb)
    nb.metadata.pop("widgets", None)
    nb.cells = [c for c in nb.cells if not is_instructor_note(c)]
    for i, cell in enumerate(nb.cells):
        if cell.get("cell_type") != "code":
            continue
        cell["outputs"] = []
        cell["execution_count"] = None
        t = tags(cell)
        if "solution" in t:
            src = cell.get("source", "")
            where = f"solution cell {cell.get('id', i)}"
            cell["source"] = clear_solution(src, where, lang) if has_markers(src) else stub(src, lang)
            cell["metadata"]["tags"] = ["exercise" if x == "solution" else x for x in t]
    return nb


def solution_cells(nb) -> list:
    """The code cells tagged solution."""
    return [c for c in nb.cells if c.get("cell_type") == "code" and "solution" in tags(c)]


def build(notebooks, out_dir) -> list:
    """Write the student edition of each notebook into out_dir; returns the paths written."""
    import nbformat

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for path in notebooks:
        path = Path(path)
        nb = nbformat.read(path, as_version=4)
        student = student_edition(nb)
        nbformat.validate(student)
        out = out_dir / path.name
        nbformat.write(student, out)
        written.append(out)
        notes = sum(1 for c in nb.cells if is_instructor_note(c))
        print(f"student: {path.name}: {len(solution_cells(nb))} solution cell(s) stubbed, "
              f"{notes} instructor note(s) dropped -> {out}")
    return written


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="Write student editions (no solutions) of the notebooks.")
    parser.add_argument("notebooks", nargs="*", help="notebooks or folders (default: notebooks/)")
    parser.add_argument("--out", default=str(ROOT / "build" / "student"), help="output folder (default build/student)")
    args = parser.parse_args(argv)
    paths = []
    for arg in args.notebooks or [str(ROOT / "notebooks")]:
        p = Path(arg)
        if p.is_dir():
            paths += sorted(p.glob("*.ipynb"))
        elif p.suffix == ".ipynb" and p.is_file():
            paths.append(p)
        else:
            print(f"student: {arg} is neither a notebook nor a folder of notebooks", file=sys.stderr)
            return 1
    if not paths:
        print("student: no notebooks found", file=sys.stderr)
        return 1
    build(paths, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
