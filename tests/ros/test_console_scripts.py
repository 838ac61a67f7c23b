"""Every node starts through its console_script from the colcon install (ros2_ws/install/<pkg>/lib/<pkg>/,
where `ros2 run <pkg> <name>` looks) as well as by `python -m`: the packages stand on their declared
dependencies, not on the repository root being on the path.

A refused parameter is the quick way through a node's whole start-up path (imports, rclpy init,
parameter declaration): exit status 2 with the parameter named. The rotor node then runs one revolution
from its console script with the repository root removed from PYTHONPATH.
"""
import os
import subprocess
import sys

import pytest

from bvi_cli.bootstrap import ROOT, console_script
from tests.conftest import requires_ros

pytestmark = [requires_ros, pytest.mark.ros]
COARSE = ROOT / "src/bvi_rotor_sim/config/hart2_coarse.yaml"
NODES = [("bvi_rotor_sim", "bvi_rotor_sim_node", "bvi_rotor_sim.node"),
         ("bvi_acoustics", "bvi_acoustics_node", "bvi_acoustics.node"),
         ("bvi_atr_controller", "bvi_atr_controller_node", "bvi_atr_controller.node"),
         ("bvi_atr_controller", "bvi_evaluation_worker", "bvi_atr_controller.worker_node")]


def _without_repository_root(env):
    """PYTHONPATH without the repository root: only the colcon install and the venv remain."""
    paths = [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p and os.path.realpath(p) != str(ROOT)]
    return dict(env, PYTHONPATH=os.pathsep.join(paths))


@pytest.mark.parametrize("package,script,module", NODES, ids=[n[1] for n in NODES])
@pytest.mark.parametrize("how", ["console_script", "python -m"])
def test_node_starts_and_refuses_an_unknown_parameter(ros_env, package, script, module, how):
    path = console_script(package, script)
    argv = [str(path)] if how == "console_script" else [sys.executable, "-m", module]
    env = _without_repository_root(ros_env) if how == "console_script" else ros_env
    assert path.is_file() and os.access(path, os.X_OK), f"{path} not installed by the colcon build"
    proc = subprocess.run(argv + ["--ros-args", "-p", "no_such_parameter:=1"], env=env, cwd="/",
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "no_such_parameter" in proc.stderr and "Traceback" not in proc.stderr, proc.stderr


def test_rotor_console_script_runs_a_revolution(ros_env):
    env = _without_repository_root(ros_env)
    proc = subprocess.run([str(console_script("bvi_rotor_sim", "bvi_rotor_sim_node")), "--ros-args",
                           "-p", f"case_file:={COARSE}", "-p", "inflow:=uniform", "-p", "max_revolutions:=1",
                           "-p", "revolution_period_s:=0.0"], env=env, cwd="/", capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "revolution 0, control step 0" in proc.stdout + proc.stderr
