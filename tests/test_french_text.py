"""The French edition speaks one French term per concept, in French typography (issue 26 point 6).

What a French student reads comes from four places: the French notebooks' prose (notebooks/fr/, markdown
cells), the library's messages (glfx.po), the chapters' own messages (nb_<chapter>.po, while they exist) and the
French code cells' string literals and comments (once those hold the French edition's own words). The checks:

- **terminology**: TERMS names each concept once, with the word this course uses and the variants it replaced.
  A rejected variant anywhere fails, naming the place. In a glossary cell only the French and meaning columns
  count (the English column is English). Chapter 00's glossary is where the other names a student will meet
  elsewhere are given (« pochoir » for the stencil, and the rest): it is the one place they may appear.
- **typography**: in the prose, U+00A0 (the non-breaking space) before « : ; ! ? », after « and before »; no
  other kind of space there and no U+202F anywhere in the prose. In the catalogues, an ordinary space before
  « : ; ! ? » and inside guillemets: what the printed outputs show, monospaced. Prose writes decimals with a
  comma (« α = 0,5 »; in maths ``0{,}5``); code spans and printed outputs keep Python's point, and chapter 00
  says so once. Version numbers (OpenGL 3.3) keep their point.
- **decks' titles**: the reveal theme uppercases headings with CSS (text-transform); a Greek letter there must
  keep its case (« α » uppercased is « Α », a capital alpha that reads as A).

Code spans, fenced code and maths are left out of the word and space checks: they are code, not French prose.
"""
from __future__ import annotations

import dataclasses
import io
import pathlib
import re
import sys
import tokenize

import nbformat
import pytest
from babel.messages.pofile import read_po

ROOT = pathlib.Path(__file__).resolve().parents[1]
FR_DIR = ROOT / "notebooks" / "fr"
LOCALE = ROOT / "lib" / "glfx" / "locale" / "fr" / "LC_MESSAGES"
GLOSSARY_ID = "glossary"
OTHER_NAMES = "00_introduction.ipynb"       # its glossary gives the other names (« pochoir »...)
NBSP = "\u00a0"                             # the prose's space before : ; ! ? and inside « »
NNBSP = "\u202f"


@dataclasses.dataclass(frozen=True)
class Term:
    concept: str                  # the concept, in English
    chosen: str                   # the course's word (a regular expression that must occur in the prose)
    rejected: tuple               # regular expressions of the variants it replaced
    english: bool = False         # rejected words are English: checked in running prose only (not in code
                                  # or in glossaries, whose French column gives the English in brackets)
    word: str = ""                # the course's word as the messages show it (default: chosen)

    @property
    def shown(self) -> str:
        return self.word or self.chosen


