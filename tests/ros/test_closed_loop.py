"""`bvi.py demo --quick` on the real cores (rotor simulator with the free-wake BEM, FW-H acoustics,
identification farmed to two workers, multicyclic control), with a hostile process publishing forged,
unsigned and replayed commands on the same domain throughout, then the bag it wrote read back.

Slow (about 3 min on 2 cores from a fresh clone: the shared baseline solve, 19 coarse free-wake
identification cases of ~10 s on two workers, a few control steps); BVI_SKIP_CLOSED_LOOP=1 skips it.
"""
import json
import os
import signal
import subprocess
import sys

import pytest

from tests.conftest import requires_ros
from tests.ros.helpers import CONTRACT, ROOT, counts_mcap_ros2, counts_rosbags, rerun_mcap_check

pytestmark = [requires_ros, pytest.mark.ros, pytest.mark.slow,
              pytest.mark.skipif(os.environ.get("BVI_SKIP_CLOSED_LOOP") == "1", reason="BVI_SKIP_CLOSED_LOOP=1")]


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("demo")
    bag = tmp / "bag"
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
    env.setdefault("ROS_DOMAIN_ID", "42")
    limit_s = int(os.environ.get("BVI_CLOSED_LOOP_TIMEOUT_S", "1800"))
    # a hostile process on the same domain for the whole run: forged, unsigned and replayed commands
    hostile = subprocess.Popen([sys.executable, str(ROOT / "tests/ros/hostile_commander.py")], env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        r = subprocess.run([sys.executable, str(ROOT / "bvi.py"), "demo", "--quick", "--bag", str(bag), "--timeout-s",
                            str(limit_s)], env=env, capture_output=True, text=True, timeout=limit_s + 300)
    finally:
        hostile.send_signal(signal.SIGINT)
        hostile_out = hostile.communicate(timeout=30)[0]
    (tmp / "demo.log").write_text(r.stdout + r.stderr)
    return {"rc": r.returncode, "out": r.stdout + r.stderr, "bag": bag, "hostile": hostile_out}


def test_quick_demo_runs_and_reduces_the_cost(demo):
    assert demo["rc"] == 0, demo["out"][-4000:]
    s = json.loads((demo["bag"] / "summary.json").read_text())
    assert s["outcome"] == "finished"
    assert s["control_steps"] >= 1
    for key in ("baseline_bvispl_db", "final_bvispl_db", "plane_bvispl_db_max_reduction"):
        assert key in s, s
    # the law minimises J: the settled final command has a lower J than the uncontrolled first step
    assert s["final_cost"] < s["cost_history"][0], s
    # and that lowers BVI noise at the controller microphone (measured 2026-12-17: -2.26 dB with the BVI
    # airload model, -2.25 dB with the paper's; a sign or scale bug in z or u would leave [-6, -0.3] dB)
    assert s["baseline_bvispl_db"] - 6.0 < s["final_bvispl_db"] < s["baseline_bvispl_db"] - 0.3, s
    # what the loop optimised, through DDS: J's two parts add up, the loop ends at its best measured point
    for row in s["steps"]:
        assert row["cost"] == pytest.approx(row["cost_output"] + row["cost_control"], rel=1e-9), row
    # accepted points only ever lower J, so the reference the loop ends at is below the uncontrolled J
    assert s["steps"][-1]["best_cost"] < s["steps"][0]["cost"], s["steps"]
    assert s["final_cost"] <= s["steps"][-1]["best_cost"] * 1.01  # re-measured: the free wake's noise
    assert "control step 1" in demo["out"]
    # the hostile commands were all dropped while the loop went on and finished as above
    import ast
    import re
    m = re.search(r"hostile: sent (\{.*\})", demo["hostile"])
    assert m, demo["hostile"]
    sent = sum(ast.literal_eval(m.group(1)).values())
    # every refusal is one the hostile sent (none counted twice), and at least a few arrived
    assert 3 <= s["rejected_commands"] <= sent and s["final_control_step"] < 1004, (s["rejected_commands"], sent)
    assert "identification case" in demo["out"] or "database cached" in demo["out"]  # cache/identification/


def test_quick_demo_bag_read_back(demo):
    counts, _ = counts_mcap_ros2(demo["bag"] / "bag_0.mcap")
    assert all(counts[t] >= 1 for t in CONTRACT), counts
    rosbags = counts_rosbags(demo["bag"])
    assert {t: rosbags[t] for t in CONTRACT} == {t: counts[t] for t in CONTRACT}
    assert rerun_mcap_check(demo["bag"] / "bag_0.mcap").returncode == 0
    r = subprocess.run([sys.executable, str(ROOT / "bvi.py"), "replay", str(demo["bag"])], capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr


def test_quick_demo_timing_on_diagnostics(demo):
    """Every node's timing reaches /diagnostics, the bag and the summary: the rotor turns at real time (demo's
    default pace 1) with its solves in the background, so its revolutions keep the period and few are late;
    the acoustics and the controller report compute and the wall latency of what they answer."""
    from bvi_cli.recorder import read_bag
    last = {}
    for _, _, msg in read_bag(demo["bag"], topics=["/diagnostics"]):
        for st in msg.status:
            last[st.name] = {kv.key: float(kv.value) for kv in st.values}
    nodes = {"bvi_rotor_sim: timing", "bvi_acoustics: timing", "bvi_atr_controller: timing"}
    assert nodes <= set(last), sorted(last)
    rotor, acoustics = last["bvi_rotor_sim: timing"], last["bvi_acoustics: timing"]
    controller = last["bvi_atr_controller: timing"]
    s = json.loads((demo["bag"] / "summary.json").read_text())
    wall_ms = 1e3 * s["wall_s"]
    # paced: the revolution rate is the rotor's (2 pi / Omega = 57.6 ms), the solves did not stop the loop
    # (a loop that solved in line misses one period per command), and the late revolutions are a small share
    assert rotor["rate_hz"] == pytest.approx(109.12 / (2 * 3.141592653589793), rel=0.1), rotor
    # (a stall re-anchors the schedule and counts once: the rate is what shows a loop that waits on its solves)
    assert 0 <= rotor["late_revolutions"] <= 0.1 * rotor["ticks"], rotor
    assert rotor["deadline_misses"] <= 0.1 * rotor["ticks"], rotor
    assert 0 < rotor["compute_max_ms"] < wall_ms and rotor["ticks"] >= 10
    assert 0 < acoustics["latency_p50_ms"] < wall_ms and 0 < acoustics["compute_p50_ms"] < wall_ms
    assert s["control_steps"] <= controller["ticks"] and 0 < controller["latency_p50_ms"] < wall_ms
    assert nodes <= set(s["timing"])
    for n in nodes:
        assert f"{n} (" in demo["out"]
    # and the rerun view plots them
    from rerun.chunk import RrdReader
    rrd = demo["bag"].parent / "timing.rrd"
    r = subprocess.run([sys.executable, str(ROOT / "bvi.py"), "view", str(demo["bag"]), "--save", str(rrd)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    paths = {c.entity_path for c in RrdReader(rrd).stream().to_chunks()}
    for node in ("bvi_rotor_sim", "bvi_acoustics", "bvi_atr_controller"):
        assert f"/timing/{node}/rate_hz" in paths, sorted(p for p in paths if p.startswith("/timing"))


def test_quick_demo_runs_on_the_reduced_model_and_checks_it(demo):
    """The paced demo answers its commands through the reduced model fitted to the identification cases, and
    the free-wake check of its final command (a u the model was not fitted to) agrees with it: z at the
    controller microphone within 1 dB (issue's criterion; measured 2026-12-18 on this case: 0.01 dB), cn_m2
    change missed under 10 % (measured 0.02 %)."""
    s = json.loads((demo["bag"] / "summary.json").read_text())
    for key in ("final_reduced_bvispl_db", "final_free_wake_bvispl_db", "reduced_model_error", "loop_s"):
        assert key in s, sorted(s)
    assert abs(s["final_reduced_bvispl_db"] - s["final_free_wake_bvispl_db"]) < 1.0, s
    assert abs(s["final_reduced_oaspl_db"] - s["final_free_wake_oaspl_db"]) < 1.0, s
    assert 0.0 < s["reduced_model_error"] < 0.1, s
    from bvi_cli.recorder import read_bag
    models = {msg.response_model for _, _, msg in read_bag(demo["bag"], topics=["/rotor/blade_state"])}
    assert models == {"free_wake", "reduced"}, models
