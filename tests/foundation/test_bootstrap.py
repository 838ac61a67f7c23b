"""The bootstrap: a second run is a no-op (no step runs, no stamp changes); a bad lock gives a clear
error naming the entry."""
import os
import shutil
import subprocess
import sys

import pytest

from bvi_cli import bootstrap
from tests.conftest import ROOT


def _stamp_state(path):
    """(inode, mtime in ns, content) of a stamp: a step that runs unlinks and rewrites its stamp."""
    st = path.stat()
    return st.st_ino, st.st_mtime_ns, path.read_text()


def test_second_bootstrap_is_a_no_op():
    stamps = (bootstrap.PACKAGES_STAMP, bootstrap.BUILD_STAMP)
    missing = [str(s) for s in stamps if not s.is_file()]
    if missing:
        # Inside the environment (`python3 bvi.py test` bootstraps first) or in CI a missing stamp
        # means the bootstrap is broken; only a bare `pytest` in a fresh checkout may skip.
        if os.environ.get("BVI_IN_ENV") == "1" or os.environ.get("CI") == "true":
            pytest.fail(f"bootstrapped environment expected, but stamp(s) missing: {missing}")
        pytest.skip("environment was never bootstrapped in this checkout")
    before = {s: _stamp_state(s) for s in stamps}
    result = subprocess.run(["python3", str(ROOT / "bvi.py"), "bootstrap"], capture_output=True,
                            text=True, timeout=600, env={k: v for k, v in os.environ.items()
                                                         if k != "BVI_IN_ENV"})
    assert result.returncode == 0, result.stdout + result.stderr
    assert "[bootstrap]" not in result.stdout, result.stdout  # no step ran (each step prints this line)
    assert "environment ready" in result.stdout
    assert {s: _stamp_state(s) for s in stamps} == before  # no step rewrote its stamp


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
