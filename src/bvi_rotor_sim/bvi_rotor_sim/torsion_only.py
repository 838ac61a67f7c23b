"""Only-torsion aeroelastic model, the paper's Eq. (2):
M_T(t) qdd + C_T(t) qd + K_T(t) q = f_aer,T(t) + m(t), rigid in bending, linear in the torsion
coordinates: the structural + quasi-steady Greenberg terms of Eq. (1) linearised about zero
torsion at the trim pitch (same torsion shape functions as the full model)."""
from dataclasses import dataclass

import numpy as np
from scipy.linalg import lu_factor, lu_solve

from .periodic import assemble_jacobian


@dataclass
class TorsionOperator:
    psi_rad: np.ndarray  # (N_psi,)
    mass: np.ndarray  # (N_psi, n, n) M_T
    damping: np.ndarray  # (N_psi, n, n) C_T (structural + aerodynamic)
    stiffness: np.ndarray  # (N_psi, n, n) K_T (structural + aerodynamic)
    forcing: np.ndarray  # (N_psi, n) f_aer,T: baseline right-hand side, no actuation
    mode_shape_at_actuators: np.ndarray  # (n, 2) torsion shapes at r1, r2
    omega_rad_s: float
    baseline_modal: np.ndarray  # (N_psi, n) baseline torsional Lagrangian coordinates


def linearise(blade, controls):
    """(K_T, C_T, M_T, f) of Eq. (2) at the given controls and the blade's current inflow."""
    n_t, n = blade.n_t, blade.n
    zero = np.zeros((n_t, n))
    r0, _ = blade.evaluate(zero, zero, zero, controls)
    k, c, m = blade.blocks(zero, zero, zero, r0, controls, central=True)
    return k, c, m, -r0


def solve_linear(k, c, m, forcing, d1, d2, gen_moment=None):
    """Periodic solution of Eq. (2) by harmonic balance on the grid; returns q and the relative residual."""
    rhs = forcing if gen_moment is None else forcing + gen_moment
    lu = lu_factor(assemble_jacobian(k, c, m, d1, d2), check_finite=False)
    q = lu_solve(lu, rhs.ravel(), check_finite=False).reshape(rhs.shape)
    res = (np.einsum("iab,ib->ia", k, q) + np.einsum("iab,ib->ia", c, d1 @ q)
           + np.einsum("iab,ib->ia", m, d2 @ q) - rhs)
    return q, float(np.linalg.norm(res) / max(np.linalg.norm(rhs), 1e-300))


def torsion_operator(case, solution) -> TorsionOperator:
    """Eq. (2) matrices about a solved rotor state (its trim controls and inflow)."""
    from .aeroelastic import AeroelasticBlade

    blade = AeroelasticBlade(case, "torsion_only")
    blade.set_inflow(solution.state["induced_velocity_m_s"], solution.state.get("gust_velocity_m_s"))
    k, c, m, f = linearise(blade, solution.trim_controls_rad)
    return TorsionOperator(blade.psi.copy(), m, c, k, f, blade.shape_at_actuators.copy(),
                           float(case.rotor.omega_rad_s), np.array(solution.torsion_modal, copy=True))
