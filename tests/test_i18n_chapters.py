"""The chapters' own messages in French (issue 17 point 2): captions, pass logs, count names, errors, image labels.

Each test renders or raises in French, then the same in English, so a message that stops going through the
catalogue (or a translation that goes missing) fails here; the code's keys (Frame.counts, count_artefacts) stay English.
"""
import pathlib
import re

import numpy as np
import pytest

import glfx
from glfx import blending, fog, result, scene, shadows, stencil

ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def small():
    r = scene.Renderer((96, 96), alpha=True)
    yield r
    r.close()


def test_the_final_scenes_pass_log_and_caption_are_french_and_its_keys_stay_english(french, small):
    demo = scene.demo_scene()
    fr = result.final_frame(small, demo)
    glfx.set_language("en")
    en = result.final_frame(small, demo)
    assert en.passes[0].startswith("1 floor -> stencil: stencil ALWAYS")
    assert fr.passes[0].startswith("1 sol -> stencil : stencil ALWAYS"), fr.passes[0]
    assert "pas de test de profondeur" in fr.passes[0] and "no depth test" not in fr.passes[0]
    assert " ; pas d'éclairage ; " in fr.passes[0], fr.passes[0]      # French spaces its semicolons
    assert [p.split(" ")[0] for p in fr.passes] == [p.split(" ")[0] for p in en.passes] == list("12345")
    assert fr.counts == en.counts and "shadow_off_floor" in fr.counts       # the code's keys, not translated
    fig = result.ResultFigure(size=(96, 96))
    try:
        glfx.set_language("fr")
        fig.render()
        caption = fig.caption()
    finally:
        fig.close()
    assert "ombre hors du sol : <b>" in caption and "shadow_off_floor" not in caption, caption
    assert "4 ombres :" in caption


def test_a_skipped_pass_is_listed_in_french(french, small):
    demo = scene.demo_scene()
    below = scene.Camera(eye=(0.0, -2.0, 3.0), target=(0.0, 0.0, 0.0))
    passes = result.final_frame(small, demo, camera=below, count=False).passes
    assert "2 reflets omis : l'œil est sous le sol, derrière le miroir" in passes, passes


def test_the_stencil_explorers_caption_and_labels_are_french(french):
    fig = stencil.ExplorerFigure(size=(96, 96))
    try:
        fig.render(func="NEVER")
        fails = fig.caption()
        fig.render(func="ALWAYS", zpass="INCR")
        passes = fig.caption()
    finally:
        fig.close()
    assert "le test de stencil échoue" in fails and "fail (le test de stencil a échoué) : KEEP donne" in fails, fails
    assert "le test de stencil réussit" in passes and "zpass (les deux tests ont réussi) : INCR donne" in passes
    assert "stencil test" not in passes and "gives" not in passes


def test_the_scenario_snapshots_are_labelled_in_french(french):
    sc = stencil.ScenarioFigure(size=(64, 64))
    try:
        shots = sc.draw(5, snapshots=True)
        log = list(sc.renderer.log)
    finally:
        sc.close()
    assert shots[0]["label"].startswith("1. le sol dans le tampon stencil"), shots[0]["label"]
    assert log[0] == "1 sol -> stencil" and log[-1] == "5 objets", log


def test_the_shadow_figure_says_in_french_why_there_is_no_shadow_pass(french):
    fig = shadows.ShadowFigure(size=(64, 64))
    try:
        fig.render(camera=scene.Camera(eye=(0.0, -2.0, 3.0), target=(0.0, 0.0, 0.0)))
        caption = fig.caption()
    finally:
        fig.close()
    assert caption == "<b>Pas de passe d'ombre</b> : l'œil est sous le sol.", caption


def test_artefact_counts_are_catalogue_messages():
    keys = ["shadow pixels", "expected", "spill off the floor", "darkened twice", "holes (z-fight, w<0)", "anti-shadow"]
    glfx.set_language("fr")
    try:
        shown = [glfx.i18n._(k) for k in keys]
    finally:
        glfx.set_language("en")
    assert shown == ["pixels d'ombre", "attendus", "déborde du sol", "assombri deux fois",
                     "trous (z-fight, w<0)", "anti-ombre"]


