"""The rotor node paced (1 = real time) through real processes (coarse case, uniform inflow): revolutions go
out on the wall-clock schedule while a command is solved in the node's solver process (the loop does not
wait on the solve) at the schedule's rate; a deliberately slow command callback makes the late-revolution
counter on /diagnostics count. Counts, not wall-clock thresholds."""
import math
import sys

import pytest

from tests.conftest import requires_ros
from tests.ros.helpers import ROOT, InProcessNode, start, stop
from tests.ros.test_command_auth import COARSE, _env

pytestmark = [requires_ros, pytest.mark.ros]
FAKE = str(ROOT / "tests/ros/fake_controller.py")
PERIOD_S = 2 * math.pi / 109.12  # the coarse case turns at the default rotor's speed


class Observer(InProcessNode):
    def __init__(self):
        from diagnostic_msgs.msg import DiagnosticArray
        from bvi_ros.wire import message_class, topic_qos
        super().__init__("test_paced_observer")
        self.states, self.timing = [], {}
        deep = topic_qos("/rotor/blade_state")
        deep.depth = 1000  # a busy test process must not lose revolutions from its reader's history (70 rev/s)
        self.node.create_subscription(message_class("bvi_msgs/msg/BladeState"), "/rotor/blade_state",
                                      self.states.append, deep)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, 10)

    def _on_diag(self, msg):
        for st in msg.status:
            if st.name.startswith("bvi_rotor_sim"):
                self.timing = {kv.key: float(kv.value) for kv in st.values}


def _run(tmp_path, argv_head, pace):
    from bvi_rotor_sim.case import load_case
    from bvi_ros.command_auth import write_key_file
    n_psi = load_case(COARSE).discretisation.n_azimuth
    key_file = write_key_file(tmp_path)
    log = tmp_path / "rotor.log"
    rotor = start([*argv_head, "--ros-args", "-p", f"case_file:={COARSE}", "-p", "inflow:=uniform",
                   "-p", f"pace:={pace}", "-p", "wait_for_subscribers:=1", "-p", f"command_key_file:={key_file}"],
                  _env(), log)
    obs, fake = None, None
    try:
        obs = Observer()
        assert obs.spin_until(lambda: len(obs.states) >= 40, 240), log.read_text()[-2000:]
        n_before = len(obs.states)
        fake = start([sys.executable, FAKE, str(key_file), "1", "2", str(n_psi), "kill"], _env(), tmp_path / "fake.log")
        assert obs.spin_until(lambda: obs.states[-1].control_step == 1, 120), log.read_text()[-2000:]
        # 40 revolutions more, then the rotor's next once-a-second diagnostics
        n_new = len(obs.states)
        assert obs.spin_until(lambda: len(obs.states) >= n_new + 40, 60)
        obs.timing = {}
        assert obs.spin_until(lambda: obs.timing, 10)
        return obs.states, n_before, obs.timing, log
    finally:
        if fake is not None:
            stop(fake)
        if obs is not None:
            obs.close()
        stop(rotor)


def test_revolutions_keep_their_schedule_while_a_command_is_solved(tmp_path):
    # pace 4: the coarse uniform-inflow solve (about 0.15 s) spans several periods (14.4 ms)
    pace = 4.0
    period_s = PERIOD_S / pace
    states, n_before, timing, log = _run(tmp_path, [sys.executable, "-m", "bvi_rotor_sim.node"], pace)
    revs = [s.revolution for s in states]
    assert revs == list(range(revs[0], revs[0] + len(revs)))  # every revolution, in order
    first_new = next(i for i, s in enumerate(states) if s.control_step == 1)
    assert all(s.control_step == 0 for s in states[:first_new])  # the command in force until its solution
    solve_s = states[first_new].solve_wall_s
    # the loop did not wait on the solve: between the revolution at which the rotor took the command up and
    # the first of its solution, up to solve time / period revolutions went out (a loop that solved in line
    # would publish the new solution at the next revolution)
    import re
    applied = int(re.search(r"revolution (\d+): applying control step 1", log.read_text()).group(1))
    during = states[first_new].revolution - applied
    # (half of them at least: a loaded machine stretches some periods, and a stall re-anchors the schedule)
    assert during >= max(3, int(0.5 * solve_s / period_s)), (during, solve_s)
    assert first_new > n_before
    print(f"solve {solve_s:.2f} s, {during} revolutions of the command in force meanwhile; {timing}")
    # the rate is the schedule's (a loop that waited on its solves would lose them from it); how many
    # revolutions a loaded machine makes late is the demo's and the benchmark's figure, not asserted here
    assert timing["rate_hz"] == pytest.approx(1.0 / period_s, rel=0.2), timing
    assert 0 <= timing["late_revolutions"] <= timing["ticks"]


def test_a_slow_callback_makes_revolutions_late(tmp_path):
    slow_s = 5 * PERIOD_S
    states, _, timing, _ = _run(tmp_path, [sys.executable, str(ROOT / "tests/ros/slow_rotor.py"), f"{slow_s}"], 1.0)
    assert timing["late_revolutions"] >= 1, timing
    assert timing["worst_lateness_ms"] >= 0.5 * (slow_s - PERIOD_S) * 1e3, timing
