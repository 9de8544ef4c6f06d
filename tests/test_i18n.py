"""The message catalogue (issue 17 point 2): every message the library shows comes from glfx.po, in French too.

- a lint (ast) over lib/glfx: no error message, warning, status line or plot label written as a bare literal;
- every message id has a non-empty French translation with the same {placeholders}; glfx.mo matches glfx.po;
- every chapter figure's control labels, option labels and titles are in the catalogue (the viewer translates them);
- set_language("fr") makes a real error French, set_language("en") restores English; GLFX_LANG at import;
- the notebooks call no translation function (no tr(), no catalogue of their own), and the French edition's code
  reads French (its comments, docstrings and shown strings).
"""
import ast
import gettext
import os
import pathlib
import re
import string
import subprocess
import sys

import pytest
from babel.messages.pofile import read_po

import glfx
from glfx import i18n

ROOT = pathlib.Path(__file__).resolve().parents[1]
LIB = pathlib.Path(glfx.__file__).parent
PO = LIB / "locale" / "fr" / "LC_MESSAGES" / "glfx.po"
MO = PO.with_suffix(".mo")
sys.path.insert(0, str(ROOT / "tools"))
import po as po_tool  # noqa: E402  (tools/po.py: the catalogue's refresh, and the course's figure table)

# Chapter modules whose strings a second round wraps (the lead empties this set then; an entry no longer needed fails)
LINT_ALLOWED = set()
# matplotlib / PIL calls whose first string argument a person reads
LABEL_CALLS = {"set_title", "set_xlabel", "set_ylabel", "set_label", "suptitle", "text", "annotate", "legend"}
STATUS_NAMES = {"status", "caption"}      # <widget>.value = "..." on these is a status line


def _words(text: str) -> bool:
    """True when a literal holds words for a person (HTML tags, entities and placeholders removed)."""
    import re
    bare = re.sub(r"<[^>]*>|&#?\w+;|\{[^}]*\}", " ", text)
    return re.search(r"[A-Za-z]{3,}", bare) is not None


def _literal_text(node):
    """The text of a bare literal argument (str constant, f-string, "a" + b, "..." % x), else None."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return node.value
    if isinstance(node, ast.JoinedStr):
        return "".join(v.value for v in node.values if isinstance(v, ast.Constant))
    if isinstance(node, ast.BinOp):
        return (_literal_text(node.left) or "") + (_literal_text(node.right) or "") or None
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "format":
        return _literal_text(node.func.value)
    return None


def untranslated(source: str, filename: str = "<source>") -> list:
    """[(line, text)] of user-facing literals not passed through _() / N_() in a module's source."""
    found = []
    for node in ast.walk(ast.parse(source, filename)):
        args = []
        if isinstance(node, ast.Raise) and isinstance(node.exc, ast.Call):
            args = node.exc.args[:1]
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
            if node.func.attr == "warn" or node.func.attr in LABEL_CALLS:
                args = node.args[:1] if node.func.attr != "text" else node.args[2:3]
        elif isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Attribute) and t.attr == "value" and isinstance(t.value, ast.Attribute)
                and t.value.attr in STATUS_NAMES for t in node.targets):
            args = [node.value]
        for arg in args:
            text = _literal_text(arg)
            if text is not None and _words(text):
                found.append((arg.lineno, text))
    return found


def _module_offences():
    return {str(p.relative_to(LIB).with_suffix("")): untranslated(p.read_text(), str(p)) for p in sorted(LIB.rglob("*.py"))}


def test_no_user_facing_literal_outside_the_catalogue():
    offences = {m: o for m, o in _module_offences().items() if o and m not in LINT_ALLOWED}
    assert not offences, "wrap these in _() (placeholders {name} and .format(), not f-strings):\n" + "\n".join(
        f"  glfx/{m}.py:{line}: {text[:70]!r}" for m, found in offences.items() for line, text in found)


def test_the_lint_allow_list_is_still_needed():
    clean = sorted(m for m, o in _module_offences().items() if m in LINT_ALLOWED and not o)
    assert not clean, f"these chapter modules are wrapped now: remove them from LINT_ALLOWED: {clean}"


@pytest.mark.parametrize("source, expected", [
    ('raise ValueError(f"bad {x}")', 1),
    ('raise ValueError("a bare message")', 1),
    ('warnings.warn("careful, this is wrong")', 1),
    ('ax.set_title("depth buffer")', 1),
    ('self.status.value = f"<b>{msg} (kept)</b>"', 1),
    ('raise ValueError(_("bad {x}").format(x=x))', 0),
    ('raise ValueError(msg)', 0),
    ('self.status.value = f"<span>{kept}</span>"', 0),
])
def test_the_lint_can_fail(source, expected):
    assert len(untranslated(source)) == expected, untranslated(source)


