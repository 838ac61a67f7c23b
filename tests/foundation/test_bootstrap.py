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


def _checkout_copy(dest):
    """The files a fresh clone of this working tree has: tracked and untracked-but-not-ignored ones (so
    uncommitted edits are under test too); no .venv, ros2_ws, cache or bags."""
    listing = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], cwd=ROOT,
                             capture_output=True, check=True).stdout.decode().split("\0")
    for rel in filter(None, listing):
        src = ROOT / rel
        if src.is_file():  # a tracked file deleted in the working tree is not in a clone of it either
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / rel)


@pytest.mark.slow
def test_bootstrap_from_a_fresh_checkout(tmp_path):
    """`python3 bvi.py bootstrap` in a copy of the checkout with nothing built: it creates the venv from the
    lock, colcon-builds every package under src/, and the result runs: a node's console_script answers
    --help from ros2_ws/install and the message package imports (a broken or skipped step fails here)."""
    clone = tmp_path / "clone"
    clone.mkdir()
    _checkout_copy(clone)
    assert not (clone / ".venv").exists() and not (clone / "ros2_ws/install").exists()
    keep = ("HOME", "PATH", "LANG", "TMPDIR", "PIP_FIND_LINKS", "PIP_CONSTRAINT", "PIP_CERT", "SSL_CERT_FILE",
            "PYENV_ROOT")
    env = {k: v for k, v in os.environ.items() if k in keep}
    # the system python3 first (the environment's .venv/bin is on PATH inside `bvi.py test`)
    env["PATH"] = os.pathsep.join(p for p in env.get("PATH", "").split(os.pathsep) if str(ROOT) not in p)
    result = subprocess.run(["python3", "bvi.py", "bootstrap"], cwd=clone, env=env, capture_output=True,
                            text=True, timeout=1500)
    assert result.returncode == 0, (result.stdout + result.stderr)[-4000:]
    assert "environment ready" in result.stdout, result.stdout[-2000:]
    for stamp in (".venv/.bvi-packages.sha256", "ros2_ws/.bootstrap-build.sha256"):
        assert (clone / stamp).is_file(), stamp
    for package in bootstrap.ros_packages():
        assert (clone / "ros2_ws/install" / package).is_dir(), package
    # the installed node's whole start-up path (imports, rclpy, parameter declaration) in the clone's own
    # environment: a refused parameter exits 2 and names it
    script = clone / "ros2_ws/install/bvi_rotor_sim/lib/bvi_rotor_sim/bvi_rotor_sim_node"
    ros = dict(env, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID=os.environ.get("ROS_DOMAIN_ID", "42"))
    run = subprocess.run(["bash", "-c", f'eval "$(python3 bvi.py env)" && exec {script} --ros-args -p '
                          'no_such_parameter:=1'], cwd=clone, env=ros, capture_output=True, text=True, timeout=300)
    assert run.returncode == 2 and "no_such_parameter" in run.stdout + run.stderr, (run.stdout + run.stderr)[-3000:]


def test_env_exports_every_key_the_runtime_environment_sets():
    """`bvi.py env` (bootstrap.EXPORTED) covers each variable runtime_env sets or changes, so a shell of one's
    own runs the nodes as the launcher does (thread and wait policies, numba cache), BVI_IN_ENV aside.
    Mutation: a new setdefault in runtime_env that the export list misses."""
    base = {"PATH": "/usr/bin", "HOME": "/root"}
    env = bootstrap.runtime_env(base)
    changed = {k for k in env if env[k] != base.get(k)} - {"BVI_IN_ENV"}
    assert changed == set(bootstrap.EXPORTED)
