"""Only the loop's own controller commands the rotor: the rotor node alone (coarse case, uniform inflow)
with a command key, and this test process as a hostile publisher on /atr/torque_command.

Forged commands (unsigned, signed with another key, signed and then tampered with) carry 1e6 N m and a
new control step: a rotor that applied them would show that step in /rotor/blade_state. They must be
dropped, counted in BladeState.rejected_commands and logged; a correctly signed command is applied;
an older signed command arriving after it (reordered) is dropped too.
"""
import os
import sys

import numpy as np
import pytest

from tests.conftest import requires_ros
from tests.ros.helpers import ROOT, InProcessNode, start, stop

pytestmark = [requires_ros, pytest.mark.ros]
COARSE = ROOT / "src/bvi_rotor_sim/config/hart2_coarse.yaml"


def _env():
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
    env.setdefault("ROS_DOMAIN_ID", "42")
    env.setdefault("FASTDDS_BUILTIN_TRANSPORTS", "UDPv4")
    return env


class Hostile(InProcessNode):
    """An rclpy node of its own context in this process: publishes AtrCommand, watches BladeState/RotorInfo."""

    def __init__(self):
        from bvi_ros.wire import message_class, topic_qos
        super().__init__("test_hostile_commander")
        self.T = lambda n: message_class(f"bvi_msgs/msg/{n}")
        self.pub = self.node.create_publisher(self.T("AtrCommand"), "/atr/torque_command",
                                              topic_qos("/atr/torque_command"))
        self.states, self.info = [], []
        self.node.create_subscription(self.T("BladeState"), "/rotor/blade_state", self.states.append,
                                      topic_qos("/rotor/blade_state"))
        self.node.create_subscription(self.T("RotorInfo"), "/rotor/info", self.info.append, topic_qos("/rotor/info"))

    def command(self, step, torque_nm, n_psi):
        from bvi_ros.wire import fill, stamp
        msg = fill(self.T("AtrCommand")(), control_step=step, azimuth_rad=2 * np.pi * np.arange(n_psi) / n_psi,
                   actuator_radius_m=[1.0, 1.5], torque_nm=torque_nm, u_rad=np.zeros(8), note="test")
        return stamp(msg, 0.0)

    def publish(self, msg, settle_s=1.0):
        """One command, then spin settle_s: the latched writer keeps depth 1, so commands sent back to back
        could replace each other before delivery."""
        self.pub.publish(msg)
        self.spin_until(lambda: False, settle_s)



