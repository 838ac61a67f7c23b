"""Distributed identification database over the EvaluateControl action: farmed to
two worker processes it equals the serial database bit for bit; a worker that vanishes mid-case, or
times out (its goal cancelled), has its case retried elsewhere. The controller's synthetic plant keeps the cases cheap: the farm, not the
physics, is under test (test_closed_loop farms the real plant)."""
import json
import sys

import numpy as np
import pytest

from tests.conftest import requires_ros
from tests.ros.helpers import ROOT, start, stop, wait_for_line

pytestmark = [requires_ros, pytest.mark.ros]


def _worker(tmp_path, env, name, module="bvi_atr_controller.worker_node", mode=None):
    argv = [sys.executable, "-m", module] if not module.endswith(".py") else [sys.executable, module, mode]
    argv += ["--ros-args", "-r", f"__node:=bvi_worker_{name}", "-p", f"worker_name:={name}", "-p", "plant:=synthetic",
             "-p", "feedback_period_s:=0.05"]
    log = tmp_path / f"{name}.log"
    proc = start(argv, env, log)
    assert wait_for_line(log, "serving", 60), log.read_text()
    return proc, log


def _farm(tmp_path, env, out, extra=()):
    import subprocess
    return subprocess.run([sys.executable, "-m", "bvi_atr_controller.farm_client", "--plant", "synthetic",
                           "--out", str(out), *extra], env=env, cwd=str(ROOT), capture_output=True, text=True,
                          timeout=180)


def _same(a, b):
    za, zb = np.load(f"{a}.npz"), np.load(f"{b}.npz")
    ja, jb = json.loads(open(f"{a}.json").read()), json.loads(open(f"{b}.json").read())
    return np.array_equal(za["z_db"], zb["z_db"]) and np.array_equal(za["u_rad"], zb["u_rad"]) \
        and ja["keys"] == jb["keys"] and ja["plant_key"] == jb["plant_key"]


def test_two_workers_equal_serial(tmp_path, ros_env):
    workers = [_worker(tmp_path, ros_env, n) for n in ("w1", "w2")]
    try:
        farmed = _farm(tmp_path, ros_env, tmp_path / "farmed", ["--min-workers", "2"])
    finally:
        for proc, _ in workers:
            stop(proc)
    assert farmed.returncode == 0, farmed.stdout + farmed.stderr
    per_worker = [line for line in farmed.stdout.splitlines() if "cases per worker" in line][0]
    assert "/w1'" in per_worker and "/w2'" in per_worker  # both took cases
    feedback = eval(per_worker.split("feedback messages per worker", 1)[1])
    assert sum(feedback.values()) >= 1, per_worker  # progress feedback reached the farm
    serial = _farm(tmp_path, ros_env, tmp_path / "serial", ["--serial"])
    assert serial.returncode == 0, serial.stderr
    assert _same(tmp_path / "farmed", tmp_path / "serial")


@pytest.mark.parametrize("mode", ["leave", "kill"])
def test_vanished_worker_case_is_retried(tmp_path, ros_env, mode):
    vanishing, vlog = _worker(tmp_path, ros_env, "v1", str(ROOT / "tests/ros/vanishing_worker.py"), mode)
    steady, _ = _worker(tmp_path, ros_env, "w1")
    try:
        farmed = _farm(tmp_path, ros_env, tmp_path / "farmed", ["--min-workers", "2"])
    finally:
        stop(steady)
        stop(vanishing)
    assert farmed.returncode == 0, farmed.stdout + farmed.stderr
    assert f"vanishing ({mode}) during case" in vlog.read_text()
    assert "vanished during case" in farmed.stdout and "retrying it elsewhere" in farmed.stdout
    serial = _farm(tmp_path, ros_env, tmp_path / "serial", ["--serial"])
    assert serial.returncode == 0, serial.stderr
    assert _same(tmp_path / "farmed", tmp_path / "serial")


