"""The rotor's watchdog through real processes (coarse case, uniform inflow): a controller killed with
SIGKILL loses its DDS liveliness and the rotor ramps the torques to zero over watchdog_ramp_revolutions
(3) consecutive revolutions, as BladeState.torque_nm and .actuation show; a controller that reports a normal
end and exits leaves its final command in force. The recorder's bag shows the same ramp."""
import signal
import sys
import time

import numpy as np
import pytest

from tests.conftest import requires_ros
from tests.ros.helpers import ROOT, InProcessNode, start, stop
from tests.ros.test_command_auth import COARSE, _env

pytestmark = [requires_ros, pytest.mark.ros]
FAKE = str(ROOT / "tests/ros/fake_controller.py")


class Observer(InProcessNode):
    """Subscribes to /rotor/blade_state only (a command writer here would keep the liveliness alive)."""

    def __init__(self, name="test_watchdog_observer"):
        from bvi_ros.wire import message_class, topic_qos
        super().__init__(name)
        self.states = []
        self.node.create_subscription(message_class("bvi_msgs/msg/BladeState"), "/rotor/blade_state",
                                      self.states.append, topic_qos("/rotor/blade_state"))


def _peak(state) -> float:
    return float(np.max(np.abs(state.torque_nm)))


def test_killed_controller_ramps_to_zero_and_a_finished_one_holds(tmp_path):
    from bvi_rotor_sim.case import load_case
    from bvi_ros.command_auth import write_key_file
    n_psi = load_case(COARSE).discretisation.n_azimuth
    key_file = write_key_file(tmp_path)
    log = tmp_path / "rotor.log"
    rotor = start([sys.executable, "-m", "bvi_rotor_sim.node", "--ros-args", "-p", f"case_file:={COARSE}",
                   "-p", "inflow:=uniform", "-p", "revolution_period_s:=0.2", "-p", "wait_for_subscribers:=1",
                   "-p", f"command_key_file:={key_file}", "-p", "watchdog_ramp_revolutions:=3",
                   "-p", "idle_after_revolutions:=100000"], _env(), log)
    bag = tmp_path / "bag"
    recorder = start([sys.executable, "-m", "bvi_cli.recorder", "--out", str(bag)], _env(), tmp_path / "rec.log")
    obs, fakes = None, []
    try:
        obs = Observer()
        assert obs.spin_until(lambda: obs.states, 240), log.read_text()
        fakes.append(start([sys.executable, FAKE, str(key_file), "3", "6", str(n_psi), "kill"], _env(),
                           tmp_path / "fake1.log"))
        assert obs.spin_until(lambda: obs.states[-1].control_step == 3, 120), log.read_text()[-2000:]
        assert _peak(obs.states[-1]) == 6.0 and obs.states[-1].actuation == "command"
        n_kill = len(obs.states)
        fakes[0].send_signal(signal.SIGKILL)
        fakes[0].wait(timeout=10)
        assert obs.spin_until(lambda: obs.states[-1].actuation.startswith("zero"), 90), log.read_text()[-2000:]
        after = obs.states[n_kill:]
        ramp = [s for s in after if s.actuation != "command"]
        assert [s.actuation for s in ramp[:3]] == ["ramp 1/3: controller lost", "ramp 2/3: controller lost",
                                                   "zero: controller lost"], [s.actuation for s in after]
        assert [_peak(s) for s in ramp[:3]] == pytest.approx([4.0, 2.0, 0.0])
        assert ramp[2].revolution - ramp[0].revolution == 2  # three consecutive revolutions
        assert all(s.control_step == 3 for s in ramp)  # the ramp is the rotor's, not a control step
        # a controller that ends normally: its final command stays after its writer is gone
        flag = tmp_path / "finish"
        fakes.append(start([sys.executable, FAKE, str(key_file), "4", "6", str(n_psi), "finish", str(flag)], _env(),
                           tmp_path / "fake2.log"))
        assert obs.spin_until(lambda: obs.states[-1].control_step == 4, 120), log.read_text()[-2000:]
        flag.touch()
        fakes[1].wait(timeout=30)
        n_end = len(obs.states)
        t_end = time.monotonic()
        # the 5 s lease and the 1 s grace, with margin: no ramp may start
        assert obs.spin_until(lambda: time.monotonic() - t_end > 10.0 and len(obs.states) > n_end + 20, 60)
        assert all(s.actuation == "command" and _peak(s) == 6.0 for s in obs.states[n_end:]), \
            [(s.revolution, s.actuation) for s in obs.states[n_end:]]
    finally:
        for f in fakes:
            stop(f)
        if obs is not None:
            obs.close()
        stop(rotor)
        stop(recorder)
    text = log.read_text()
    assert text.count("lost its liveliness without a normal end") == 1, text[-3000:]
    assert "ramp 1/3: controller lost: peak torque 4 N m" in text
    # what the bag recorded of the kill: the same three revolutions, torques from the 6 N m command to zero
    from bvi_cli.recorder import read_arrays
    states = [m for _, _, m, _ in read_arrays(bag, {"/rotor/blade_state"})]
    ramp = [s for s in states if s.actuation != "command"]
    assert [_peak(s) for s in ramp[:3]] == pytest.approx([4.0, 2.0, 0.0])
    assert ramp[2].revolution - ramp[0].revolution == 2


def test_command_refused_after_solving_keeps_the_previous_solution(tmp_path):
    """A signed command inside the torque envelope whose solution twists the blade beyond the case's
    envelope.max_twist_change_deg (set to 0.001 deg here) is refused after its solve: the rotor stays at
    control step 0 with zero torque, counts it, and says why."""
    import yaml
    from bvi_rotor_sim.case import load_case
    from bvi_ros.command_auth import write_key_file
    n_psi = load_case(COARSE).discretisation.n_azimuth
    data = yaml.safe_load(COARSE.read_text())
    data.setdefault("envelope", {})["max_twist_change_deg"] = 0.001
    case_file = tmp_path / "tight.yaml"
    case_file.write_text(yaml.safe_dump(data))
    key_file = write_key_file(tmp_path)
    log = tmp_path / "rotor.log"
    rotor = start([sys.executable, "-m", "bvi_rotor_sim.node", "--ros-args", "-p", f"case_file:={case_file}",
                   "-p", "inflow:=uniform", "-p", "revolution_period_s:=0.2", "-p", "wait_for_subscribers:=1",
                   "-p", f"command_key_file:={key_file}", "-p", "idle_after_revolutions:=100000"], _env(), log)
    obs, fake = None, None
    try:
        obs = Observer()
        assert obs.spin_until(lambda: obs.states, 240), log.read_text()
        fake = start([sys.executable, FAKE, str(key_file), "3", "30", str(n_psi), "kill"], _env(), tmp_path / "f.log")
        assert obs.spin_until(lambda: obs.states[-1].rejected_commands == 1, 120), log.read_text()[-2000:]
        n = len(obs.states)
        assert obs.spin_until(lambda: len(obs.states) > n + 3, 60)
        assert all(s.control_step == 0 and _peak(s) == 0.0 for s in obs.states), "the refused command was applied"
    finally:
        if fake is not None:
            stop(fake)
        if obs is not None:
            obs.close()
        stop(rotor)
    text = log.read_text()
    assert "step 3 refused after solving" in text and "> envelope.max_twist_change_deg 0.001 deg" in text, text[-2000:]
