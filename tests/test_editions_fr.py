"""The French edition is the English one in French (issue 17 point 1, issue 26 point 5): same cells, same code,
prose, strings and comments in French.

Every notebooks/NN_*.ipynb has a twin notebooks/fr/NN_*.ipynb: the language cell first, then the same cells in the
same order (ids, types, metadata and tags; the French cells add metadata.glfx.en_sha), each French cell stamped
with the hash of the English text it translates (a changed English cell makes its translation stale: run
`make sync-fr`). Code cells have the same code: the two editions' cells, compared with comments, docstrings and
string literals removed (tools/codecells.py, tokenize), are identical; and the French cell has no English left
of its twin's comments, docstrings and shown strings. Prose is French (French stop words far more frequent than
English ones). A missing twin fails: the French edition is part of the course.
"""
import copy
import pathlib
import re
import sys

import nbformat
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
import codecells  # noqa: E402
import sync_fr  # noqa: E402

EN_DIR = ROOT / "notebooks"
FR_DIR = EN_DIR / "fr"
CHAPTERS = sorted(p.name for p in EN_DIR.glob("[0-9][0-9]_*.ipynb"))

# words frequent in prose of one language and rare in the other (no "a", "on", "son", "pour"...: both languages)
FR_WORDS = set("le la les un une des du de et est sont dans que qui sur au aux avec ce cette ces par pas ne se "
               "il elle nous vous leur leurs où mais donc comme être fait quand sans sous entre chaque puis "
               "aussi très tout tous même lorsque ainsi dont".split())
EN_WORDS = set("the of and is are to in that this with for it be by as from which not what when you can each "
               "then its into only has have will would there their these those".split())
GLOSSARY_ID = "glossary"       # the glossary cell pairs both languages: left out of the per-cell check
MIN_RATIO = 4                  # French stop words per English one, over a notebook's prose


def _words(text: str):
    text = re.sub(r"`[^`]*`|\$[^$]*\$|https?://\S+|<[^>]+>", " ", text)      # code, maths, links, tags
    text = re.sub(r"```.*?```", " ", text, flags=re.S)
    return re.findall(r"[a-zàâçéèêëîïôûùüÿœæ]+", text.lower())


def stop_words(text: str) -> tuple:
    """(French stop words, English stop words) in a markdown text, code and maths left out."""
    words = _words(text)
    return sum(w in FR_WORDS for w in words), sum(w in EN_WORDS for w in words)


def _without_stamp(metadata) -> dict:
    meta = copy.deepcopy(dict(metadata))
    glfx = dict(meta.get("glfx", {}))
    glfx.pop("en_sha", None)
    glfx.pop("untranslated", None)       # reported on its own ("not translated yet")
    if glfx:
        meta["glfx"] = glfx
    else:
        meta.pop("glfx", None)
    return meta


def _language_cell_problems(fr_nb, name) -> list:
    first = fr_nb.cells[0] if fr_nb.cells else None
    if (first is None or first.cell_type != "code" or first.get("id") != sync_fr.LANGUAGE_CELL_ID
            or first.source != sync_fr.LANGUAGE_SOURCE or dict(first.metadata) != sync_fr.LANGUAGE_METADATA):
        return [f"fr/{name}: the first cell must be the language cell: code, id {sync_fr.LANGUAGE_CELL_ID!r}, "
                f"metadata {sync_fr.LANGUAGE_METADATA}, source {sync_fr.LANGUAGE_SOURCE!r}"]
    return []