TERMS = (
    Term("stencil (buffer, test)", r"tampon stencil", (r"\bpochoirs?\b",)),
    Term("the stencil test", r"test de stencil", (r"\btests? du stencil\b", r"\btests? stencil\b")),
    Term("the stencil operation", r"opération de stencil", (r"\bopérations? stencil\b",)),
    Term("the stencil pass", r"passe de stencil", (r"\bpasses? stencil\b",)),
    Term("overdraw", r"surcharge de tracé", (r"\bsurcouches?\b", r"\bsur-?dessins?\b", r"\bsur-?tracés?\b")),
    Term("overdraw (the English word)", r"surcharge de tracé", (r"\boverdraw\b",), english=True),
    Term("the slides", r"diapositive",
         (r"\b(?:le|les|des|du|aux?|un|ce|cet|premier|second)\s+transparents?\b",
          r"\bTransparents?\s+(?:d['’]origine|«)")),
    Term("predict (predict, then run)", r"Prédisez", (r"\bprévo(?:yez|ir|it|ient|yons)\b", r"\bprévisions?\b")),
    Term("draw (the slides' « tracer »)", r"\btracer\b",
         (r"(?<!mamelles du )\bdessin(?:s|er|e|es|é|ée|és|ées|ons|ez|ent|ant)?\b",), word="tracer"),
    Term("draw calls", r"appels? de tracé", (r"\bdessins\s*:", r"\bappels? de dessin\b"), word="appel de tracé"),
    Term("drawing order", r"ordre de tracé", (r"\bordres? d[eu] dessin\b",)),
    Term("RGB", r"\bRGBA?\b", (r"\bRVBA?\b",), word="RGB, RGBA"),
    Term("crossing panes", r"\bsécant", (r"\bvitres? croisées?\b",), word="vitres sécantes"),
    Term("the view's frame (an image)", r"\bimage\b", (r"\bcadres?\b",), word="image"),
    Term("eye-plane depth", r"distance au plan de l['’]œil",
         (r"(?<!distance au )\bplan de l['’]œil", r"\bplan de l['’]écran"), word="distance au plan de l'œil"),
    Term("negate the matrix (fix w < 0)", r"\bchang\w*\s+(?:le\s+)?(?:de\s+)?signe",
         (r"\bmatrice à l['’]échelle\b", r"\bmettre (?:la matrice )?à l['’]échelle\b"), word="changer le signe"),
    Term("colour writes off", r"écriture de la couleur coupée", (r"\bmasque de couleur fermé\b",)),
    Term("clear (glClear, glClearColor: the slides' « nettoyage »)", r"\bnettoy",
         (r"\beffacements?\b", r"\bcouleur d['’]effacement\b"), word="nettoyer, nettoyage"),
    Term("mirror the lights", r"symétris",
         (r"\blumières? (?:NON |non )?réfléchies?\b", r"\bréfléchir les lumières\b"), word="symétriser"),
    Term("polygon offset", r"décalage de polygones", (r"\bdécalages? de polygone\b(?!s)",)),
    Term("polygon offset (the English words)", r"décalage de polygones", (r"\bpolygon offset\b",), english=True),
    Term("depth writes", r"écriture de la profondeur", (r"\bécritures? de profondeur\b",)),
    Term("destination alpha", r"alpha de destination", (r"\balpha destination\b",)),
    Term("a trick (dinoshade's switches)", r"\bastuces?\b",
         (r"\bprécautions? actives?\b", r"\bautres précautions\b", r"\btechnique commutable\b"), word="astuce"),
    Term("framebuffer", r"\bframebuffer\b", (r"\btampons? d['’]image\b",), word="framebuffer"),
    Term("billboard", r"\bbillboards?\b", (r"\bpanneaux? \(billboards?\)", r"\bmode de panneau\b"), word="billboard"),
    Term("z-fighting", r"\bz-fighting\b", (r"\bconflits? de profondeur\b",), word="z-fighting"),
    Term("shader", r"\bshaders?\b", (r"\bnuanceurs?\b",), word="shader"),
    Term("multisampling", r"multiéchantillonn", (r"\bmulti-échantillonn\w*",), word="multiéchantillonnage"),
)

# Where a rejected word is the right word after all, and why (notebook, cell id, word).
ALLOWED = {
    ("05_stencil.ipynb", "86ab637a", "pochoir"): "the chapter on the stencil says once what the word means",
}


# ---- what a French student reads -----------------------------------------------------------------------------
def _notebooks():
    return sorted(FR_DIR.glob("[0-9][0-9]_*.ipynb"))


def _catalogues():
    return sorted(LOCALE.glob("*.po"))


_CODE = re.compile(r"```.*?```|``[^`]*``|`[^`\n]*`", re.S)
_MATH = re.compile(r"\$\$.*?\$\$|(?<![\\$])\$(?!\$)[^$]*?(?<!\\)\$", re.S)
_URL = re.compile(r"https?://\S+|<[^>\n]+>")
HOLE = "\ue000"     # what a code span or a formula leaves in the prose: a word of its own


def prose_of(markdown: str, *, math: bool = False) -> str:
    """The French of a markdown text: code (spans, fences), URLs, tags and (unless math) formulas become HOLE."""
    text = _CODE.sub(HOLE, markdown)
    text = _URL.sub(HOLE, text)
    return text if math else _MATH.sub(HOLE, text)


def _glossary_french(markdown: str) -> str:
    """A glossary cell without its English column (the table's second one)."""
    lines = []
    for line in markdown.splitlines():
        cells = line.split("|")
        if line.lstrip().startswith("|") and len(cells) >= 5:
            del cells[2]
            line = "|".join(cells)
        lines.append(line)
    return "\n".join(lines)


