"""Every exercise's check passes the notebook's own solution and judges the mistakes students make as a careful
teaching assistant would.

For each exercise (an nbgrader grade_id shared by its solution cell and its check cell) WRONG holds five or more
plausible wrong answers (sign errors, a forgotten term, a transposed or mis-scaled matrix, degrees for radians, a
hard-coded value that fits one case, the library's own function where the task says write it, malformed answers),
and RIGHT a few other right answers (chapter 03's ZERO guard in the lab, ...). Each replaces the solution's BEGIN/END
SOLUTION region, then the check runs. What it earns is read from the executed check cell with nbgrader's own
`determine_grade` (its documented rule where nbgrader is not installed), as `nbgrader autograde` reads it: a wrong answer earns nothing, or, in an exercise of several
parts, exactly the parts it gets right (the score given with it); a right one earns the cell's points.

Each chapter is executed once, in a kernel, with every trial run just before the notebook's own solution and
check, so the rest of the notebook runs as usual; the later tests read that same run.
Run with -s to print, per chapter, what each check gave each wrong answer.
"""
import ast
import functools
import re

import pytest

import nbrun
import student

try:                                     # nbgrader's own reading of a grade cell (the instructor's install)
    from nbgrader.utils import determine_grade
except ImportError:                      # a student's install: the same rule, as nbgrader 0.9.6 documents and codes it
    determine_grade = None

LIB = "the library's own function"      # the label of every write-it-yourself trial (point 3 of issue 23)
LAB = ("floor_into_stencil = stencil.state({0})\nreflections_on_floor = stencil.state({1})\n"
       "shadows_once = stencil.state({2})")

