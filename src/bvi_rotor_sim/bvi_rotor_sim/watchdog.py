"""The rotor's safe state when its controller is gone: the actuation ramps to zero.

The rotor node feeds it the liveliness of the /atr/torque_command writers (DDS liveliness: a killed or hung
controller process loses it within the lease, a normal exit removes its writer) and the controller's end
states from /atr/status. A controller that ended normally (finished, converged, step limit) leaves its
final command in force: that is the loop's result. One that vanished without an end state (killed, crashed,
a fault) leaves torques that nobody watches any more; the rotor then ramps them linearly to zero over
`ramp_revolutions` revolutions (torque x (1 - k / N) at the k-th), so the actuators do not step.
No ROS here: the node is the adapter.
"""
from dataclasses import dataclass

import numpy as np

NORMAL_ENDS = ("finished", "converged", "step_limit")  # ControlState values of a controller that ended normally


@dataclass
class Actuation:
    """What the rotor applies from this revolution on: the torques, and why (BladeState.actuation)."""
    torque_nm: object  # [2 x N_psi] or None (no command yet)
    note: str


class CommandWatchdog:
    """Decides, once per revolution, whether the torques in force stay or ramp down (see the module)."""

    def __init__(self, ramp_revolutions: int, grace_s: float = 1.0):
        """ramp_revolutions 0: hold the last command whatever happens (the watchdog off). grace_s: how long a
        lost writer waits for the controller's end state before the ramp starts (the end state and the
        writer's removal travel on different topics and can arrive in either order)."""
        if ramp_revolutions < 0:
            raise ValueError(f"ramp_revolutions {ramp_revolutions} < 0")
        self.ramp_revolutions = int(ramp_revolutions)
        self.grace_s = float(grace_s)
        self.writers_alive = 0
        self.seen_writer = False
        self.lost_at_s = None  # when the last writer lost its liveliness
        self.ended = ""  # the controller's normal end state, once seen
        self.ramp_from_nm = None
        self.ramp_step = 0  # revolutions of the ramp applied so far

    def liveliness(self, alive_count: int, now_s: float):
        """The DDS liveliness-changed event of the command subscription."""
        if alive_count > 0:
            if self.writers_alive == 0 and self.lost_at_s is not None:
                self.ended = ""  # a new controller: its own end state counts
            self.seen_writer, self.lost_at_s = True, None
        elif self.seen_writer and self.lost_at_s is None:
            self.lost_at_s = now_s
        self.writers_alive = int(alive_count)

    def status(self, state: str):
        """A ControlStatus.state from /atr/status."""
        if state in NORMAL_ENDS:
            self.ended = state

    def command_applied(self):
        """A new command is in force: any ramp is over."""
        self.ramp_from_nm, self.ramp_step = None, 0

    @property
    def controller_lost(self) -> bool:
        return self.lost_at_s is not None and not self.ended

    def next(self, torque_in_force_nm, now_s: float) -> Actuation:
        """The actuation of the next revolution. torque_in_force_nm: what is applied now (None before any
        command). Returns the same array object when nothing changes."""
        if self.ramp_revolutions == 0 or torque_in_force_nm is None:
            return Actuation(torque_in_force_nm, "command")
        if self.ramp_step == 0 and (not self.controller_lost or now_s - self.lost_at_s < self.grace_s):
            return Actuation(torque_in_force_nm, "command")
        if self.ramp_step >= self.ramp_revolutions:
            return Actuation(torque_in_force_nm, "zero: controller lost")
        if self.ramp_step == 0:
            self.ramp_from_nm = np.asarray(torque_in_force_nm, dtype=float).copy()
        self.ramp_step += 1
        scale = 1.0 - self.ramp_step / self.ramp_revolutions
        note = ("zero" if self.ramp_step == self.ramp_revolutions else
                f"ramp {self.ramp_step}/{self.ramp_revolutions}") + ": controller lost"
        return Actuation(self.ramp_from_nm * scale, note)