def prose_texts():
    """(where, notebook name, cell id, markdown) for every French markdown cell."""
    for path in _notebooks():
        for cell in nbformat.read(path, as_version=4).cells:
            if cell.cell_type == "markdown":
                yield f"fr/{path.name} cell {cell.get('id')}", path.name, cell.get("id"), cell.source


def catalogue_texts():
    """(where, msgstr) for every translated message of the catalogues."""
    for path in _catalogues():
        with path.open("rb") as f:
            for msg in read_po(f):
                if not msg.id:
                    continue
                for text in (msg.string if isinstance(msg.string, tuple) else (msg.string,)):
                    if text:
                        yield f"{path.name}: msgid {str(msg.id)[:60]!r}", text


def code_texts():
    """(where, text) for the string literals and comments of the French code cells (IPython magics left out)."""
    for path in _notebooks():
        for cell in nbformat.read(path, as_version=4).cells:
            if cell.cell_type != "code":
                continue
            source = "\n".join("" if line.lstrip().startswith(("%", "!")) else line
                               for line in cell.source.splitlines())
            try:
                tokens = list(tokenize.generate_tokens(io.StringIO(source + "\n").readline))
            except (tokenize.TokenError, SyntaxError, IndentationError):
                continue
            for tok in tokens:
                if tok.type in (tokenize.STRING, tokenize.COMMENT):
                    yield f"fr/{path.name} cell {cell.get('id')} line {tok.start[0]}", tok.string


# ---- the checks (each returns its problems; test_each_check_can_fail runs them on made-up text) ------------------
def term_problems(where, text, *, terms=TERMS, english=True, allowed=frozenset()):
    found = []
    for term in terms:
        if term.english and not english:
            continue
        for pattern in term.rejected:
            for m in re.finditer(pattern, text, flags=re.I):
                word = m.group(0)
                if any(a.lower() in word.lower() for a in allowed):
                    continue
                context = text[max(0, m.start() - 30):m.end() + 30].replace("\n", " ").replace(HOLE, "…")
                found.append(f"{where}: « {word} » — this course says « {term.shown} » "
                             f"for {term.concept} (…{context}…)")
    return found


_VERSION = re.compile(r"(?:OpenGL|GL|GLSL|table|Python|version)\s+$")


def prose_typography_problems(where, markdown):
    found = []
    text = prose_of(markdown)
    if NNBSP in text:
        found.append(f"{where}: U+202F (narrow no-break space): the prose uses U+00A0 before : ; ! ? and in « »")
    for m in re.finditer(r"(.)([:;!?])", text, flags=re.S):
        before, mark = m.groups()
        if before != NBSP:
            kind = {" ": "an ordinary space", "\n": "a line break", NNBSP: "U+202F"}.get(before, "no space")
            context = text[max(0, m.start() - 25):m.end() + 5].replace("\n", " ").replace(HOLE, "…")
            found.append(f"{where}: {kind} before « {mark} » (French puts U+00A0 there): …{context}…")
    for m in re.finditer(r"«(.)|(.)»", text, flags=re.S):
        space = m.group(1) if m.group(1) is not None else m.group(2)
        if space != NBSP:
            context = text[max(0, m.start() - 20):m.end() + 20].replace("\n", " ").replace(HOLE, "…")
            found.append(f"{where}: guillemets without U+00A0 inside: …{context}…")
    for m in re.finditer(r"(?<![\w.,{])\d+\.\d+(?![\w.])", text):
        if not _VERSION.search(text[max(0, m.start() - 12):m.start()]):
            found.append(f"{where}: decimal point in « {m.group(0)} »: the prose writes « "
                         f"{m.group(0).replace('.', ',')} » (code and printed output keep the point)")
    for formula in _MATH.findall(prose_of(markdown, math=True)):
        for m in re.finditer(r"\d\.\d", formula):
            found.append(f"{where}: decimal point in the formula {formula[:60]!r}: write {{,}} "
                         f"(« {m.group(0)[0]}{{,}}{m.group(0)[2]} »)")
    for sentence in re.split(r"(?<=[.!?])\s+", text):
        if len(re.findall(r"\bcontre\b", sentence)) >= 2:
            found.append(f"{where}: two « contre » in one sentence read as one trade: {sentence[:120]!r}")
    return found