# exercise -> {what the student got wrong: the answer that replaces the solution region, or (answer, points earned)}
WRONG = {
    "00_introduction.ipynb": {
        "00_ex1": {
            "z_ndc stored as it is": "return np.asarray(z_ndc, float)",
            "halved, not shifted": "return np.asarray(z_ndc, float) / 2.0",
            "near and far swapped": "return (1.0 - np.asarray(z_ndc, float)) / 2.0",
            "shifted, not halved": "return np.asarray(z_ndc, float) + 1.0",
            "the value seen from 8 units up, hard-coded": "return 0.97222",
            "clamped to [0, 1], not mapped": "return np.clip(np.asarray(z_ndc, float), 0.0, 1.0)",
            "one number only (float() of an array)": "return (float(z_ndc) + 1.0) / 2.0",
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
            "width and height swapped in the aspect": "w, h = size\n"
                              "clip = camera.projection(h / w) @ camera.view() @ np.r_[np.asarray(point, float), 1.0]\n"
                              "ndc = clip[:3] / clip[3]\n"
                              "return int((1 - ndc[1]) / 2 * h), int((ndc[0] + 1) / 2 * w)",
            "the first probe's pixel, hard-coded": "return 33, 57",
            LIB: "px, _w = T.to_screen([point], camera, size)\nreturn int(px[0, 1]), int(px[0, 0])",
        },
        "00_ex3": {
            "pixels counted, not a fraction": "floor_fraction = float((stencil_values == 1).sum())",
            "the part without floor": "floor_fraction = float((stencil_values == 0).mean())",
            "one row only": "floor_fraction = float((stencil_values[stencil_values.shape[0] // 2] == 1).mean())",
            "divided by the width only": "floor_fraction = float((stencil_values == 1).sum() / stencil_values.shape[1])",
            "rounded to two decimals": "floor_fraction = round(float((stencil_values == 1).mean()), 2)",
            "a guess": "floor_fraction = 0.25",
        },
    },
    "01_fog.ipynb": {
        "01_ex1": {
            "GL_EXP instead of GL_EXP2": "return np.clip(np.exp(-density * np.asarray(z, float)), 0, 1)",
            "only z squared": "return np.clip(np.exp(-density * np.asarray(z, float) ** 2), 0, 1)",
            "no minus sign, clamped": "return np.clip(np.exp((density * np.asarray(z, float)) ** 2), 0, 1)",
            "1 - f, the fog's share": "return 1 - np.exp(-(density * np.asarray(z, float)) ** 2)",
            "density squared, z not": "return np.exp(-(density ** 2) * np.asarray(z, float))",
            "math.exp: one distance only": "return math.exp(-(density * z) ** 2)",
            LIB: "return fog.fog_factor(z, 'exp2', density=density)",
        },
        "01_ex2": {
            "the 1/255 cut-off instead of 1/2": "if mode == 'linear':\n    return end - (end - start) / 255\n"
                                                "if mode == 'exp':\n    return math.log(255) / density\n"
                                                "return math.sqrt(math.log(255)) / density",
            "EXP2 without the square root": ("if mode == 'linear':\n    return (start + end) / 2\n"
                                             "return math.log(2) / density", 2 / 3),
            "density multiplied, not divided": ("if mode == 'linear':\n    return (start + end) / 2\n"
                                                "if mode == 'exp':\n    return math.log(2) * density\n"
                                                "return math.sqrt(math.log(2)) * density", 1 / 3),
            "LINEAR: start forgotten": ("if mode == 'linear':\n    return end / 2\n"
                                        "if mode == 'exp':\n    return math.log(2) / density\n"
                                        "return math.sqrt(math.log(2)) / density", 2 / 3),
            "ln 2 / density for every mode": ("return math.log(2) / density", 1 / 3),
            LIB: "return fog.cutoff_distance(mode, density=density, start=start, end=end, threshold=0.5)",
        },
        "01_ex3": {
            "aspect forgotten": "t = math.tan(math.radians(fovy) / 2)\n"
                                "return d * np.sqrt((x * t) ** 2 + (y * t) ** 2 + 1.0)",
            "degrees given to tan": "t = math.tan(fovy / 2)\n"
                                    "return d * np.sqrt((x * aspect * t) ** 2 + (y * t) ** 2 + 1.0)",
            "the depth itself (eye-plane)": "return d + 0 * x * y",
            "the whole field of view, not half": "t = math.tan(math.radians(fovy))\n"
                                                 "return d * np.sqrt((x * aspect * t) ** 2 + (y * t) ** 2 + 1.0)",
            "aspect on y": "t = math.tan(math.radians(fovy) / 2)\n"
                           "return d * np.sqrt((x * t) ** 2 + (y * aspect * t) ** 2 + 1.0)",
            "the squared distance": "t = math.tan(math.radians(fovy) / 2)\n"
                                    "return d ** 2 * ((x * aspect * t) ** 2 + (y * t) ** 2 + 1.0)",
            "the first camera's aspect, hard-coded": "t = math.tan(math.radians(fovy) / 2)\n"
                                                     "return d * np.sqrt((x * 1.5 * t) ** 2 + (y * t) ** 2 + 1.0)",
            LIB: "t = math.tan(math.radians(fovy) / 2)\n"
                 "p = np.stack(np.broadcast_arrays(x * aspect * t * d, y * t * d, -d + 0 * x * y), axis=-1)\n"
                 "return fog.fog_coordinate(p, 'radial')",
        },
        "01_ex4": {
            "f and 1 - f swapped": "f4 = math.exp(-0.1 * 8)\nmy_pixel = tuple(int(round(255 * ((1 - f4) * s + f4 * c))) "
                                   "for s, c in zip((0.9, 0.2, 0.1), (0.5, 0.6, 0.7)))",
            "EXP2 instead of EXP": "f4 = math.exp(-(0.1 * 8) ** 2)\nmy_pixel = tuple(int(round(255 * (f4 * s + (1 - f4) * c))) "
                                   "for s, c in zip((0.9, 0.2, 0.1), (0.5, 0.6, 0.7)))",
            "colours left in 0..1": "f4 = math.exp(-0.1 * 8)\nmy_pixel = tuple(f4 * s + (1 - f4) * c "
                                    "for s, c in zip((0.9, 0.2, 0.1), (0.5, 0.6, 0.7)))",
            "the fog colour forgotten": "f4 = math.exp(-0.1 * 8)\n"
                                        "my_pixel = tuple(int(round(255 * f4 * s)) for s in (0.9, 0.2, 0.1))",
            "the depth divided, not multiplied": "f4 = math.exp(-0.1 / 8)\nmy_pixel = tuple(int(round(255 * (f4 * s + "
                                                 "(1 - f4) * c))) for s, c in zip((0.9, 0.2, 0.1), (0.5, 0.6, 0.7)))",
            "(R, G) only": "my_pixel = (183, 96)",
        },
    },
    "02_blending.ipynb": {
        "02_ex1": {
            "factors swapped": "S, D = np.asarray(S, float), np.asarray(D, float)\n"
                               "return (1 - S[3]) * S[:3] + S[3] * D[:3]",
            "the destination forgotten": "S = np.asarray(S, float)\nreturn S[3] * S[:3]",
            "the destination's alpha used": "S, D = np.asarray(S, float), np.asarray(D, float)\n"
                                            "return D[3] * S[:3] + (1 - D[3]) * D[:3]",
            "plain sum, clamped": "return np.clip(np.asarray(S, float)[:3] + np.asarray(D, float)[:3], 0, 1)",
            "alpha applied twice": "S, D = np.asarray(S, float), np.asarray(D, float)\n"
                                   "return S[3] ** 2 * S[:3] + (1 - S[3]) * D[:3]",
            "RGBA returned": "S, D = np.asarray(S, float), np.asarray(D, float)\nreturn S[3] * S + (1 - S[3]) * D",
            "the task's pixel, hard-coded": "return np.array([0.375, 0.375, 0.625])",
            LIB: "return blending.blend(S, D, 'SRC_ALPHA', 'ONE_MINUS_SRC_ALPHA')[:3]",
        },
        "02_ex2": {
            "straight-alpha over (alpha applied twice)":
                "src, dst = np.asarray(src, float), np.asarray(dst, float)\n"
                "return np.clip(src * src[..., 3:4] + (1.0 - src[..., 3:4]) * dst, 0.0, 1.0)",
            "the destination's alpha": "src, dst = np.asarray(src, float), np.asarray(dst, float)\n"
                                       "return np.clip(src + (1.0 - dst[..., 3:4]) * dst, 0.0, 1.0)",
            "plain addition": "return np.clip(np.asarray(src, float) + np.asarray(dst, float), 0.0, 1.0)",
            "factors swapped": "src, dst = np.asarray(src, float), np.asarray(dst, float)\n"
                               "return np.clip((1.0 - src[..., 3:4]) * src + dst, 0.0, 1.0)",
            "alpha left out of the blend": "src, dst = np.asarray(src, float), np.asarray(dst, float)\n"
                "return np.concatenate([src[..., :3] + (1.0 - src[..., 3:4]) * dst[..., :3], src[..., 3:]], axis=-1)",
            "RGB only": "src, dst = np.asarray(src, float), np.asarray(dst, float)\n"
                        "return src[..., :3] + (1.0 - src[..., 3:4]) * dst[..., :3]",
            LIB: "return blending.blend(src, dst, 'ONE', 'ONE_MINUS_SRC_ALPHA')",
        },
        "02_ex3": {
            "additive": "multiply_factors = ('ONE', 'ONE')",
            "alpha instead of colour": "multiply_factors = ('DST_ALPHA', 'ZERO')",
            "both terms kept": "multiply_factors = ('DST_COLOR', 'SRC_COLOR')",
            "each colour squared": "multiply_factors = ('SRC_COLOR', 'DST_COLOR')",
            "the destination kept": "multiply_factors = ('DST_COLOR', 'ONE')",
            "the usual transparency": "multiply_factors = ('SRC_ALPHA', 'ONE_MINUS_SRC_ALPHA')",
            "one name only": "multiply_factors = 'DST_COLOR'",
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
            "as listed": "return list(objects)",
            "sorted by name": "return sorted(objects, key=lambda o: o.name)",
            "sorted in place, nothing returned": "def depth(obj):\n    lo, hi = obj.mesh.bounds()\n"
                             "    return -T.apply(camera.view() @ obj.model, (lo + hi) / 2)[2]\n"
                             "objects.sort(key=depth, reverse=True)",
            LIB: "return blending.sort_objects(objects, camera, 'back to front')",
        },
    },
    "03_shadows.ipynb": {
        "03_ex1": {
            "towards the sun (GL_POSITION's direction)":
                "ray = np.asarray(tip, float) - np.asarray(shadow, float)\nreturn ray / np.linalg.norm(ray)",
            "not normalised": "return np.asarray(shadow, float) - np.asarray(tip, float)",
            "horizontal only": "ray = (np.asarray(shadow, float) - np.asarray(tip, float)) * [1, 0, 1]\n"
                               "return ray / np.linalg.norm(ray)",
            "the shadow's position as a direction": "ray = np.asarray(shadow, float)\nreturn ray / np.linalg.norm(ray)",
            "divided by the height, not the length": "ray = np.asarray(shadow, float) - np.asarray(tip, float)\n"
                                                     "return ray / abs(ray[1])",
            "the first pole's ray, hard-coded": "ray = np.array([0.8, -1.0, -0.3])\nreturn ray / np.linalg.norm(ray)",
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
            "dropped along the normal": "P = np.asarray(points, float)\nn, d = np.asarray(plane[:3], float), float(plane[3])\n"
                                        "return P - ((P @ n + d) / (n @ n))[:, None] * n",
            "the lamp taken for a sun": "P = np.asarray(points, float)\nn, d = np.asarray(plane[:3], float), float(plane[3])\n"
                                        "Dir = -np.asarray(light_pos, float)\nalpha = -(P @ n + d) / (Dir @ n)\n"
                                        "return P + alpha[:, None] * Dir",
            LIB + " (the shadow matrix)": "return shadows.transform_with_w(points, shadows.shadow_matrix(plane, "
                                          "(*light_pos, 1.0)))[0]",
            LIB + " (ray_hits)": "return shadows.ray_hits(points, plane, (*light_pos, 1.0))",
        },
        "03_ex3": {
            "darkness and alpha swapped": "return np.round(np.asarray(floor_rgb, float) * darkness)",
            "darkness subtracted": "return np.round(np.asarray(floor_rgb, float) - 255 * darkness)",
            "in 0..1, not 0..255": "return np.asarray(floor_rgb, float) / 255 * (1.0 - darkness)",
            "darkness 0.35 hard-coded": "return np.round(np.asarray(floor_rgb, float) * 0.65)",
            "darkened twice": "return np.round(np.asarray(floor_rgb, float) * (1.0 - darkness) ** 2)",
            LIB: "from glfx import blending\n"
                 "D = np.c_[np.asarray(floor_rgb, float) / 255, np.ones(len(floor_rgb))]\n"
                 "S = np.broadcast_to([0.0, 0.0, 0.0, 1.0 - darkness], D.shape)\n"
                 "return np.round(blending.blend(S, D, 'ZERO', 'SRC_ALPHA')[:, :3] * 255)",
        },
        "03_ex4": {
            "EQUAL 5, KEEP (no guard)": "MY_STENCIL = dict(func='EQUAL', ref=5)",
            "ALWAYS, ZERO (no floor test)": "MY_STENCIL = dict(func='ALWAYS', ref=5, zpass='ZERO')",
            "EQUAL 5, INCR (darkened once, but ends at 6)": "MY_STENCIL = dict(func='EQUAL', ref=5, zpass='INCR')",
            "EQUAL 1, ZERO (the old floor value)": "MY_STENCIL = dict(func='EQUAL', ref=1, zpass='ZERO')",
            "NOTEQUAL 0, ZERO (passes where other passes wrote 1-4)":
                "MY_STENCIL = dict(func='NOTEQUAL', ref=0, zpass='ZERO')",
            "LESS 0, ZERO (anything above 0)": "MY_STENCIL = dict(func='LESS', ref=0, zpass='ZERO')",
            "EQUAL 5 under the mask 0x04, ZERO (4 passes too)":
                "MY_STENCIL = dict(func='EQUAL', ref=5, mask=0x04, zpass='ZERO')",
            "a tuple, not a dict": "MY_STENCIL = ('EQUAL', 5, 'ZERO')",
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
            "transposed": "a, b, c, d = (float(v) for v in plane)\nn = np.array([a, b, c])\nm = np.eye(4)\n"
                          "m[:3, :3] -= 2 * np.outer(n, n) / (n @ n)\nm[:3, 3] = -2 * d * n / (n @ n)\nreturn m.T",
            "the translation's sign": "a, b, c, d = (float(v) for v in plane)\nn = np.array([a, b, c])\nm = np.eye(4)\n"
                                      "m[:3, :3] -= 2 * np.outer(n, n) / (n @ n)\nm[:3, 3] = 2 * d * n / (n @ n)\nreturn m",
            "d not divided by |n|": "a, b, c, d = (float(v) for v in plane)\nn = np.array([a, b, c])\nm = np.eye(4)\n"
                                    "m[:3, :3] -= 2 * np.outer(n, n) / (n @ n)\nm[:3, 3] = -2 * d * n / np.sqrt(n @ n)\n"
                                    "return m",
            LIB: "return reflections.reflection_matrix(plane)",
        },
        "04_ex2": {
            "always CW through a mirror matrix": "return 'CCW' if np.allclose(matrix, np.eye(4)) else 'CW'",
            "the sign of the y entry": "return 'CW' if np.asarray(matrix, float)[1, 1] < 0 else 'CCW'",
            "determinant's sign reversed": "return 'CW' if np.linalg.det(np.asarray(matrix, float)[:3, :3]) > 0 else 'CCW'",
            "CW whenever a diagonal entry is negative": "return 'CW' if np.any(np.diag(np.asarray(matrix, float))[:3] "
                                                        "< 0) else 'CCW'",
            "always CW": "return 'CW'",
            "a boolean, not a winding": "return bool(np.linalg.det(np.asarray(matrix, float)[:3, :3]) < 0)",
            LIB: "return reflections.front_face_for(matrix)",
        },
        "04_ex3": {
            "the marker itself, not mirrored": "clip = cam.projection(1.0) @ cam.view() @ np.r_[MARK, 1.0]\n"
                                              "ndc = clip[:3] / clip[3]\nmy_pixel = ((ndc[0] + 1) * 64, (1 - ndc[1]) * 64)",
            "y not flipped": "clip = cam.projection(1.0) @ cam.view() @ np.r_[MARK * [1, -1, 1], 1.0]\n"
                             "ndc = clip[:3] / clip[3]\nmy_pixel = ((ndc[0] + 1) * 64, (ndc[1] + 1) * 64)",
            "no divide by w": "clip = cam.projection(1.0) @ cam.view() @ np.r_[MARK * [1, -1, 1], 1.0]\n"
                              "my_pixel = ((clip[0] + 1) * 64, (1 - clip[1]) * 64)",
            "(y, x) instead of (x, y)": "clip = cam.projection(1.0) @ cam.view() @ np.r_[MARK * [1, -1, 1], 1.0]\n"
                                        "ndc = clip[:3] / clip[3]\nmy_pixel = ((1 - ndc[1]) * 64, (ndc[0] + 1) * 64)",
            "x scaled by 120, not 128": "clip = cam.projection(1.0) @ cam.view() @ np.r_[MARK * [1, -1, 1], 1.0]\n"
                                        "ndc = clip[:3] / clip[3]\nmy_pixel = ((ndc[0] + 1) * 60, (1 - ndc[1]) * 64)",
            "mirrored in x, not y": "clip = cam.projection(1.0) @ cam.view() @ np.r_[MARK * [-1, 1, 1], 1.0]\n"
                                    "ndc = clip[:3] / clip[3]\nmy_pixel = ((ndc[0] + 1) * 64, (1 - ndc[1]) * 64)",
        },
        "04_ex4": {
            "the forbidden shortcut (|eye - p'|, no X)": (
                "eye, plane, point = (np.asarray(v, float) for v in (eye, plane, point))\n"
                "n, d = plane[:3], plane[3]\nimage = point - 2 * (n @ point + d) / (n @ n) * n\n"
                "return np.linalg.norm(eye - image), image", 0.5),
            "X = the foot of the point on the mirror":
                "eye, plane, point = (np.asarray(v, float) for v in (eye, plane, point))\n"
                "n, d = plane[:3], plane[3]\nX = point - (n @ point + d) / (n @ n) * n\n"
                "return np.linalg.norm(X - eye) + np.linalg.norm(point - X), X",
            "the straight line eye -> point": (
                "eye, plane, point = (np.asarray(v, float) for v in (eye, plane, point))\n"
                "n, d = plane[:3], plane[3]\nimage = point - 2 * (n @ point + d) / (n @ n) * n\n"
                "s_eye, s_img = n @ eye + d, n @ image + d\nX = eye + s_eye / (s_eye - s_img) * (image - eye)\n"
                "return np.linalg.norm(point - eye), X", 0.5),
            "d forgotten where the line meets the mirror":
                "eye, plane, point = (np.asarray(v, float) for v in (eye, plane, point))\n"
                "n, d = plane[:3], plane[3]\nimage = point - 2 * (n @ point + d) / (n @ n) * n\n"
                "s_eye, s_img = n @ eye, n @ image\nX = eye + s_eye / (s_eye - s_img) * (image - eye)\n"
                "return np.linalg.norm(X - eye) + np.linalg.norm(point - X), X",
            "(X, length) swapped":
                "eye, plane, point = (np.asarray(v, float) for v in (eye, plane, point))\n"
                "n, d = plane[:3], plane[3]\nimage = point - 2 * (n @ point + d) / (n @ n) * n\n"
                "s_eye, s_img = n @ eye + d, n @ image + d\nX = eye + s_eye / (s_eye - s_img) * (image - eye)\n"
                "return X, np.linalg.norm(X - eye) + np.linalg.norm(point - X)",
            LIB: "eye, plane, point = (np.asarray(v, float) for v in (eye, plane, point))\n"
                 "n, d = plane[:3], plane[3]\nimage = point - 2 * (n @ point + d) / (n @ n) * n\n"
                 "s_eye, s_img = n @ eye + d, n @ image + d\nX = eye + s_eye / (s_eye - s_img) * (image - eye)\n"
                 "return reflections.path_length(eye, plane, point[None])[0], X",
        },
    },
    "05_stencil.ipynb": {
        "05_ex1": {
            "the mask on the reference only": ("s = np.asarray(stored)\nr = ref & mask\n"
                "return {'NEVER': s < 0, 'LESS': r < s, 'LEQUAL': r <= s, 'GREATER': r > s, 'GEQUAL': r >= s,\n"
                "        'EQUAL': r == s, 'NOTEQUAL': r != s, 'ALWAYS': s >= 0}[func]", 0.5),
            "the mask on the stored value only": ("s = np.asarray(stored) & mask\nr = ref\n"
                "return {'NEVER': s < 0, 'LESS': r < s, 'LEQUAL': r <= s, 'GREATER': r > s, 'GEQUAL': r >= s,\n"
                "        'EQUAL': r == s, 'NOTEQUAL': r != s, 'ALWAYS': s >= 0}[func]", 0.5),
            "no mask": ("s, r = np.asarray(stored), ref\n"
                "return {'NEVER': s < 0, 'LESS': r < s, 'LEQUAL': r <= s, 'GREATER': r > s, 'GEQUAL': r >= s,\n"
                "        'EQUAL': r == s, 'NOTEQUAL': r != s, 'ALWAYS': s >= 0}[func]", 0.5),
            "stored on the left": "r, s = ref & mask, np.asarray(stored) & mask\n"
                "return {'NEVER': s < 0, 'LESS': s < r, 'LEQUAL': s <= r, 'GREATER': s > r, 'GEQUAL': s >= r,\n"
                "        'EQUAL': r == s, 'NOTEQUAL': r != s, 'ALWAYS': s >= 0}[func]",
            "LESS and LEQUAL swapped": "r, s = ref & mask, np.asarray(stored) & mask\n"
                "return {'NEVER': s < 0, 'LESS': r <= s, 'LEQUAL': r < s, 'GREATER': r > s, 'GEQUAL': r >= s,\n"
                "        'EQUAL': r == s, 'NOTEQUAL': r != s, 'ALWAYS': s >= 0}[func]",
            "ALWAYS and NEVER as one boolean": ("r, s = ref & mask, np.asarray(stored) & mask\n"
                "return {'NEVER': False, 'LESS': r < s, 'LEQUAL': r <= s, 'GREATER': r > s, 'GEQUAL': r >= s,\n"
                "        'EQUAL': r == s, 'NOTEQUAL': r != s, 'ALWAYS': True}[func]", 0.5),
            LIB: "return stencil_test(func, ref, mask, stored)",
        },
        "05_ex2": {
            "INCR wraps": ("v = np.asarray(value, np.int64)\n"
                          "result = {'KEEP': v, 'ZERO': 0 * v, 'REPLACE': 0 * v + ref, 'INCR': (v + 1) % 256,\n"
                          "          'DECR': np.maximum(v - 1, 0), 'INVERT': 255 - v, 'INCR_WRAP': (v + 1) % 256,\n"
                          "          'DECR_WRAP': (v - 1) % 256}[op]\n"
                          "return (v & ~writemask) | (result & writemask)", 0.5),
            "write mask ignored": ("v = np.asarray(value, np.int64)\n"
                          "return {'KEEP': v, 'ZERO': 0 * v, 'REPLACE': 0 * v + ref, 'INCR': np.minimum(v + 1, 255),\n"
                          "        'DECR': np.maximum(v - 1, 0), 'INVERT': 255 - v, 'INCR_WRAP': (v + 1) % 256,\n"
                          "        'DECR_WRAP': (v - 1) % 256}[op]", 0.5),
            "write mask zeroes the other bits": ("v = np.asarray(value, np.int64)\n"
                          "result = {'KEEP': v, 'ZERO': 0 * v, 'REPLACE': 0 * v + ref, 'INCR': np.minimum(v + 1, 255),\n"
                          "          'DECR': np.maximum(v - 1, 0), 'INVERT': 255 - v, 'INCR_WRAP': (v + 1) % 256,\n"
                          "          'DECR_WRAP': (v - 1) % 256}[op]\n"
                          "return result & writemask", 0.5),
            "uint8 arithmetic (255 + 1 wraps)": ("v = np.asarray(value)\n"
                          "result = {'KEEP': v, 'ZERO': 0 * v, 'REPLACE': 0 * v + ref, 'INCR': np.minimum(v + 1, 255),\n"
                          "          'DECR': np.where(v > 0, v - 1, 0), 'INVERT': 255 - v, 'INCR_WRAP': v + 1,\n"
                          "          'DECR_WRAP': v - 1}[op]\n"
                          "return (v & ~writemask) | (result & writemask)", 0.5),
            "REPLACE keeps the stored value": ("v = np.asarray(value, np.int64)\n"
                          "result = {'KEEP': v, 'ZERO': 0 * v, 'REPLACE': v, 'INCR': np.minimum(v + 1, 255),\n"
                          "          'DECR': np.maximum(v - 1, 0), 'INVERT': 255 - v, 'INCR_WRAP': (v + 1) % 256,\n"
                          "          'DECR_WRAP': (v - 1) % 256}[op]\n"
                          "return (v & ~writemask) | (result & writemask)", 0.5),
            "INCR wraps and the write mask ignored": "v = np.asarray(value, np.int64)\n"
                          "return {'KEEP': v, 'ZERO': 0 * v, 'REPLACE': 0 * v + ref, 'INCR': (v + 1) % 256,\n"
                          "        'DECR': np.maximum(v - 1, 0), 'INVERT': 255 - v, 'INCR_WRAP': (v + 1) % 256,\n"
                          "        'DECR_WRAP': (v - 1) % 256}[op]",
            LIB: "return stencil_op(op, value, ref, writemask=writemask)",
        },
        "05_ex3": {
            "EQUAL 1 without the mask": "func3, ref3, mask3 = 'EQUAL', 1, 0xFF",
            "NOTEQUAL 0 (includes 2)": "func3, ref3, mask3 = 'NOTEQUAL', 0, 0xFF",
            "the comparison the wrong way round": "func3, ref3, mask3 = 'GEQUAL', 1, 0xFF",
            "EQUAL 1 under 0x03 (3 fails)": "func3, ref3, mask3 = 'EQUAL', 1, 0x03",
            "NOTEQUAL 2 (includes 0)": "func3, ref3, mask3 = 'NOTEQUAL', 2, 0xFF",
            "a made-up function": "func3, ref3, mask3 = 'ODD', 1, 0x01",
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
            "zfail REPLACE: a mark, not a count": "renderer.clear(BG, stencil=0)\n"
                "with stencil.state('ALWAYS', 1, zfail='REPLACE'):\n"
                "    renderer.draw(objects, camera, (), state=scene.RenderState(cull='BACK', lighting=False))\n"
                "return renderer.target.read_stencil()",
            "the stencil not cleared": "with stencil.state('ALWAYS', 0, zfail='INCR'):\n"
                "    renderer.draw(objects, camera, (), state=scene.RenderState(cull='BACK', lighting=False))\n"
                "return renderer.target.read_stencil()",
            "back faces not culled": "renderer.clear(BG, stencil=0)\n"
                "with stencil.state('ALWAYS', 0, zfail='INCR'):\n"
                "    renderer.draw(objects, camera, (), state=scene.RenderState(cull=None, lighting=False))\n"
                "return renderer.target.read_stencil()",
        },
    },
    "06_result.ipynb": {
        "06_ex1": {
            "a single rounding": "return np.round(np.asarray(D, float) * a * a).astype(np.uint8)",
            "truncated, not rounded": "return np.floor(np.floor(np.asarray(D, float) * a) * a).astype(np.uint8)",
            "darkened once": "return np.round(np.asarray(D, float) * a).astype(np.uint8)",
            "the colour in 0..1": "return np.asarray(D, float) / 255 * a * a",
            "alpha 0.5 hard-coded": "return np.round(np.round(np.asarray(D, float) * 0.5) * 0.5).astype(np.uint8)",
            LIB: "rgba = np.concatenate([np.asarray(D, float) / 255, np.ones(np.shape(D)[:-1] + (1,))], axis=-1)\n"
                 "s = np.broadcast_to([0.0, 0.0, 0.0, a], rgba.shape)\n"
                 "once = blending.quantize(blending.blend(s, rgba, 'ZERO', 'SRC_ALPHA'))\n"
                 "return np.round(blending.quantize(blending.blend(s, once, 'ZERO', 'SRC_ALPHA'))[..., :3] * 255)",
        },
        "06_ex2": {
            "every fragment drawn (no test)": "return [True] * n, [start + k + 1 for k in range(n)]",
            "the stencil counts the failures too": "drawn, values, s = [], [], start\n"
                "for _k in range(n):\n    drawn.append(s == 1)\n    s += 1\n    values.append(s)\n"
                "return drawn, values",
            "the start value ignored": "drawn, values, s = [], [], 1\n"
                "for _k in range(n):\n    passes = s == 1\n    drawn.append(passes)\n"
                "    if passes:\n        s += 1\n    values.append(s)\nreturn drawn, values",
            "drawn right, every fragment incrementing": ("drawn = [k == 0 and start == 1 for k in range(n)]\n"
                                                         "return drawn, [start + k + 1 for k in range(n)]", 0.5),
            "the values before each fragment, not after": ("drawn, values, s = [], [], start\n"
                "for _k in range(n):\n    values.append(s)\n    passes = s == 1\n    drawn.append(passes)\n"
                "    if passes:\n        s += 1\nreturn drawn, values", 0.5),
            "n + 1 values": "drawn, values, s = [], [start], start\n"
                "for _k in range(n):\n    passes = s == 1\n    drawn.append(passes)\n"
                "    if passes:\n        s += 1\n    values.append(s)\nreturn drawn, values",
            LIB: "from glfx.stencil import stencil_op, stencil_test\n"
                 "drawn, values, s = [], [], start\n"
                 "for _k in range(n):\n    passes = bool(stencil_test('EQUAL', 1, 0xFF, s))\n    drawn.append(passes)\n"
                 "    s = int(stencil_op('INCR' if passes else 'KEEP', s, 1))\n    values.append(s)\n"
                 "return drawn, values",
        },
        "06_ex3": {
            "d ignored (points mirrored across the plane through the origin)": (
                "v, p = np.asarray(vector, float), np.asarray(plane, float)\n"
                "k = (p[:3] @ v[:3]) / (p[:3] @ p[:3])\nreturn v - 2 * k * np.r_[p[:3], 0.0]", 0.5),
            "w mirrored too": "v, p = np.asarray(vector, float), np.asarray(plane, float)\n"
                "k = (p[:3] @ v[:3] + p[3] * v[3]) / (p[:3] @ p[:3])\nreturn v - 2 * k * p",
            "normal assumed unit": "v, p = np.asarray(vector, float), np.asarray(plane, float)\n"
                "k = p[:3] @ v[:3] + p[3] * v[3]\nreturn v - 2 * k * np.r_[p[:3], 0.0]",
            "factor 2 missing": "v, p = np.asarray(vector, float), np.asarray(plane, float)\n"
                "k = (p[:3] @ v[:3] + p[3] * v[3]) / (p[:3] @ p[:3])\nreturn v - k * np.r_[p[:3], 0.0]",
            LIB + " (reflection_matrix)": "return reflections.reflection_matrix(plane) @ np.asarray(vector, float)",
            LIB + " (Light.transformed)": "p = np.asarray(plane, float)\nn = p[:3]\nm = np.eye(4)\n"
                "m[:3, :3] -= 2 * np.outer(n, n) / (n @ n)\nm[:3, 3] = -2 * p[3] * n / (n @ n)\n"
                "return np.asarray(scene.Light(tuple(vector)).transformed(m).vector)",
        },
        "06_ex4": {
            "the distance to the point itself": "distance = np.linalg.norm(np.asarray(point, float) - np.asarray(eye, float))\n"
                                                "return np.exp(-(density * distance) ** 2)",
            "GL_EXP instead of GL_EXP2": "mirrored = np.asarray(point, float) * [1, -1, 1]\n"
                "return np.exp(-density * np.linalg.norm(mirrored - np.asarray(eye, float)))",
            "only the way down to the floor": "eye = np.asarray(eye, float)\npoint = np.asarray(point, float)\n"
                "mirrored = point * [1, -1, 1]\nX = eye + eye[1] / (eye[1] - mirrored[1]) * (mirrored - eye)\n"
                "return np.exp(-(density * np.linalg.norm(X - eye)) ** 2)",
            "density not squared": "mirrored = np.asarray(point, float) * [1, -1, 1]\n"
                "return np.exp(-density * np.linalg.norm(mirrored - np.asarray(eye, float)) ** 2)",
            "the final scene's camera, hard-coded": "mirrored = np.asarray(point, float) * [1, -1, 1]\n"
                "distance = np.linalg.norm(mirrored - np.array([2.4723, 2.9290, 4.2821]))\n"
                "return np.exp(-(density * distance) ** 2)",
            LIB: "from glfx import fog\n"
                 "return fog.fog_factor(reflections.path_length(eye, (0, 1, 0, 0), np.asarray(point)[None])[0], "
                 "'exp2', density=density)",
        },
        "06_ex5": {
            "step 1 keeps the stencil (KEEP, not REPLACE)": (LAB.format("'ALWAYS', 1", "'EQUAL', 1",
                                                                        "'EQUAL', 1, zpass='INCR'"), 2),
            "reflections under ALWAYS (they spill)": (LAB.format("'ALWAYS', 1, zpass='REPLACE'", "'ALWAYS', 1",
                                                                 "'EQUAL', 1, zpass='INCR'"), 2),
            "shadows without the guard (KEEP)": (LAB.format("'ALWAYS', 1, zpass='REPLACE'", "'EQUAL', 1",
                                                            "'EQUAL', 1"), 2),
            "the wrong compare function (NOTEQUAL) for the reflections": (
                LAB.format("'ALWAYS', 1, zpass='REPLACE'", "'NOTEQUAL', 1", "'EQUAL', 1, zpass='INCR'"), 2),
            "step 1 through the write mask 0": (LAB.format("'ALWAYS', 1, zpass='REPLACE', writemask=0", "'EQUAL', 1",
                                                           "'EQUAL', 1, zpass='INCR'"), 2),
            "reflections that INCR the floor's mark": (LAB.format("'ALWAYS', 1, zpass='REPLACE'",
                                                                  "'EQUAL', 1, zpass='INCR'", "'EQUAL', 1, zpass='INCR'"),
                                                       2),
            "no stencil test at all": LAB.format("'ALWAYS', 1", "'ALWAYS', 1", "'ALWAYS', 1"),
            "shadows on the reference's floor value 1, after a floor marked 3": (
                LAB.format("'ALWAYS', 3, zpass='REPLACE'", "'EQUAL', 3", "'EQUAL', 1, zpass='INCR'"), 2),
        },
    },
    "07_beyond.ipynb": {
        "07_ex1": {
            "INCR and DECR swapped between the faces": 'MY_ZFAIL = {"front": ("INCR_WRAP", "KEEP"), "back": ("DECR_WRAP", "KEEP")}',
            "z-pass's operations (where the depth test passes)":
                'MY_ZFAIL = {"front": ("KEEP", "INCR_WRAP"), "back": ("KEEP", "DECR_WRAP")}',
            "the saturating INCR / DECR in one pass": 'MY_ZFAIL = {"front": ("DECR", "KEEP"), "back": ("INCR", "KEEP")}',
            "both faces INCR_WRAP": 'MY_ZFAIL = {"front": ("INCR_WRAP", "KEEP"), "back": ("INCR_WRAP", "KEEP")}',
            "depth fail and depth pass swapped in the tuples":
                'MY_ZFAIL = {"front": ("KEEP", "DECR_WRAP"), "back": ("KEEP", "INCR_WRAP")}',
            "a tuple, not a dict": 'MY_ZFAIL = ("DECR_WRAP", "INCR_WRAP")',
            "an operation that is not OpenGL's": 'MY_ZFAIL = {"front": ("DECREMENT", "KEEP"), "back": ("INCR_WRAP", "KEEP")}',
        },
        "07_ex2": {
            "no back cap for the lamp": ('MY_CAPS = {"lamp": ("sides", "front_cap"), "sun": ("sides", "front_cap")}', 0.5),
            "no front caps": 'MY_CAPS = {"lamp": ("sides", "back_cap"), "sun": ("sides", "back_cap")}',
            "the sides only, as z-pass draws": 'MY_CAPS = {"lamp": ("sides",), "sun": ("sides",)}',
            "the caps without the sides": 'MY_CAPS = {"lamp": ("front_cap", "back_cap"), "sun": ("front_cap",)}',
            "one tuple for both lights": 'MY_CAPS = ("sides", "front_cap", "back_cap")',
            "a misspelt part for the lamp": ('MY_CAPS = {"lamp": ("sides", "front cap", "back_cap"), '
                                             '"sun": ("sides", "front_cap")}', 0.5),
        },
        "07_ex3": {
            "V @ P, the view applied last": "p = np.c_[np.asarray(points, float), np.ones(len(points))]\n"
                                            "clip = p @ (np.asarray(view_matrix) @ np.asarray(proj_matrix)).T\n"
                                            "return clip[:, :3] / clip[:, 3:4] * 0.5 + 0.5",
            "points as rows times S (S transposed)": "p = np.c_[np.asarray(points, float), np.ones(len(points))]\n"
                                                     "clip = p @ (np.asarray(proj_matrix) @ np.asarray(view_matrix))\n"
                                                     "return clip[:, :3] / clip[:, 3:4] * 0.5 + 0.5",
            "no division by w": "p = np.c_[np.asarray(points, float), np.ones(len(points))]\n"
                                "clip = p @ (np.asarray(proj_matrix) @ np.asarray(view_matrix)).T\n"
                                "return clip[:, :3] * 0.5 + 0.5",
            "left in [-1, 1]": "p = np.c_[np.asarray(points, float), np.ones(len(points))]\n"
                               "clip = p @ (np.asarray(proj_matrix) @ np.asarray(view_matrix)).T\n"
                               "return clip[:, :3] / clip[:, 3:4]",
            "the light's view only": "p = np.c_[np.asarray(points, float), np.ones(len(points))]\n"
                                     "clip = p @ np.asarray(view_matrix).T\n"
                                     "return clip[:, :3] / clip[:, 3:4] * 0.5 + 0.5",
            "(u, v) only": "p = np.c_[np.asarray(points, float), np.ones(len(points))]\n"
                           "clip = p @ (np.asarray(proj_matrix) @ np.asarray(view_matrix)).T\n"
                           "return clip[:, :2] / clip[:, 3:4] * 0.5 + 0.5",
            LIB: "return shadowmaps.map_coordinates(points, np.asarray(proj_matrix) @ np.asarray(view_matrix))",
        },
        "07_ex4": {
            "the bias added: the wrong sign": "bias = (constant + slope * np.asarray(tan_theta, float)) / resolution\n"
                                              "return np.asarray(z, float) + bias <= np.asarray(stored, float)",
            "the bias left in texels": "bias = constant + slope * np.asarray(tan_theta, float)\n"
                                       "return np.asarray(z, float) - bias <= np.asarray(stored, float)",
            "no slope-scaled part": "return np.asarray(z, float) - constant / resolution <= np.asarray(stored, float)",
            "the comparison reversed": "bias = (constant + slope * np.asarray(tan_theta, float)) / resolution\n"
                                       "return np.asarray(z, float) - bias >= np.asarray(stored, float)",
            "no bias at all": "return np.asarray(z, float) <= np.asarray(stored, float)",
            "the bias returned, not the verdict": "return (constant + slope * np.asarray(tan_theta, float)) / resolution",
            LIB: "return shadowmaps.compare_reference(np.asarray(stored)[None], z, None, None, None)[0] > 0",
        },
    },
}

