"""environment.yml and pyproject.toml pin the same versions; notebooks are committed without outputs."""
import json
import pathlib
import re
import sys

import pytest
import yaml

ROOT = pathlib.Path(__file__).resolve().parents[1]

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    tomllib = pytest.importorskip("tomli")


def _norm(name):
    return re.sub(r"[-_.]+", "-", name).lower()


# extras environment.yml leaves out: nbgrader is the instructor's route (make instructor), and environment.yml is
# the students' conda environment and the hub image's, which have no nbgrader
NOT_IN_ENVIRONMENT = ("grading",)


def _pyproject_pins(python="3.11", extras=None):
    """name -> version of the dependencies and of the extras (all of them when extras is None)."""
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())
    reqs = list(data["project"]["dependencies"])
    for name, extra in data["project"].get("optional-dependencies", {}).items():
        if extras is None or name in extras:
            reqs += extra
    pins = {}
    for req in reqs:
        spec, _, marker = req.partition(";")
        m = re.fullmatch(r"\s*([A-Za-z0-9_.\-]+)\s*==\s*([^\s]+)\s*", spec)
        assert m, f"pyproject requirement {req!r} is not an exact pin (name==version)"
        if marker:
            mm = re.fullmatch(r"\s*python_version\s*(<|>=)\s*'([\d.]+)'\s*", marker)
            assert mm, f"unexpected marker in {req!r}"
            op, ver = mm.groups()
            v = tuple(map(int, python.split("."))), tuple(map(int, ver.split(".")))
            if not ((v[0] < v[1]) if op == "<" else (v[0] >= v[1])):
                continue
        pins[_norm(m.group(1))] = m.group(2)
    return pins


def _environment_pins():
    env = yaml.safe_load((ROOT / "environment.yml").read_text())
    pins, python = {}, None
    for dep in env["dependencies"]:
        if isinstance(dep, dict):
            for item in dep.get("pip", []):
                if item.startswith("-e"):
                    continue
                name, _, ver = item.partition("==")
                pins[_norm(name)] = ver
        elif dep != "pip":
            name, _, ver = dep.partition("=")
            if name == "python":
                python = ver
            else:
                pins[_norm(name)] = ver
    return pins, python


def _extras():
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]


def test_environment_and_pyproject_pin_the_same_versions():
    env, python = _environment_pins()
    assert python, "environment.yml must pin python"
    project = _pyproject_pins(python, [e for e in _extras() if e not in NOT_IN_ENVIRONMENT])
    assert env == project
    every = _pyproject_pins(python)
    assert all(every[name] == version for name, version in env.items()), "a pin differs between the two files"


def test_the_students_conda_environment_has_no_nbgrader():
    env, python = _environment_pins()
    grading = set(_pyproject_pins(python, NOT_IN_ENVIRONMENT)) - set(_pyproject_pins(python, ()))
    assert "nbgrader" in grading, "the grading extra no longer holds nbgrader: update NOT_IN_ENVIRONMENT"
    assert not grading & set(env), f"environment.yml installs the instructor's {sorted(grading & set(env))}"


def test_environment_installs_the_checkout():
    text = (ROOT / "environment.yml").read_text()
    assert re.search(r"^\s*-\s*-e \.\s*$", text, re.M)


NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebooks_are_stripped_and_have_slide_metadata(path):
    nb = json.loads(path.read_text())
    for i, cell in enumerate(nb["cells"]):
        if cell["cell_type"] == "code":
            assert not cell.get("outputs"), f"{path.name} cell {i} has outputs committed"
            assert cell.get("execution_count") is None, f"{path.name} cell {i} has an execution count"
        assert "slide_type" in cell.get("metadata", {}).get("slideshow", {}), f"{path.name} cell {i}: no slide_type"
