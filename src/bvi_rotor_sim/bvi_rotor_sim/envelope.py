"""The rotor's actuation envelope: which torque commands the rotor accepts, independent of the controller.

The controller limits its own commands (controller.yaml safety.*), but it can be wrong or replaced; the
rotor refuses a command whose torque (2 actuators x N_psi samples, N m) leaves the case file's envelope:
peak |torque| per actuator (envelope.max_torque_nm) and the largest change of any sample from the torques
in force (envelope.max_torque_change_nm). The twist a torque gives needs the rotor's solve; the torque and
its change bound it through the blade's torsional stiffness, so the rotor checks those before solving.
"""
import numpy as np


def envelope_violation(case, torque_in_force_nm, torque_new_nm) -> str:
    """'' when torque_new_nm is inside the case's envelope, else a one-line reason (value and limit)."""
    new = np.asarray(torque_new_nm, dtype=float)
    old = np.zeros_like(new) if torque_in_force_nm is None else np.asarray(torque_in_force_nm, dtype=float)
    peak = float(np.max(np.abs(new), initial=0.0))
    if peak > case.envelope_max_torque_nm:
        return f"peak torque {peak:.4g} N m > envelope.max_torque_nm {case.envelope_max_torque_nm:.4g} N m"
    change = float(np.max(np.abs(new - old), initial=0.0))
    if change > case.envelope_max_torque_change_nm:
        return (f"torque change {change:.4g} N m from the command in force > envelope.max_torque_change_nm "
                f"{case.envelope_max_torque_change_nm:.4g} N m")
    return ""