# exercise -> {another right answer: the answer} (each earns the cell's points)
RIGHT = {
    "02_blending.ipynb": {"02_ex3": {"(ZERO, SRC_COLOR)": "multiply_factors = ('ZERO', 'SRC_COLOR')"}},
    "05_stencil.ipynb": {"05_ex3": {"NOTEQUAL 0 under the mask 1": "func3, ref3, mask3 = 'NOTEQUAL', 0, 0x01"},
                         "05_ex4": {"zfail INCR_WRAP": "renderer.clear(BG, stencil=0)\n"
                                    "with stencil.state('ALWAYS', 0, zfail='INCR_WRAP'):\n"
                                    "    renderer.draw(objects, camera, (), state=scene.RenderState(cull='BACK', "
                                    "lighting=False))\nreturn renderer.target.read_stencil()"}},
    "06_result.ipynb": {"06_ex5": {
        "chapter 03's ZERO guard": LAB.format("'ALWAYS', 1, zpass='REPLACE'", "'EQUAL', 1", "'EQUAL', 1, zpass='ZERO'"),
        "the floor marked 3 throughout": LAB.format("'ALWAYS', 3, zpass='REPLACE'", "'EQUAL', 3",
                                                    "'EQUAL', 3, zpass='INCR'"),
        "step 1 by INCR on the cleared stencil": LAB.format("'ALWAYS', 1, zpass='INCR'", "'EQUAL', 1",
                                                            "'EQUAL', 1, zpass='INCR'")}},
    "07_beyond.ipynb": {
        "07_ex1": {"OpenGL's names, GL_ prefixed": 'MY_ZFAIL = {"front": ("GL_DECR_WRAP", "GL_KEEP"), '
                                                  '"back": ("GL_INCR_WRAP", "GL_KEEP")}'},
        "07_ex2": {"the sun's back cap drawn too": 'MY_CAPS = {"lamp": ("sides", "front_cap", "back_cap"), '
                                                   '"sun": ("sides", "front_cap", "back_cap")}'},
        "07_ex3": {"S made first, the points as columns": "S = np.asarray(proj_matrix) @ np.asarray(view_matrix)\n"
                                                          "q = S @ np.c_[points, np.ones(len(points))].T\n"
                                                          "return (q[:3] / q[3]).T * 0.5 + 0.5"}},
}

