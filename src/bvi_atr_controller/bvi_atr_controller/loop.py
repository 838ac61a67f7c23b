"""The closed loop's schedule around Controller.step (paper Sec. 3.3 step ii): which revolution is a
measurement, when the loop has finished, when it faults. The controller node only wires it to topics.

- A measurement is taken once the command in force has settled: at least `settling_revolutions`
  revolutions of it came before; it is the energy average of the harmonics of the next
  `average_revolutions` revolutions (1: the first settled revolution alone, the paper's measurement).
- Each measurement gives one Eq. (6) step, whose command is sent; the step that converges, or the last
  one allowed (max_steps), is measured once more under its own command (FINISHED), so the result is the
  settled rotor under the final command. The last allowed step commands the best measured point, not an
  untried step (Controller.step(last=True)).
- A rejected measurement keeps the command in force; `max_rejections` in a row fault the loop.
"""
from dataclasses import dataclass
from typing import Optional

import numpy as np
from bvi_acoustics.spectra import stacked_outputs

from .multicyclic import cost
from .states import ControlState

MAX_REJECTIONS = 5  # consecutive rejected measurements (NaN, wrong length) before the controller faults


@dataclass
class Revolution:
    """What the loop reads of one BpfHarmonics message."""

    control_step: int
    revolution: int
    harmonics: np.ndarray  # (N_h,)
    spl_db: np.ndarray  # (N_h,) at the controller microphone, or (N_m, N_h) at each configured microphone
    bvispl_db: float  # at the first of them (for the log)


@dataclass
class LoopEvent:
    """One status to publish; `result` is the StepResult of a step taken; `command`: send it."""

    state: ControlState
    message: str
    result: object = None
    z_db: Optional[np.ndarray] = None
    cost: float = np.nan
    command: bool = False
    log: str = ""


class ClosedLoop:
    def __init__(self, controller, z_harmonics, settling_revolutions: int, max_steps: int,
                 max_rejections: int = MAX_REJECTIONS, average_revolutions: int = 1):
        self.controller, self.z_harmonics = controller, tuple(z_harmonics)
        self.settling_revolutions, self.max_steps, self.max_rejections = settling_revolutions, max_steps, max_rejections
        if average_revolutions < 1:
            raise ValueError(f"average_revolutions {average_revolutions}: must be >= 1")
        self.average_revolutions = int(average_revolutions)
        self._settled = []  # settled revolutions of the command in force, averaged once there are enough
        self.in_force = 0  # control step of the command in force (0: no command, the baseline)
        self.first_revolution = None  # first revolution seen under the command in force
        self.final_pending = False  # the last command was sent: its measurement ends the loop
        self.finished = False
        self.faulted = False
        self.rejections = 0

    def settled(self, revolutions):
        """(z, revolution) of the first complete settled measurement among `revolutions` (in arrival order),
        else (None, None); revolutions after it are not looked at (the next command changes what is
        settled). z: SPL of the energy-averaged harmonics (Bendat & Piersol, averaging of mean-square
        spectra) of `average_revolutions` settled revolutions; `revolution` is the last of them."""
        for rev in revolutions:
            if rev.control_step != self.in_force:
                continue
            if self.first_revolution is None:
                self.first_revolution = rev.revolution
            if rev.revolution < self.first_revolution + self.settling_revolutions:
                continue
            if self._settled and rev.revolution <= self._settled[-1].revolution:
                continue  # a revolution seen already
            self._settled.append(rev)
            if len(self._settled) == self.average_revolutions:
                spl = np.stack([r.spl_db for r in self._settled])
                mean_db = 10.0 * np.log10(np.mean(10.0 ** (spl / 10.0), axis=0))
                self._settled = []
                return stacked_outputs(mean_db, rev.harmonics, self.z_harmonics), rev
        return None, None

    def on_measurement(self, z, rev: Revolution) -> list:
        """The events of one settled measurement z (dB) of revolution `rev`."""
        ctrl = self.controller
        if self.final_pending:
            j = cost(z, ctrl.u, ctrl.wz, ctrl.wu)
            self.finished = True
            return [LoopEvent(ControlState.FINISHED, f"final measurement at revolution {rev.revolution}: J {j:.6g}, "
                                                     f"BVISPL {rev.bvispl_db:.2f} dB", z_db=z, cost=j,
                              log=f"finished: J {j:.6g}, BVISPL {rev.bvispl_db:.2f} dB at revolution {rev.revolution}")]
        result = ctrl.step(z, last=ctrl.step_index + 1 >= self.max_steps)  # the last step commands the best point
        done = result.converged or result.control_step >= self.max_steps
        log = (f"control step {result.control_step} at revolution {rev.revolution}: J {result.cost:.6g} "
               f"(z'Wz z {result.cost_output:.6g} + u'Wu u {result.cost_control:.6g}; measured/predicted decrease "
               f"{result.cost_ratio:.3g}; next predicted {result.predicted_cost:.6g}), BVISPL {rev.bvispl_db:.2f} dB, "
               f"|du| {result.du_norm_rad:.3g} rad, {result.state}: {result.message}")
        state = result.state if not done or result.converged else ControlState.STEP_LIMIT
        events = [LoopEvent(state, result.message, result=result, log=log)]
        if result.rejected:
            self.rejections += 1
            if self.rejections >= self.max_rejections:  # a persistent mismatch, not a glitch: stop, name it
                self.finished = self.faulted = True
                events.append(LoopEvent(ControlState.FAULT, f"{self.rejections} measurements in a row rejected: "
                                                            f"{result.message}"))
            return events
        self.rejections = 0
        events[0].command = True
        self.in_force, self.first_revolution, self._settled = result.control_step, None, []
        self.final_pending = done
        return events