def _cell_problems(en, fr, where) -> list:
    if (fr.get("id"), fr.cell_type) != (en.get("id"), en.cell_type):
        return [f"{where}: expected {en.cell_type} cell {en.get('id')!r}, found {fr.cell_type} cell "
                f"{fr.get('id')!r} (run make sync-fr)"]
    found = []
    if _without_stamp(fr.metadata) != _without_stamp(en.metadata):
        found.append(f"{where}: metadata differ from the English cell's (run make sync-fr)")
    if en.cell_type == "code":
        if codecells.skeleton(fr.source) != codecells.skeleton(en.source):
            found.append(f"{where}: the code differs from the English edition's (comments, docstrings and strings "
                         f"aside; run make sync-fr)")
        elif fr.metadata.get("glfx", {}).get("en_sha") != sync_fr.en_sha(en.source):
            found.append(f"{where}: stale code cell, the English cell changed since its French was written (run "
                         f"make sync-fr: it carries the French strings and comments over and lists the new ones)")
        for line, what in codecells.english_left(en.source, fr.source):
            found.append(f"{where} line {line}: English left in the French code ({what}): write its French")
    if en.cell_type == "markdown":
        meta = fr.metadata.get("glfx", {})
        if meta.get("untranslated") or "en_sha" not in meta:
            found.append(f"{where}: not translated yet (translate it, then stamp metadata.glfx.en_sha)")
        elif meta["en_sha"] != sync_fr.en_sha(en.source):
            found.append(f"{where}: stale translation, the English text changed since (run make sync-fr: it shows "
                         f"the English diff; then re-stamp en_sha = {sync_fr.en_sha(en.source)})")
        else:
            fr_n, en_n = stop_words(fr.source)
            if en.get("id") != GLOSSARY_ID and en_n >= 4 and fr_n < en_n:
                found.append(f"{where}: reads as English ({fr_n} French, {en_n} English stop words)")
    return found


def twin_problems(en_nb, fr_nb, name: str) -> list:
    """What keeps fr_nb from being the French twin of en_nb (empty: none)."""
    found = _language_cell_problems(fr_nb, name)
    fr_cells = fr_nb.cells[1:] if not found else fr_nb.cells
    if [c.get("id") for c in fr_cells] != [c.get("id") for c in en_nb.cells]:
        en_ids, fr_ids = [c.get("id") for c in en_nb.cells], [c.get("id") for c in fr_cells]
        found.append(f"fr/{name}: the cells differ from the English ones: missing {sorted(set(en_ids) - set(fr_ids))}, "
                     f"extra {sorted(set(fr_ids) - set(en_ids))}, or the order (run make sync-fr)")
    for en, fr in zip(en_nb.cells, fr_cells):
        found += _cell_problems(en, fr, f"fr/{name} cell {en.get('id')}")
    prose = "\n".join(c.source for c in fr_cells if c.cell_type == "markdown" and c.get("id") != GLOSSARY_ID)
    fr_n, en_n = stop_words(prose)
    if fr_n < MIN_RATIO * max(en_n, 1) or fr_n < 20:
        found.append(f"fr/{name}: the prose is not French enough: {fr_n} French stop words, {en_n} English ones "
                     f"(expected at least {MIN_RATIO} French ones per English one)")
    return found


@pytest.mark.parametrize("name", CHAPTERS)
def test_every_chapter_has_a_french_twin(name):
    fr_path = FR_DIR / name
    assert fr_path.exists(), (f"notebooks/fr/{name} is missing: every chapter has a French twin "
                              f"(make sync-fr creates it with the English cells marked untranslated)")
    problems = twin_problems(nbformat.read(EN_DIR / name, as_version=4), nbformat.read(fr_path, as_version=4), name)
    assert not problems, "\n".join(problems)


def test_no_french_notebook_without_an_english_one():
    orphans = sorted(p.name for p in FR_DIR.glob("*.ipynb") if not (EN_DIR / p.name).exists())
    assert not orphans, f"French notebooks without an English original: {orphans}"


# ---- the checks above on notebooks made here (a temp copy, never committed): each can fail -------------------
EN_TEXT = "The fog colour is mixed with the fragment colour, and the factor depends on the distance to the eye."
FR_TEXT = "La couleur du brouillard est mélangée à celle du fragment, et le facteur dépend de la distance à l'œil."
EN_CODE = "import glfx\n# the fog factor one unit away\nprint('fog factor at distance 1:', glfx.fog.fog_factor(1.0, 'exp'))"
FR_CODE = ("import glfx\n# le facteur de brouillard à une unité de l'œil\n"
           "print('facteur de brouillard à la distance 1 :', glfx.fog.fog_factor(1.0, 'exp'))")


