"""pytest hooks for the notebooks (`make test` executes both editions under nbval): a cell that prints a numpy
scalar's repr (np.float64(-0.0)) where a student should read a number fails, with the offending lines."""
import importlib.util
import pathlib

import pytest

_spec = importlib.util.spec_from_file_location("glfx_nbrun", pathlib.Path(__file__).parent / "tests" / "nbrun.py")
nbrun = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(nbrun)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_call(item):
    result = yield
    outputs = getattr(item, "test_outputs", None)     # an nbval cell: what the kernel printed this run
    shown = nbrun.numpy_reprs(outputs or [])
    if shown:
        raise AssertionError("the cell prints numpy's repr where a student should read numbers (convert with "
                             "float()/int() or print the array): " + " | ".join(shown[:3]))
    return result
