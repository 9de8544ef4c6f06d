"""Every exercise's check passes the notebook's own solution and rejects the mistakes students make.

For each exercise (an nbgrader grade_id shared by its solution cell and its check cell) WRONG holds at least two
plausible wrong answers: each replaces the solution's BEGIN/END SOLUTION region, and the check must then fail with
an AssertionError that says something. Each chapter is executed once, in a kernel, with every wrong answer and its
check run just before the notebook's own solution and check, so the rest of the notebook runs as usual.

Run with -s to print, per chapter, the exercises and how many wrong answers each check rejects.
"""
import ast

import pytest

import nbrun
import student

# exercise -> {what the student got wrong: the answer that replaces the solution region}
WRONG = {
    "00_introduction.ipynb": {
        "00_ex1": {
            "z_ndc stored as it is": "return np.asarray(z_ndc, float)",
            "halved, not shifted": "return np.asarray(z_ndc, float) / 2.0",
            "near and far swapped": "return (1.0 - np.asarray(z_ndc, float)) / 2.0",
        },
        "00_ex2": {
            "no divide by w": "w, h = size\n"
                              "clip = camera.projection(w / h) @ camera.view() @ np.r_[np.asarray(point, float), 1.0]\n"
                              "return int((1 - clip[1]) / 2 * h), int((clip[0] + 1) / 2 * w)",
            "y not flipped (bottom-up rows)": "w, h = size\n"
                              "clip = camera.projection(w / h) @ camera.view() @ np.r_[np.asarray(point, float), 1.0]\n"
                              "ndc = clip[:3] / clip[3]\n"
                              "return int((ndc[1] + 1) / 2 * h), int((ndc[0] + 1) / 2 * w)",
            "(x, y) instead of (row, column)": "w, h = size\n"
                              "clip = camera.projection(w / h) @ camera.view() @ np.r_[np.asarray(point, float), 1.0]\n"
                              "ndc = clip[:3] / clip[3]\n"
                              "return int((ndc[0] + 1) / 2 * w), int((1 - ndc[1]) / 2 * h)",
        },
        "00_ex3": {
            "pixels counted, not a fraction": "floor_fraction = float((stencil_values == 1).sum())",
            "the part without floor": "floor_fraction = float((stencil_values == 0).mean())",
            "one row only": "floor_fraction = float((stencil_values[stencil_values.shape[0] // 2] == 1).mean())",
        },
    },
    "01_fog.ipynb": {
        "01_ex1": {
            "GL_EXP instead of GL_EXP2": "return np.clip(np.exp(-density * np.asarray(z, float)), 0, 1)",
            "only z squared": "return np.clip(np.exp(-density * np.asarray(z, float) ** 2), 0, 1)",
            "no minus sign, clamped": "return np.clip(np.exp((density * np.asarray(z, float)) ** 2), 0, 1)",
        },
        "01_ex2": {
            "the 1/255 cut-off instead of 1/2": "if mode == 'linear':\n    return end - (end - start) / 255\n"
                                                "if mode == 'exp':\n    return math.log(255) / density\n"
                                                "return math.sqrt(math.log(255)) / density",
            "EXP2 without the square root": "if mode == 'linear':\n    return (start + end) / 2\n"
                                            "return math.log(2) / density",
            "density multiplied, not divided": "if mode == 'linear':\n    return (start + end) / 2\n"
                                               "if mode == 'exp':\n    return math.log(2) * density\n"
                                               "return math.sqrt(math.log(2)) * density",
        },
        "01_ex3": {
            "aspect forgotten": "t = math.tan(math.radians(fovy) / 2)\n"
                                "return d * np.sqrt((x * t) ** 2 + (y * t) ** 2 + 1.0)",
            "degrees given to tan": "t = math.tan(fovy / 2)\n"
                                    "return d * np.sqrt((x * aspect * t) ** 2 + (y * t) ** 2 + 1.0)",
            "the depth itself (eye-plane)": "return d + 0 * x * y",
        },
        "01_ex4": {
            "f and 1 - f swapped": "f4 = math.exp(-0.1 * 8)\nmy_pixel = tuple(int(round(255 * ((1 - f4) * s + f4 * c))) "
                                   "for s, c in zip((0.9, 0.2, 0.1), (0.5, 0.6, 0.7)))",
            "EXP2 instead of EXP": "f4 = math.exp(-(0.1 * 8) ** 2)\nmy_pixel = tuple(int(round(255 * (f4 * s + (1 - f4) * c))) "
                                   "for s, c in zip((0.9, 0.2, 0.1), (0.5, 0.6, 0.7)))",
            "colours left in 0..1": "f4 = math.exp(-0.1 * 8)\nmy_pixel = tuple(f4 * s + (1 - f4) * c "
                                    "for s, c in zip((0.9, 0.2, 0.1), (0.5, 0.6, 0.7)))",
        },
    },
    "02_blending.ipynb": {
        "02_ex1": {
            "factors swapped": "predicted = (0.75 * 0.9 + 0.25 * 0.2, 0.75 * 0.3 + 0.25 * 0.4, 0.75 * 0.1 + 0.25 * 0.8)",
            "the destination forgotten": "predicted = (0.25 * 0.9, 0.25 * 0.3, 0.25 * 0.1)",
            "the destination's alpha (1) used": "predicted = (0.9 + 0 * 0.2, 0.3 + 0 * 0.4, 0.1 + 0 * 0.8)",
        },
        "02_ex2": {
            "straight-alpha over (alpha applied twice)":
                "src, dst = np.asarray(src, float), np.asarray(dst, float)\n"
                "return np.clip(src * src[..., 3:4] + (1.0 - src[..., 3:4]) * dst, 0.0, 1.0)",
            "the destination's alpha": "src, dst = np.asarray(src, float), np.asarray(dst, float)\n"
                                       "return np.clip(src + (1.0 - dst[..., 3:4]) * dst, 0.0, 1.0)",
            "plain addition": "return np.clip(np.asarray(src, float) + np.asarray(dst, float), 0.0, 1.0)",
        },
        "02_ex3": {
            "additive": "multiply_factors = ('ONE', 'ONE')",
            "alpha instead of colour": "multiply_factors = ('DST_ALPHA', 'ZERO')",
            "both terms kept": "multiply_factors = ('DST_COLOR', 'SRC_COLOR')",
        },
        "02_ex4": {
            "front to back": "def depth(obj):\n    lo, hi = obj.mesh.bounds()\n"
                             "    return -T.apply(camera.view() @ obj.model, (lo + hi) / 2)[2]\n"
                             "return sorted(objects, key=depth)",
            "sign of the eye z forgotten": "def depth(obj):\n    lo, hi = obj.mesh.bounds()\n"
                             "    return T.apply(camera.view() @ obj.model, (lo + hi) / 2)[2]\n"
                             "return sorted(objects, key=depth, reverse=True)",
            "world z instead of eye z": "def depth(obj):\n    lo, hi = obj.mesh.bounds()\n"
                             "    return -T.apply(obj.model, (lo + hi) / 2)[2]\n"
                             "return sorted(objects, key=depth, reverse=True)",
        },
    },
    "03_shadows.ipynb": {
        "03_ex1": {
            "towards the sun (GL_POSITION's direction)":
                "ray = np.asarray(tip, float) - np.asarray(shadow, float)\nreturn ray / np.linalg.norm(ray)",
            "not normalised": "return np.asarray(shadow, float) - np.asarray(tip, float)",
            "horizontal only": "ray = np.asarray(shadow, float) - np.asarray(tip, float) * [1, 0, 1]\n"
                               "return ray / np.linalg.norm(ray)",
        },
        "03_ex2": {
            "d left out of alpha": "P = np.asarray(points, float)\nn = np.asarray(plane[:3], float)\n"
                                   "Dir = P - np.asarray(light_pos, float)\nalpha = -(P @ n) / (Dir @ n)\n"
                                   "return P + alpha[:, None] * Dir",
            "alpha's sign flipped": "P = np.asarray(points, float)\nn, d = np.asarray(plane[:3], float), float(plane[3])\n"
                                    "Dir = P - np.asarray(light_pos, float)\nalpha = (P @ n + d) / (Dir @ n)\n"
                                    "return P + alpha[:, None] * Dir",
            "the ray from the origin": "P = np.asarray(points, float)\nn, d = np.asarray(plane[:3], float), float(plane[3])\n"
                                       "alpha = -(P @ n + d) / (P @ n)\nreturn P + alpha[:, None] * P",
        },
        "03_ex3": {
            "darkness and alpha swapped": "return np.round(np.asarray(floor_rgb, float) * darkness)",
            "darkness subtracted": "return np.round(np.asarray(floor_rgb, float) - 255 * darkness)",
            "in 0..1, not 0..255": "return np.asarray(floor_rgb, float) / 255 * (1.0 - darkness)",
        },
        "03_ex4": {
            "EQUAL 5, KEEP (no guard)": "MY_STENCIL = dict(func='EQUAL', ref=5)",
            "ALWAYS, ZERO (no floor test)": "MY_STENCIL = dict(func='ALWAYS', ref=5, zpass='ZERO')",
            "EQUAL 5, INCR (darkened once, but ends at 6)": "MY_STENCIL = dict(func='EQUAL', ref=5, zpass='INCR')",
            "EQUAL 1, ZERO (the old floor value)": "MY_STENCIL = dict(func='EQUAL', ref=1, zpass='ZERO')",
        },
    },
    "04_reflections.ipynb": {
        "04_ex1": {
            "unit normal assumed": "a, b, c, d = (float(v) for v in plane)\nn = np.array([a, b, c])\nm = np.eye(4)\n"
                                   "m[:3, :3] -= 2 * np.outer(n, n)\nm[:3, 3] = -2 * d * n\nreturn m",
            "d forgotten": "a, b, c, d = (float(v) for v in plane)\nn = np.array([a, b, c])\nm = np.eye(4)\n"
                           "m[:3, :3] -= 2 * np.outer(n, n) / (n @ n)\nreturn m",
            "factor 2 missing (a projection)": "a, b, c, d = (float(v) for v in plane)\nn = np.array([a, b, c])\n"
                           "m = np.eye(4)\nm[:3, :3] -= np.outer(n, n) / (n @ n)\nm[:3, 3] = -d * n / (n @ n)\nreturn m",
        },
        "04_ex2": {
            "always CW through a mirror matrix": "return 'CCW' if np.allclose(matrix, np.eye(4)) else 'CW'",
            "the sign of the 4x4 determinant's y entry": "return 'CW' if np.asarray(matrix, float)[1, 1] < 0 else 'CCW'",
            "determinant's sign reversed": "return 'CW' if np.linalg.det(np.asarray(matrix, float)[:3, :3]) > 0 else 'CCW'",
        },
        "04_ex3": {
            "the marker itself, not mirrored": "clip = cam.projection(1.0) @ cam.view() @ np.r_[MARK, 1.0]\n"
                                              "ndc = clip[:3] / clip[3]\nmy_pixel = ((ndc[0] + 1) * 64, (1 - ndc[1]) * 64)",
            "y not flipped": "clip = cam.projection(1.0) @ cam.view() @ np.r_[MARK * [1, -1, 1], 1.0]\n"
                             "ndc = clip[:3] / clip[3]\nmy_pixel = ((ndc[0] + 1) * 64, (ndc[1] + 1) * 64)",
            "no divide by w": "clip = cam.projection(1.0) @ cam.view() @ np.r_[MARK * [1, -1, 1], 1.0]\n"
                              "my_pixel = ((clip[0] + 1) * 64, (1 - clip[1]) * 64)",
        },
        "04_ex4": {
            "the forbidden shortcut (|eye - p'|, no X)":
                "eye, plane, point = (np.asarray(v, float) for v in (eye, plane, point))\n"
                "n, d = plane[:3], plane[3]\nimage = point - 2 * (n @ point + d) / (n @ n) * n\n"
                "return np.linalg.norm(eye - image), image",
            "X = the foot of the point on the mirror":
                "eye, plane, point = (np.asarray(v, float) for v in (eye, plane, point))\n"
                "n, d = plane[:3], plane[3]\nX = point - (n @ point + d) / (n @ n) * n\n"
                "return np.linalg.norm(X - eye) + np.linalg.norm(point - X), X",
            "the straight line eye -> point": "eye, plane, point = (np.asarray(v, float) for v in (eye, plane, point))\n"
                "n, d = plane[:3], plane[3]\nimage = point - 2 * (n @ point + d) / (n @ n) * n\n"
                "s_eye, s_img = n @ eye + d, n @ image + d\nX = eye + s_eye / (s_eye - s_img) * (image - eye)\n"
                "return np.linalg.norm(point - eye), X",
        },
    },
    "05_stencil.ipynb": {
        "05_ex1": {
            "stored on the left (stored <= ref)": "answer1 = [True, True, True, True, True, False, True, False]",
            "mask forgotten": "answer1 = [False, False, False, False, False, False, True, True]",
            "mask on the stored value only": "answer1 = [False] * 8",
        },
        "05_ex2": {
            "INCR wraps": "v = np.asarray(value, np.int64)\n"
                          "result = {'KEEP': v, 'ZERO': 0 * v, 'REPLACE': 0 * v + ref, 'INCR': (v + 1) % 256,\n"
                          "          'DECR': np.maximum(v - 1, 0), 'INVERT': 255 - v, 'INCR_WRAP': (v + 1) % 256,\n"
                          "          'DECR_WRAP': (v - 1) % 256}[op]\n"
                          "return (v & ~writemask) | (result & writemask)",
            "write mask ignored": "v = np.asarray(value, np.int64)\n"
                          "return {'KEEP': v, 'ZERO': 0 * v, 'REPLACE': 0 * v + ref, 'INCR': np.minimum(v + 1, 255),\n"
                          "        'DECR': np.maximum(v - 1, 0), 'INVERT': 255 - v, 'INCR_WRAP': (v + 1) % 256,\n"
                          "        'DECR_WRAP': (v - 1) % 256}[op]",
            "write mask zeroes the other bits": "v = np.asarray(value, np.int64)\n"
                          "result = {'KEEP': v, 'ZERO': 0 * v, 'REPLACE': 0 * v + ref, 'INCR': np.minimum(v + 1, 255),\n"
                          "          'DECR': np.maximum(v - 1, 0), 'INVERT': 255 - v, 'INCR_WRAP': (v + 1) % 256,\n"
                          "          'DECR_WRAP': (v - 1) % 256}[op]\n"
                          "return result & writemask",
        },
        "05_ex3": {
            "EQUAL 1 without the mask": "func3, ref3, mask3 = 'EQUAL', 1, 0xFF",
            "NOTEQUAL 0 (includes 2)": "func3, ref3, mask3 = 'NOTEQUAL', 0, 0xFF",
            "the comparison the wrong way round": "func3, ref3, mask3 = 'GEQUAL', 1, 0xFF",
        },
        "05_ex4": {
            "zpass: the visible fragments": "renderer.clear(BG, stencil=0)\n"
                "with stencil.state('ALWAYS', 0, zpass='INCR'):\n"
                "    renderer.draw(objects, camera, (), state=scene.RenderState(cull='BACK', lighting=False))\n"
                "return renderer.target.read_stencil()",
            "fail: the stencil test's failures": "renderer.clear(BG, stencil=0)\n"
                "with stencil.state('ALWAYS', 0, fail='INCR'):\n"
                "    renderer.draw(objects, camera, (), state=scene.RenderState(cull='BACK', lighting=False))\n"
                "return renderer.target.read_stencil()",
            "depth test off": "renderer.clear(BG, stencil=0)\n"
                "with stencil.state('ALWAYS', 0, zfail='INCR', zpass='INCR'):\n"
                "    renderer.draw(objects, camera, (), state=scene.RenderState(cull='BACK', lighting=False, depth_test=False))\n"
                "return renderer.target.read_stencil()",
        },
    },
    "06_result.ipynb": {
        "06_ex1": {
            "a single rounding": "return np.round(np.asarray(D, float) * a * a).astype(np.uint8)",
            "truncated, not rounded": "return np.floor(np.floor(np.asarray(D, float) * a) * a).astype(np.uint8)",
            "darkened once": "return np.round(np.asarray(D, float) * a).astype(np.uint8)",
        },
        "06_ex2": {
            "every fragment drawn (no test)": "return [True] * n, [start + k + 1 for k in range(n)]",
            "the stencil counts the failures too": "drawn, values, s = [], [], start\n"
                "for _ in range(n):\n    drawn.append(s == 1)\n    s += 1\n    values.append(s)\n"
                "return drawn, values",
            "the start value ignored": "drawn, values, s = [], [], 1\n"
                "for _ in range(n):\n    passes = s == 1\n    drawn.append(passes)\n"
                "    if passes:\n        s += 1\n    values.append(s)\nreturn drawn, values",
        },
        "06_ex3": {
            "d ignored (points mirrored across the plane through the origin)":
                "v, p = np.asarray(vector, float), np.asarray(plane, float)\n"
                "k = (p[:3] @ v[:3]) / (p[:3] @ p[:3])\nreturn v - 2 * k * np.r_[p[:3], 0.0]",
            "w mirrored too": "v, p = np.asarray(vector, float), np.asarray(plane, float)\n"
                "k = (p[:3] @ v[:3] + p[3] * v[3]) / (p[:3] @ p[:3])\nreturn v - 2 * k * p",
            "normal assumed unit": "v, p = np.asarray(vector, float), np.asarray(plane, float)\n"
                "k = p[:3] @ v[:3] + p[3] * v[3]\nreturn v - 2 * k * np.r_[p[:3], 0.0]",
        },
        "06_ex4": {
            "the distance to the point itself": "distance = np.linalg.norm(np.asarray(point, float) - np.asarray(eye, float))\n"
                                                "return np.exp(-(density * distance) ** 2)",
            "GL_EXP instead of GL_EXP2": "mirrored = np.asarray(point, float) * [1, -1, 1]\n"
                "return np.exp(-density * np.linalg.norm(mirrored - np.asarray(eye, float)))",
            "only the way down to the floor": "eye = np.asarray(eye, float)\npoint = np.asarray(point, float)\n"
                "mirrored = point * [1, -1, 1]\nX = eye + eye[1] / (eye[1] - mirrored[1]) * (mirrored - eye)\n"
                "return np.exp(-(density * np.linalg.norm(X - eye)) ** 2)",
        },
        "06_ex5": {
            "step 1 keeps the stencil (KEEP, not REPLACE)":
                "floor_into_stencil = stencil.state('ALWAYS', 1)\n"
                "reflections_on_floor = stencil.state('EQUAL', 1)\n"
                "shadows_once = stencil.state('EQUAL', 1, zpass='INCR')",
            "reflections under ALWAYS (they spill)":
                "floor_into_stencil = stencil.state('ALWAYS', 1, zpass='REPLACE')\n"
                "reflections_on_floor = stencil.state('ALWAYS', 1)\n"
                "shadows_once = stencil.state('EQUAL', 1, zpass='INCR')",
            "shadows without the guard (KEEP)":
                "floor_into_stencil = stencil.state('ALWAYS', 1, zpass='REPLACE')\n"
                "reflections_on_floor = stencil.state('EQUAL', 1)\n"
                "shadows_once = stencil.state('EQUAL', 1)",
            "the wrong compare function (NOTEQUAL) for the reflections":
                "floor_into_stencil = stencil.state('ALWAYS', 1, zpass='REPLACE')\n"
                "reflections_on_floor = stencil.state('NOTEQUAL', 1)\n"
                "shadows_once = stencil.state('EQUAL', 1, zpass='INCR')",
        },
    },
}