def catalogue_typography_problems(where, text):
    found = []
    plain = re.sub(r"\{[^{}]*\}|&\w+;|&#\d+;|https?://\S+", "x", text)
    for m in re.finditer(r"(.)([:;!?])", plain, flags=re.S):
        if m.group(1) != " ":
            found.append(f"{where}: {'no space' if m.group(1) not in (NBSP, NNBSP) else 'a special space'} before "
                         f"« {m.group(2)} » in {text[:80]!r}: the catalogues print an ordinary space there")
    for m in re.finditer(r"«(.)|(.)»", plain, flags=re.S):
        space = m.group(1) if m.group(1) is not None else m.group(2)
        if space != " ":
            found.append(f"{where}: guillemets without an ordinary space inside in {text[:80]!r}")
    return found


# ---- the tests over the course --------------------------------------------------------------------------------
def _prose_term_problems():
    found = []
    for where, name, cell_id, source in prose_texts():
        if cell_id == GLOSSARY_ID and name == OTHER_NAMES:
            continue                                       # where the other names are given
        glossary = cell_id == GLOSSARY_ID
        text = prose_of(_glossary_french(source) if glossary else source)
        allowed = {word for (nb, cid, word) in ALLOWED if nb == name and cid == cell_id}
        found += term_problems(where, text, english=not glossary, allowed=allowed)
    return found


def test_the_french_prose_uses_one_term_per_concept():
    problems = _prose_term_problems()
    assert not problems, f"{len(problems)} rejected variants in the French prose:\n" + "\n".join(problems)


def test_the_catalogues_use_the_prose_terms():
    problems = [p for where, text in catalogue_texts() for p in term_problems(where, text)]
    assert not problems, f"{len(problems)} rejected variants in the catalogues' French:\n" + "\n".join(problems)


def test_the_french_code_cells_literals_and_comments_use_the_prose_terms():
    problems = [p for where, text in code_texts() for p in term_problems(where, text, english=False)]
    assert not problems, "\n".join(problems)


def test_every_chosen_term_is_used_and_chapter_00_gives_the_other_names():
    prose = "\n".join(prose_of(source) for *_, source in prose_texts())
    unused = [t.chosen for t in TERMS if not re.search(t.chosen, prose)]
    assert not unused, f"chosen terms the French prose never uses (a term list gone stale?): {unused}"
    glossary = next(source for _, name, cell_id, source in prose_texts()
                    if name == OTHER_NAMES and cell_id == GLOSSARY_ID)
    for other in ("pochoir", "tampon d'image", "conflit de profondeur", "nuanceur"):
        assert other in glossary, f"chapter 00's glossary must give « {other} », the other name of a course term"


def test_the_french_prose_has_french_typography():
    problems = [p for where, _, _, source in prose_texts() for p in prose_typography_problems(where, source)]
    assert not problems, f"{len(problems)} typography problems in the French prose:\n" + "\n".join(problems[:80])


def test_the_catalogues_space_their_french_punctuation():
    problems = [p for where, text in catalogue_texts() for p in catalogue_typography_problems(where, text)]
    assert not problems, "\n".join(problems)


def test_chapter_00_says_once_that_prose_writes_a_comma_and_output_a_point():
    said = [cell_id for _, name, cell_id, source in prose_texts() if name == OTHER_NAMES
            and "virgule" in source and re.search(r"0,5", prose_of(source)) and "`0.5`" in source]
    assert len(said) == 1, f"chapter 00 says where decimals take a comma and where a point in cells {said}"


# ---- each check can fail --------------------------------------------------------------------------------------
@pytest.mark.parametrize("text, expected", [
    ("Le tampon pochoir limite le tracé.", "« pochoir »"),
    ("Les transparents tracent le sol.", "« Les transparents »"),
    ("**Prévoyez, puis exécutez.**", "« Prévoyez »"),
    ("dessins : 10 sur 10", "« dessins : »"),
    ("masque de couleur fermé", "« masque de couleur fermé »"),
    ("la profondeur dans le plan de l'œil", "« plan de l'œil »"),
    ("le comptage de l'overdraw", "« overdraw »"),
])
def test_each_rejected_variant_is_found(text, expected):
    problems = term_problems("x", prose_of(text))
    assert any(expected in p for p in problems), problems


