"""ATR actuation: concentrated torques at the actuator stations -> generalised torsion moments m(t)
(the paper's Eq. 1/2 term m), through the torsion shape functions at those stations."""
import numpy as np


def check_torque(torque_nm, n_azimuth: int) -> np.ndarray:
    t = np.asarray(torque_nm, dtype=float)
    if t.shape != (2, n_azimuth):
        raise ValueError(f"torque_nm has shape {t.shape}: expected (2, {n_azimuth}) "
                         "(two actuators x azimuth steps of the blade's own azimuth)")
    if not np.all(np.isfinite(t)):
        raise ValueError("torque_nm contains non-finite values")
    return t


def generalized_moments(torque_nm, shape_at_actuators) -> np.ndarray:
    """m (N_psi, n_torsion) = sum over actuators of torque (nose up positive) x shape value.

    shape_at_actuators: (n_torsion, 2) torsion shapes at r1, r2."""
    return np.asarray(torque_nm).T @ np.asarray(shape_at_actuators).T
