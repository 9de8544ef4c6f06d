"""The tests and the browser harness use the viewer and its cache through public names only (issue 24).

Read with ast: every ``x._name`` attribute (single underscore, not a dunder) and every ``setattr(x, "_name")`` in
tests/*.py and browser/*.py, and in the kernel-side code those files send as strings, outside a class's own
``self``. The few private names allowed belong to other modules (ipywidgets' ``_dom_classes``, a tool's helper);
none of them may be a private name of glfx's viewer, viewport or controls.
"""
import ast
import pathlib

import glfx

ROOT = pathlib.Path(__file__).resolve().parents[1]
LIB = pathlib.Path(glfx.__file__).parent
FILES = [p for p in sorted((ROOT / "tests").glob("*.py")) + sorted((ROOT / "browser").glob("*.py"))
         if p.name != "test_public_api.py"]
# private names of other modules the tests may use, with whose they are
ALLOWED = {
    "_": "glfx.i18n's gettext function, _()",
    "_repr_mimebundle_": "IPython's display protocol (a public hook)",
    "_repr_markdown_": "IPython's display protocol (a public hook)",
    "_dom_classes": "ipywidgets' CSS classes of a widget (the harness tags figures with it)",
    "_instances": "ipywidgets' registry of live widgets (the lifecycle test counts them)",
    "_SUBMODULES": "glfx/__init__.py's list of submodules",
    "_ctx": "glfx.gpu's context (test_gpu replaces it to test the error message)",
    "_create": "glfx.gpu's context maker (idem)",
    "_StencilFigure": "glfx.stencil's shared base of its two figures",
    "_pieces": "tools/slides.py", "_docstring": "tools/student.py",
    "_english": "tools/sync_fr.py", "_translated": "tools/sync_fr.py", "_answer": "tests/test_exercises.py",
}


def private_uses(tree) -> list:
    """(line, name) of private attributes used on anything but self, and of setattr(x, "_name")."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__"):
            if not (isinstance(node.value, ast.Name) and node.value.id in ("self", "cls")):
                found.append((node.lineno, node.attr))
        elif isinstance(node, ast.ImportFrom):
            found += [(node.lineno, a.name) for a in node.names if a.name.startswith("_") and node.module != "__future__"]
        elif (isinstance(node, ast.Call) and "setattr" in (getattr(node.func, "attr", ""), getattr(node.func, "id", ""))
              and len(node.args) > 1
              and isinstance(node.args[1], ast.Constant) and str(node.args[1].value).startswith("_")):
            found.append((node.lineno, node.args[1].value))
    return found


def code_strings(tree):
    """The string constants that are Python code (the kernel-side snippets the harness runs)."""
    import textwrap

    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and "\n" in node.value:
            try:
                yield node.lineno, ast.parse(textwrap.dedent(node.value.replace("{{", "{").replace("}}", "}")))
            except SyntaxError:
                continue


def glfx_private_names() -> set:
    """Private names the viewer, the viewport (its cache) and the controls define: methods and self._x attributes."""
    names = set()
    for module in ("viewer", "viewport", "controls", "orbit"):
        for node in ast.walk(ast.parse((LIB / f"{module}.py").read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.name.startswith("_"):
                names.add(node.name)
            elif isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__"):
                names.add(node.attr)
    return names - {"__init__"}


def test_tests_and_the_harness_use_no_private_name_of_the_viewer_or_its_cache():
    bad = []
    for path in FILES:
        tree = ast.parse(path.read_text())
        uses = private_uses(tree) + [(line, name) for line, snippet in code_strings(tree)
                                     for _, name in private_uses(snippet)]
        bad += [f"{path.relative_to(ROOT)}:{line} .{name}" for line, name in uses if name not in ALLOWED]
    assert not bad, "private names used (make what the test needs public):\n" + "\n".join(bad)


def test_the_allowed_names_are_none_of_the_viewers():
    clash = sorted(set(ALLOWED) & glfx_private_names() - {"_repr_mimebundle_", "_dom_classes"})
    assert not clash, f"allowed as another module's, but private names of the viewer or its cache: {clash}"


def test_the_check_finds_a_private_use():
    tree = ast.parse("fig._sent\nsetattr(viewer, '_cell_key', 1)\nself._ok\ncache.stats")
    assert private_uses(tree) == [(1, "_sent"), (2, "_cell_key")]
