"""tools/sync_fr.py (make sync-fr): how a change to an English chapter reaches the French edition.

Run on notebooks made in a temporary folder (and on copies of the real chapters): a new twin gets every English
cell marked untranslated; after a translation, an English change of code reaches the French cell with its French
strings and comments kept and the new English ones listed, a new English cell is inserted untranslated, a removed
one is dropped, and a changed English text is reported stale with its diff (from git).
"""
import pathlib
import shutil
import subprocess
import sys

import nbformat

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
import sync_fr  # noqa: E402
import test_editions_fr as twins  # noqa: E402

TOOL = [sys.executable, str(ROOT / "tools" / "sync_fr.py")]


def _run(en_dir, fr_dir, *extra):
    return subprocess.run([*TOOL, str(en_dir), str(fr_dir), *extra], capture_output=True, text=True, timeout=120)


def _git(cwd, *args):
    subprocess.run(["git", "-C", str(cwd), "-c", "user.name=t", "-c", "user.email=t@t", *args], check=True,
                   capture_output=True)


def test_a_new_twin_has_the_language_cell_and_every_english_cell_untranslated(tmp_path):
    en = twins._english()
    nbformat.write(en, tmp_path / "01_x.ipynb")
    out = _run(tmp_path, tmp_path / "fr")
    assert out.returncode == 0, out.stderr
    fr = nbformat.read(tmp_path / "fr" / "01_x.ipynb", as_version=4)
    assert [c.id for c in fr.cells] == ["langue", "cell0", "cell1", "cell2"]
    assert fr.cells[2].source == en.cells[1].source
    assert all(c.metadata["glfx"]["untranslated"] for c in fr.cells if c.cell_type == "markdown")
    problems = twins.twin_problems(en, fr, "01_x.ipynb")
    assert sum("not translated yet" in p for p in problems) == 2, problems
    assert "untranslated: cell0, cell2" in out.stdout


def _translated_repo(tmp_path, git=True):
    en = twins._english()
    nbformat.write(en, tmp_path / "01_x.ipynb")
    (tmp_path / "fr").mkdir()
    nbformat.write(twins._translated(en), tmp_path / "fr" / "01_x.ipynb")
    if git:
        _git(tmp_path, "init", "-q")
        _git(tmp_path, "add", "-A")
        _git(tmp_path, "commit", "-qm", "translated")
    return en


def test_english_changes_reach_the_twin(tmp_path):
    en = _translated_repo(tmp_path)
    assert _run(tmp_path, tmp_path / "fr", "--check").returncode == 0
    en.cells[1].source = twins.EN_CODE.replace("'exp'", "'exp2'") + "\nprint('and the code changed')"
    en.cells[0].source = en.cells[0].source.replace("the eye", "the camera")
    new = nbformat.v4.new_markdown_cell("A new paragraph.")
    new.id = "added1"
    en.cells.insert(2, new)
    del en.cells[3]                                           # cell2 leaves the English edition
    nbformat.write(en, tmp_path / "01_x.ipynb")
    assert _run(tmp_path, tmp_path / "fr", "--check").returncode == 1
    out = _run(tmp_path, tmp_path / "fr")
    fr = nbformat.read(tmp_path / "fr" / "01_x.ipynb", as_version=4)
    assert [c.id for c in fr.cells] == ["langue", "cell0", "cell1", "added1"], out.stdout
    # the code changed: the French comment and string stay, the new English string comes in English, listed
    assert fr.cells[2].source == twins.FR_CODE.replace("'exp'", "'exp2'") + "\nprint('and the code changed')"
    assert "English left in code cell cell1" in out.stdout and "'and the code changed'" in out.stdout, out.stdout
    assert fr.cells[3].metadata["glfx"]["untranslated"] and fr.cells[3].source == "A new paragraph."
    assert fr.cells[1].source.startswith("# Brouillard")           # the French text stays until re-translated
    assert "dropped: cell2" in out.stdout and "added: added1" in out.stdout
    assert "stale translation of cell cell0" in out.stdout
    assert "-The fog colour is mixed with the fragment colour, and the factor depends on the distance to the eye." \
           in out.stdout and "+" in out.stdout, out.stdout        # the English diff, from git history
    problems = twins.twin_problems(en, fr, "01_x.ipynb")
    assert any("cell cell0: stale translation" in p for p in problems), problems
    assert any("cell added1: not translated yet" in p for p in problems), problems
    assert any("cell cell1 line 4: English left" in p and "and the code changed" in p for p in problems), problems
    assert not any("code differs" in p or "stale code cell" in p for p in problems), problems
    # the translator writes the French in place: the twin is whole again, without a stamp to set by hand
    fr.cells[2].source = fr.cells[2].source.replace("'and the code changed'", "'et le code a changé'")
    nbformat.write(fr, tmp_path / "fr" / "01_x.ipynb")
    problems = twins.twin_problems(en, fr, "01_x.ipynb")
    assert not any("cell1" in p for p in problems), problems


