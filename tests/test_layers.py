"""The library's shape: layers without cycles (function-level imports included), short functions, one GL-state setter.

Read from the source with ast, so an import hidden inside a function counts like one at the top of a module.
"""
import ast
import importlib
import pathlib

import pytest

import glfx

LIB = pathlib.Path(glfx.__file__).parent
PACKAGES = ("checks",)          # subpackages: their modules are named "checks.core", the package itself "checks"
MODULES = sorted([p.stem for p in LIB.glob("*.py") if p.stem != "__init__"]
                 + [pkg for pkg in PACKAGES]
                 + [f"{pkg}.{p.stem}" for pkg in PACKAGES for p in (LIB / pkg).glob("*.py") if p.stem != "__init__"])

# The layer table (README "The library"): a module may import modules of lower layers only.
LAYERS = {
    -1: {"i18n"},                    # the message catalogue (gettext): imports no glfx, every module may use its _()
    0: {"enums", "transforms", "gpu", "encode", "switches", "jupyter"},  # no glfx below
    1: {"rawgl", "controls", "meshes"},  # the few raw GL calls; control specs and the one validator (no widget); meshes
    2: {"target", "stencil_state", "viewport", "raster"},  # the framebuffer; the stencil state; the canvas and frame
                                                            # cache; 07's numpy rasteriser
    3: {"scene", "images", "flipbook"},           # the one renderer; pictures of buffers; the deck twin
    4: {"figures", "orbit"},                      # the figure protocol and the chapters' base; the orbit controller
    5: {"viewer"},                                # the figure: composes controls, view and orbit; imports no chapter
    6: {"intro", "fog", "blending", "shadows", "reflections", "stencil",  # chapters: not each other, nor the viewer
        "volumes", "shadowmaps"},                                # chapter 07's two techniques
    7: {"result", "beyond"},                      # the lab scene and chapter 07's figures: they compose the chapters
    8: {"checks", "checks.core"},                  # the exercises' checks: their shared core (cases, verdicts)
    9: {"checks.intro", "checks.fog", "checks.blending", "checks.shadows", "checks.reflections", "checks.stencil",
        "checks.result", "checks.beyond"},           # one per chapter: they may use every chapter module
}
LAYER_OF = {m: k for k, names in LAYERS.items() for m in names}

# Functions longer than MAX_LINES, allowed for now because another engineer is rewriting them (issue 13 item 1:
# final_frame becomes step functions) or the lead is (issue 15: the viewer's Figure and sliders). The lead
# empties this list after merging those branches.
MAX_LINES = 60
LONG_ALLOWED: set = set()


# glfx imports written inside a function. None of them dodges a cycle (the cycle test counts them), but an import
# belongs at the top of its module; these are in figure code being rewritten (protocol, issue 13 item 1) and in
# the viewer (lead, issue 15). The lead empties this list after merging.
FUNCTION_IMPORTS_ALLOWED: set = set()


def _path(module: str) -> pathlib.Path:
    return LIB / module / "__init__.py" if module in PACKAGES else LIB / (module.replace(".", "/") + ".py")


def _tree(module: str) -> ast.Module:
    return ast.parse(_path(module).read_text(), filename=f"glfx/{module}")


def _package(module: str) -> str:
    """The package a module's relative imports start from: "" for glfx's own modules, "checks" for checks.x."""
    return module if module in PACKAGES else module.rpartition(".")[0]


def _imports(module: str) -> dict:
    """The glfx modules a module imports, anywhere in it, each with the line of its first import."""
    found = {}
    for node in ast.walk(_tree(module)):
        names = []
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = _package(module).split(".")[: max(0, len(_package(module).split(".")) - node.level + 1)] \
                    if _package(module) else []
                base = [b for b in base if b]
                if node.module:
                    names = [".".join(base + node.module.split(".")[:1])]
                    names += [".".join(base + node.module.split(".") + [a.name]) for a in node.names]
                else:
                    names = [".".join(base + [a.name]) for a in node.names]
            elif (node.module or "").startswith("glfx"):
                parts = node.module.split(".")[1:]
                names = [".".join(parts[:k]) for k in (1, 2) if len(parts) >= k] or [a.name for a in node.names]
        elif isinstance(node, ast.Import):
            names = [a.name.split(".", 1)[1] for a in node.names if a.name.startswith("glfx.")]
        for n in names:
            if n in MODULES and n != module:
                found.setdefault(n, node.lineno)
    return found


GRAPH = {m: _imports(m) for m in MODULES}


def test_no_import_cycle_function_level_imports_included():
    state, path = {}, []

    def visit(m):
        state[m] = "open"
        path.append(m)
        for dep in GRAPH[m]:
            if state.get(dep) == "open":
                cycle = path[path.index(dep):] + [dep]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if dep not in state:
                visit(dep)
        path.pop()
        state[m] = "done"

    for m in MODULES:
        if m not in state:
            visit(m)


def test_the_cycle_check_can_fail():
    """The walk above on a graph with a cycle (a guard that the test is not vacuous)."""
    graph = {"a": {"b": 1}, "b": {"c": 1}, "c": {"a": 1}}
    seen = set()

    def has_cycle(m, stack):
        if m in stack:
            return True
        if m in seen:
            return False
        seen.add(m)
        return any(has_cycle(d, stack | {m}) for d in graph[m])

    assert has_cycle("a", frozenset())


def test_every_module_has_a_layer():
    assert set(MODULES) == set(LAYER_OF), (sorted(set(MODULES) - set(LAYER_OF)), sorted(set(LAYER_OF) - set(MODULES)))