@pytest.mark.parametrize("call, french_message, english_message", [
    (lambda: fog.mode_name("GL_FOGGY"), r"mode de brouillard inconnu 'GL_FOGGY' ; modes valides",
     r"unknown fog mode 'GL_FOGGY'; valid modes"),
    (lambda: blending.factor("HALF", np.zeros(4), np.zeros(4)), r"facteur de mélange : nom inconnu 'HALF'",
     r"unknown blend factor 'HALF'"),
    (lambda: shadows.shadow_matrix((0, 1, 0, 0), (1, 0, 0, 0)), r"les rayons de la lumière \[1\.0, 0\.0, 0\.0\] sont "
     r"parallèles au plan", r"the light's rays \[1\.0, 0\.0, 0\.0\] are parallel to the plane"),
])
def test_chapter_errors_are_french_then_english_again(french, call, french_message, english_message):
    with pytest.raises(ValueError, match=french_message):
        call()
    glfx.set_language("en")
    with pytest.raises(ValueError, match=english_message):
        call()


def test_the_fog_curves_axis_is_labelled_in_french(french):
    fig = fog.FogFigure(size=(64, 64))
    try:
        fig.render()
        labels = fig.plot.ax.get_xlabel(), fig.plot.ax.get_ylabel()
    finally:
        fig.close()
    assert labels == ("z = |z_eye|, la distance au plan de l'œil", "f (1 = pas de brouillard)"), labels


def test_a_slider_refuses_nan_in_french(french):
    from traitlets import TraitError
    from glfx import viewer
    fig = viewer.Figure(fog.FogFigure(size=(64, 64)), route="image")
    try:
        with pytest.raises(TraitError, match="la valeur doit être un nombre fini"):
            fig.controls["density"].value = float("nan")
        assert "la valeur doit être un nombre fini" in fig.status.value, fig.status.value
        assert "le contrôle &#x27;GL_FOG_DENSITY&#x27; a refusé nan" in fig.status.value
        assert "(image précédente conservée)" in fig.status.value
    finally:
        fig.close()


# Issue 26 point 4: no English where a French student reads (the library's side)
class _BadSpec:
    """A figure object whose slider has a NaN maximum."""
    title, main = "", "density"

    def controls(self):
        return [{"name": "density", "type": "float", "min": 0.0, "max": float("nan"), "value": 0.0}]

    def render(self, **values):
        return np.zeros((8, 8, 4), np.uint8)


@pytest.mark.parametrize("call, french_message, english_word", [
    (lambda: scene.Fog(density=-1), r"^densité du brouillard : il faut un nombre fini >= 0 ; reçu -1$", "fog density"),
    (lambda: glfx.transforms.check_plane((0, 0, 0, 1)), r"^plan : la normale \(a, b, c\) ne doit pas être le vecteur "
     r"nul ; \[0\.0, 0\.0, 0\.0, 1\.0\] n'est pas un plan$", "plane :"),
    (lambda: glfx.reflections.reflection_matrix((0, 0, 0, 1)), r"^plan du miroir : la normale", "de plan"),
    (lambda: glfx.viewer.Figure(_BadSpec(), route="image"), r"density\.max'? : il faut un nombre fini ; reçu nan",
     "control"),
])
def test_a_named_value_is_refused_in_french_without_english(french, call, french_message, english_word):
    """The four mixed messages of the issue: the value's name is French too, and each message reads as one sentence
    (« nom : il faut ... » rather than a noun without its article before « doit »)."""
    with pytest.raises(ValueError, match=french_message) as err:
        call()
    assert english_word not in str(err.value), str(err.value)


