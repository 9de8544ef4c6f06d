"""nbgrader's route, end to end on one chapter: generate_assignment gives make student's edition, and autograde
gives full marks to the instructor notebook and zero to an unsolved one.

Needs the grading extra: the instructor's route (`make instructor`, which CI takes) installs it; the students'
install (`make venv`) has no nbgrader, and there this test is skipped.
"""
import os
import shutil
import subprocess
import sys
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
