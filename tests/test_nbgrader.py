"""nbgrader's route, end to end: generate_assignment gives make student's edition; autograde gives full marks to
the instructor notebook and zero to an unsolved one (chapter 00), and to partial submissions of 03 and 06 the
points a teacher would (a point per right pass of the lab, half a point per right part).

Needs the grading extra: the instructor's route (`make instructor`, which CI takes) installs it; the students'
install (`make venv`) has no nbgrader, and there this test is skipped.
"""
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import nbrun
import student

pytest.importorskip("nbgrader", reason="nbgrader is the instructor's route: make instructor installs it")

ROOT = Path(__file__).resolve().parents[1]
CHAPTER = "00_introduction.ipynb"          # the quickest chapter to execute; the metadata is the same in all
ASSIGNMENT = "ch00"


def nbgrader(course, *args):
    """Run the nbgrader command line in the course directory; its output on failure."""
    # nbgrader calls the `alembic` command of its environment: put the environment's bin/ first on PATH
    env = {**os.environ, "PATH": os.pathsep.join([str(Path(sys.executable).parent), os.environ.get("PATH", "")])}
    run = subprocess.run([sys.executable, "-m", "nbgrader", *args], cwd=course, capture_output=True, text=True,
                         timeout=900, env=env)
    assert run.returncode == 0, f"nbgrader {' '.join(args)} failed:\n{run.stdout[-3000:]}\n{run.stderr[-3000:]}"
    return run


@pytest.fixture(scope="module")
def course(tmp_path_factory):
    course = tmp_path_factory.mktemp("course")
    shutil.copy(ROOT / "tools" / "nbgrader_config.py", course / "nbgrader_config.py")
    (course / "source" / ASSIGNMENT).mkdir(parents=True)
    shutil.copy(ROOT / "notebooks" / CHAPTER, course / "source" / ASSIGNMENT / CHAPTER)
    nbgrader(course, "generate_assignment", ASSIGNMENT, "--force")
    return course


def test_generate_assignment_gives_the_student_edition(course):
    released = nbrun.nbformat.read(course / "release" / ASSIGNMENT / CHAPTER, as_version=4)
    ours = student.student_edition(nbrun.read(CHAPTER))
    assert [(c.cell_type, c.source) for c in released.cells] == [(c.cell_type, c.source) for c in ours.cells]


def test_autograde_gives_full_marks_to_the_solution_and_zero_to_the_unsolved(course):
    from nbgrader.api import Gradebook

    for who, source in (("teacher", course / "source" / ASSIGNMENT / CHAPTER),
                        ("newcomer", course / "release" / ASSIGNMENT / CHAPTER)):
        folder = course / "submitted" / who / ASSIGNMENT
        folder.mkdir(parents=True)
        shutil.copy(source, folder / CHAPTER)
    nbgrader(course, "autograde", ASSIGNMENT, "--force")
    with Gradebook(f"sqlite:///{course / 'gradebook.db'}") as gb:
        nb_name = CHAPTER.removesuffix(".ipynb")
        top = gb.find_submission_notebook(nb_name, ASSIGNMENT, "teacher")
        new = gb.find_submission_notebook(nb_name, ASSIGNMENT, "newcomer")
        assert top.max_score == len(nbrun.exercises_of(nbrun.read(CHAPTER))) > 0
        assert top.score == top.max_score, f"the instructor's notebook scores {top.score} of {top.max_score}"
        assert new.score == 0, f"the unsolved notebook scores {new.score} of {new.max_score}"


# Partial submissions (issue 23 point 5): nbgrader's real autograde gives the points a teacher would. Each exercise's
# answer replaces the released notebook's stub, as a student writes it; the scores come from the gradebook.
import test_exercises  # noqa: E402  (the wrong answers, and their points, are test_exercises.WRONG's)

