"""Numbers printed as numbers (issue 26, point 3): no executed output of a chapter, in either edition, shows numpy's
repr of a scalar (np.float64(-0.0)). The check runs where the notebooks already run: the repository's conftest.py
fails an nbval cell whose outputs print one (`make test` executes both editions under nbval)."""
from pathlib import Path

import nbformat
import numpy as np
import pytest

import nbrun

ROOT = Path(__file__).resolve().parents[1]
pytest_plugins = ["pytester"]


def test_a_numpy_scalar_repr_is_found_in_streams_and_results_and_plain_numbers_pass():
    bad = [{"output_type": "stream", "name": "stdout", "text": f"clip plane: {(np.float64(-0.0), np.float64(-1.0))}\n"},
           {"output_type": "execute_result", "data": {"text/plain": repr([np.int64(3)])}},
           {"output_type": "stream", "name": "stdout", "text": f"{np.bool_(True)!r} and {np.float32(0.5)!r}\n"}]
    assert len(nbrun.numpy_reprs(bad)) == 3, nbrun.numpy_reprs(bad)
    good = [{"output_type": "stream", "name": "stdout",
             "text": f"{tuple(float(v) for v in (-0.0, -1.0))} {np.array([0.5, 1.0])} np.float64 is a type\n"},
            {"output_type": "execute_result", "data": {"text/plain": "array([1., 2.])"}}]
    assert nbrun.numpy_reprs(good) == []


def test_the_notebook_run_fails_a_cell_that_prints_a_numpy_scalar(pytester):
    """The repository's conftest.py under a real nbval run: the cell printing np.float64(...) fails, the cell
    printing the same numbers as numbers passes."""
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell("import numpy as np\nprint(tuple(-np.array([0.0, 1.0])))"),
                nbformat.v4.new_code_cell("print(tuple(float(v) + 0.0 for v in -np.array([0.0, 1.0])))")]
    pytester.makefile(".ipynb", probe=nbformat.writes(nb))
    pytester.makeconftest((ROOT / "conftest.py").read_text().replace(
        'pathlib.Path(__file__).parent / "tests" / "nbrun.py"', repr(str(ROOT / "tests" / "nbrun.py"))))
    result = pytester.runpytest_subprocess("--nbval-lax", "--nbval-current-env", "-p", "no:cacheprovider",
                                           "probe.ipynb")
    result.assert_outcomes(passed=1, failed=1)
    result.stdout.fnmatch_lines(["*prints numpy's repr where a student should read numbers*np.float64(-0.0)*"])