# the tasks that ask the student to write what the library has: each check must reject the library's function
WRITE_IT_YOURSELF = {"00_ex2", "01_ex1", "01_ex2", "01_ex3", "02_ex1", "02_ex2", "02_ex4", "03_ex2", "03_ex3",
                     "04_ex1", "04_ex2", "04_ex4", "05_ex1", "05_ex2", "06_ex1", "06_ex2", "06_ex3", "06_ex4",
                     "07_ex3", "07_ex4"}
# malformed answers (issue 23 point 6): the words their message must hold, saying what shape or type was expected
MALFORMED = {("04_ex4", "(X, length) swapped"): "(length, X)",
             ("05_ex2", "uint8 arithmetic (255 + 1 wraps)"): "uint8",
             ("03_ex4", "a tuple, not a dict"): "dict",
             ("02_ex3", "one name only"): "tuple",
             ("02_ex1", "RGBA returned"): "shape",
             ("04_ex2", "a boolean, not a winding"): "\"CCW\" or \"CW\"",
             ("07_ex1", "a tuple, not a dict"): "a dict",
             ("07_ex2", "one tuple for both lights"): "a dict",
             ("07_ex4", "the bias returned, not the verdict"): "boolean"}

CHAPTERS = nbrun.chapters()


def exercises(nb):
    """grade_id stem -> {"solution": cell, "check": cell} for every exercise of a notebook."""
    found = {}
    for c in nb.cells:
        t = student.tags(c)
        if "solution" in t or "check" in t:
            found.setdefault(nbrun.exercise_id(c), {})["solution" if "solution" in t else "check"] = c
    return found


