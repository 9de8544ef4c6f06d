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
