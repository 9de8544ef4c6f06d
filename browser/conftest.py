"""Fixtures for the real-browser tests: one JupyterLab server and one headless Chromium for the whole session,
and each notebook opened (and run) once, in its own page, kept open so later tests drive the same kernel."""
import pytest

import lab


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: minutes long (make test-browser runs it too)")


def pytest_terminal_summary(terminalreporter):
    """List the control moves whose own direct render gave the same picture (fresh, but a student sees nothing)."""
    import sys

    mod = sys.modules.get("test_browser")
    unchanged = getattr(mod, "UNCHANGED", None)
    if unchanged:
        terminalreporter.write_sep("-", "moves that left the picture unchanged (the figure's render ignores them)")
        for line in unchanged:
            terminalreporter.write_line(line)


def notebooks():
    """The chapter notebooks present now, then this folder's own fixture notebook (always there)."""
    return lab.chapter_notebooks() + [lab.FIXTURE]


@pytest.fixture(scope="session")
def server():
    srv = lab.LabServer(notebooks())
    yield srv
    srv.close()


@pytest.fixture(scope="session")
def context():
    with lab.chromium() as ctx:
        yield ctx


@pytest.fixture(scope="session")
def opened(server, context):
    """name -> Notebook, opened and run through Run > Run All Cells the first time a test asks for it."""
    pages = {}

    def get(name):
        if name not in pages:
            nb = lab.Notebook(server, context, name)
            pages[name] = nb
            nb.run_all()
        return pages[name]

    yield get
    for nb in pages.values():
        nb.close()