def _answer(entry):
    return entry if isinstance(entry, str) else entry[0]


def _earns(entry, points):
    return 0.0 if isinstance(entry, str) else entry[1] * (points if entry[1] <= 1 else 1)


@pytest.mark.parametrize("name", CHAPTERS)
def test_every_exercise_is_marked_and_tried_with_five_wrong_answers(name):
    """Solution cells mark their answer and carry nbgrader's metadata; check cells are graded; every exercise has
    five or more wrong answers, and every write-it-yourself one the library's own function among them."""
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
        wrong = WRONG.get(name, {}).get(ex, {})
        assert len(wrong) >= 5, f"{name} {ex}: WRONG holds {len(wrong)} wrong answers, five or more wanted"
        if ex in WRITE_IT_YOURSELF:
            assert any(k.startswith(LIB) for k in wrong), f"{name} {ex}: no trial of the library's own function"
    assert set(WRONG.get(name, {})) <= set(found), f"{name}: WRONG names exercises the notebook does not have"


def test_check_cells_are_one_call_with_no_words():
    """A check cell is a call of glfx.checks, identical in both editions: no tr(), no English of its own."""
    for name in CHAPTERS:
        for edition in (nbrun.read(name), nbrun.nbformat.read(nbrun.NOTEBOOKS / "fr" / name, as_version=4)):
            for c in edition.cells:
                if "check" in student.tags(c):
                    tree = ast.parse(c.source)
                    strings = [n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)]
                    assert c.source.startswith("checks.") and not strings and "tr(" not in c.source, \
                        f"{name} {nbrun.grade_id(c)}: {c.source!r}"