def _shadowing(source: str) -> list:
    """Lines where a function of a module that imports _ binds "_" itself (for _, x in ...: then _() breaks there)."""
    tree = ast.parse(source)
    if not any(isinstance(n, ast.ImportFrom) and any(a.name == "_" for a in n.names) for n in tree.body):
        return []
    found = []
    for fn in ast.walk(tree):
        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            stack = list(ast.iter_child_nodes(fn))
            while stack:
                n = stack.pop()
                if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ListComp, ast.SetComp,
                                  ast.DictComp, ast.GeneratorExp)):
                    continue                                    # their own scope
                if isinstance(n, ast.Name) and n.id == "_" and isinstance(n.ctx, ast.Store):
                    found.append(n.lineno)
                stack.extend(ast.iter_child_nodes(n))
    return found


def test_no_function_rebinds_the_catalogue_function():
    found = {str(p.relative_to(LIB)): _shadowing(p.read_text()) for p in sorted(LIB.rglob("*.py"))}
    found = {k: v for k, v in found.items() if v}
    assert not found, f"these functions bind '_' (the catalogue's _()), use another throwaway name: {found}"
    assert _shadowing("from .i18n import _\ndef f(pairs):\n    for _, x in pairs:\n        pass\n") == [3]


def _catalog():
    with PO.open("rb") as f:
        return read_po(f, locale="fr", domain="glfx")


def _fields(text: str) -> list:
    """The {placeholders} of a message (name, conversion, format spec), sorted."""
    return sorted((name, conv or "", spec or "") for _, name, spec, conv in string.Formatter().parse(text)
                  if name is not None)


def test_every_message_has_a_french_translation_with_the_same_placeholders():
    missing, mismatched = [], []
    for m in _catalog():
        if not m.id:
            continue
        if not m.string or m.fuzzy:
            missing.append(m.id)
        elif _fields(m.id) != _fields(m.string):
            mismatched.append(f"{m.id!r}: {_fields(m.id)} vs {_fields(m.string)}")
    assert not missing, f"{len(missing)} messages without French (translate them in {PO.name}): {missing[:10]}"
    assert not mismatched, "placeholders differ between msgid and msgstr:\n" + "\n".join(mismatched)


def test_the_placeholder_check_can_fail():
    assert _fields("got {v!r} in [{lo}, {hi}]") != _fields("reçu {v} dans [{lo}, {hi}]")
    assert _fields("{a} and {b:g}") == _fields("{b:g} et {a}")


def test_the_catalogue_holds_every_message_of_the_code_and_figures():
    """glfx.po and glfx.mo are what `make po` makes of today's sources (new messages, compiled catalogue)."""
    po_bytes, mo_bytes = po_tool.refreshed()
    assert PO.read_bytes() == po_bytes, "glfx.po is not up to date with the library's messages: run make po"
    assert MO.read_bytes() == mo_bytes, "glfx.mo is not compiled from today's glfx.po: run make po"


def test_every_figure_label_option_and_title_is_translated():
    catalog = {m.id: m.string for m in _catalog() if m.id}
    strings = po_tool.figure_strings()
    assert len(strings) > 100, f"the figure table gave only {len(strings)} strings"
    missing = {text: where for text, where in strings.items() if not catalog.get(text)}
    assert not missing, f"figure texts without French in {PO.name}: {missing}"


def test_the_compiled_catalogue_is_what_gettext_loads():
    t = gettext.translation("glfx", localedir=str(LIB / "locale"), languages=["fr"])
    assert t.gettext("eye and target must differ") == "l'œil et la cible doivent être distincts"


def test_set_language_makes_a_real_error_french_and_english_again(french):
    from glfx import transforms
    with pytest.raises(ValueError, match=r"il faut 0 < near < far ; reçu near=-1, far=10"):
        transforms.perspective(60, 1.0, -1, 10)
    glfx.set_language("en")
    with pytest.raises(ValueError, match=r"need 0 < near < far, got near=-1, far=10"):
        transforms.perspective(60, 1.0, -1, 10)


def test_the_viewer_shows_french_labels_and_titles(french):
    from glfx import fog, viewer
    fig = viewer.Figure(fog.FogFigure(size=(64, 64)), route="image")
    try:
        labels = {w.description for w in fig.controls.values()}
        assert {"coordonnée de brouillard", "brouillard de hauteur : sommet h"} <= labels, labels
        options = dict(fig.controls["distance"].options)
        assert options["distance au plan de l'œil"] == "eye", options          # the label is French, the value stays the code's
        assert "Brouillard" in fig.widget.children[0].value
    finally:
        fig.close()


@pytest.mark.parametrize("bad", ["de", "FR_be", "", None, 1])
def test_set_language_refuses_other_languages_naming_the_valid_ones(bad):
    with pytest.raises(ValueError, match=r"valid languages: en, fr"):
        glfx.set_language(bad)
    assert glfx.language() in i18n.LANGUAGES


@pytest.mark.parametrize("value, language, warns", [("fr", "fr", False), (" FR ", "fr", False),
                                                    ("en", "en", False), ("klingon", "en", True)])
