"""The node layer end to end, each node its own process on the test's domain, started by
`bvi.py run`: rotor simulator (real solver, uniform inflow), acoustics (real F1A), controller (real
multicyclic law; the controller core's synthetic plant for the database and inverse, farmed to two
workers), recorder; plus an external rclpy subscriber. The surface pressure comes from
tests/ros/surface_stand_in.py (uniform inflow gives none), so this checks the wiring, QoS, timing,
kill behaviour and the bag, not noise reduction (test_closed_loop.py runs the real plant).
Mid-run the controller is SIGKILLed: the simulator must go on with the last command."""
import json
import re
import signal
import subprocess
import sys
from collections import defaultdict

import pytest

from tests.conftest import requires_ros
from tests.ros.helpers import CONTRACT, ROOT, counts_mcap_ros2, counts_rosbags, rerun_mcap_check, start, stop, \
    wait_for_line, wait_until

pytestmark = [requires_ros, pytest.mark.ros]
REVOLUTIONS_AFTER_KILL = 20  # revolutions on the last command the simulator must publish after the kill


def _lines(path):
    got = defaultdict(list)
    for line in path.read_text().splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[0] in ("command", "harmonics", "blade_state"):
            got[parts[0]].append((int(parts[1]), int(parts[2])))
    return got


@pytest.fixture(scope="module")
def loop(tmp_path_factory):
    import os
    tmp = tmp_path_factory.mktemp("loop")
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
    env.setdefault("ROS_DOMAIN_ID", "42")
    env.setdefault("FASTDDS_BUILTIN_TRANSPORTS", "UDPv4")
    stand_in = start([sys.executable, str(ROOT / "tests/ros/surface_stand_in.py")], env, tmp / "stand_in.log")
    sub = start([sys.executable, str(ROOT / "tests/ros/external_subscriber.py")], env, tmp / "sub.log")
    bag = tmp / "bag"
    launcher = start([sys.executable, str(ROOT / "bvi.py"), "run", "--config",
                      str(ROOT / "src/bvi_rotor_sim/config/hart2_default.yaml"), "--inflow", "uniform",
                      "--plant", "synthetic", "--max-steps", "1000", "--bag", str(bag), "--timeout-s", "400",
                      "--keep-going", "--no-cache", "--verbose"], env, tmp / "launch.log")
    result = {"tmp": tmp, "bag": bag}
    try:
        assert wait_for_line(tmp / "launch.log", "started controller", 60), (tmp / "launch.log").read_text()
        pid = int(re.search(r"started controller \(pid (\d+)\)", (tmp / "launch.log").read_text()).group(1))
        result["commanded_before_kill"] = bool(wait_until(
            lambda: max([s for s, _ in _lines(tmp / "sub.log")["command"]] or [0]) >= 2, 300, period_s=0.5))
        os.kill(pid, signal.SIGKILL)
        # the newest revolution the subscriber has seen once the controller is gone (the simulator may be
        # a few revolutions further on)
        result["revolution_at_kill"] = max([r for _, r in _lines(tmp / "sub.log")["blade_state"]] or [-1])

        def on_its_own():
            # revolutions after the kill that carry the newest command ever sent (no command can follow
            # the kill; one in flight may still land, so the newest is re-read each time)
            got = _lines(tmp / "sub.log")
            last = max([s for s, _ in got["command"]] or [-1])
            return sum(1 for s, r in got["blade_state"]
                       if r > result["revolution_at_kill"] and s == last) >= REVOLUTIONS_AFTER_KILL
        # generous (20 revolutions take seconds) and, with the 300 s above, inside the run's --timeout-s 400
        result["ran_on_after_kill"] = bool(wait_until(on_its_own, 90, period_s=0.5))
        result["launcher_exit"] = stop(launcher, signal.SIGINT, 90)
    finally:
        for p in (launcher, sub, stand_in):
            stop(p, signal.SIGINT, 30)
    result["sub"] = _lines(tmp / "sub.log")
    # every command was sent before the kill (the controller is not restarted): the newest is the last
    result["last_command"] = max([s for s, _ in result["sub"]["command"]] or [-1])
    result["launch_log"] = (tmp / "launch.log").read_text()
    return result


def test_external_subscriber_receives_commands_and_harmonics(loop):
    assert len({s for s, _ in loop["sub"]["command"]}) >= 2, loop["launch_log"][-3000:]
    assert len(loop["sub"]["harmonics"]) >= 5


