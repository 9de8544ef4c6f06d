"""Refreshes the French catalogue (make po): extracts the library's messages, merges them into glfx.po, compiles glfx.mo.

The message ids are the strings passed to ``_()`` / ``N_()`` anywhere in lib/glfx (Babel's Python extractor, the
engine of ``pybabel extract``), plus every chapter figure's control labels, option labels and title, which the
viewer translates at display time (FIGURES below is the course's figure table), and the ``//`` comments of the
shaders, which ``scene.shader_source`` shows translated where a chapter prints GLSL. New ids arrive untranslated (the
catalogue test fails until someone writes their French); ids no longer used are dropped. Then ``glfx.mo`` is
compiled (the engine of ``pybabel compile``), so the repository's compiled catalogue matches glfx.po.

    python tools/po.py            refresh glfx.po and glfx.mo
    python tools/po.py --check    exit 1 (saying what) when glfx.po or glfx.mo is not up to date

The notebooks' own messages (``tr("...")`` in the English notebooks' code cells) go to one catalogue per chapter,
``nb_<notebook stem>.po`` / ``.mo`` beside glfx.po (notebook_catalogues below; both commands cover them too).
"""
import argparse
import ast
import datetime
import importlib
import io
import json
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
NOTEBOOKS = ROOT / "notebooks"
KEYWORDS = {"_": None, "N_": None}
# fixed header dates: the same sources give the same bytes (git shows only real changes; --check can compare)
STAMP = datetime.datetime(2026, 1, 1, tzinfo=datetime.timezone.utc)

# every chapter figure, as module.class (the labels and titles the viewer shows come from these)
FIGURES = ("intro.IntroFigure", "fog.FogFigure", "fog.HeatFigure", "blending.ExplorerFigure",
           "blending.BillboardFigure", "blending.GlassFigure", "shadows.ShadowFigure", "shadows.LightDragFigure",
           "reflections.FloorFigure", "reflections.TiltedFigure", "reflections.FacingFigure",
           "stencil.ExplorerFigure", "stencil.ScenarioFigure", "result.ResultFigure")


def _figures():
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
    for dotted, make in _figures():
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


def notebook_messages(path: pathlib.Path) -> dict:
    """{message: [cell ids]} of the tr("...") literals in a notebook's code cells (IPython magics skipped).

    tr(name) with a variable is allowed (a library value such as an order's name, which glfx.po translates);
    tr(f"...") is refused, since its message id would change with the values."""
    found = {}
    for cell in json.loads(path.read_text(encoding="utf-8"))["cells"]:
        if cell["cell_type"] != "code":
            continue
        source = "".join(cell["source"]) if isinstance(cell["source"], list) else cell["source"]
        # a magic or shell line becomes an empty line: the rest parses as Python, line numbers kept
        lines = ["" if line.lstrip().startswith(("%", "!")) else line for line in source.splitlines()]
        for node in ast.walk(ast.parse("\n".join(lines), f"{path.name} cell {cell.get('id')}")):
            if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "tr"):
                continue
            arg = node.args[0] if len(node.args) == 1 and not node.keywords else None
            if arg is None or isinstance(arg, ast.JoinedStr) or (
                    isinstance(arg, ast.Constant) and not isinstance(arg.value, str)):
                raise ValueError(f"{path.name}, cell {cell.get('id')}, line {node.lineno}: tr() takes one "
                                 "string (a literal, with {name} placeholders and .format(), not an f-string)")
            if isinstance(arg, ast.Constant):   # tr(variable): a library value glfx.po already translates
                found.setdefault(arg.value, []).append(cell.get("id"))
    return found


def notebook_catalogues() -> dict:
    """{nb_<stem>.po or .mo path: bytes as they should be}: each English notebook's tr() messages, merged with the
    French already written (new ids untranslated, dropped ids removed), then compiled."""
    out = {}
    for notebook in sorted(NOTEBOOKS.glob("*.ipynb")):
        messages, po_path = notebook_messages(notebook), PO.parent / f"nb_{notebook.stem}.po"
        if not messages and not po_path.exists():
            continue
        domain = po_path.stem
        pot = Catalog(domain=domain, project="glfx", version="0.1.0", creation_date=STAMP,
                      header_comment=f"# glfx: the messages of notebooks/{notebook.name}, in French.")
        for text, cells in messages.items():
            pot.add(text, locations=[(f"notebooks/{notebook.name}", None)],
                    auto_comments=[f"cell {', '.join(dict.fromkeys(str(c) for c in cells))}"])
        if po_path.exists():
            with po_path.open("rb") as f:
                catalog = read_po(f, locale="fr", domain=domain)
        else:
            catalog = Catalog(locale="fr", domain=domain, project="glfx", version="0.1.0", creation_date=STAMP,
                              header_comment=pot.header_comment)
        catalog.update(pot, no_fuzzy_matching=True)
        catalog.obsolete.clear()
        catalog.creation_date = catalog.revision_date = STAMP
        catalog.fuzzy = False                  # the header: the catalogue is reviewed French, not a draft
        catalog.msgid_bugs_address, catalog.last_translator, catalog.language_team = "", "glfx course team", "fr"
        po, mo = io.BytesIO(), io.BytesIO()
        write_po(po, catalog, width=116, sort_output=True, include_previous=False, include_lineno=False)
        write_mo(mo, catalog, use_fuzzy=False)
        out[po_path], out[po_path.with_suffix(".mo")] = po.getvalue(), mo.getvalue()
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="only say whether glfx.po and glfx.mo are up to date")
    args = ap.parse_args(argv)
    po, mo = refreshed()
    outputs = {PO: po, MO: mo, **notebook_catalogues()}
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