def test_glfx_lang_is_read_at_import(value, language, warns):
    env = dict(os.environ, GLFX_LANG=value)
    code = "import warnings; warnings.simplefilter('always'); import glfx; print(glfx.language())"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == language
    assert ("valid values: en, fr" in out.stderr) is warns, out.stderr


# The notebooks call no translation function: each edition's code cells carry their own language's strings,
# comments and docstrings (tools/codecells.py; tests/test_editions_fr.py holds both editions to the same code).
NOTEBOOKS = ROOT / "notebooks"
EDITIONS = sorted(NOTEBOOKS.glob("*.ipynb")) + sorted((NOTEBOOKS / "fr").glob("*.ipynb"))
sys.path.insert(0, str(ROOT / "tests"))
import codecells  # noqa: E402  (tools/, on the path above)
from test_editions_fr import stop_words  # noqa: E402


def _code_cells(path):
    import json
    for cell in json.loads(path.read_text(encoding="utf-8"))["cells"]:
        if cell["cell_type"] == "code":
            yield cell.get("id"), "".join(cell["source"])


def translation_plumbing(source: str) -> list:
    """[line] where a notebook cell calls tr(), _() or N_(), or imports from glfx.i18n."""
    lines = [n for name in ("tr", "_", "N_") for n in codecells.calls(source, name)]
    lines += [n for n, line in enumerate(source.splitlines(), 1) if re.search(r"\bglfx\.i18n\b|from glfx import.*\bi18n\b",
                                                                            line)]
    return sorted(lines)


def test_no_notebook_calls_a_translation_function():
    found = [f"{p.relative_to(NOTEBOOKS)} cell {cid} line {line}" for p in EDITIONS for cid, src in _code_cells(p)
             for line in translation_plumbing(src)]
    assert len(EDITIONS) >= 14, EDITIONS
    assert not found, ("a notebook's code reads as plain code: write the edition's own words as literals (README, "
                       "'How a change to a chapter reaches both editions'):\n" + "\n".join(found))


def test_the_notebooks_have_no_catalogue_of_their_own():
    assert not sorted(PO.parent.glob("nb_*")), "the notebooks' catalogues are gone: their words live in the notebooks"
    assert not hasattr(i18n, "tr"), "glfx.i18n.tr was the notebooks' name for _(): no notebook needs it"


@pytest.mark.parametrize("source, found", [
    ('print(tr("the floor covers {f:.1%}").format(f=x))', [1]),
    ('%matplotlib inline\nfrom glfx.i18n import _\nprint(_("x"))', [2, 3]),
    ('import glfx\nglfx.set_language("fr")', []),
    ('print("the floor covers {f:.1%}".format(f=x))  # tr() is gone', []),
])
def test_the_plumbing_lint_can_fail(source, found):
    assert translation_plumbing(source) == found


def _french_words(path) -> str:
    """The words a French student reads in a French notebook's code: its comments, docstrings and shown strings."""
    return "\n".join(w.value() for _id, src in _code_cells(path) if (cell := codecells.analyse(src))
                     for w in cell.words if w.prose)


@pytest.mark.parametrize("path", sorted((NOTEBOOKS / "fr").glob("*.ipynb")), ids=lambda p: p.name)
def test_the_french_code_cells_read_as_french(path):
    """Over a French notebook, its code's comments, docstrings and shown strings hold far more French stop words than
    English ones (tests/test_editions_fr.py finds, cell by cell, any left as the English twin has it)."""
    fr_n, en_n = stop_words(_french_words(path))
    assert fr_n >= 20 and fr_n >= 6 * en_n, (f"fr/{path.name}: its code's words read as English: {fr_n} French stop "
                                             f"words, {en_n} English ones")


def test_the_french_words_check_can_fail(tmp_path):
    nb = tmp_path / "x.ipynb"
    english = "# the fog factor is the share of the surface colour that is kept\nprint('the colour of the fog:', c)\n"
    nb.write_text('{"cells": [{"cell_type": "code", "id": "c", "source": %s}]}' % __import__("json").dumps(english * 5))
    fr_n, en_n = stop_words(_french_words(nb))
    assert en_n > fr_n


def test_an_exercise_check_speaks_french(french):
    """A check's failure comes from the library's catalogue: French in the French edition, English again after."""
    import numpy as np
    from glfx import checks

    def towards_the_sun(tip, shadow):                 # exercise 3.1's classic sign error
        ray = np.subtract(tip, shadow)
        return ray / np.linalg.norm(ray)

    with pytest.raises(AssertionError, match=r"my_pixel : encore \.\.\. dans la cellule ci-dessus ; écrivez-y "
                                             r"d'abord votre prédiction"):
        checks.fog.pixel(...)
    with pytest.raises(AssertionError, match=r"ressemble à une erreur de signe \(vers le soleil"):
        checks.shadows.sun_ray(towards_the_sun)
    glfx.set_language("en")
    with pytest.raises(AssertionError, match=r"looks like a sign error \(towards the sun"):
        checks.shadows.sun_ray(towards_the_sun)