def test_simulator_keeps_running_on_last_command_after_controller_dies(loop):
    assert loop["commanded_before_kill"], loop["launch_log"][-3000:]  # killed mid-run, after command 2
    assert loop["ran_on_after_kill"], loop["launch_log"][-3000:]
    after = [(s, r) for s, r in loop["sub"]["blade_state"] if r > loop["revolution_at_kill"]]
    revolutions = [r for _, r in after]
    assert revolutions == sorted(set(revolutions))  # in order, each once
    steps = [s for s, _ in after]
    assert loop["last_command"] in steps, steps
    first = steps.index(loop["last_command"])
    # the command in force at the kill until the one in flight (if any) lands, then the last one for good
    assert len(set(steps[:first])) <= 1 and all(s < loop["last_command"] for s in steps[:first]), steps
    assert steps[first:] == [loop["last_command"]] * len(steps[first:])
    assert len(steps[first:]) >= REVOLUTIONS_AFTER_KILL
    assert "node(s) died: controller" in loop["launch_log"]
    assert "recorder: closed" in loop["launch_log"] or "stopped all processes" in loop["launch_log"]


def test_bag_has_every_contract_topic_for_three_readers(loop):
    bag = loop["bag"]
    counts, stats = counts_mcap_ros2(bag / "bag_0.mcap")
    assert all(counts[t] >= 1 for t in CONTRACT), counts
    assert counts["/rotor/blade_state"] >= 20
    assert stats.message_count == sum(counts.values())
    rosbags = counts_rosbags(bag)
    assert {t: rosbags[t] for t in CONTRACT} == {t: counts[t] for t in CONTRACT}
    check = rerun_mcap_check(bag / "bag_0.mcap")
    assert check.returncode == 0, check.stdout + check.stderr


def test_replay_from_the_bag_alone(loop):
    out = loop["tmp"] / "replay"
    r = subprocess.run([sys.executable, str(ROOT / "bvi.py"), "replay", str(loop["bag"]), "--out", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    for name in ("cn_m2_hf_087R.png", "cn_m2_window_spectrum.png", "tip_torsion_difference.png", "map_bvispl.png",
                 "map_oaspl.png", "control_history.png", "cn_m2_087R.csv", "control_history.csv"):
        assert (out / name).stat().st_size > 0, name
    numbers = json.loads((out / "replay.json").read_text())
    assert numbers["final_control_step"] == loop["last_command"]
    assert len(numbers["history"]["cost"]) >= 2


def test_view_saves_a_verified_rrd(loop):
    rrd = loop["tmp"] / "run.rrd"
    r = subprocess.run([sys.executable, str(ROOT / "bvi.py"), "view", str(loop["bag"]), "--save", str(rrd)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    verify = subprocess.run([str(ROOT / ".venv/bin/rerun"), "rrd", "verify", str(rrd)], capture_output=True,
                            text=True, timeout=120)
    assert verify.returncode == 0, verify.stdout + verify.stderr


def test_controller_node_commands_equal_the_core(loop):
    """Re-run the controller core on the z the node measured (from /atr/status): the same u and
    torques as the recorded /atr/torque_command messages."""
    import numpy as np

    from bvi_atr_controller.config import load_config, make_controller
    from bvi_atr_controller.database import Database
    from bvi_atr_controller.driver import build_plant
    from bvi_atr_controller.identification import identify
    from bvi_ros.wire import arrays
    from bvi_cli.recorder import read_bag
    cfg = load_config(None, {"plant.model": "torsion_only"})
    _, key, inverse = build_plant("synthetic", cfg)
    # the database the node names in its status, and in its log (the cores' code digest in the key may change
    # while tests run, so it is not recomputed here)
    steps = [arrays(m) for t, _, m in read_bag(loop["bag"], {"/atr/status"})]
    named = {s["database"] for s in steps if s["state"] not in ("identifying",)}
    stem = re.search(r"identification database saved to (\S+) ", loop["launch_log"]).group(1)
    assert named == {stem}, (named, stem)
    db = Database.load(stem)
    assert db.plant_key.startswith(key + "@code-")
    ctrl = make_controller(cfg, identify(db, cfg.degree), inverse)
    steps = [s for s in steps if s["state"] not in ("identifying", "settling", "finished")]
    commands = {c["control_step"]: c for c in (arrays(m) for _, _, m in read_bag(loop["bag"], {"/atr/torque_command"}))}
    assert len(steps) >= 2
    # every status and command names its inputs and outputs (the paper's window, the controller microphone)
    assert all(s["u_labels"] == cfg.window.names() and s["z_labels"] == cfg.z_labels() for s in steps)
    assert all(c["u_labels"] == cfg.window.names() for c in commands.values()) and commands
    assert steps[0]["u_labels"][0] == "phiI_4C" and steps[0]["z_labels"][-1] == "controller_mic.bpf17"
    for s in steps:
        r = ctrl.step(s["z_db"])
        assert r.control_step == s["control_step"]
        np.testing.assert_allclose(r.u_rad, s["u_rad"], rtol=1e-12, atol=1e-15)
        if r.control_step in commands:
            np.testing.assert_allclose(commands[r.control_step]["u_rad"], r.u_rad, rtol=1e-12, atol=1e-15)
            np.testing.assert_allclose(commands[r.control_step]["torque_nm"], r.torque_nm, rtol=1e-12, atol=1e-12)
