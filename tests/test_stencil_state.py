"""The stencil state half of glfx.stencil: it masks a region, and restores what it found."""
import numpy as np
import pytest

from glfx import meshes, scene, stencil

TOP = scene.Camera(eye=(0, 3, 1e-3), target=(0, 0, 0), up=(0, 0, -1), fovy=60)
FLAT = scene.RenderState(lighting=False, depth_test=False)


def test_stencil_masks_a_region():
    r = scene.Renderer((48, 48))
    r.clear((0, 0, 0, 1))
    small = scene.Object(meshes.floor(1.0))
    with stencil.state("ALWAYS", 1, zpass="REPLACE"):
        r.draw([small], TOP, state=FLAT.but(color_mask=(False,) * 4))
    assert np.all(r.read()[..., :3] == 0), "the colour mask kept the mask pass out of the colour buffer"
    footprint = r.target.read_stencil() == 1
    assert 0 < footprint.sum() < footprint.size
    big = scene.Object(meshes.floor(5.0), material=scene.Material((0, 1, 0, 1)))
    with stencil.state("EQUAL", 1):
        r.draw([big], TOP, state=FLAT)
    green = r.read()[..., 1] == 255
    assert np.array_equal(green, footprint)
    with stencil.state("NOTEQUAL", 1):
        r.draw([big], TOP, state=FLAT.but(color_override=(1, 0, 0, 1)))
    red = r.read()[..., 0] == 255
    assert np.array_equal(red, ~footprint)


def test_state_restores_what_it_found():
    outer = stencil.Face("LEQUAL", 3, 0x0F, "INCR", "DECR", "INVERT", 0xF0)
    stencil.apply(True, outer, stencil.Face("GREATER", 2), clear=5)
    before = stencil.current()
    with stencil.state("EQUAL", 1, 0xFF, "ZERO", "REPLACE", "INCR_WRAP", writemask=0x01):
        inside = stencil.current()
        assert inside["front"].func == "EQUAL" and inside["front"].zpass == "INCR_WRAP"
        assert inside["back"] == inside["front"] and inside["enabled"]
    assert stencil.current() == before
    with stencil.disabled():
        assert not stencil.current()["enabled"]
    assert stencil.current() == before
    stencil.apply(False, stencil.Face(), clear=0)


def test_state_restores_after_an_error():
    stencil.apply(False, stencil.Face())
    before = stencil.current()
    with pytest.raises(RuntimeError):
        with stencil.state("ALWAYS", 1, zpass="REPLACE"):
            raise RuntimeError("boom")
    assert stencil.current() == before


@pytest.mark.parametrize("kwargs, word", [
    ({"func": "SOMETIMES"}, "ALWAYS"),
    ({"zpass": "ADD"}, "REPLACE"),
    ({"ref": 256}, "[0, 255]"),
    ({"ref": -1}, "[0, 255]"),
    ({"ref": 1.5}, "integer"),
])
def test_bad_stencil_input(kwargs, word):
    with pytest.raises(ValueError, match=None) as err:
        with stencil.state(**kwargs):
            pass
    assert word in str(err.value)
