"""Brings the French edition (notebooks/fr/) up to the English one (make sync-fr), cell by cell id.

    python tools/sync_fr.py notebooks notebooks/fr           sync every chapter, list what needs a translator
    python tools/sync_fr.py notebooks notebooks/fr --check   change nothing; exit 1 when a twin is out of step

For each English notebook, its French twin becomes: the language cell (``glfx.set_language("fr")``), then every
English cell in the English order, with the English cell's id, type and metadata. Code cells are copied from the
English edition (code is the same in both editions). A markdown cell keeps its French text and its stamp
``metadata.glfx.en_sha`` (the hash of the English text it translates); an English cell the twin does not have yet
is inserted in English, marked ``metadata.glfx.untranslated``; French cells whose id left the English edition are
dropped. Stale translations (the English text changed since: ``en_sha`` differs) are listed with the English diff
(from git history where the translated version can be found). tests/test_editions_fr.py fails until every inserted
cell is translated and every stale one re-stamped.
"""
import argparse
import copy
import difflib
import hashlib
import json
import pathlib
import subprocess
import sys

import nbformat

LANGUAGE_CELL_ID = "langue"
LANGUAGE_SOURCE = 'import glfx\nglfx.set_language("fr")'
LANGUAGE_METADATA = {"glfx": {"language_cell": True}}


def en_sha(source: str) -> str:
    """The stamp of an English markdown text: sha1 of its UTF-8 bytes, 12 hex digits."""
    return hashlib.sha1(source.encode("utf-8")).hexdigest()[:12]


def language_cell():
    """The French edition's first cell: the library's messages in French."""
    cell = nbformat.v4.new_code_cell(LANGUAGE_SOURCE, metadata=copy.deepcopy(LANGUAGE_METADATA))
    cell.id = LANGUAGE_CELL_ID
    return cell


def _english_copy(cell, untranslated: bool):
    new = copy.deepcopy(cell)
    if new.cell_type == "code":
        new.outputs, new.execution_count = [], None
    if untranslated:
        new.metadata.setdefault("glfx", {})["untranslated"] = True
    return new


def _french_markdown(fr, en):
    """The French cell kept with the English cell's metadata (its own en_sha / untranslated marks kept)."""
    new = copy.deepcopy(en)
    new.source = fr.source
    mine = {k: v for k, v in fr.metadata.get("glfx", {}).items() if k in ("en_sha", "untranslated")}
    if mine:
        new.metadata.setdefault("glfx", {}).update(mine)
    if "attachments" in fr:
        new.attachments = copy.deepcopy(fr.attachments)
    return new


def sync(en_nb, fr_nb=None) -> tuple:
    """(the French twin brought up to the English notebook, report {added, dropped, stale, untranslated})."""
    old = {c.id: c for c in (fr_nb.cells if fr_nb is not None else []) if c.id != LANGUAGE_CELL_ID}
    cells, report = [language_cell()], {"added": [], "dropped": [], "stale": [], "untranslated": []}
    for en in en_nb.cells:
        fr = old.pop(en.id, None)
        if fr is None or fr.cell_type != en.cell_type:
            cells.append(_english_copy(en, untranslated=en.cell_type == "markdown"))
            report["added"].append(en.id)
        elif en.cell_type == "markdown":
            cells.append(_french_markdown(fr, en))
        else:
            cells.append(_english_copy(en, untranslated=False))
        last = cells[-1]
        if last.cell_type == "markdown":
            meta = last.metadata.get("glfx", {})
            if meta.get("untranslated"):
                report["untranslated"].append(en.id)
            elif meta.get("en_sha") != en_sha(en.source):
                report["stale"].append(en.id)
    report["dropped"] = sorted(old)
    twin = copy.deepcopy(fr_nb) if fr_nb is not None else nbformat.v4.new_notebook(metadata=en_nb.metadata)
    twin.cells = cells
    twin.metadata = copy.deepcopy(en_nb.metadata)
    twin.nbformat, twin.nbformat_minor = en_nb.nbformat, en_nb.nbformat_minor
    return twin, report


def translated_english(path: pathlib.Path, cell_id: str, sha: str, limit: int = 200) -> str | None:
    """The English text of a cell as it was when translated (git history of the English notebook), or None."""
    try:
        top = subprocess.run(["git", "-C", str(path.parent), "rev-parse", "--show-toplevel"], capture_output=True,
                             text=True, check=True).stdout.strip()
        rel = path.resolve().relative_to(pathlib.Path(top).resolve()).as_posix()
        commits = subprocess.run(["git", "-C", top, "log", f"-{limit}", "--format=%H", "--", rel],
                                 capture_output=True, text=True, check=True).stdout.split()
    except (subprocess.CalledProcessError, OSError, ValueError):
        return None
    for commit in commits:
        shown = subprocess.run(["git", "-C", top, "show", f"{commit}:{rel}"], capture_output=True, text=True)
        try:
            cells = json.loads(shown.stdout)["cells"] if shown.returncode == 0 else []
        except ValueError:
            continue
        for c in cells:
            text = "".join(c.get("source", ""))
            if c.get("id") == cell_id and en_sha(text) == sha:
                return text
    return None


def stale_diff(en_path: pathlib.Path, en_cell, fr_cell) -> str:
    """What changed in the English text since the French one was written (a unified diff), or the new text."""
    before = translated_english(en_path, en_cell.id, fr_cell.metadata.get("glfx", {}).get("en_sha", ""))
    if before is None:
        return "  (the translated English version is not in git history; the English text now:)\n" + "".join(
            "  | " + line for line in en_cell.source.splitlines(keepends=True))
    return "".join(difflib.unified_diff(before.splitlines(keepends=True), en_cell.source.splitlines(keepends=True),
                                        "English when translated", "English now", n=1))


def _describe(name, report, en_nb, twin, en_path) -> list:
    lines = []
    for key in ("added", "dropped", "untranslated"):
        if report[key]:
            lines.append(f"{name}: {key}: {', '.join(report[key])}")
    by_id = {c.id: c for c in twin.cells}
    for cell in en_nb.cells:
        if cell.id in report["stale"]:
            lines.append(f"{name}: stale translation of cell {cell.id} (update the French, then set "
                         f"metadata.glfx.en_sha to {en_sha(cell.source)}):\n{stale_diff(en_path, cell, by_id[cell.id])}")
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("english", type=pathlib.Path, help="the English notebooks' folder (notebooks)")
    ap.add_argument("french", type=pathlib.Path, help="the French twins' folder (notebooks/fr)")
    ap.add_argument("--check", action="store_true", help="write nothing; exit 1 if a twin needs syncing")
    args = ap.parse_args(argv)
    out_of_step = False
    for en_path in sorted(args.english.glob("*.ipynb")):
        fr_path = args.french / en_path.name
        en_nb = nbformat.read(en_path, as_version=4)
        fr_nb = nbformat.read(fr_path, as_version=4) if fr_path.exists() else None
        twin, report = sync(en_nb, fr_nb)
        changed = fr_nb is None or nbformat.writes(twin) != nbformat.writes(fr_nb)
        for line in _describe(en_path.name, report, en_nb, twin, en_path):
            print(line)
        out_of_step |= changed or bool(report["stale"] or report["untranslated"])
        if changed and not args.check:
            fr_path.parent.mkdir(parents=True, exist_ok=True)
            nbformat.write(twin, fr_path)
            print(f"{fr_path}: {'written' if fr_nb is None else 'updated'}")
    return 1 if (args.check and out_of_step) else 0


if __name__ == "__main__":
    sys.exit(main())
