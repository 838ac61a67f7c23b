"""Online update of the gradient matrix T from the closed loop's own measurements (the paper's "adaptive control
procedure for the gradient matrix update", its Sec. 5 outlook).

The identified model T0(u) is kept and corrected: T(u) = T0(u) + C. Between two measurements (u_a, z_a),
(u_b, z_b) the secant dz = z_b - z_a = T(u_mid) du holds exactly for the pairwise quadratic polynomials of
identification.py (and to first order otherwise), so C is estimated by recursive least squares with
exponential forgetting on the regressor du, every row of T sharing one covariance P (Ljung, System
Identification, 2nd ed., Sec. 11.2; T as the state of a Kalman filter: Johnson, NASA TP-1996, 1982):
    e = dz - T(u_mid) du,  k = P du / (lam + du'P du),  C += e k',  P = (P - k du'P) / lam.
Guards (a rejected update leaves C and P unchanged and says why): too little excitation, non-finite
data, a correction larger than `max_relative_change` of T0 in the Wz-weighted Frobenius norm
|A|_W = sqrt(trace(A'Wz A)) (outputs the cost does not weigh do not count), a T whose T'Wz T + Wu has a
condition number above `max_condition`. P is capped at its initial trace (no covariance wind-up
while the loop sits still).
"""
from dataclasses import dataclass

import numpy as np


class AdaptiveError(ValueError):
    """Adaptive-update settings out of range."""


GRADIENT_UPDATES = ("fixed", "rls")


@dataclass(frozen=True)
class RlsSettings:
    forgetting: float = 0.9  # lam: a measurement's weight falls to 1/e after 1 / (1 - lam) = 10 steps
    initial_covariance_per_rad2: float = 1.0 / np.deg2rad(0.05) ** 2  # P0 = this x I: a 0.2 deg step nearly fits its secant
    min_step_rad: float = np.deg2rad(0.005)  # ||du|| below this carries no information above the solver noise
    max_relative_change: float = 1.0  # |C|_W <= this x |T0(0)|_W
    max_condition: float = 1e12  # of T'Wz T + Wu
    # An update needs the step's predicted output change |T du|_W at least this many times the noise of a measured
    # difference, sqrt(2) |sigma|_W with sigma the identification's fit residual per output (the gradient model's
    # noise_db); 0: no such gate. Choice: 2. Below it the secant is mostly the plant's noise: in the default study's
    # both-sides stage the 0.01-0.02 deg steps against sigma of 1.5-2.2 dB on the dominant outputs drove the
    # correction to 0.78 x |T0| in 10 steps.
    min_signal_to_noise: float = 2.0

    def __post_init__(self):
        if not 0.5 <= self.forgetting <= 1.0:
            raise AdaptiveError(f"adaptive.forgetting={self.forgetting}: allowed [0.5, 1]")
        for name in ("initial_covariance_per_rad2", "min_step_rad", "max_relative_change", "max_condition"):
            if not getattr(self, name) > 0.0:
                raise AdaptiveError(f"adaptive.{name}={getattr(self, name)}: must be > 0")
        if not self.min_signal_to_noise >= 0.0:
            raise AdaptiveError(f"adaptive.min_signal_to_noise={self.min_signal_to_noise}: must be >= 0")


def _weighted_norm(a, wz) -> float:
    """|A|_W = sqrt(trace(A'Wz A))."""
    return float(np.sqrt(max(np.trace(a.T @ wz @ a), 0.0)))


class AdaptiveGradient:
    """T(u) = base.gradient(u) + C, C updated by `observe` (RLS with forgetting, guarded)."""

    def __init__(self, base, n_u: int, settings: RlsSettings = RlsSettings()):
        from .multicyclic import ConstantGradient
        self.base = ConstantGradient(base) if isinstance(base, np.ndarray) else base
        self.settings = settings
        t0 = np.asarray(self.base.gradient(np.zeros(n_u)), dtype=float)
        self.correction = np.zeros_like(t0)
        self.p0 = settings.initial_covariance_per_rad2 * np.eye(n_u)
        self.covariance = self.p0.copy()
        self._t0 = t0
        self.updates = 0

    def gradient(self, u_rad):
        return np.asarray(self.base.gradient(u_rad), dtype=float) + self.correction

    def observe(self, u_a, z_a, u_b, z_b, wz, wu):
        """Update C from the measured pair; (updated: bool, message)."""
        s = self.settings
        u_a, z_a, u_b, z_b = (np.asarray(v, dtype=float) for v in (u_a, z_a, u_b, z_b))
        du, dz = u_b - u_a, z_b - z_a
        if not (np.all(np.isfinite(du)) and np.all(np.isfinite(dz))):
            return False, "gradient update rejected: non-finite step or output change"
        step = float(np.linalg.norm(du))
        if step < s.min_step_rad:
            return False, f"gradient update skipped: step {step:.3g} rad < {s.min_step_rad:.3g} rad (no excitation)"
        t_mid = self.gradient(0.5 * (u_a + u_b))
        noise = getattr(self.base, "noise_db", None)
        if s.min_signal_to_noise > 0.0 and noise is not None and np.all(np.isfinite(noise)):
            signal = _weighted_norm((t_mid @ du)[:, None], wz)
            floor = np.sqrt(2.0) * _weighted_norm(np.asarray(noise, dtype=float)[:, None], wz)
            if signal < s.min_signal_to_noise * floor:
                return False, (f"gradient update skipped: the {np.rad2deg(step):.3g} deg step's predicted change "
                               f"{signal:.3g} dB (weighted) < {s.min_signal_to_noise:g} x the noise of a measured "
                               f"difference {floor:.3g} dB (the identification's fit residual)")
        e = dz - t_mid @ du
        pdu = self.covariance @ du
        k = pdu / (s.forgetting + du @ pdu)
        c_new = self.correction + np.outer(e, k)
        rel = _weighted_norm(c_new, wz) / max(_weighted_norm(self._t0, wz), 1e-300)
        if not rel <= s.max_relative_change:
            return False, (f"gradient update rejected: correction {rel:.3g} x |T0| > {s.max_relative_change:g} "
                           f"(innovation {_weighted_norm(e[:, None], wz):.3g} dB (weighted) on a {np.rad2deg(step):.3g} deg step)")
        t_new = self.base.gradient(u_b) + c_new
        cond = float(np.linalg.cond(t_new.T @ wz @ t_new + wu))
        if not cond <= s.max_condition:
            return False, f"gradient update rejected: cond(T'Wz T + Wu) {cond:.3g} > {s.max_condition:.3g}"
        p_new = (self.covariance - np.outer(k, pdu)) / s.forgetting
        p_new = 0.5 * (p_new + p_new.T)
        cap = np.trace(self.p0) / np.trace(p_new)
        self.covariance = p_new * min(1.0, cap)
        self.correction = c_new
        self.updates += 1
        return True, f"gradient updated: innovation {_weighted_norm(e[:, None], wz):.3g} dB (weighted), correction {rel:.3g} x |T0|"
