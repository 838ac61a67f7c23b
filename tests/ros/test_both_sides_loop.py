"""Two control windows and two microphones through the node layer (`bvi.py run`, each node its own process):
the controller takes z from both microphones of the acoustics' harmonics, in its configured order, and every
status and command names its 16 inputs and 24 outputs. The rotor runs with uniform inflow and
tests/ros/surface_stand_in.py's surface (as test_loop.py); the database comes from the controller core's
synthetic plant, so this checks the wiring of the layout, not noise reduction."""
import signal
import sys

import numpy as np
import pytest
import yaml

from tests.conftest import requires_ros
from tests.ros.helpers import ROOT, start, stop

pytestmark = [requires_ros, pytest.mark.ros]
BOTH_SIDES = {
    "windows": [{"label": "retreating", "start_deg": 260.0, "end_deg": 320.0, "harmonics": [4, 5], "n_coordinates": 2},
                {"label": "advancing", "start_deg": 40.0, "end_deg": 100.0, "harmonics": [4, 5], "n_coordinates": 2}],
    # the skid microphone first: z's order is the config's, not the observer file's
    "outputs.microphones": ["right_skid_mic", "controller_mic"],
    "weights.microphone_weights": [1.0, 1.0],
    "identification.amplitudes_deg": [0.2], "identification.n_combined": 2}


def test_two_windows_and_two_microphones_on_the_wire(tmp_path):
    import os

    from bvi_atr_controller.config import DEFAULT_CONFIG, apply_dotted, load_config
    from bvi_cli.recorder import read_bag
    from bvi_ros.wire import arrays
    d = apply_dotted(yaml.safe_load(DEFAULT_CONFIG.read_text()), BOTH_SIDES, "test")
    config = tmp_path / "controller_both_sides.yaml"
    config.write_text(yaml.safe_dump(d))
    cfg = load_config(config)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
    env.setdefault("ROS_DOMAIN_ID", "42")
    env.setdefault("FASTDDS_BUILTIN_TRANSPORTS", "UDPv4")
    stand_in = start([sys.executable, str(ROOT / "tests/ros/surface_stand_in.py")], env, tmp_path / "stand_in.log")
    bag = tmp_path / "bag"
    launcher = start([sys.executable, str(ROOT / "bvi.py"), "run", "--config",
                      str(ROOT / "src/bvi_rotor_sim/config/hart2_default.yaml"), "--inflow", "uniform",
                      "--plant", "synthetic", "--max-steps", "2", "--controller-config", str(config),
                      "--bag", str(bag), "--timeout-s", "400", "--no-cache", "--verbose"], env, tmp_path / "launch.log")
    try:
        code = launcher.wait(timeout=480)
    finally:
        for p in (launcher, stand_in):
            stop(p, signal.SIGINT, 30)
    log = (tmp_path / "launch.log").read_text()
    assert code == 0, log[-3000:]
    status = [arrays(m) for _, _, m in read_bag(bag, {"/atr/status"})]
    commands = [arrays(m) for _, _, m in read_bag(bag, {"/atr/torque_command"})]
    harmonics = [arrays(m) for _, _, m in read_bag(bag, {"/acoustics/bpf_harmonics"})]
    assert cfg.window.names()[8] == "advancing.phiI_4C" and cfg.z_labels()[0] == "right_skid_mic.bpf6"
    assert status and all(s["u_labels"] == cfg.window.names() and s["z_labels"] == cfg.z_labels() for s in status)
    assert commands and all(c["u_labels"] == cfg.window.names() and c["u_rad"].size == 16 for c in commands)
    measured = [s for s in status if s["state"] not in ("identifying", "settling") and np.all(np.isfinite(s["z_db"]))]
    assert measured, [s["state"] for s in status]
    # each measured z is the SPL of BPF 6-17 of a recorded revolution under that command: right skid, then controller
    by_step = {}
    for h in harmonics:
        spl = np.asarray(h["spl_db"]).reshape(len(h["names"]), -1)
        k = list(np.asarray(h["harmonics"]).astype(int))
        rows = [spl[list(h["names"]).index(m)][[k.index(n) for n in range(6, 18)]] for m in cfg.microphones]
        by_step.setdefault(int(h["control_step"]), []).append(np.concatenate(rows))
    for s in measured:
        step = int(s["control_step"]) if s["state"] == "finished" else int(s["control_step"]) - 1
        assert any(np.allclose(z, s["z_db"], atol=1e-9) for z in by_step.get(step, [])), (s["state"], step)
    assert not np.allclose(np.asarray(measured[0]["z_db"])[:12], np.asarray(measured[0]["z_db"])[12:])