CHAPTERS = nbrun.chapters()


def exercises(nb):
    """grade_id stem -> (solution cell, check cell) for every exercise of a notebook."""
    found = {}
    for c in nb.cells:
        t = student.tags(c)
        if "solution" in t or "check" in t:
            found.setdefault(nbrun.exercise_id(c), {})["solution" if "solution" in t else "check"] = c
    return found


@pytest.mark.parametrize("name", CHAPTERS)
def test_every_exercise_is_marked_for_both_routes(name):
    """Solution cells mark their answer and carry nbgrader's metadata; check cells are graded and assert with messages."""
    nb = nbrun.read(name)
    found = exercises(nb)
    assert None not in found, f"{name}: a solution or check cell has no nbgrader grade_id"
    for ex, cells in found.items():
        assert set(cells) == {"solution", "check"}, f"{name} {ex}: needs one solution cell and one check cell"
        sol, chk = cells["solution"], cells["check"]
        assert student.has_markers(sol.source), f"{name} {ex}: the solution has no {student.BEGIN} region"
        g = sol.metadata["nbgrader"]
        assert g["solution"] and not g["grade"] and not g["locked"], f"{name} {ex}: solution metadata {g}"
        g = chk.metadata["nbgrader"]
        assert g["grade"] and not g["solution"] and g["locked"] and g["points"] > 0, f"{name} {ex}: check {g}"
        for node in ast.walk(ast.parse(chk.source)):
            if isinstance(node, ast.Assert):
                assert node.msg is not None, (f"{name} {ex}: `assert {ast.unparse(node.test)}` has no message "
                                              "(say what was expected, what came out, and a hint)")
        assert len(WRONG.get(name, {}).get(ex, {})) >= 2, f"{name} {ex}: WRONG needs two or more wrong answers"
    assert set(WRONG.get(name, {})) <= set(found), f"{name}: WRONG names exercises the notebook does not have"


