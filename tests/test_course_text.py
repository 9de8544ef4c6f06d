"""What the chapters say, checked against the specification: sentences a lecturer must be able to trust."""
import re
from pathlib import Path

import nbformat

NOTEBOOKS = Path(__file__).resolve().parent.parent / "notebooks"


def _cells(name):
    return nbformat.read(NOTEBOOKS / name, as_version=4).cells


def _table_row(cells, first_column):
    for cell in cells:
        for line in cell.source.splitlines():
            if line.startswith(f"| {first_column}"):
                return [c.strip() for c in line.strip("|").split("|")]
    raise AssertionError(f"no table row starts with {first_column!r}")


def test_00_keeps_gldrawbuffer_in_core_opengl():
    """glDrawBuffer is core OpenGL (3.3 and 4.x): what the core profile removed is the fixed-function pipeline."""
    cells = _cells("00_introduction.ipynb")
    row = _table_row(cells, "`glDrawBuffer(GL_NONE)`")
    assert row[1].startswith("unchanged"), f"00 says glDrawBuffer's core replacement is {row[1]!r}"
    text = "\n".join(c.source for c in cells if c.cell_type == "markdown")
    assert "fixed-function pipeline" in text and "core profile" in text
    assert re.search(r"3\.1 removed", text), "00 must say when the fixed-function pipeline was removed"
    proof = [c.source for c in cells if c.cell_type == "code" and "glDrawBuffer(GL.GL_NONE)" in c.source]
    assert proof and "GL_CONTEXT_CORE_PROFILE_BIT" in proof[0], "00 shows glDrawBuffer(GL_NONE) on a core context"


FRENCH_QUOTE = re.compile(r"«\s*([^»]*?)\s*»")
ENGLISH_GLOSS = re.compile(r"\s*\(“[^”]+”")


def test_05_glosses_every_french_expression_it_uses():
    """The slides are French; the English edition follows every « ... » with its English (“ ... ”) in parentheses,
    and leaves no French word outside those quotes (accented words are the give-away)."""
    unglossed, stray = [], []
    for cell in _cells("05_stencil.ipynb"):
        if cell.id == "glossary":      # the English-French glossary is French by design, a table of glosses
            continue
        text = cell.source
        for m in FRENCH_QUOTE.finditer(text):
            if not ENGLISH_GLOSS.match(text, m.end()):
                unglossed.append(f"{cell.id}: « {m.group(1)} »")
        outside = FRENCH_QUOTE.sub("", text)
        stray += [f"{cell.id}: {w}" for w in re.findall(r"\b\w*[éèêàçâîôûù]\w*\b", outside)]
        if "mamelles" in text and "breasts" not in text:
            unglossed.append(f"{cell.id}: 'mamelles' without its English")
    assert not unglossed, "French without an English gloss: " + "; ".join(unglossed)
    assert not stray, "French words outside « »: " + ", ".join(stray)
