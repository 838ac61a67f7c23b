"""The bootstrap: a second run is a no-op; a bad lock gives a clear error naming the entry."""
import shutil
import subprocess
import sys
import time

import pytest

from bvi_cli import bootstrap
from tests.conftest import ROOT


def test_second_bootstrap_is_a_quick_no_op():
    if not bootstrap.PACKAGES_STAMP.is_file():
        pytest.skip("environment was never bootstrapped in this checkout")
    start = time.perf_counter()
    result = subprocess.run(["python3", str(ROOT / "bvi.py"), "bootstrap"], capture_output=True,
                            text=True, timeout=60, env={k: v for k, v in __import__("os").environ.items()
                                                        if k != "BVI_IN_ENV"})
    elapsed_s = time.perf_counter() - start
    assert result.returncode == 0, result.stderr
    assert "[bootstrap]" not in result.stdout  # no step ran
    assert "environment ready" in result.stdout
    assert elapsed_s < 10.0  # generous: a no-op is ~0.3 s; a reinstall takes minutes


def test_corrupted_lock_line_names_the_line(tmp_path):
    lock = tmp_path / "requirements.lock"
    lock.write_text("numpy==2.4.6\nscipy=1.17.1\n")
    with pytest.raises(bootstrap.BootstrapError) as info:
        bootstrap.parse_lock(lock, tmp_path / "absent.in")
    text = str(info.value)
    assert "step 'lock'" in text and "line 2" in text and "scipy=1.17.1" in text


def test_missing_lock_entry_names_the_requirement(tmp_path):
    lock = tmp_path / "requirements.lock"
    lines = [l for l in (ROOT / "requirements.lock").read_text().splitlines()
             if not l.lower().startswith("numba==")]
    lock.write_text("\n".join(lines) + "\n")
    with pytest.raises(bootstrap.BootstrapError) as info:
        bootstrap.parse_lock(lock, ROOT / "requirements.in")
    assert "no pin for 'numba'" in str(info.value)


def test_missing_lock_file_is_a_clear_error(tmp_path):
    with pytest.raises(bootstrap.BootstrapError, match="lock file .* is missing"):
        bootstrap.parse_lock(tmp_path / "nope.lock")


def test_wrong_python_version_is_refused(monkeypatch):
    monkeypatch.setattr(sys, "version_info", (3, 12, 0, "final", 0))
    with pytest.raises(bootstrap.BootstrapError, match="CPython 3.11 is required"):
        bootstrap._check_python()


def test_failed_step_reports_command_and_output():
    with pytest.raises(bootstrap.BootstrapError) as info:
        bootstrap._run("demo step", [shutil.which("python3"), "-c",
                                     "import sys; print('line one'); print('boom'); sys.exit(3)"])
    text = str(info.value)
    assert "step 'demo step'" in text and "exit status 3" in text and "boom" in text
