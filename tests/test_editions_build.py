"""Both editions everywhere (issue 17 point 4): make test-notebooks collects notebooks/fr/ (and not a build folder),
make slides builds build/slides/fr/ with French deck words and the French speaker notes, make student builds
build/student/fr/. Run on a small French notebook made here (the real twins come from the translators)."""
import io
import os
import pathlib
import shlex
import subprocess
import sys

import nbformat

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
import slides  # noqa: E402
import student  # noqa: E402
import sync_fr  # noqa: E402

NOTE_FR = "Note pour l'enseignant : insistez sur le facteur de brouillard."


def _french_notebook():
    nb = nbformat.v4.new_notebook()
    cells = [sync_fr.language_cell(),
             nbformat.v4.new_markdown_cell("# 01 · Le brouillard\n\nUn effet qui ne coûte presque rien.",
                                           metadata={"slideshow": {"slide_type": "slide"}}),
             nbformat.v4.new_markdown_cell(NOTE_FR, metadata={"slideshow": {"slide_type": "notes"},
                                                              "glfx": {"instructor_note": True}}),
             nbformat.v4.new_code_cell("answer = 2\n### BEGIN SOLUTION\nanswer = 1\n### END SOLUTION",
                                       metadata={"tags": ["solution"]})]
    for i, c in enumerate(cells[1:]):
        c.id = f"c{i}"
    nb.cells = cells
    return nb


def _make_dry(target: str) -> list:
    out = subprocess.run(["make", "-n", "-s", "-C", str(ROOT), target], capture_output=True, text=True, timeout=60,
                         env=dict(os.environ, LANG="en_US.UTF-8"))
    assert out.returncode == 0, out.stderr
    return out.stdout.splitlines()


def test_test_notebooks_collects_the_french_edition_and_not_a_build_folder(tmp_path):
    line, = [ln for ln in _make_dry("test-notebooks") if "pytest" in ln]
    args = shlex.split(line)
    tree = tmp_path / "notebooks"
    for sub in ("", "fr", "build"):
        (tree / sub).mkdir(parents=True, exist_ok=True)
        nbformat.write(nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("1")]), tree / sub / "01_x.ipynb")
    assert args[-1] == "notebooks", args
    cmd = [sys.executable, *args[1:-1], "--collect-only", "-q", "-c",
           str(ROOT / "pyproject.toml"), "--rootdir", str(tmp_path), str(tree)]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    collected = out.stdout
    assert "notebooks/01_x.ipynb" in collected and "notebooks/fr/01_x.ipynb" in collected, collected + out.stderr
    assert "build/" not in collected, collected


def test_make_slides_and_student_build_the_french_edition():
    slides_lines, student_lines = _make_dry("slides"), _make_dry("student")
    fr = list((ROOT / "notebooks" / "fr").glob("*.ipynb"))
    if fr:
        assert any("notebooks/fr --out build/slides/fr" in ln for ln in slides_lines), slides_lines
        assert any("notebooks/fr --out build/student/fr" in ln for ln in student_lines), student_lines
    else:   # before the translations are merged, make says so instead of failing on a missing folder
        assert any("French edition is not built" in ln for ln in slides_lines + student_lines)


def test_a_french_deck_has_french_words_and_notes_and_hides_the_language_cell(tmp_path):
    src = tmp_path / "fr"
    src.mkdir()
    nbformat.write(_french_notebook(), src / "01_brouillard.ipynb")
    out = tmp_path / "slides" / "fr"
    deck, = slides.build([src / "01_brouillard.ipynb"], out, run=False, stream=io.StringIO())
    assert deck["lang"] == "fr"
    html = (out / "01_brouillard.html").read_text()
    assert 'document.documentElement.lang = "fr"' in html
    assert "Notes sur la diapositive (mode présentateur : make present)" in html
    assert "Notes on the slide" not in html
    assert NOTE_FR.replace("'", "&#39;") in html or NOTE_FR in html       # the French speaker note
    assert "set_language" not in html                                        # the language cell is no slide
    index = (out / "index.html").read_text()
    assert '<html lang="fr">' in index and "diapositives" in index and "English slide decks" in index
    for english in ("slide decks</h1>", "Speaker view", "flipbooks,"):
        assert english not in index, english


def test_an_english_deck_keeps_english_words(tmp_path):
    nb = _french_notebook()
    nb.cells = nb.cells[1:2]
    nbformat.write(nb, tmp_path / "01_x.ipynb")
    deck, = slides.build([tmp_path / "01_x.ipynb"], tmp_path / "out", run=False, stream=io.StringIO())
    assert deck["lang"] == "en"
    assert "Notes on the slide (speaker view: make present)" in (tmp_path / "out" / "01_x.html").read_text()
    assert "Version française" not in (tmp_path / "out" / "index.html").read_text()   # no fr/ built beside it


def test_the_french_student_edition_keeps_the_language_cell_and_drops_the_notes(tmp_path):
    src = tmp_path / "fr"
    src.mkdir()
    nbformat.write(_french_notebook(), src / "01_brouillard.ipynb")
    assert student.main([str(src), "--out", str(tmp_path / "student" / "fr")]) == 0
    nb = nbformat.read(tmp_path / "student" / "fr" / "01_brouillard.ipynb", as_version=4)
    assert nb.cells[0].source == sync_fr.LANGUAGE_SOURCE
    assert not any(NOTE_FR in c.source for c in nb.cells)
    assert not any("answer = 1" in c.source for c in nb.cells)