@functools.lru_cache(maxsize=None)
def run(name):
    """The chapter executed once with every trial: [(kind, exercise, answer name, check cell, record)]."""
    wrong = {ex: {k: _answer(v) for k, v in answers.items()} for ex, answers in WRONG.get(name, {}).items()}
    nb, trials = nbrun.trial_notebook(nbrun.read(name), wrong, RIGHT.get(name, {}))
    errs = nbrun.errors(nb)
    out, problems = [], []
    for i, err in enumerate(errs):
        kind, ex, what = trials.get(i, ("cell", None, None))
        if kind in ("wrong", "right"):
            out.append([kind, ex, what, nb.cells[i], None])
        elif kind == "record":
            out[-1][4] = nbrun.record_of(nb.cells[i])
        elif kind.endswith("answer"):
            continue                  # a wrong answer may itself raise; its check must still judge it
        elif err is not None:
            where = f"{ex}'s {kind} cell" if ex else f"cell {i} ({nb.cells[i].get('id')})"
            problems.append(f"{where} fails: {err[0]}: {err[1][:300]}")
    return out, problems, nbrun.shown_problems(nb)


def _score(cell):
    """(points earned, points) of an executed check cell, as nbgrader autograde reads them: an error or anything on
    stderr earns 0, a numeric result is partial credit, anything else the cell's points."""
    if determine_grade is not None:
        return determine_grade(cell)
    points = float(cell.metadata["nbgrader"]["points"])
    for o in cell.outputs:
        if o.output_type == "error" or (o.output_type == "stream" and o.name == "stderr"):
            return 0, points
        if o.output_type == "execute_result":
            try:
                return float(o["data"]["text/plain"]), points
            except (KeyError, ValueError):
                return points, points
    return points, points


