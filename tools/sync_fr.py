"""Brings the French edition (notebooks/fr/) up to the English one (make sync-fr), cell by cell id.

    python tools/sync_fr.py notebooks notebooks/fr           sync every chapter, list what needs a translator
    python tools/sync_fr.py notebooks notebooks/fr --check   change nothing; exit 1 when a twin is out of step

For each English notebook, its French twin becomes: the language cell (``glfx.set_language("fr")``), then every
English cell in the English order, with the English cell's id, type and metadata. Each French cell carries the
stamp ``metadata.glfx.en_sha``, the hash of the English text it translates.

- A markdown cell keeps its French text and stamp. An English cell the twin does not have yet is inserted in
  English, marked ``metadata.glfx.untranslated``; French cells whose id left the English edition are dropped.
  Stale translations (the English text changed since: ``en_sha`` differs) are listed with the English diff (from
  git history where the translated version can be found).
- A code cell has the English cell's code with its own French strings, comments and docstrings
  (tools/codecells.py). When the English cell changed since the French was written, the French cell is made
  again from the new English code: every string literal and comment the English cell still has as it was gets
  its French back (the English text the French translates comes from git history, by the stamp), and a new or
  changed one comes in English, listed ("English left") until a translator writes its French in place. When
  that English text cannot be found, the French words are carried over by place, listed for checking, and the
  cell stays stale until its stamp is set by hand.

tests/test_editions_fr.py fails until every inserted cell is translated, every stale one re-stamped and no code
cell has English left.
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

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import codecells  # noqa: E402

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


def _stamp(cell, sha):
    cell.metadata.setdefault("glfx", {})["en_sha"] = sha
    return cell


def _french_code(fr, en, english_at, report):
    """The French twin of an English code cell: the French source kept, or made again from the changed English."""
    new, sha = _english_copy(en, untranslated=False), en_sha(en.source)
    stamp = fr.metadata.get("glfx", {}).get("en_sha") if fr is not None else None
    if fr is None or stamp == sha or (stamp is None and fr.source == en.source):
        new.source = fr.source if fr is not None else en.source
        return _stamp(new, sha)
    before = english_at(en.id, stamp) if stamp else None
    carried = codecells.carry(before, fr.source, en.source)
    if carried is None:                       # no Python (a broken cell): the English code, every word listed
        new.source = en.source
        return _stamp(new, sha)
    new.source = carried.source
    if before is not None:
        return _stamp(new, sha)
    report["stale"].append(en.id)            # carried by place: a translator checks, then stamps
    report["check"][en.id] = [(w, text) for w, text in carried.kept if w.prose]
    if stamp:
        _stamp(new, stamp)
    return new


def sync(en_nb, fr_nb=None, english_at=None) -> tuple:
    """(the French twin brought up to the English notebook, report {added, dropped, stale, untranslated, left,
    check}). english_at(cell_id, en_sha) gives the English text a French cell translates (None: not known)."""
    english_at = english_at or (lambda cell_id, sha: None)
    old = {c.id: c for c in (fr_nb.cells if fr_nb is not None else []) if c.id != LANGUAGE_CELL_ID}
    cells = [language_cell()]
    report = {"added": [], "dropped": [], "stale": [], "untranslated": [], "left": {}, "check": {}}
    for en in en_nb.cells:
        fr = old.pop(en.id, None)
        if fr is not None and fr.cell_type != en.cell_type:
            fr = None
        if fr is None:
            report["added"].append(en.id)
        if en.cell_type == "code":
            cells.append(_french_code(fr, en, english_at, report))
            left = codecells.english_left(en.source, cells[-1].source)
            if left:
                report["left"][en.id] = left
            continue
        if fr is None:
            cells.append(_english_copy(en, untranslated=en.cell_type == "markdown"))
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


class EnglishHistory:
    """The English texts French cells were translated from, by (cell id, en_sha): the sync's own record of the
    English it has seen (build/sync-fr/english.json beside the repository, so an uncommitted change twice synced
    is still known), then git history of the English notebook, read one commit at a time as far as needed."""

    def __init__(self, path: pathlib.Path, limit: int = 200):
        self.path, self.limit = pathlib.Path(path), limit
        self.found, self._commits, self._top, self._rel = {}, None, None, None
        self.record = self._record_path()
        self.seen = {}
        if self.record is not None and self.record.exists():
            try:
                self.seen = json.loads(self.record.read_text(encoding="utf-8"))
            except ValueError:
                self.seen = {}

    def _git(self):
        if self._commits is None:
            self._commits = []
            try:
                top = subprocess.run(["git", "-C", str(self.path.parent), "rev-parse", "--show-toplevel"],
                                     capture_output=True, text=True, check=True).stdout.strip()
                self._top = top
                self._rel = self.path.resolve().relative_to(pathlib.Path(top).resolve()).as_posix()
                self._commits = subprocess.run(["git", "-C", top, "log", f"-{self.limit}", "--format=%H", "--",
                                                self._rel], capture_output=True, text=True,
                                               check=True).stdout.split()
            except (subprocess.CalledProcessError, OSError, ValueError):
                self._commits = []
        return self._commits

    def _record_path(self):
        try:
            top = subprocess.run(["git", "-C", str(self.path.parent), "rev-parse", "--show-toplevel"],
                                 capture_output=True, text=True, check=True).stdout.strip()
        except (subprocess.CalledProcessError, OSError):
            return None
        return pathlib.Path(top) / "build" / "sync-fr" / "english.json"

    def text(self, cell_id: str, sha: str) -> str | None:
        """The English text whose stamp is sha (cell cell_id), or None when neither record nor history has it."""
        if sha in self.seen:
            return self.seen[sha]
        if (cell_id, sha) in self.found:
            return self.found[(cell_id, sha)]
        commits = self._git()
        while commits:
            commit = commits.pop(0)
            shown = subprocess.run(["git", "-C", self._top, "show", f"{commit}:{self._rel}"], capture_output=True,
                                   text=True)
            try:
                cells = json.loads(shown.stdout)["cells"] if shown.returncode == 0 else []
            except ValueError:
                continue
            for c in cells:
                text = "".join(c.get("source", ""))
                self.found.setdefault((c.get("id"), en_sha(text)), text)
            if (cell_id, sha) in self.found:
                return self.found[(cell_id, sha)]
        return None

    def remember(self, notebook) -> None:
        """Records the English texts of a notebook (what the French stamps now refer to)."""
        if self.record is None:
            return
        for c in notebook.cells:
            self.seen[en_sha(c.source)] = c.source
        self.record.parent.mkdir(parents=True, exist_ok=True)
        self.record.write_text(json.dumps(self.seen, ensure_ascii=False, sort_keys=True), encoding="utf-8")


def stale_diff(history: EnglishHistory, en_cell, fr_cell) -> str:
    """What changed in the English text since the French one was written (a unified diff), or the new text."""
    before = history.text(en_cell.id, fr_cell.metadata.get("glfx", {}).get("en_sha", ""))
    if before is None:
        return "  (the translated English version is not in git history; the English text now:)\n" + "".join(
            "  | " + line for line in en_cell.source.splitlines(keepends=True))
    return "".join(difflib.unified_diff(before.splitlines(keepends=True), en_cell.source.splitlines(keepends=True),
                                        "English when translated", "English now", n=1))


def _describe(name, report, en_nb, twin, history) -> list:
    lines = []
    for key in ("added", "dropped", "untranslated"):
        if report[key]:
            lines.append(f"{name}: {key}: {', '.join(report[key])}")
    by_id = {c.id: c for c in twin.cells}
    for cell in en_nb.cells:
        if cell.id in report["check"]:
            pairs = "".join(f"\n  line {w.line}: {w.text.splitlines()[0][:80]}\n      -> {text.splitlines()[0][:80]}"
                            for w, text in report["check"][cell.id])
            lines.append(f"{name}: stale code cell {cell.id}: the English its French follows is not in git history; "
                         f"the French strings and comments were carried over by place. Check each against the "
                         f"English now, then set metadata.glfx.en_sha to {en_sha(cell.source)}:{pairs}")
        elif cell.id in report["stale"]:
            lines.append(f"{name}: stale translation of cell {cell.id} (update the French, then set "
                         f"metadata.glfx.en_sha to {en_sha(cell.source)}):\n{stale_diff(history, cell, by_id[cell.id])}")
        if cell.id in report["left"]:
            lines.append(f"{name}: English left in code cell {cell.id} (write its French in place, in "
                         f"notebooks/fr/):" + "".join(f"\n  line {line}: {what}"
                                                      for line, what in report["left"][cell.id]))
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
        history = EnglishHistory(en_path)
        twin, report = sync(en_nb, fr_nb, history.text)
        changed = fr_nb is None or nbformat.writes(twin) != nbformat.writes(fr_nb)
        for line in _describe(en_path.name, report, en_nb, twin, history):
            print(line)
        out_of_step |= changed or bool(report["stale"] or report["untranslated"] or report["left"])
        if changed and not args.check:
            fr_path.parent.mkdir(parents=True, exist_ok=True)
            nbformat.write(twin, fr_path)
            print(f"{fr_path}: {'written' if fr_nb is None else 'updated'}")
        if not args.check:
            history.remember(en_nb)
    return 1 if (args.check and out_of_step) else 0


if __name__ == "__main__":
    sys.exit(main())