@pytest.mark.parametrize("name", [n for n in CHAPTERS if n in WRONG])
def test_checks_pass_the_solution_and_reject_every_wrong_answer(name):
    nb, trials = nbrun.trial_notebook(nbrun.read(name), WRONG[name])
    errs = nbrun.errors(nb)
    problems, rejected = [], {}
    for i, err in enumerate(errs):
        kind, ex, what = trials.get(i, ("cell", None, None))
        if kind == "wrong":
            if err is None:
                problems.append(f"{ex}: the check PASSES the wrong answer {what!r}")
            elif err[0] != "AssertionError" or not err[1].strip():
                problems.append(f"{ex}: the wrong answer {what!r} fails with {err[0]}: {err[1]!r}, not with an "
                                "assertion that says why")
            else:
                rejected.setdefault(ex, []).append(what)
        elif kind == "wrong-answer":
            continue                  # a wrong answer may itself raise; its check must still fail
        elif err is not None:
            where = f"{ex}'s {kind} cell" if ex else f"cell {i}"
            problems.append(f"{where} fails: {err[0]}: {err[1][:300]}")
    print(f"\n{name}: " + "; ".join(f"{ex} rejects {len(v)} wrong answers" for ex, v in sorted(rejected.items())))
    # the same run, looked at as a student sees it: every picture opaque, the framebuffer's own RGB
    problems += nbrun.shown_problems(nb)
    assert not problems, "\n".join(problems)
