"""Trust region on the multicyclic step: the quadratic model of J, its minimiser within a radius, step acceptance.

About the best measured point (u_b, z_b), with z = z_b + T (u - u_b), the model of J = z'Wz z + u'Wu u is
m(du) = J_b + 2 g'du + du' H du,  g = T'Wz z_b + Wu u_b,  H = T'Wz T + Wu;
its unconstrained minimiser du = -H^-1 g is Eq. (6)'s step. Within ||du|| <= radius the minimiser is
du(lam) = -(H + lam I)^-1 g with the lam >= 0 that puts it on the boundary (Nocedal & Wright, Numerical
Optimization, 2nd ed., Sec. 4.3, Theorem 4.1; H is positive definite here, the "easy case").
A measured J is judged by rho = (J_b - J_measured) / (J_b - J_predicted) (N&W Algorithm 4.1).
"""
from dataclasses import dataclass

import numpy as np


class TrustRegionError(ValueError):
    """Trust-region settings out of range."""


@dataclass(frozen=True)
class TrustRegion:
    """Step control: radius on ||u_n - u_best|| (2-norm over the cos/sin coefficients, rad)."""

    initial_radius_rad: float = np.deg2rad(0.2)
    max_radius_rad: float = np.deg2rad(1.0)
    accept_ratio: float = 0.1  # rho below this: the measured J missed the predicted decrease by > 90 %: step undone
    shrink_ratio: float = 0.25  # rho below this (or an undone step): radius = shrink_factor x the step (N&W Alg. 4.1)
    expand_ratio: float = 0.75  # rho above this with the step on the boundary: radius doubled (N&W Alg. 4.1)
    shrink_factor: float = 0.25

    def __post_init__(self):
        if not 0.0 < self.initial_radius_rad <= self.max_radius_rad:
            raise TrustRegionError(f"trust_region.initial_radius_deg={np.rad2deg(self.initial_radius_rad):.6g}: "
                                   f"allowed (0, max_radius_deg={np.rad2deg(self.max_radius_rad):.6g}]")
        if not 0.0 <= self.accept_ratio <= self.shrink_ratio < self.expand_ratio < 1.0:
            raise TrustRegionError(f"trust_region.accept_ratio={self.accept_ratio}, shrink_ratio={self.shrink_ratio}, "
                                   f"expand_ratio={self.expand_ratio}: need 0 <= accept <= shrink < expand < 1")
        if not 0.0 < self.shrink_factor < 1.0:
            raise TrustRegionError(f"trust_region.shrink_factor={self.shrink_factor}: allowed (0, 1)")


def model_terms(u_b, z_b, t_matrix, wz, wu):
    """(g, H) of the quadratic model about (u_b, z_b)."""
    tw = t_matrix.T @ wz
    return tw @ z_b + wu @ u_b, tw @ t_matrix + wu


def predicted_cost(j_b, g, h, du) -> float:
    """m(du) = J_b + 2 g'du + du' H du."""
    return float(j_b + 2.0 * g @ du + du @ h @ du)


def bounded_step(g, h, radius: float):
    """(du, on_boundary): the minimiser of m within ||du|| <= radius (H symmetric positive definite)."""
    lam_h, q = np.linalg.eigh(h)
    if lam_h.min() <= 0.0:
        raise np.linalg.LinAlgError("T'Wz T + Wu is not positive definite")
    gq = q.T @ g

    def step(lam):
        return -q @ (gq / (lam_h + lam))

    du = step(0.0)
    if np.linalg.norm(du) <= radius:
        return du, False
    lo, hi = 0.0, max(1.0, float(np.linalg.norm(g)) / radius)  # at lam = |g| / radius, ||du|| <= radius
    while np.linalg.norm(step(hi)) > radius:
        hi *= 2.0
    for _ in range(100):  # ||du(lam)|| falls monotonically with lam: bisection to 1e-12 relative
        mid = 0.5 * (lo + hi)
        if np.linalg.norm(step(mid)) > radius:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-12 * hi:
            break
    return step(hi), True


def reduction_ratio(j_b: float, j_measured: float, j_predicted: float) -> float:
    """rho = measured / predicted decrease of J; NaN when the model predicted no decrease."""
    predicted = j_b - j_predicted
    if not predicted > 0.0:
        return np.nan
    return float((j_b - j_measured) / predicted)
