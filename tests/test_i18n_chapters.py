"""The chapters' own messages in French (issue 17 point 2): captions, pass logs, count names, errors, image labels.

Each test renders or raises in French, then the same in English, so a message that stops going through the
catalogue (or a translation that goes missing) fails here; the code's keys (Frame.counts, count_artefacts) stay English.
"""
import numpy as np
import pytest

import glfx
from glfx import blending, fog, result, scene, shadows, stencil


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
        shown = [glfx.i18n.tr(k) for k in keys]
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
