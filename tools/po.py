"""Refreshes the French catalogue (make po): extracts the library's messages, merges them into glfx.po, compiles glfx.mo.

The message ids are the strings passed to ``_()`` / ``N_()`` anywhere in lib/glfx (Babel's Python extractor, the
engine of ``pybabel extract``), plus every chapter figure's control labels, option labels and title, which the
viewer translates at display time (FIGURES below is the course's figure table), and the ``//`` comments of the
shaders, which ``scene.shader_source`` shows translated where a chapter prints GLSL. New ids arrive untranslated (the
catalogue test fails until someone writes their French); ids no longer used are dropped. Then ``glfx.mo`` is
compiled (the engine of ``pybabel compile``), so the repository's compiled catalogue matches glfx.po.

    python tools/po.py            refresh glfx.po and glfx.mo
    python tools/po.py --check    exit 1 (saying what) when glfx.po or glfx.mo is not up to date

The notebooks' own words are no catalogue's: each edition's code cells carry their own language's strings and
comments (README, "How a change to a chapter reaches both editions").
"""
import argparse
import datetime
import importlib
import io
import pathlib
import sys

from babel.messages.catalog import Catalog
from babel.messages.extract import extract_from_dir
from babel.messages.mofile import write_mo
from babel.messages.pofile import read_po, write_po

ROOT = pathlib.Path(__file__).resolve().parents[1]
LIB = ROOT / "lib" / "glfx"
PO = LIB / "locale" / "fr" / "LC_MESSAGES" / "glfx.po"
MO = PO.with_suffix(".mo")
KEYWORDS = {"_": None, "N_": None}
# fixed header dates: the same sources give the same bytes (git shows only real changes; --check can compare)
STAMP = datetime.datetime(2026, 1, 1, tzinfo=datetime.timezone.utc)

# every chapter figure, as module.class (the labels and titles the viewer shows come from these)
FIGURES = ("intro.IntroFigure", "fog.FogFigure", "fog.HeatFigure", "blending.ExplorerFigure",
           "blending.BillboardFigure", "blending.GlassFigure", "shadows.ShadowFigure", "shadows.LightDragFigure",
           "reflections.FloorFigure", "reflections.TiltedFigure", "reflections.FacingFigure",
           "stencil.ExplorerFigure", "stencil.ScenarioFigure", "result.ResultFigure", "beyond.PassesFigure",
           "beyond.InsideFigure", "beyond.FarPlaneFigure", "beyond.GlassFigure", "beyond.MapFigure",
           "beyond.CompareFigure")


def chapter_figures():
    """(where, what makes it) for every chapter figure: FIGURES, then chapter 03's smaller ones (shadows.FIGURES)."""
    for dotted in FIGURES:
        module, cls = dotted.split(".")
        yield dotted, getattr(importlib.import_module(f"glfx.{module}"), cls)
    shadows = importlib.import_module("glfx.shadows")
    for name in shadows.FIGURES:
        yield f"shadows.figure({name!r})", lambda name=name: shadows.figure(name)


def figure_strings() -> dict:
    """{text: "module.Class"} for every control label, option label and title of the course's figures."""
    found = {}
    for dotted, make in chapter_figures():
        fig = make()
        try:
            texts = [fig.title] if getattr(fig, "title", None) else []
            for spec in fig.controls():
                texts.append(spec.get("label") or spec["name"].replace("_", " "))
                texts += [str(o) for o in spec.get("options", ())]
        finally:
            if callable(getattr(fig, "close", None)):
                fig.close()
        for text in texts:
            found.setdefault(text, dotted)
    return found


def template() -> Catalog:
    """The catalogue of every message id the course shows (no translations)."""
    pot = Catalog(domain="glfx", project="glfx", version="0.1.0", creation_date=STAMP,
                  header_comment="# glfx: the course pack's messages, in French.")
    for filename, lineno, message, comments, context in extract_from_dir(
            str(LIB), method_map=[("**.py", "python")], keywords=KEYWORDS, comment_tags=("TRANSLATORS:",)):
        pot.add(message, locations=[(f"glfx/{filename}", lineno)], auto_comments=comments, context=context)
    for text, where in sorted(figure_strings().items()):
        pot.add(text, locations=[(where, None)])
    for text, where in sorted(shader_comments().items()):
        pot.add(text, locations=[(where, None)])
    return pot


def shader_comments() -> dict:
    """{comment text: "glfx/shaders/<file>"} of the // comments in the shaders (scene.shader_source shows them in
    the course's language: chapters print GLSL)."""
    from glfx.scene import GLSL_COMMENT

    found = {}
    for path in sorted((LIB / "shaders").glob("*.glsl")):
        for m in GLSL_COMMENT.finditer(path.read_text(encoding="utf-8")):
            if m.group(1):
                found.setdefault(m.group(1), f"glfx/shaders/{path.name}")
    return found


def refreshed() -> tuple[bytes, bytes]:
    """(glfx.po, glfx.mo) as they should be: the current translations merged with the current message ids."""
    with PO.open("rb") as f:
        catalog = read_po(f, locale="fr", domain="glfx")
    catalog.update(template(), no_fuzzy_matching=True)
    catalog.obsolete.clear()
    catalog.revision_date = STAMP
    catalog.msgid_bugs_address, catalog.last_translator, catalog.language_team = "", "glfx course team", "fr"
    po, mo = io.BytesIO(), io.BytesIO()
    # no line numbers: an edit elsewhere in a module does not make the catalogue stale (file names only)
    write_po(po, catalog, width=116, omit_header=False, sort_output=True, include_previous=False,
             include_lineno=False)
    write_mo(mo, catalog, use_fuzzy=False)
    return po.getvalue(), mo.getvalue()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="only say whether glfx.po and glfx.mo are up to date")
    args = ap.parse_args(argv)
    po, mo = refreshed()
    outputs = {PO: po, MO: mo}
    if args.check:
        stale = [p.name for p, data in outputs.items() if not p.exists() or p.read_bytes() != data]
        if stale:
            print(f"{', '.join(stale)} not up to date: run make po", file=sys.stderr)
            return 1
        return 0
    for path, data in outputs.items():
        path.write_bytes(data)
    print(f"wrote {', '.join(p.name for p in outputs)} in {PO.parent.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