def test_terms_leave_code_maths_and_the_right_words_alone():
    text = ("La `surcouche` et $\\text{pochoir}$ sont du code ; la distance au plan de l'œil, le tampon stencil, "
            "et l'ombre s'efface.")
    assert term_problems("x", prose_of(text)) == []


@pytest.mark.parametrize("markdown, expected", [
    ("Le test : il réussit.", "an ordinary space before « : »"),
    ("Le test: il réussit.", "no space before « : »"),
    (f"Le test{NNBSP}: il réussit.", "U+202F"),
    (f"Un « mot{NBSP}» ici.", "guillemets"),
    (f"avec α = 0.5{NBSP}; puis", "decimal point in « 0.5 »"),
    ("la formule $\\alpha = 0.5$ ici", "decimal point in the formula"),
    ("elle échange X contre Y et Z contre W.", "two « contre »"),
])
def test_each_typography_check_can_fail(markdown, expected):
    problems = prose_typography_problems("x", markdown)
    assert any(expected in p for p in problems), problems


def test_typography_leaves_code_versions_and_good_french_alone():
    good = (f"Depuis OpenGL 3.3{NBSP}: `glBlendFunc(GL_ONE, 0.5)`, α = 0,5 et $\\alpha = 0{{,}}5${NBSP}; "
            f"«{NBSP}mot{NBSP}»{NBSP}! Pourquoi{NBSP}?\n```python\nx = {{'a': 0.5}}\n```")
    assert prose_typography_problems("x", good) == []


@pytest.mark.parametrize("text, ok", [("sol : {n:.2f} px", True), ("sol: {n}", False), (f"sol{NBSP}: 1", False),
                                      ("(a &amp; b) ; c", True), ("« hauteur »", True), (f"«{NBSP}h »", False)])
def test_the_catalogue_spacing_check_can_fail(text, ok):
    assert (catalogue_typography_problems("x", text) == []) is ok


# ---- the decks' titles ----------------------------------------------------------------------------------------
sys.path.insert(0, str(ROOT / "tools"))
import slides  # noqa: E402


def _shown_upper(heading_html: str) -> str:
    """What a browser shows of a heading under text-transform: uppercase: the keep-case spans and the maths (MathJax
    sets text-transform: none on its own output) as written, the rest uppercased."""
    keep = rf'(<span class="{slides.KEEP_CASE}">.*?</span>|\$[^$]*\$)'
    parts = re.split(keep, re.sub(r"<a class=.anchor-link.*?</a>", "", heading_html))
    return "".join(re.sub(r"<[^>]+>", "", p) if re.fullmatch(keep, p) else re.sub(r"<[^>]+>", "", p).upper()
                   for p in parts)


def test_the_deck_theme_uppercases_titles_and_the_decks_keep_greek_letters():
    theme = (slides.reveal_source() / "dist" / "theme" / "white.css").read_text()
    assert "--r-heading-text-transform: uppercase" in theme, "the theme no longer uppercases: this test is moot"
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_markdown_cell("# 02 · Le mélange — « La vérité sur α enfin dévoilée ! »\n\n"
                                              "## Avec $\\alpha$ en maths, et θ aussi")]
    for c in nb.cells:
        c.metadata["slideshow"] = {"slide_type": "slide"}
    html = slides.export(slides.prepare(nb), "t", "fr")
    assert re.search(rf"\.{slides.KEEP_CASE}\s*\{{[^}}]*text-transform:\s*none", html), \
        "the deck's CSS must keep the case of what it wraps"
    headings = re.findall(r"<h[12][^>]*>.*?</h[12]>", html, flags=re.S)
    shown = " | ".join(_shown_upper(h) for h in headings)
    assert "LA VÉRITÉ SUR α ENFIN DÉVOILÉE" in shown and "ET θ AUSSI" in shown, shown
    assert "AVEC $\\alpha$ EN MATHS" in shown, f"the maths in a title must reach MathJax untouched: {shown}"


def test_keep_case_wraps_greek_letters_in_headings_only():
    html = '<h1 id="a">sur α et $\\beta$</h1><p>α reste</p><h2>θ<code>φ</code></h2>'
    out = slides.keep_heading_case(html)
    assert out.count(slides.KEEP_CASE) == 2 and "<p>α reste</p>" in out and "$\\beta$" in out, out
    assert slides.keep_heading_case(out) == out, "applied twice, nothing changes"