def test_a_case_past_its_timeout_is_cancelled_on_its_worker_and_retried(tmp_path, ros_env):
    """A worker whose case does not finish within the farm's case timeout: the farm cancels the goal (the
    worker stops the case at once and says so), drops that worker and the case is answered elsewhere."""
    slow, slog = _worker(tmp_path, ros_env, "s1", str(ROOT / "tests/ros/vanishing_worker.py"), "slow")
    steady, _ = _worker(tmp_path, ros_env, "w1")
    try:
        farmed = _farm(tmp_path, ros_env, tmp_path / "farmed", ["--min-workers", "2", "--case-timeout-s", "3"])
        assert wait_for_line(slog, "canceled case", 30), slog.read_text()
    finally:
        stop(steady)
        stop(slow)
    assert farmed.returncode == 0, farmed.stdout + farmed.stderr
    assert "s1 timed out during case" in farmed.stdout and "retrying it elsewhere" in farmed.stdout
    serial = _farm(tmp_path, ros_env, tmp_path / "serial", ["--serial"])
    assert serial.returncode == 0, serial.stderr
    assert _same(tmp_path / "farmed", tmp_path / "serial")


def test_farm_with_the_run_key_ignores_an_impostor_worker(tmp_path, ros_env):
    """A stranger serving a worker action and answering with a fabricated z (999 dB, a made-up tag)
    gets cases but never feeds the database: its answers fail the run-key check, it is dropped and its
    cases go to the run's own worker; the database equals the serial one."""
    from bvi_ros.command_auth import write_key_file
    key = write_key_file(tmp_path)
    own = start([sys.executable, "-m", "bvi_atr_controller.worker_node", "--ros-args", "-r", "__node:=bvi_worker_w1",
                 "-p", "worker_name:=w1", "-p", "plant:=synthetic", "-p", f"command_key_file:={key}"], ros_env,
                tmp_path / "w1.log")
    impostor = start([sys.executable, str(ROOT / "tests/ros/impostor_worker.py")], ros_env, tmp_path / "imp.log")
    try:
        assert wait_for_line(tmp_path / "w1.log", "goals authenticated", 60), (tmp_path / "w1.log").read_text()
        assert wait_for_line(tmp_path / "imp.log", "serving", 60)
        farmed = _farm(tmp_path, ros_env, tmp_path / "farmed", ["--min-workers", "2", "--command-key", str(key)])
    finally:
        stop(own)
        stop(impostor)
    assert farmed.returncode == 0, farmed.stdout + farmed.stderr
    assert "asked case" in (tmp_path / "imp.log").read_text()  # it did get a case ...
    assert "not this run's worker" in farmed.stdout  # ... and was dropped for it
    serial = _farm(tmp_path, ros_env, tmp_path / "serial", ["--serial"])
    assert serial.returncode == 0, serial.stderr
    assert _same(tmp_path / "farmed", tmp_path / "serial")
    assert not np.any(np.load(tmp_path / "farmed.npz")["z_db"] == 999.0)


def test_worker_with_the_run_key_refuses_unsigned_requests(tmp_path, ros_env):
    """A client without the run's key cannot use the run's workers: refused before any work, named."""
    from bvi_ros.command_auth import write_key_file
    key = write_key_file(tmp_path)
    own = start([sys.executable, "-m", "bvi_atr_controller.worker_node", "--ros-args", "-r", "__node:=bvi_worker_w1",
                 "-p", "worker_name:=w1", "-p", "plant:=synthetic", "-p", f"command_key_file:={key}"], ros_env,
                tmp_path / "w1.log")
    try:
        assert wait_for_line(tmp_path / "w1.log", "goals authenticated", 60)
        farmed = _farm(tmp_path, ros_env, tmp_path / "farmed")
    finally:
        stop(own)
    assert farmed.returncode != 0
    assert "refused the request" in farmed.stdout + farmed.stderr, farmed.stdout + farmed.stderr
    assert "refused case" in (tmp_path / "w1.log").read_text()
