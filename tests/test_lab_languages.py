"""`make lab` stays English, `make lab LANG=fr` opens notebooks/fr/ with JupyterLab's French interface (issue 17.3).

The Makefile's dry run (make -n) shows the command of each; a real JupyterLab from this environment, given the
French session's settings folder as `make lab LANG=fr` does, reports the locale fr_FR and serves the language
pack's French catalogue.
"""
import os
import shlex
import shutil
import subprocess
import sys
import uuid
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "browser"))
import lab  # noqa: E402

TRANSLATION = "@jupyterlab/translation-extension:plugin"
FR_SETTINGS = ROOT / "jupyter-config/lab/user-settings-fr"


def lab_command(*make_args, env_lang="en_US.UTF-8") -> list:
    """The `jupyter lab` command line of `make lab <make_args>` (dry run, the environment's LANG as given)."""
    env = dict(os.environ, LANG=env_lang)
    out = subprocess.run(["make", "-n", "-s", "-C", str(ROOT), "lab", *make_args], env=env,
                         capture_output=True, text=True, timeout=60)
    lines = [ln for ln in out.stdout.splitlines() if " lab " in ln and "/jupyter" in ln]
    assert out.returncode == 0 and len(lines) == 1, (out.returncode, out.stdout, out.stderr)
    return shlex.split(lines[0])


@pytest.mark.parametrize("env_lang", ["en_US.UTF-8", "fr_FR.UTF-8", "C"])
def test_make_lab_is_english_whatever_the_environment_lang(env_lang):
    cmd = lab_command(env_lang=env_lang)
    assert "--notebook-dir=notebooks" in cmd, cmd
    assert not any("user_settings_dir" in a or a.startswith("GLFX_LANG") for a in cmd), cmd


@pytest.mark.parametrize("given", ["LANG=fr", "LANG=fr_FR.UTF-8"])
def test_make_lab_lang_fr_opens_the_french_edition_with_the_french_settings(given):
    cmd = lab_command(given)
    assert "--notebook-dir=notebooks/fr" in cmd, cmd
    assert "GLFX_LANG=fr" in cmd, cmd
    assert "--LabApp.user_settings_dir=build/lab-fr/user-settings" in cmd, cmd


def test_make_lab_refuses_another_language_naming_the_valid_ones():
    out = subprocess.run(["make", "-s", "-C", str(ROOT), "lab", "LANG=de"], capture_output=True, text=True,
                         timeout=60, env=dict(os.environ, LANG="en_US.UTF-8"))
    assert out.returncode != 0
    assert "valid languages are LANG=en (the default) and LANG=fr" in out.stdout + out.stderr


def test_jupyterlab_with_the_french_settings_speaks_french(tmp_path):
    settings = tmp_path / "user-settings"
    shutil.copytree(FR_SETTINGS, settings)
    srv = lab.LabServer([], args=[f"--LabApp.user_settings_dir={settings}"], token=uuid.uuid4().hex)
    try:
        got = srv.api(f"/lab/api/settings/{TRANSLATION}")
        assert got["settings"].get("locale") == "fr_FR", got["settings"]
        packs = srv.api("/lab/api/translations")["data"]
        assert "fr_FR" in packs, f"the French language pack is not installed (make venv): {sorted(packs)}"
        catalog = srv.api("/lab/api/translations/fr_FR")["data"]["jupyterlab"]
        assert catalog.get("Settings") == ["Paramètres"], catalog.get("Settings")   # the Settings menu
    finally:
        srv.close()


def test_jupyterlab_without_them_stays_english():
    srv = lab.LabServer([], token=uuid.uuid4().hex)
    try:
        got = srv.api(f"/lab/api/settings/{TRANSLATION}")
        assert got["settings"].get("locale", "default") in ("default", "en"), got["settings"]
    finally:
        srv.close()
