"""The rotor's actuation envelope: which torque commands the rotor accepts, independent of the controller.

The controller limits its own commands (controller.yaml safety.*), but it can be wrong or replaced; the
rotor refuses a command whose torque (2 actuators x N_psi samples, N m) leaves the case file's envelope:
peak |torque| per actuator (envelope.max_torque_nm) and the largest change of any sample from the torques
in force (envelope.max_torque_change_nm). The twist a torque gives needs the rotor's solve; the torque and
its change bound it through the blade's torsional stiffness, so the rotor checks those before solving.
After solving, the solution itself is checked (solution_violation): finite, periodic to
envelope.max_solve_residual, and a tip twist change from the uncontrolled revolution within
envelope.max_twist_change_deg; the rotor node also stops a solve after envelope.max_solve_wall_s. A
command that fails either is refused and the previous solution stays in force.
"""
import numpy as np


def envelope_violation(case, torque_in_force_nm, torque_new_nm) -> str:
    """'' when torque_new_nm is inside the case's envelope, else a one-line reason (value and limit)."""
    new = np.asarray(torque_new_nm, dtype=float)
    old = np.zeros_like(new) if torque_in_force_nm is None else np.asarray(torque_in_force_nm, dtype=float)
    peak = float(np.max(np.abs(new), initial=0.0))
    if peak > case.envelope.max_torque_nm:
        return f"peak torque {peak:.4g} N m > envelope.max_torque_nm {case.envelope.max_torque_nm:.4g} N m"
    change = float(np.max(np.abs(new - old), initial=0.0))
    if change > case.envelope.max_torque_change_nm:
        return (f"torque change {change:.4g} N m from the command in force > envelope.max_torque_change_nm "
                f"{case.envelope.max_torque_change_nm:.4g} N m")
    return ""


def solution_violation(case, uncontrolled, solution) -> str:
    """'' when the solution of a command may be put in force, else a one-line reason (value and limit).
    uncontrolled: the solution at zero torque, the twist change is measured from it."""
    for name in ("cn_m2", "torsion_rad", "thrust_n"):
        if not np.all(np.isfinite(np.asarray(getattr(solution, name), dtype=float))):
            return f"the solve diverged: non-finite {name}"
    if not solution.residual <= case.envelope.max_solve_residual:
        return (f"the solve did not settle: periodicity residual {solution.residual:.3g} > "
                f"envelope.max_solve_residual {case.envelope.max_solve_residual:.3g}")
    change = np.rad2deg(np.asarray(solution.tip_torsion_rad) - np.asarray(uncontrolled.tip_torsion_rad))
    peak = float(np.max(np.abs(change), initial=0.0))
    if peak > case.envelope.max_twist_change_deg:
        return (f"tip twist change {peak:.3g} deg from the uncontrolled revolution > envelope.max_twist_change_deg "
                f"{case.envelope.max_twist_change_deg:.3g} deg")
    return ""
