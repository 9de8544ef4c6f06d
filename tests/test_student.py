"""Student editions that work: `make student` drops the instructor notes, keeps the givens, and every cell runs.

The running test builds each chapter's student edition and executes it in a kernel: every stubbed exercise cell
defines functions that raise NotImplementedError (or raises it itself), every check cell fails with
NotImplementedError or with an assertion that tells the student to write the answer first (never a TypeError on
Ellipsis, never a NameError), and every other cell runs.
"""
import json

import pytest

import nbrun
import student

CHAPTERS = nbrun.chapters()


@pytest.mark.parametrize("name", CHAPTERS)
def test_instructor_notes_are_marked_and_dropped(name):
    nb = nbrun.read(name)
    for c in nb.cells:
        slide_note = (c.metadata.get("slideshow") or {}).get("slide_type") == "notes"
        marked = bool((c.metadata.get("glfx") or {}).get("instructor_note"))
        assert slide_note == marked, (f"{name} cell {c.get('id')}: an instructor note is both marked "
                                      "glfx.instructor_note and a deck speaker note (slide_type notes)")
    notes = [c for c in nb.cells if student.is_instructor_note(c)]
    stud = student.student_edition(nb)
    assert not any(student.is_instructor_note(c) for c in stud.cells)
    assert len(stud.cells) == len(nb.cells) - len(notes)
    text = json.dumps([c.source for c in stud.cells])
    for c in notes:
        assert json.dumps(c.source)[1:-1] not in text, f"{name}: an instructor note reached the student edition"


@pytest.mark.parametrize("name", [n for n in CHAPTERS if not n.startswith("00")])
def test_two_predict_then_reveal_moments_per_chapter(name):
    """A question cell (glfx.predict) right before the cell that shows the answer, twice or more per chapter."""
    nb = nbrun.read(name)
    cells = nb.cells
    asks = [i for i, c in enumerate(cells) if (c.metadata.get("glfx") or {}).get("predict")]
    assert len(asks) >= 2, f"{name}: {len(asks)} predict-then-reveal questions, two or more wanted"
    for i in asks:
        assert cells[i].cell_type == "markdown" and "?" in cells[i].source, f"{name} cell {i}: not a question"
        after = [c for c in cells[i + 1:] if not student.is_instructor_note(c)][:3]
        assert any(c.cell_type == "code" for c in after), f"{name} cell {i}: no cell reveals the answer after it"


def test_givens_stay_in_the_student_edition():
    """04's exercise 3 needs MARK and cam: they are outside the answer, so the student edition keeps them (and the
    check's marker is the same point)."""
    from glfx import checks
    assert list(checks.reflections.MARK) == [0.8, 0.35, 0.3]
    stud = student.student_edition(nbrun.read("04_reflections.ipynb"))
    cell = next(c for c in stud.cells if nbrun.grade_id(c) == "04_ex3_answer")
    assert "MARK = np.array([0.8, 0.35, 0.3])" in cell.source and "cam = sc.camera" in cell.source
    assert "my_pixel = ...  " in cell.source and "ndc" not in cell.source
    assert "raise NotImplementedError()" in cell.source


def test_solution_regions_become_nbgraders_stub():
    src = ("def f(x):\n    \"\"\"Doc.\"\"\"\n    ### BEGIN SOLUTION\n    return 2 * x\n    ### END SOLUTION\n"
           "GIVEN = 3\n### BEGIN SOLUTION\nanswer = f(GIVEN)\n### END SOLUTION\n")
    out = student.clear_solution(src)
    assert out == ("def f(x):\n    \"\"\"Doc.\"\"\"\n    # YOUR CODE HERE\n    raise NotImplementedError()\n"
                   "GIVEN = 3\n# YOUR CODE HERE\nraise NotImplementedError()\n")
    for bad, word in (("### BEGIN SOLUTION\nx = 1\n", "never closed"), ("x = 1\n### END SOLUTION\n", "without"),
                      ("### BEGIN SOLUTION\n### BEGIN SOLUTION\n### END SOLUTION\n", "inside")):
        with pytest.raises(ValueError, match=word):
            student.clear_solution(bad)


@pytest.mark.parametrize("name", CHAPTERS)
def test_student_edition_runs_and_every_check_asks_for_the_answer(name, tmp_path):
    stud = student.student_edition(nbrun.read(name))
    errs = nbrun.errors(stud)
    problems = []
    for i, (c, err) in enumerate(zip(stud.cells, errs)):
        if c.cell_type != "code":
            continue
        t = student.tags(c)
        where = f"cell {i} ({nbrun.grade_id(c) or c.get('id')})"
        if "exercise" in t:       # a stub defines its functions (which raise) or raises itself
            if err is not None and err[0] != "NotImplementedError":
                problems.append(f"{where}: the stubbed exercise fails with {err[0]}, not NotImplementedError")
        elif "check" in t:
            if err is None:
                problems.append(f"{where}: the check passes an unsolved exercise")
            elif err[0] == "AssertionError":
                if "first" not in err[1]:
                    problems.append(f"{where}: the check's assertion does not tell the student to answer first: "
                                    f"{err[1][:200]!r}")
            elif err[0] != "NotImplementedError":
                problems.append(f"{where}: the check fails with {err[0]}: {err[1][:200]!r}")
        elif err is not None:
            problems.append(f"{where}: fails in the student edition: {err[0]}: {err[1][:200]}")
    assert not problems, f"{name}:\n" + "\n".join(problems)


@pytest.mark.parametrize("name", CHAPTERS)
def test_each_edition_stubs_its_answers_in_its_own_language(name):
    """The answer stub a student sees is in the edition's language: `# YOUR CODE HERE` in notebooks/, `# VOTRE CODE
    ICI` in notebooks/fr/ (nbgrader's generate_assignment writes the same, tools/nbgrader_config.py)."""
    import nbformat
    editions = {"en": nbrun.read(name), "fr": nbformat.read(nbrun.ROOT / "notebooks" / "fr" / name, as_version=4)}
    for lang, nb in editions.items():
        assert student.language(nb) == lang
        stubs = [c.source for c in student.student_edition(nb).cells if "exercise" in (c.metadata.get("tags") or [])]
        assert stubs, f"{lang}/{name}: no exercise cell"
        mine, other = student.CODE_STUBS[lang][0], student.CODE_STUBS["fr" if lang == "en" else "en"][0]
        assert all(mine in s and other not in s for s in stubs), f"{lang}/{name}: the stubs are not all {mine!r}"


def test_the_french_fallback_stub_is_french():
    out = student.stub("x = 1\n", "fr")
    assert out.startswith("# Exercice : remplacez chaque NotImplementedError") and "x = ...  # votre réponse" in out
    assert "raise NotImplementedError('donnez une valeur à x')" in out