def test_an_english_change_synced_twice_before_a_commit_keeps_the_french(tmp_path):
    en = _translated_repo(tmp_path)
    for k, value in enumerate(("'exp2'", "'linear'")):          # two edits, each synced, nothing committed
        en.cells[1].source = twins.EN_CODE.replace("'exp'", value)
        nbformat.write(en, tmp_path / "01_x.ipynb")
        out = _run(tmp_path, tmp_path / "fr")
        fr = nbformat.read(tmp_path / "fr" / "01_x.ipynb", as_version=4)
        assert fr.cells[2].source == twins.FR_CODE.replace("'exp'", value), (k, out.stdout)
        assert "English left" not in out.stdout and "stale" not in out.stdout, out.stdout


def test_without_the_translated_english_the_french_is_carried_by_place_and_stays_stale(tmp_path):
    en = _translated_repo(tmp_path, git=False)                  # no git: the English the French follows is unknown
    en.cells[1].source = twins.EN_CODE.replace("at distance 1:", "one unit away:")
    nbformat.write(en, tmp_path / "01_x.ipynb")
    out = _run(tmp_path, tmp_path / "fr")
    fr = nbformat.read(tmp_path / "fr" / "01_x.ipynb", as_version=4)
    assert fr.cells[2].source == twins.FR_CODE, out.stdout        # the French kept by place...
    assert "stale code cell cell1" in out.stdout and "facteur de brouillard" in out.stdout, out.stdout
    problems = twins.twin_problems(en, fr, "01_x.ipynb")          # ...and the cell stale until checked
    assert any("cell cell1: stale code cell" in p for p in problems), problems


def test_on_the_real_chapters_the_sync_keeps_code_and_metadata(tmp_path):
    for p in sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb")):
        shutil.copy(p, tmp_path / p.name)
    assert _run(tmp_path, tmp_path / "fr").returncode == 0
    for p in sorted(tmp_path.glob("*.ipynb")):
        en, fr = nbformat.read(p, as_version=4), nbformat.read(tmp_path / "fr" / p.name, as_version=4)
        problems = twins.twin_problems(en, fr, p.name)
        markdown = sum(c.cell_type == "markdown" for c in en.cells)
        assert sum("not translated yet" in x for x in problems) == markdown, p.name
        assert not [x for x in problems if "code differs" in x or "metadata differ" in x or "cells differ" in x
                    or "language cell" in x], problems
    again = _run(tmp_path, tmp_path / "fr")                          # a second sync changes nothing
    assert not [line for line in again.stdout.splitlines() if line.endswith(": updated")], again.stdout


def test_the_stamp_is_sha1_of_the_english_text():
    # sha1(b"abc") is FIPS 180's first test vector: a9993e364706816aba3e25717850c26c9cd0d89d
    assert sync_fr.en_sha("abc") == "a9993e364706"
