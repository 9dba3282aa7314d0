"""scripts/install-system-deps.sh checks the browser the tests run, and CI goes through it."""

import os
import subprocess
from pathlib import Path

import chromium

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "install-system-deps.sh"


def _run(tmp_path, browser: str):
    # A `chromium` on PATH that is not the browser the tests use must not satisfy the script.
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir(exist_ok=True)
    decoy = bin_dir / "chromium"
    decoy.write_text("#!/bin/sh\nexit 0\n")
    decoy.chmod(0o755)
    env = {**os.environ, "PATH": f"{bin_dir}:{os.environ['PATH']}",
           "MULTIBODY_CHROMIUM": browser}
    return subprocess.run(["bash", str(SCRIPT)], env=env, capture_output=True, text=True,
                          timeout=60)


def test_a_chromium_on_path_is_not_the_one_the_tests_use(tmp_path):
    missing = str(tmp_path / "no-such-chromium")
    result = _run(tmp_path, missing)
    assert result.returncode != 0 and missing in result.stderr


def test_the_browser_the_tests_use_is_enough(tmp_path):
    browser = tmp_path / "my-chromium"
    browser.write_text("#!/bin/sh\nexit 0\n")
    browser.chmod(0o755)
    result = _run(tmp_path, str(browser))
    assert result.returncode == 0 and result.stderr == ""


def test_the_script_and_the_tests_default_to_the_same_path():
    assert 'MULTIBODY_CHROMIUM:-/usr/bin/chromium' in SCRIPT.read_text()
    assert os.environ.get("MULTIBODY_CHROMIUM", "/usr/bin/chromium") == chromium.CHROMIUM


def test_ci_installs_through_make_test_only():
    ci = (ROOT / ".ci" / "run").read_text()
    assert "make test" in ci and "apt-get" not in ci
    assert "scripts/install-system-deps.sh" in (ROOT / "Makefile").read_text()