def test_the_buffer_panels_are_titled_in_french(french):
    """images.show_buffers (05's scenario, step by step): colour, depth and stencil in the course's language."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from glfx import images
    fig = images.show_buffers(np.zeros((8, 8, 4), np.uint8), np.ones((8, 8)), np.zeros((8, 8), np.uint8))
    try:
        titles = [ax.get_title() for ax in fig.axes[:3]]
    finally:
        plt.close(fig)
    assert titles == ["couleur", "profondeur", "stencil"], titles


def test_printed_glsl_has_french_comments(french):
    """A chapter that prints GLSL (01, 04) prints scene.shader_source: the file, its // comments in French."""
    src = scene.shader_source("scene.vert.glsl")
    assert "uniform vec4 u_clip_plane;     // repère du monde ; conservé là où dot(plane, p) >= 0" in src, src
    assert "world space" not in src and "// (une projection d'ombre ou un miroir)" in src
    assert "gl_ClipDistance[0] = dot(u_clip_plane, world);" in src      # the code itself untouched
    glfx.set_language("en")
    with open(glfx.scene.__file__.replace("scene.py", "shaders/scene.vert.glsl"), encoding="utf-8") as f:
        assert scene.shader_source("scene.vert.glsl") == f.read()
    with pytest.raises(ValueError, match="unknown shader 'x.glsl'; glfx's shaders: blending_wboit.frag.glsl"):
        scene.shader_source("x.glsl")


# the control names a French figure may show as they are: GL's own parameter names (glStencilFunc(func, ref, mask),
# glStencilOp(fail, zfail, zpass)) and words French spells the same
SAME_IN_FRENCH = {"mode", "func", "ref", "fail", "zfail", "zpass", "writemask", "stencil", "style"}


def test_every_figure_control_reads_french(french):
    """In French, every chapter figure's control shows a French label: a control with no label of its own shows its
    name (03's z-fighting figure showed « zfight », « units », « lift », its anti-shadow figure « elevation »)."""
    import sys
    sys.path.insert(0, str(ROOT / "tools"))
    import po as po_tool
    english = []
    for dotted, make in po_tool.chapter_figures():
        fig = make()
        try:
            for spec in fig.controls():
                text = spec.get("label") or spec["name"].replace("_", " ")
                shown = glfx.i18n._(text)
                if shown == text and not re.fullmatch(r"gl\w*\(GL_\w+\)|GL_\w+", text) and text not in SAME_IN_FRENCH:
                    english.append(f"{dotted}: {spec['name']} shows {shown!r}")
        finally:
            if callable(getattr(fig, "close", None)):
                fig.close()
    assert not english, "\n".join(english)


def test_the_chapters_print_glsl_through_shader_source():
    """The GLSL a chapter prints (01's fog, 04's clip plane) comes from scene.shader_source, in both editions: a
    shader file read as it is would show its English // comments to a French student."""
    import json
    notebooks = ROOT / "notebooks"
    users = set()
    for path in sorted(notebooks.glob("*.ipynb")) + sorted((notebooks / "fr").glob("*.ipynb")):
        for cell in json.loads(path.read_text(encoding="utf-8"))["cells"]:
            src = "".join(cell["source"])
            if cell["cell_type"] != "code" or ".glsl" not in src:
                continue
            where = f"{path.relative_to(notebooks)} cell {cell.get('id')}"
            assert not re.search(r"read_text|open\(|resources\.files", src), f"{where} reads a shader file itself"
            assert "scene.shader_source(" in src, where
            users.add(path.name)
    assert {"01_fog.ipynb", "04_reflections.ipynb"} <= users, users


def test_the_decks_line_of_fixed_values_is_french(french):
    """A flipbook names the controls it does not sweep as the live figure labels them, with their values, in
    French (it read "mode = blend, order = front to back, depth_write = on")."""
    from glfx import flipbook, viewer
    with viewer.Figure(blending.BillboardFigure(size=(64, 64)), route="image") as fig:
        html = flipbook.html(fig, 2)
    line = re.search(r'class="glfx-flipbook-others"[^>]*>(.*?)</div>', html).group(1)
    line = __import__("html").unescape(line)
    assert "mode = mélange" in line and "écriture de la profondeur = activé" in line, line
    assert "de l'avant vers l'arrière" in line, line
    for english in ("blend", "front to back", "= on", "depth"):
        assert english not in line, line


def test_the_artefact_table_names_its_columns_in_french(french):
    table = shadows.artefact_table([("sans correction", {"shadow pixels": 8869, "holes (z-fight, w<0)": 3515})])
    header, row = table.splitlines()
    assert header.split() == ["pixels", "d'ombre", "trous", "(z-fight,", "w<0)"], header
    assert row.split() == ["sans", "correction", "8869", "3515"], row
    glfx.set_language("en")
    assert "shadow pixels" in shadows.artefact_table([("x", {"shadow pixels": 1})])