@pytest.mark.parametrize("name", CHAPTERS)
def test_checks_pass_the_solution_and_judge_every_trial(name):
    """The solution earns full marks; every wrong answer earns exactly what it gets right (nothing, for most), and
    fails with a message, never a crash inside the check; every other right answer earns full marks."""
    trials, problems, shown = run(name)
    problems = list(problems)
    table = []
    for kind, ex, what, cell, _record in trials:
        earned, points = _score(cell)
        err = next(((o.get("ename"), o.get("evalue", "")) for o in cell.outputs if o.get("output_type") == "error"),
                   None)
        if kind == "right":
            if earned != points:
                problems.append(f"{ex}: the right answer {what!r} earns {earned} of {points}: {nbrun.text_of(cell)[:400]}")
            continue
        entry = WRONG[name][ex][what]
        want = _earns(entry, points)
        table.append(f"  {ex} {what!r}: {earned:g} of {points:g}")
        if earned is None or abs(earned - want) > 1e-3:
            problems.append(f"{ex}: the wrong answer {what!r} earns {earned} of {points}, not {want:g}: "
                            f"{nbrun.text_of(cell)[:400]}")
        elif want == 0 and (err is None or err[0] not in ("AssertionError", "NotImplementedError") or not err[1].strip()):
            problems.append(f"{ex}: the wrong answer {what!r} fails with {err}, not with an assertion that says why")
        elif want > 0 and "✗" not in nbrun.text_of(cell):
            problems.append(f"{ex}: the partly right answer {what!r} earns {earned} without saying what is wrong")
    print(f"\n{name}:\n" + "\n".join(table))
    problems += shown           # the same run, looked at as a student sees it: every picture opaque
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("name", CHAPTERS)
def test_every_write_it_yourself_check_rejects_the_library(name):
    """The library's own function, where the task says write it: less than full marks, and the message says that
    the task asks for it to be written (the function was unavailable while the answer ran)."""
    trials, _problems, _shown = run(name)
    seen = set()
    for kind, ex, what, cell, _record in trials:
        if kind == "wrong" and what.startswith(LIB):
            seen.add(ex)
            earned, points = _score(cell)
            text = nbrun.text_of(cell)
            assert earned < points and re.search(r"calls glfx\.\S+", text), (ex, what, earned, text[:400])
    assert seen == {ex for ex in WRITE_IT_YOURSELF if ex.startswith(name[:2])}