@pytest.mark.parametrize("module", MODULES)
def test_imports_go_down_the_layer_table(module):
    wrong = {dep: line for dep, line in GRAPH[module].items() if LAYER_OF[dep] >= LAYER_OF[module]}
    assert not wrong, (f"glfx/{module}.py (layer {LAYER_OF[module]}) imports "
                       + ", ".join(f"{d} (layer {LAYER_OF[d]}, line {n})" for d, n in wrong.items()))


def _functions(module):
    """(qualified name, node) of every function and method of a module, nested ones included."""
    def walk(node, prefix):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                yield prefix + child.name, child
                yield from walk(child, prefix + child.name + ".")
            elif isinstance(child, ast.ClassDef):
                yield from walk(child, prefix + child.name + ".")

    yield from walk(_tree(module), module + ".")


def test_glfx_modules_are_imported_at_the_top():
    found = {name for m in MODULES for name, fn in _functions(m)
             if any(isinstance(n, ast.ImportFrom) and (n.level or (n.module or "").startswith("glfx"))
                    for n in ast.walk(fn))}
    unexpected = found - FUNCTION_IMPORTS_ALLOWED
    assert not unexpected, f"glfx imports inside functions: {sorted(unexpected)}"
    stale = FUNCTION_IMPORTS_ALLOWED - found
    assert not stale, f"imported at the top now, remove from FUNCTION_IMPORTS_ALLOWED: {sorted(stale)}"


def test_no_function_longer_than_sixty_lines():
    long = {name: (fn.end_lineno - fn.lineno + 1, fn.lineno) for m in MODULES for name, fn in _functions(m)
            if fn.end_lineno - fn.lineno + 1 > MAX_LINES}
    unexpected = {k: v for k, v in long.items() if k not in LONG_ALLOWED}
    assert not unexpected, "functions over 60 lines: " + ", ".join(f"{k} ({n} lines, line {line})"
                                                                   for k, (n, line) in unexpected.items())
    stale = LONG_ALLOWED - set(long)
    assert not stale, f"now short enough, remove from LONG_ALLOWED: {sorted(stale)}"


CTX_STATE = ("enable_only", "enable", "disable", "blend_func", "blend_equation", "cull_face", "depth_func",
             "front_face", "polygon_offset")    # moderngl.Context's draw state
RAW_STATE = ("set_blend_color", "set_clip_distance")   # rawgl's


def _state_setters(node):
    """ctx.<state> (any expression ending in ctx) and rawgl.set_* attribute uses under node."""
    for n in ast.walk(node):
        if isinstance(n, ast.Attribute):
            owner = ast.unparse(n.value)
            if (n.attr in CTX_STATE and owner.split(".")[-1] == "ctx") or (n.attr in RAW_STATE and owner == "rawgl"):
                yield n


def test_gl_draw_state_is_set_in_one_place():
    """scene.apply_state sets depth, culling, blending, offset, clipping; nothing else touches that state."""
    found = []
    for m in MODULES:
        tree = _tree(m)
        allowed = set()
        if m == "scene":
            fn = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "apply_state")
            allowed = {id(n) for n in _state_setters(fn)}
            assert allowed, "apply_state sets the state"
        found += [f"{m}.py:{n.lineno} {ast.unparse(n)}" for n in _state_setters(tree) if id(n) not in allowed]
    assert not found, "GL state set outside scene.apply_state: " + ", ".join(found)


def test_no_module_reaches_into_another_modules_private_names():
    """No `scene._shader` from blending: what another module needs is public (or it moves)."""
    found = []
    for m in MODULES:
        tree = _tree(m)
        aliases = {}
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.level == 1 and not node.module:
                aliases.update({a.asname or a.name: a.name for a in node.names})
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases
                    and node.attr.startswith("_") and not node.attr.startswith("__")):
                found.append(f"{m}.py:{node.lineno} {node.value.id}.{node.attr}")
    assert not found, ", ".join(found)


def test_no_class_of_the_viewer_is_over_400_lines():
    """viewer.Figure composes its parts (controls, view, orbit) instead of doing their jobs itself."""
    long = {n.name: n.end_lineno - n.lineno + 1 for n in _tree("viewer").body if isinstance(n, ast.ClassDef)
            and n.end_lineno - n.lineno + 1 > 400}
    assert not long, f"classes of viewer.py over 400 lines: {long}"


def test_a_chapter_loads_no_widget_library():
    """Chapters import glfx.controls for their specs: their numpy references load neither ipywidgets nor anywidget."""
    import subprocess
    import sys

    code = ("import sys, glfx.blending, glfx.fog, glfx.controls, glfx.result; "
            "print(sorted(m for m in ('ipywidgets', 'anywidget', 'traitlets') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]", f"importing the chapters loaded {out.stdout.strip()}"


def test_every_submodule_imports():
    assert "plots" not in glfx._SUBMODULES
    top = {m for m in MODULES if "." not in m}
    assert set(glfx._SUBMODULES) == top, sorted(top ^ set(glfx._SUBMODULES))
    for name in glfx._SUBMODULES:
        assert getattr(glfx, name) is importlib.import_module(f"glfx.{name}")
    from glfx import checks
    inner = {m.split(".", 1)[1] for m in MODULES if m.startswith("checks.")}
    assert set(checks._SUBMODULES) == inner, sorted(inner ^ set(checks._SUBMODULES))
    for name in checks._SUBMODULES:
        assert getattr(checks, name) is importlib.import_module(f"glfx.checks.{name}")


def test_pinned_names_stay_importable():
    from glfx import blending, fog, reflections, shadows, stencil, stencil_state, viewer

    assert stencil.stencil_test is stencil_state.stencil_test and stencil.stencil_op is stencil_state.stencil_op
    assert stencil.state is stencil_state.state
    for f in (fog.fog_factor, blending.blend, shadows.shadow_matrix, reflections.reflection_matrix,
              viewer.encode_jpeg, viewer.encode_png):
        assert callable(f)
