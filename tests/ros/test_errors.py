"""Bad input gives a clear error naming the problem and a non-zero exit."""
import subprocess
import sys

import pytest

from tests.conftest import requires_ros
from tests.ros.helpers import ROOT

pytestmark = [requires_ros, pytest.mark.ros]


def _run(argv, env, timeout=60):
    return subprocess.run(argv, env=env, cwd=str(ROOT), capture_output=True, text=True, timeout=timeout)


def test_malformed_parameter_file(tmp_path, ros_env):
    bad = tmp_path / "bad.params.yaml"
    bad.write_text("bvi_rotor_sim:\n  ros__parameters:\n    model: [unclosed\n")
    r = _run([sys.executable, "-m", "bvi_rotor_sim.node", "--ros-args", "--params-file", str(bad)], ros_env)
    assert r.returncode != 0
    assert "parameter file" in r.stderr and str(bad) in r.stderr


@pytest.mark.parametrize("args, names", [
    (["-p", "model:=fancy"], ["'model'", "torsion_only"]),
    (["-p", "revolution_period_s:=-1.0"], ["'revolution_period_s'", "out of range"]),
    (["-p", "max_revolutions:=abc"], ["'max_revolutions'", "wrong type"]),
    (["-p", "no_such_parameter:=1"], ["no_such_parameter", "unknown parameter"]),
])
def test_bad_parameter_refused(ros_env, args, names):
    r = _run([sys.executable, "-m", "bvi_rotor_sim.node", "--ros-args", *args], ros_env)
    assert r.returncode == 2, r.stdout + r.stderr
    for text in names:
        assert text in r.stderr, r.stderr


def test_unknown_case_file_key(tmp_path, ros_env):
    case = (ROOT / "src/bvi_rotor_sim/config/hart2_coarse.yaml").read_text()
    bad = tmp_path / "case.yaml"
    bad.write_text(case.replace("  radius_m: 2.0", "  radius_m: 2.0\n  radius_mm: 2000.0"))
    r = _run([sys.executable, "-m", "bvi_rotor_sim.node", "--ros-args", "-p", f"case_file:={bad}"], ros_env)
    assert r.returncode == 2
    assert "rotor.radius_mm" in r.stderr and "case_file" in r.stderr
    r = _run([sys.executable, str(ROOT / "bvi.py"), "run", "--config", str(bad)], ros_env)
    assert r.returncode != 0 and "rotor.radius_mm" in r.stderr


def test_replay_and_view_of_a_non_bag(tmp_path, ros_env):
    for target in (tmp_path, tmp_path / "missing", ROOT / "bvi.py"):
        for command in ("replay", "view"):
            r = _run([sys.executable, str(ROOT / "bvi.py"), command, str(target)], ros_env)
            assert r.returncode == 2, (command, target, r.stdout, r.stderr)
            assert "not a bag" in r.stderr or "not an MCAP file" in r.stderr, r.stderr
