import numpy as np
import pytest


@pytest.fixture(scope="session")
def ctx():
    from glfx import gpu

    return gpu.context()


@pytest.fixture
def rng():
    return np.random.default_rng(1234)
