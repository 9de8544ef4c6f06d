"""The library's constructors refuse what they cannot draw (issue 27.3): every bad call below raises a ValueError
whose message names what is valid, and no good call is refused.

Also a probe: `python tests/test_constructors.py` counts how many of the bad calls are refused with a ValueError,
how many are taken silently and how many fail with another exception (run it against another checkout's lib/
with PYTHONPATH=<checkout>/lib to compare).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from glfx import meshes, scene, target

NAN, INF = math.nan, math.inf

# (call, what the message must say). Each call is written as a student or a chapter would write it by mistake.
BAD = {
    # Renderer and Target: the size, the alpha switch, the samples
    "Renderer('64')": (lambda: scene.Renderer("64"), "two whole numbers of pixels from 1 to 8192"),
    "Renderer(64)": (lambda: scene.Renderer(64), "two whole numbers of pixels"),
    "Renderer((512,))": (lambda: scene.Renderer((512,)), "two whole numbers of pixels"),
    "Renderer((64, 64, 3))": (lambda: scene.Renderer((64, 64, 3)), "two whole numbers of pixels"),
    "Renderer((0, 64))": (lambda: scene.Renderer((0, 64)), "from 1 to 8192"),
    "Renderer((-8, 8))": (lambda: scene.Renderer((-8, 8)), "from 1 to 8192"),
    "Renderer((64.5, 64))": (lambda: scene.Renderer((64.5, 64)), "whole numbers"),
    "Renderer((nan, 64))": (lambda: scene.Renderer((NAN, 64)), "whole numbers"),
    "Renderer((inf, 64))": (lambda: scene.Renderer((INF, 64)), "whole numbers"),
    "Renderer((True, 64))": (lambda: scene.Renderer((True, 64)), "whole numbers"),
    "Renderer(('64', '64'))": (lambda: scene.Renderer(("64", "64")), "whole numbers"),
    "Renderer(None)": (lambda: scene.Renderer(None), "two whole numbers of pixels"),
    "Renderer((10000, 8))": (lambda: scene.Renderer((10000, 8)), "from 1 to 8192"),
    "Renderer(((8, 8), 8))": (lambda: scene.Renderer(((8, 8), 8)), "two whole numbers of pixels"),
    "Renderer(alpha='no')": (lambda: scene.Renderer((8, 8), alpha="no"), "True or False"),
    "Renderer(alpha=1)": (lambda: scene.Renderer((8, 8), alpha=1), "True or False"),
    "Renderer(alpha=None)": (lambda: scene.Renderer((8, 8), alpha=None), "True or False"),
    "Renderer(samples=3)": (lambda: scene.Renderer((8, 8), samples=3), "one of (0, 2, 4)"),
    "Renderer(samples=True)": (lambda: scene.Renderer((8, 8), samples=True), "one of (0, 2, 4)"),
    "Renderer(samples='4')": (lambda: scene.Renderer((8, 8), samples="4"), "one of (0, 2, 4)"),
    "Target('64')": (lambda: target.Target("64"), "two whole numbers of pixels"),
    "Target((8, 8.5))": (lambda: target.Target((8, 8.5)), "whole numbers"),
    "Target(alpha='False')": (lambda: target.Target((8, 8), alpha="False"), "True or False"),
    "Target(alpha=0)": (lambda: target.Target((8, 8), alpha=0), "True or False"),
    "Target(samples=8)": (lambda: target.Target((8, 8), samples=8), "one of (0, 2, 4)"),
    "Target.resize('64')": (lambda: target.Target((8, 8)).resize("64"), "two whole numbers of pixels"),
    "Target.resize((8, -1))": (lambda: target.Target((8, 8)).resize((8, -1)), "from 1 to 8192"),
    # Light
    "Light((1, 2, 3, 1e-320))": (lambda: scene.Light((1, 2, 3, 1e-320)), "w = 0"),
    "Light((1e308, 0, 0, 1e-10))": (lambda: scene.Light((1e308, 0, 0, 1e-10)), "w = 0"),
    "Light((1, 2, 3))": (lambda: scene.Light((1, 2, 3)), "4 numbers (x, y, z, w)"),
    "Light('sun')": (lambda: scene.Light("sun"), "4 numbers (x, y, z, w)"),
    "Light((nan, 0, 0, 1))": (lambda: scene.Light((NAN, 0, 0, 1)), "finite"),
    "Light((0, 1, 0, inf))": (lambda: scene.Light((0, 1, 0, INF)), "finite"),
    "Light((0, 0, 0, 0))": (lambda: scene.Light((0, 0, 0, 0)), "non-zero direction"),
    "Light(color=(1, 1))": (lambda: scene.Light(color=(1, 1)), "3 components"),
    "Light(color=(nan, 1, 1))": (lambda: scene.Light(color=(NAN, 1, 1)), "finite"),
    "Light(color='white')": (lambda: scene.Light(color="white"), "must be numbers"),
    "Light.directional('up')": (lambda: scene.Light.directional("up"), "must be numbers"),
    "Light.directional((0, 0, 0))": (lambda: scene.Light.directional((0, 0, 0)), "non-zero direction"),
    "Light.point((nan, 1, 0))": (lambda: scene.Light.point((NAN, 1, 0)), "finite"),
    # Material
    "Material(shininess=nan)": (lambda: scene.Material(shininess=NAN), "from 0 to 128"),
    "Material(shininess=inf)": (lambda: scene.Material(shininess=INF), "from 0 to 128"),
    "Material(shininess=-1)": (lambda: scene.Material(shininess=-1), "from 0 to 128"),
    "Material(shininess=1000)": (lambda: scene.Material(shininess=1000), "from 0 to 128"),
    "Material(shininess='32')": (lambda: scene.Material(shininess="32"), "from 0 to 128"),
    "Material(shininess=None)": (lambda: scene.Material(shininess=None), "from 0 to 128"),
    "Material(ambient=nan)": (lambda: scene.Material(ambient=NAN), "from 0 to 1"),
    "Material(ambient=-0.1)": (lambda: scene.Material(ambient=-0.1), "from 0 to 1"),
    "Material(ambient=2)": (lambda: scene.Material(ambient=2), "from 0 to 1"),
    "Material(ambient='0.2')": (lambda: scene.Material(ambient="0.2"), "from 0 to 1"),
    "Material(ambient=True)": (lambda: scene.Material(ambient=True), "from 0 to 1"),
    "Material(specular=inf)": (lambda: scene.Material(specular=INF), "from 0 to 1"),
    "Material(specular=-1)": (lambda: scene.Material(specular=-1), "from 0 to 1"),
    "Material(specular=None)": (lambda: scene.Material(specular=None), "from 0 to 1"),
    "Material(specular=np.array([0.3]))": (lambda: scene.Material(specular=np.array([0.3])), "from 0 to 1"),
    "Material((1, 1, 1, 2))": (lambda: scene.Material((1, 1, 1, 2)), "lie in [0, 1]"),
    "Material('red')": (lambda: scene.Material("red"), "must be numbers"),
    "Material((nan, 0, 0, 1))": (lambda: scene.Material((NAN, 0, 0, 1)), "finite"),
    "Material((1, 1))": (lambda: scene.Material((1, 1)), "RGB or RGBA"),
    # Fog
    "Fog(per_vertex='no')": (lambda: scene.Fog(per_vertex="no"), "True or False"),
    "Fog(per_vertex=1)": (lambda: scene.Fog(per_vertex=1), "True or False"),
    "Fog(per_vertex=None)": (lambda: scene.Fog(per_vertex=None), "True or False"),
    "Fog(per_vertex=np.array([True]))": (lambda: scene.Fog(per_vertex=np.array([True])), "True or False"),
    "Fog('fast')": (lambda: scene.Fog("fast"), "valid names: LINEAR, EXP, EXP2"),
    "Fog(2)": (lambda: scene.Fog(2), "valid names: LINEAR, EXP, EXP2"),
    "Fog(density=nan)": (lambda: scene.Fog(density=NAN), "finite number >= 0"),
    "Fog(density=-1)": (lambda: scene.Fog(density=-1), "finite number >= 0"),
    "Fog(density='0.3')": (lambda: scene.Fog(density="0.3"), "finite number >= 0"),
    "Fog(density=True)": (lambda: scene.Fog(density=True), "finite number >= 0"),
    "Fog(start=inf)": (lambda: scene.Fog(start=INF), "finite number"),
    "Fog(end=nan)": (lambda: scene.Fog(end=NAN), "finite number"),
    "Fog(end='12')": (lambda: scene.Fog(end="12"), "must be a number"),
    "Fog(start=5, end=5)": (lambda: scene.Fog("linear", start=5, end=5), "end != start"),
    "Fog(coordinate='radius')": (lambda: scene.Fog(coordinate="radius"), "one of eye, radial, height"),
    "Fog(coordinate=None)": (lambda: scene.Fog(coordinate=None), "one of eye, radial, height"),
    "Fog(coordinate=np.array(['eye']))": (lambda: scene.Fog(coordinate=np.array(["eye"])), "one of eye, radial"),
    "Fog(coordinate=['eye', 'radial'])": (lambda: scene.Fog(coordinate=["eye", "radial"]), "one of eye, radial"),
    "Fog(height=nan)": (lambda: scene.Fog(height=NAN), "finite number"),
    "Fog(color=(2, 0, 0))": (lambda: scene.Fog(color=(2, 0, 0)), "lie in [0, 1]"),
    "Fog(color='grey')": (lambda: scene.Fog(color="grey"), "must be numbers"),
    # RenderState (and the Blend it holds)
    "RenderState(depth_test='False')": (lambda: scene.RenderState(depth_test="False"), "True or False"),
    "RenderState(depth_test=1)": (lambda: scene.RenderState(depth_test=1), "True or False"),
    "RenderState(depth_test=None)": (lambda: scene.RenderState(depth_test=None), "True or False"),
    "RenderState(depth_write='no')": (lambda: scene.RenderState(depth_write="no"), "True or False"),
    "RenderState(depth_write=0.0)": (lambda: scene.RenderState(depth_write=0.0), "True or False"),
    "RenderState(lighting='off')": (lambda: scene.RenderState(lighting="off"), "True or False"),
    "RenderState(lighting=0)": (lambda: scene.RenderState(lighting=0), "True or False"),
    "RenderState(color_mask=(1, 1, 1, 0))": (lambda: scene.RenderState(color_mask=(1, 1, 1, 0)), "True or False"),
    "RenderState(color_mask=('False',) * 4)": (lambda: scene.RenderState(color_mask=("False",) * 4),
                                              "True or False"),
    "RenderState(color_mask='rgba')": (lambda: scene.RenderState(color_mask="rgba"), "4 switches"),
    "RenderState(color_mask=True)": (lambda: scene.RenderState(color_mask=True), "4 switches"),
    "RenderState(color_mask=(True,) * 3)": (lambda: scene.RenderState(color_mask=(True,) * 3), "4 switches"),
    "RenderState(cull='SIDE')": (lambda: scene.RenderState(cull="SIDE"), "valid names: FRONT, BACK"),
    "RenderState(cull=True)": (lambda: scene.RenderState(cull=True), "valid names: FRONT, BACK"),
    "RenderState(front_face='CLOCKWISE')": (lambda: scene.RenderState(front_face="CLOCKWISE"), "CCW, CW"),
    "RenderState(depth_func='SOMETIMES')": (lambda: scene.RenderState(depth_func="SOMETIMES"), "NEVER, LESS"),
    "RenderState(blend='yes')": (lambda: scene.RenderState(blend="yes"), "scene.Blend"),
    "RenderState(blend=True)": (lambda: scene.RenderState(blend=True), "scene.Blend"),
    "RenderState(blend=('SRC_ALPHA', 'ONE'))": (lambda: scene.RenderState(blend=("SRC_ALPHA", "ONE")),
                                               "scene.Blend"),
    "RenderState(fog='exp')": (lambda: scene.RenderState(fog="exp"), "scene.Fog"),
    "RenderState(fog=0.3)": (lambda: scene.RenderState(fog=0.3), "scene.Fog"),
    "RenderState(polygon_offset=(nan, 1))": (lambda: scene.RenderState(polygon_offset=(NAN, 1)), "finite"),
    "RenderState(polygon_offset=1)": (lambda: scene.RenderState(polygon_offset=1), "2 components"),
    "RenderState(clip_plane=(0, 0, 0, 1))": (lambda: scene.RenderState(clip_plane=(0, 0, 0, 1)), "zero vector"),
    "RenderState(clip_plane=(0, nan, 0, 0))": (lambda: scene.RenderState(clip_plane=(0, NAN, 0, 0)), "finite"),
    "RenderState(color_override=(2, 0, 0))": (lambda: scene.RenderState(color_override=(2, 0, 0)), "[0, 1]"),
    "RenderState(color_override='black')": (lambda: scene.RenderState(color_override="black"), "must be numbers"),
    "RenderState().but(depth_test='no')": (lambda: scene.RenderState().but(depth_test="no"), "True or False"),
    "Blend('HALF')": (lambda: scene.Blend("HALF"), "valid names: ZERO, ONE"),
    "Blend(equation='PLUS')": (lambda: scene.Blend(equation="PLUS"), "valid names: ADD"),
    "Blend(color=(2, 0, 0, 0))": (lambda: scene.Blend(color=(2, 0, 0, 0)), "[0, 1]"),
    # meshes
    "floor(size=nan)": (lambda: meshes.floor(size=NAN), "finite number greater than 0"),
    "floor(size=-1)": (lambda: meshes.floor(size=-1), "finite number greater than 0"),
    "floor(size=0)": (lambda: meshes.floor(size=0), "finite number greater than 0"),
    "floor(size='4')": (lambda: meshes.floor(size="4"), "finite number greater than 0"),
    "floor(size=inf)": (lambda: meshes.floor(size=INF), "finite number greater than 0"),
    "floor(divisions=0)": (lambda: meshes.floor(divisions=0), "whole number from 1 to 1024"),
    "floor(divisions=2.5)": (lambda: meshes.floor(divisions=2.5), "whole number from 1 to 1024"),
    "floor(divisions='4')": (lambda: meshes.floor(divisions="4"), "whole number from 1 to 1024"),
    "floor(divisions=True)": (lambda: meshes.floor(divisions=True), "whole number from 1 to 1024"),
    "floor(divisions=10**6)": (lambda: meshes.floor(divisions=10 ** 6), "whole number from 1 to 1024"),
    "floor(y=nan)": (lambda: meshes.floor(y=NAN), "finite number"),
    "floor(y='0')": (lambda: meshes.floor(y="0"), "must be a number"),
    "quad(width=nan)": (lambda: meshes.quad(width=NAN), "finite number greater than 0"),
    "quad(height=-1)": (lambda: meshes.quad(height=-1), "finite number greater than 0"),
    "quad(0, 1)": (lambda: meshes.quad(0, 1), "finite number greater than 0"),
    "quad('1')": (lambda: meshes.quad("1"), "finite number greater than 0"),
    "cube(nan)": (lambda: meshes.cube(NAN), "finite number greater than 0"),
    "cube(0)": (lambda: meshes.cube(0), "finite number greater than 0"),
    "cube(-1)": (lambda: meshes.cube(-1), "finite number greater than 0"),
    "cube('1')": (lambda: meshes.cube("1"), "finite number greater than 0"),
    "sphere(radius=nan)": (lambda: meshes.sphere(radius=NAN), "finite number greater than 0"),
    "sphere(radius=0)": (lambda: meshes.sphere(radius=0), "finite number greater than 0"),
    "sphere(stacks=1)": (lambda: meshes.sphere(stacks=1), "whole number from 2 to 1024"),
    "sphere(stacks=2.5)": (lambda: meshes.sphere(stacks=2.5), "whole number from 2 to 1024"),
    "sphere(slices='48')": (lambda: meshes.sphere(slices="48"), "whole number from 3 to 1024"),
    "sphere(slices=2)": (lambda: meshes.sphere(slices=2), "whole number from 3 to 1024"),
    "sphere(stacks=10**5)": (lambda: meshes.sphere(stacks=10 ** 5), "whole number from 2 to 1024"),
    "torus(major=nan)": (lambda: meshes.torus(major=NAN), "finite number greater than 0"),
    "torus(minor=0)": (lambda: meshes.torus(minor=0), "finite number greater than 0"),
    "torus(0.5, 0.6)": (lambda: meshes.torus(0.5, 0.6), "0 < minor < major"),
    "torus(major='0.5')": (lambda: meshes.torus(major="0.5"), "finite number greater than 0"),
    "torus(rings=2)": (lambda: meshes.torus(rings=2), "whole number from 3 to 1024"),
    "torus(rings=2.5)": (lambda: meshes.torus(rings=2.5), "whole number from 3 to 1024"),
    "torus(sides=0)": (lambda: meshes.torus(sides=0), "whole number from 3 to 1024"),
    "torus(sides=None)": (lambda: meshes.torus(sides=None), "whole number from 3 to 1024"),
    "Mesh(positions with a NaN)": (lambda: meshes.Mesh([[0, 0, 0], [1, 0, 0], [0, NAN, 0]], [[0, 0, 1]] * 3,
                                                       [[0, 1, 2]]), "finite"),
    "Mesh(5 coordinates)": (lambda: meshes.Mesh([0, 0, 0, 1, 0], [[0, 0, 1]] * 2, [[0, 1, 1]]), "(N, 3)"),
    "Mesh(normals with an inf)": (lambda: meshes.Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]],
                                                      [[0, 0, 1], [0, 0, INF], [0, 0, 1]], [[0, 1, 2]]), "finite"),
    "Mesh(negative index)": (lambda: meshes.Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1]] * 3, [[0, 1, -1]]),
                             "index"),
}

GOOD = {
    "Renderer((8, 8))": lambda: scene.Renderer((8, 8)),
    "Renderer(np.array([8, 6]))": lambda: scene.Renderer(np.array([8, 6])),
    "Renderer((8.0, 6.0))": lambda: scene.Renderer((8.0, 6.0)),
    "Renderer(alpha=np.bool_(False), samples=np.int64(4))": lambda: scene.Renderer((8, 8), alpha=np.bool_(False),
                                                                                   samples=np.int64(4)),
    "Target((8, 8), alpha=False)": lambda: target.Target((8, 8), alpha=False),
    "Light((1, 2, 3, 2))": lambda: scene.Light((1, 2, 3, 2)),
    "Light((1, 2, 3, -1))": lambda: scene.Light((1, 2, 3, -1)),
    "Light.directional((0.6, 1, 0.4))": lambda: scene.Light.directional((0.6, 1, 0.4)),
    "Material(shininess=0, ambient=1, specular=0)": lambda: scene.Material(shininess=0, ambient=1, specular=0),
    "Material(shininess=np.float32(128))": lambda: scene.Material(shininess=np.float32(128)),
    "Fog('EXP2', per_vertex=True, coordinate='height')": lambda: scene.Fog("EXP2", per_vertex=True,
                                                                         coordinate="height"),
    "Fog(per_vertex=np.bool_(True), density=0)": lambda: scene.Fog(per_vertex=np.bool_(True), density=0),
    "Fog(start=12, end=2)": lambda: scene.Fog(start=12, end=2),
    "RenderState(color_mask=(False,) * 4, depth_test=np.bool_(False))":
        lambda: scene.RenderState(color_mask=(False,) * 4, depth_test=np.bool_(False)),
    "RenderState(color_mask=np.array([True, True, True, False]))":
        lambda: scene.RenderState(color_mask=np.array([True, True, True, False])),
    "RenderState(blend=Blend(), fog=Fog(), cull='back')": lambda: scene.RenderState(blend=scene.Blend(),
                                                                                     fog=scene.Fog(), cull="back"),
    "floor(1, 3, -0.5)": lambda: meshes.floor(1, 3, -0.5),
    "floor(np.float64(2), np.int64(2))": lambda: meshes.floor(np.float64(2), np.int64(2)),
    "sphere(0.5, 2, 3)": lambda: meshes.sphere(0.5, 2, 3),
    "torus(0.5, 0.2, 3, 3)": lambda: meshes.torus(0.5, 0.2, 3, 3),
    "quad(2, 1)": lambda: meshes.quad(2, 1),
    "cube(0.5)": lambda: meshes.cube(0.5),
}


def _close(made):
    if hasattr(made, "close"):
        made.close()


@pytest.mark.parametrize("call", list(BAD))
def test_a_bad_value_is_refused_saying_what_is_valid(call):
    fn, words = BAD[call]
    with pytest.raises(ValueError) as exc:
        _close(fn())
    assert words in str(exc.value), f"{call}: the message {str(exc.value)!r} does not say {words!r}"


@pytest.mark.parametrize("call", list(GOOD))
def test_a_good_value_is_taken(call):
    _close(GOOD[call]())


def test_switches_and_numbers_come_out_as_plain_values():
    fog = scene.Fog(per_vertex=np.bool_(True), density=np.float32(0.5))
    assert fog.per_vertex is True and type(fog.density) is float
    state = scene.RenderState(color_mask=np.array([True, False, True, True]), lighting=np.bool_(False))
    assert state.color_mask == (True, False, True, True) and state.lighting is False
    m = scene.Material(shininess=np.int64(16))
    assert type(m.shininess) is float and m.shininess == 16.0
    with scene.Renderer((8.0, 6.0), alpha=np.bool_(False)) as r:
        assert r.size == (8, 6) and type(r.size[0]) is int and r.target.alpha is False


def test_a_homogeneous_light_is_divided_out_and_stays_finite():
    assert scene.Light((2, 4, 6, 2)).vector == (1.0, 2.0, 3.0, 1.0)
    assert np.all(np.isfinite(scene.Light((1, 2, 3, 1e-300)).vector))


def probe() -> dict:
    """Try every bad call: {"refused": [...], "accepted": [...], "other": [(call, exception), ...]}."""
    out = {"refused": [], "accepted": [], "other": []}
    for call, (fn, _words) in BAD.items():
        try:
            _close(fn())
        except ValueError:
            out["refused"].append(call)
        except Exception as exc:  # noqa: BLE001 - a probe counts every other failure as such
            out["other"].append((call, f"{type(exc).__name__}: {exc}"))
        else:
            out["accepted"].append(call)
    return out


if __name__ == "__main__":
    import glfx

    found = probe()
    print(f"glfx from {glfx.__file__}")
    print(f"{len(found['refused'])} of {len(BAD)} bad calls refused with a ValueError, "
          f"{len(found['accepted'])} taken silently, {len(found['other'])} failed otherwise")
    for call in found["accepted"]:
        print(f"  taken:  {call}")
    for call, exc in found["other"]:
        print(f"  other:  {call}: {exc[:100]}")