PARTIAL = {
    "03_shadows.ipynb": ({
        "03_ex1": None,                                                # the instructor's answer: right
        "03_ex2": test_exercises.LIB + " (ray_hits)",                  # the library's own function: 0
        "03_ex3": None,
        "03_ex4": "EQUAL 5, KEEP (no guard)",                          # darkens twice: 0
    }, {"03_ex1": 1, "03_ex2": 0, "03_ex3": 1, "03_ex4": 0}),
    "06_result.ipynb": ({
        "06_ex1": None,
        "06_ex2": "drawn right, every fragment incrementing",          # one part of two: 0.5
        "06_ex3": "d ignored (points mirrored across the plane through the origin)",   # suns right: 0.5
        "06_ex4": test_exercises.LIB,                                  # 0
        "06_ex5": "step 1 keeps the stencil (KEEP, not REPLACE)",      # passes 2 and 4 right: 2 of 3
    }, {"06_ex1": 1, "06_ex2": 0.5, "06_ex3": 0.5, "06_ex4": 0, "06_ex5": 2}),
    "07_beyond.ipynb": ({
        "07_ex1": None,
        "07_ex2": "no back cap for the lamp",                          # the sun right: 0.5
        "07_ex3": test_exercises.LIB,                                  # 0
        "07_ex4": "the bias added: the wrong sign",                    # 0
    }, {"07_ex1": 1, "07_ex2": 0.5, "07_ex3": 0, "07_ex4": 0}),
}
PARTIAL_ASSIGNMENT = "partial"      # one assignment of both chapters: one generate_assignment, one autograde


def _answered(released, source, answers, chapter):
    """The released notebook with each exercise's stub replaced by an answer (None: the instructor's own)."""
    nb = nbrun.nbformat.read(released, as_version=4)
    own = {nbrun.exercise_id(c): c for c in nbrun.nbformat.read(source, as_version=4).cells
           if "solution" in student.tags(c)}
    for cell in nb.cells:
        ex = nbrun.exercise_id(cell)
        if ex not in answers or (cell.metadata.get("nbgrader") or {}).get("grade"):
            continue
        name = answers[ex]
        answer = own[ex].source.split(student.BEGIN)[1].split(student.END)[0] if name is None else \
            test_exercises._answer(test_exercises.WRONG[chapter][ex][name])
        lines, out = cell.source.splitlines(), []
        for i, line in enumerate(lines):
            if line.strip() == student.CODE_STUB[1] and i and lines[i - 1].strip() == student.CODE_STUB[0]:
                indent = line[: len(line) - len(line.lstrip())]
                out[-1:] = [indent + a.strip("\n") if a.strip() else a
                            for a in textwrap.dedent(answer).strip("\n").splitlines()]
            else:
                out.append(line)
        cell.source = "\n".join(out) + "\n"
    return nb


@pytest.fixture(scope="module")
def partial_course(tmp_path_factory):
    course = tmp_path_factory.mktemp("partial")
    shutil.copy(ROOT / "tools" / "nbgrader_config.py", course / "nbgrader_config.py")
    source, folder = course / "source" / PARTIAL_ASSIGNMENT, course / "submitted" / "partial" / PARTIAL_ASSIGNMENT
    source.mkdir(parents=True)
    folder.mkdir(parents=True)
    for chapter in PARTIAL:
        shutil.copy(ROOT / "notebooks" / chapter, source / chapter)
    nbgrader(course, "generate_assignment", PARTIAL_ASSIGNMENT, "--force")
    for chapter, (answers, _points) in PARTIAL.items():
        nb = _answered(course / "release" / PARTIAL_ASSIGNMENT / chapter, source / chapter, answers, chapter)
        nbrun.nbformat.write(nb, folder / chapter)
    nbgrader(course, "autograde", PARTIAL_ASSIGNMENT, "--force")
    return course


@pytest.mark.parametrize("chapter", sorted(PARTIAL))
def test_autograde_gives_a_partial_submission_the_points_a_teacher_would(partial_course, chapter):
    """03 with two of four exercises right; 06 with one right, two half right (one part of two), the library's own
    function in exercise 4, and two of the lab's three passes right; 07 with one right, the caps right for the sun
    only, the library's own function and the bias's sign flipped: nbgrader's scores, exercise by exercise."""
    from nbgrader.api import Gradebook

    _answers, points = PARTIAL[chapter]
    with Gradebook(f"sqlite:///{partial_course / 'gradebook.db'}") as gb:
        nb = gb.find_submission_notebook(chapter.removesuffix(".ipynb"), PARTIAL_ASSIGNMENT, "partial")
        scores = {g.name.rsplit("_", 1)[0]: g.score for g in nb.grades}
        print(f"\n{chapter}: {scores}, total {nb.score} of {nb.max_score}")
        assert scores == pytest.approx(points), scores
        assert nb.score == pytest.approx(sum(points.values()))