def _english():
    nb = nbformat.v4.new_notebook()
    cells = [nbformat.v4.new_markdown_cell("# Fog\n\n" + EN_TEXT * 3, metadata={"slideshow": {"slide_type": "slide"}}),
             nbformat.v4.new_code_cell(EN_CODE, metadata={"tags": ["a"]}),
             nbformat.v4.new_markdown_cell(EN_TEXT, metadata={"glfx": {"instructor_note": True}})]
    for i, c in enumerate(cells):
        c.id = f"cell{i}"
    nb.cells = cells
    return nb


def _translated(en_nb):
    twin, _ = sync_fr.sync(en_nb)
    for fr, en in zip(twin.cells[1:], en_nb.cells):
        if fr.cell_type == "code":
            fr.source = FR_CODE
        if fr.cell_type == "markdown":
            fr.source = "# Brouillard\n\n" + FR_TEXT * 3 if en.id == "cell0" else FR_TEXT
            fr.metadata["glfx"].pop("untranslated")
            fr.metadata["glfx"]["en_sha"] = sync_fr.en_sha(en.source)
    return twin


def test_a_good_twin_passes():
    en = _english()
    assert twin_problems(en, _translated(en), "x.ipynb") == []


@pytest.mark.parametrize("spoil, expected", [
    (lambda en, fr: fr.cells.pop(0), "language cell"),
    (lambda en, fr: fr.cells.pop(2), "missing ['cell1']"),
    (lambda en, fr: setattr(fr.cells[2], "source", "print(1)"), "code differs"),
    (lambda en, fr: setattr(fr.cells[2], "source", FR_CODE.replace("1.0, 'exp'", "2.0, 'exp'")), "code differs"),
    (lambda en, fr: setattr(en.cells[1], "source", EN_CODE.replace("'exp'", "'exp2'")), "stale code cell"),
    (lambda en, fr: setattr(fr.cells[2], "source", FR_CODE.replace("le facteur de brouillard à une unité de l'œil",
                                                                   "the fog factor one unit away")),
     "English left"),
    (lambda en, fr: setattr(fr.cells[2], "source", FR_CODE.replace("facteur de brouillard à la distance 1 :",
                                                                   "fog factor at distance 1:")), "English left"),
    (lambda en, fr: setattr(fr.cells[2], "source", FR_CODE.split("\n", 2)[0] + "\n" + FR_CODE.split("\n", 2)[2]),
     "no French for the comment"),
    (lambda en, fr: fr.cells[2].metadata.update(tags=["b"]), "metadata differ"),
    (lambda en, fr: setattr(en.cells[0], "source", en.cells[0].source + " More."), "stale translation"),
    (lambda en, fr: fr.cells[3].metadata["glfx"].update(untranslated=True), "not translated yet"),
    (lambda en, fr: setattr(fr.cells[3], "source", EN_TEXT), "reads as English"),
    (lambda en, fr: [setattr(c, "source", EN_TEXT) for c in fr.cells[1:] if c.cell_type == "markdown"],
     "not French enough"),
])
def test_each_check_can_fail(spoil, expected):
    en = _english()
    fr = _translated(en)
    spoil(en, fr)
    problems = twin_problems(en, fr, "x.ipynb")
    assert any(expected in p for p in problems), problems


def test_a_missing_twin_fails_and_does_not_skip(tmp_path, monkeypatch):
    (tmp_path / "fr").mkdir()
    nbformat.write(_english(), tmp_path / "01_x.ipynb")
    monkeypatch.setattr(sys.modules[__name__], "FR_DIR", tmp_path / "fr")
    with pytest.raises(AssertionError, match="notebooks/fr/01_x.ipynb is missing"):
        test_every_chapter_has_a_french_twin("01_x.ipynb")


@pytest.mark.parametrize("source, prose", [
    ('order = kw.get("order", "back to front")', []),                       # a library value: code in both editions
    ('d.setdefault("colour of the fog", 1)', []),
    ('print(kw.get("order", "back to front"))', []),
    ('ax.set_title("the order of the panes")', ["the order of the panes"]),
    ('f(kw.get("k"), "sorted back to front, read-only depth")', ["sorted back to front, read-only depth"]),
])
def test_a_dict_lookup_s_key_and_default_are_code(source, prose):
    """A string passed to .get / .setdefault / .pop is a key or a value the code compares, not words: the French
    edition keeps it as the English one has it."""
    assert [w.value() for w in codecells.analyse(source).words if w.prose] == prose
