import numpy as np
import pytest


@pytest.fixture(scope="session")
def ctx():
    from glfx import gpu

    return gpu.context()


@pytest.fixture
def rng():
    return np.random.default_rng(1234)


@pytest.fixture
def french():
    """glfx in French for one test, then back to the language it had (tests/test_i18n*.py)."""
    import glfx

    before = glfx.language()
    glfx.set_language("fr")
    yield
    glfx.set_language(before)


# make test runs on two processes (pytest-xdist, --dist loadgroup). A test file's tests stay together on one process
# (they share module fixtures such as a JupyterLab server), except the files below, whose tests each run a whole
# chapter in a kernel of their own and share nothing: one chapter per task, so the longest file is split.
SPREAD = {"test_rerun.py", "test_exercises.py", "test_student.py"}


def pytest_collection_modifyitems(config, items):
    for item in items:
        name = item.path.name
        group = item.nodeid if name in SPREAD else name
        item.add_marker(pytest.mark.xdist_group(group))