def test_rotor_applies_only_commands_signed_with_the_runs_key(tmp_path):
    from bvi_rotor_sim.case import load_case
    from bvi_ros.command_auth import CommandKey, CommandSigner, load_key_file, new_key, write_key_file
    n_psi = load_case(COARSE).discretisation.n_azimuth
    key_file = write_key_file(tmp_path)
    key = load_key_file(key_file)
    log = tmp_path / "rotor.log"
    rotor = start([sys.executable, "-m", "bvi_rotor_sim.node", "--ros-args", "-p", f"case_file:={COARSE}",
                   "-p", "inflow:=uniform", "-p", "revolution_period_s:=0.1", "-p", "wait_for_subscribers:=1",
                   "-p", f"command_key_file:={key_file}"], _env(), log)
    hostile = None
    try:
        hostile = Hostile()
        # both: the latched RotorInfo and the first BladeState can arrive in either order
        assert hostile.spin_until(lambda: hostile.states and hostile.info, 240), log.read_text()
        assert hostile.info and hostile.info[-1].commands_authenticated
        assert hostile.states[-1].control_step == 0 and hostile.states[-1].rejected_commands == 0
        huge = np.full(2 * n_psi, 1e6)
        # 1. unsigned; 2. a good-looking tag from another key; 3. signed, then the torque raised
        hostile.publish(hostile.command(7, huge, n_psi))
        hostile.publish(CommandSigner(CommandKey(new_key().key, key.run_id)).sign(hostile.command(8, huge, n_psi)))
        tampered = CommandSigner(key).sign(hostile.command(9, np.zeros(2 * n_psi), n_psi))
        tampered.torque_nm = huge.tolist()
        hostile.publish(tampered)
        assert hostile.spin_until(lambda: hostile.states[-1].rejected_commands >= 3, 60), \
            [s.rejected_commands for s in hostile.states[-5:]]
        n_before = len(hostile.states)
        assert hostile.spin_until(lambda: len(hostile.states) >= n_before + 3, 60)  # a few more revolutions
        assert {s.control_step for s in hostile.states} == {0}, "a forged command was applied"
        assert hostile.states[-1].rejected_commands == 3
        # the loop's own controller: signed commands, sequence 1 (step 5) and 2 (step 6); 2 is sent first
        signer = CommandSigner(key)
        older = signer.sign(hostile.command(5, np.full(2 * n_psi, 2.0), n_psi))
        newer = signer.sign(hostile.command(6, np.full(2 * n_psi, 1.0), n_psi))
        hostile.publish(newer)
        assert hostile.spin_until(lambda: hostile.states[-1].control_step == 6, 120), log.read_text()[-2000:]
        hostile.publish(older)  # reordered: without the sequence check step 5 would replace step 6
        assert hostile.spin_until(lambda: hostile.states[-1].rejected_commands == 4, 60)
        n_before = len(hostile.states)
        assert hostile.spin_until(lambda: len(hostile.states) >= n_before + 3, 60)
        assert hostile.states[-1].control_step == 6
        assert {s.control_step for s in hostile.states} == {0, 6}
        # the actuation in force, as the rotor reports it: step 6's 1 N m, before it zeros
        assert np.array_equal(np.asarray(hostile.states[-1].torque_nm), np.ones(2 * n_psi))
        assert np.array_equal(np.asarray(hostile.states[0].torque_nm), np.zeros(2 * n_psi))
        # signed with the run's key but outside the rotor's envelope (case file: 400 N m peak): refused too
        hostile.publish(signer.sign(hostile.command(10, huge, n_psi)))
        assert hostile.spin_until(lambda: hostile.states[-1].rejected_commands == 5, 60)
        n_before = len(hostile.states)
        assert hostile.spin_until(lambda: len(hostile.states) >= n_before + 3, 60)
        assert hostile.states[-1].control_step == 6
    finally:
        if hostile is not None:
            hostile.close()
        stop(rotor)
    text = log.read_text()
    assert "commands authenticated" in text
    dropped = [line for line in text.splitlines() if "dropped /atr/torque_command" in line]
    # rate-limited: the first drop at once, the three within 10 s of it folded into the next line (if any)
    assert dropped and "unsigned command" in dropped[0] and "1 in all" in dropped[0], dropped
    assert len(dropped) <= 2, dropped
    assert "applying control step 6" in text and "applying control step 5" not in text
    assert "applying control step 7" not in text and "applying control step 9" not in text
    assert "step 10 outside the rotor's envelope" in text and "peak torque 1e+06 N m > envelope.max_torque_nm 400" in text
    assert "applying control step 10" not in text


def test_rotor_refuses_a_key_file_others_can_read(tmp_path):
    from bvi_ros.command_auth import write_key_file
    key_file = write_key_file(tmp_path)
    key_file.chmod(0o644)
    log = tmp_path / "rotor.log"
    rotor = start([sys.executable, "-m", "bvi_rotor_sim.node", "--ros-args", "-p", f"case_file:={COARSE}",
                   "-p", "inflow:=uniform", "-p", f"command_key_file:={key_file}"], _env(), log)
    try:
        rotor.wait(timeout=120)
    finally:
        stop(rotor)
    text = log.read_text()
    assert rotor.returncode == 2, text
    assert "parameter 'command_key_file'" in text and "mode 0644" in text, text