@pytest.mark.parametrize("name", CHAPTERS)
def test_malformed_answers_say_what_was_expected(name):
    trials, _problems, _shown = run(name)
    for kind, ex, what, cell, _record in trials:
        words = MALFORMED.get((ex, what))
        if kind == "wrong" and words:
            text = nbrun.text_of(cell)
            assert words in text, (ex, what, text[:400])


NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:e-?\d+)?")


def _numbers(text):
    return [float(x) for x in NUMBER.findall(text)]


@pytest.mark.parametrize("name", CHAPTERS)
def test_no_failure_message_shows_the_reference_answer(name):
    """No number a failure prints is a value its case expected (what the reference answer, the GPU or the library
    gives there), unless the wrong answer was given it or produced it too: the check's record of each case (its
    inputs, the answer's outputs, the expected values) is compared with the failure's text in the kernel
    (nbrun.RECORD_CELL). Without a record (a check that keeps none), the numbers the solution's check printed
    stand for the reference's values, and none may appear in a wrong answer's message."""
    trials, _problems, _shown = run(name)
    printed = {ex: [x for x in _numbers(nbrun.text_of(cell)) if (abs(x) >= 10 or x != int(x)) and x != 255]
               for kind, ex, what, cell, _rec in trials if kind == "right" and what == "reference"}
    leaks = []
    for kind, ex, what, cell, rec in trials:
        if kind != "wrong":
            continue
        if rec is None:
            message = nbrun.text_of(cell)
            leaks += [f"{ex} {what!r}: {x} in {message[:300]!r}" for x in _numbers(message) if x in printed.get(ex, ())]
            continue
        leaks += [f"{ex} {what!r}, {f['case']}: {f['leaks']} in {f['came_out']!r}" for f in rec["failures"]
                  if f["leaks"]]
    assert not leaks, "\n".join(leaks)


# Issue 23 point 4: what answered an exercise before its task now comes after its check, as a predict-then-reveal.
# exercise -> what no cell a student reads before the exercise's check may hold (code or prose, both editions)
REVEALS = {
    "03_ex2": ("ray_hits",),                                    # the library's own solved ray, and its docstring
    "04_ex2": ("front_face_for", r"\det = +1", r"\det P_k"),    # the determinant rule, and the table it prints
    "05_ex4": ('zfail="INCR"', "zfail='INCR'", "zfail INCR"),   # the counting of hidden fragments, done
    "06_ex5": ("renderer.log", ".passes", "INCR", "fig.caption"),  # the pass list with its states, the slides' calls
}


def _editions(name):
    yield "en", nbrun.read(name)
    yield "fr", nbrun.nbformat.read(nbrun.NOTEBOOKS / "fr" / name, as_version=4)


@pytest.mark.parametrize("name", CHAPTERS)
def test_no_answer_is_shown_before_its_exercise(name):
    """In the student edition (what a student reads: answers stubbed, instructor notes left out), nothing before an
    exercise's check shows its answer; the reveal that used to come first follows the check, after a question."""
    for lang, nb in _editions(name):
        cells = student.student_edition(nb).cells
        for ex, words in REVEALS.items():
            if not ex.startswith(name[:2]):
                continue
            at = next(i for i, c in enumerate(cells) if "check" in student.tags(c) and nbrun.exercise_id(c) == ex)
            before = [c for c in cells[:at] if "exercise" not in student.tags(c)]
            shown = [(c.get("id"), w) for c in before for w in words if w in c.source]
            assert not shown, f"{lang} {name}: {shown} show {ex}'s answer before its check"
            after = cells[at + 1:at + 6]
            assert any((c.metadata.get("glfx") or {}).get("predict") or "?" in c.source
                       for c in after if c.cell_type == "markdown"), f"{lang} {name}: no question after {ex}'s check"
            assert any(w in c.source for c in cells[at + 1:] for w in words), f"{lang} {name}: {ex}'s reveal is gone"


# Issue 23 point 7: the exercise sections speak to the student about the cells the student has.
STAFF_WORDS = ("student edition", "édition étudiante", "tagged `solution`", "étiquetée `solution`", "solution cell",
               "cellule de solution")


@pytest.mark.parametrize("name", CHAPTERS)
def test_exercise_prose_speaks_to_the_student(name):
    for lang, nb in _editions(name):
        for c in nb.cells:
            if c.cell_type == "markdown" and not student.is_instructor_note(c):
                found = [w for w in STAFF_WORDS if w in c.source]
                assert not found, f"{lang} {name} cell {c.get('id')}: {found}"
        if name.startswith("06"):
            task = next(c for c in nb.cells if c.cell_type == "markdown" and "guard(" in c.source)
            assert "start" in task.source, f"{lang}: 06's exercise 2 does not say what its start parameter is"
