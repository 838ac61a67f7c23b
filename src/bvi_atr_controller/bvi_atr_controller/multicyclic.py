"""Optimal multicyclic control law, the paper's Eq. (6), with cost, convergence and safety.

Minimising J = z_n' Wz z_n + u_n' Wu u_n under z_n = z_{n-1} + T (u_n - u_{n-1}) (z_{n-1} measured at u_{n-1}):
dJ/du_n = 0 -> (T'Wz T + Wu) u_n = T'Wz T u_{n-1} - T'Wz z_{n-1}, i.e. u_n = Gu u_{n-1} - Gz z_{n-1},
Gu = D T'Wz T, Gz = D T'Wz, D = (T'Wz T + Wu)^-1.
"""
import time
from dataclasses import dataclass, field

import numpy as np

from .harmonics import ControlLayout, WindowSpec, basis, check_u, coordinate_matrix
from .safety import SafetyError, SafetyLimits, check_output, feasible_fraction
from .states import ControlState
from .trust_region import TrustRegion, bounded_step, model_terms, predicted_cost, reduction_ratio


class ControlError(ValueError):
    """Bad weights, tolerances or gradient shape."""


def weight_matrix(w, n: int, name: str):
    """Scalar, diagonal vector or full (n, n) symmetric positive semi-definite weight."""
    a = np.asarray(w, dtype=float)
    if a.ndim == 0:
        a = np.full(n, float(a))
    if a.ndim == 1:
        if a.size != n:
            raise ControlError(f"{name}: {a.size} diagonal values, expected {n}")
        a = np.diag(a)
    if a.shape != (n, n):
        raise ControlError(f"{name}: shape {a.shape}, expected ({n}, {n})")
    if not np.all(np.isfinite(a)) or not np.allclose(a, a.T):
        raise ControlError(f"{name}: must be finite and symmetric")
    if np.linalg.eigvalsh(a).min() < -1e-12 * max(1.0, np.abs(a).max()):
        raise ControlError(f"{name}: must be positive semi-definite (min eigenvalue {np.linalg.eigvalsh(a).min():.3g})")
    return a


def gains(t_matrix, wz, wu):
    """(Gu, Gz) of Eq. (6) for the gradient T (n_z, n_u)."""
    tw = t_matrix.T @ wz
    h = tw @ t_matrix + wu
    try:
        c = np.linalg.cholesky(h)
    except np.linalg.LinAlgError as exc:
        raise ControlError("T'Wz T + Wu is singular: add control weight Wu or check T") from exc
    gz = np.linalg.solve(c.T, np.linalg.solve(c, tw))
    return gz @ t_matrix, gz


def cost(z, u, wz, wu) -> float:
    """J = z'Wz z + u'Wu u."""
    return float(z @ wz @ z + u @ wu @ u)


class ConstantGradient:
    """A fixed gradient matrix (the 'global' controller, or a synthetic plant's T)."""

    def __init__(self, t_matrix):
        self.t_matrix = np.asarray(t_matrix, dtype=float)

    def gradient(self, u_rad):
        return self.t_matrix


@dataclass
class StepResult:
    """What one control step decided (the ControlStatus and AtrCommand fields)."""

    control_step: int
    u_rad: np.ndarray  # command now in force (n_u,)
    z_db: np.ndarray  # the output this step received (n_z,), NaN-filled when rejected
    cost: float  # J of the received z at the command it was measured with (NaN when rejected)
    converged: bool
    state: str  # a states.ControlState
    message: str
    limited: bool = False
    step_undone: bool = False  # the measured J missed the predicted decrease: back to the best point, shorter step
    rejected: bool = False
    cost_output: float = np.nan  # z'Wz z of the received z
    cost_control: float = np.nan  # u'Wu u of the command it was measured with
    predicted_cost: float = np.nan  # J the model predicts at the new command
    cost_ratio: float = np.nan  # measured / predicted J decrease of the step just judged (NaN: first step)
    best_cost: float = np.nan  # J of the best measured point, where the next step starts
    trust_radius_rad: float = np.inf  # radius on ||u_next - u_best|| (inf: the paper's unbounded Eq. 6 step)
    gradient_updated: bool = False  # the adaptive T took this measurement
    step_compute_s: float = 0.0
    du_norm_rad: float = np.nan
    cost_change_rel: float = np.nan
    torque_nm: np.ndarray = None  # (2, N_psi) when an inverse is attached
    azimuth_rad: np.ndarray = None
    gradient: np.ndarray = field(default=None, repr=False)


@dataclass(frozen=True)
class _Trial:
    predicted_cost: float  # the model's J at the command
    length_rad: float  # ||command - best point||
    on_boundary: bool  # the step was cut by the trust radius or a safety limit


class Controller:
    """Stateful multicyclic controller: step(z) -> StepResult, once per revolution.

    trust_region=None is the paper's law: every measurement is the new reference and the next command is the
    full Eq. (6) step. With a TrustRegion the step starts at the best measured point, is bounded by the
    radius, and a measured J that misses the predicted decrease undoes the step (trust_region.py). A
    gradient model with an `observe` method (adaptive.AdaptiveGradient) is updated from every measured pair.
    """

    def __init__(self, gradient_model, wz=1.0, wu=0.0, *, n_outputs=None, u0=None,
                 window: WindowSpec = WindowSpec(), limits: SafetyLimits = SafetyLimits(),
                 du_tol_rad: float = 1e-5, dj_tol_rel: float = 1e-3, inverse=None,
                 trust_region: TrustRegion = None):
        self.model = ConstantGradient(gradient_model) if isinstance(gradient_model, np.ndarray) else gradient_model
        self.window = window
        self.n_u = window.n_controls
        t0 = np.asarray(self.model.gradient(np.zeros(self.n_u)))
        if t0.ndim != 2 or t0.shape[1] != self.n_u:
            raise ControlError(f"gradient shape {t0.shape}, expected (n_z, {self.n_u})")
        self.n_z = int(n_outputs or t0.shape[0])
        if t0.shape[0] != self.n_z:
            raise ControlError(f"gradient has {t0.shape[0]} rows, controller expects {self.n_z} outputs")
        self.wz = weight_matrix(wz, self.n_z, "Wz")
        self.wu = weight_matrix(wu, self.n_u, "Wu")
        if not (du_tol_rad > 0 and dj_tol_rel > 0):
            raise ControlError(f"tolerances du_tol_rad={du_tol_rad}, dj_tol_rel={dj_tol_rel}: must be > 0")
        self.du_tol_rad, self.dj_tol_rel = float(du_tol_rad), float(dj_tol_rel)
        self.limits, self.inverse = limits, inverse
        # increment samples for the twist limit: 241 points over each window
        fine = basis(ControlLayout.of(window).fine_azimuths_rad(241), window)
        coord = coordinate_matrix(window)
        rows = [fine * coord[m] for m in range(window.n_coordinates)]
        # twist samples = A u: commanded coordinates on a fine window grid, plus every coordinate's increment
        # (free higher modes included) on the operator grid when the inverse provides it
        if inverse is not None and hasattr(inverse, "modal_increment_matrix"):
            rows.append(inverse.modal_increment_matrix)
        self._twist_matrix = np.vstack(rows)
        self.u = np.zeros(self.n_u) if u0 is None else check_u(u0, window).copy()
        self.trust = trust_region
        self._restart()

    def _restart(self):
        self.step_index = 0
        self._best = None  # (u, z, J) of the best measured point (with trust_region None: the last one)
        self._last = None  # (u, z) of the last measurement (the adaptive update's pair)
        self._pending = None  # _Trial of the command in force
        self.radius = np.inf if self.trust is None else self.trust.initial_radius_rad
        self._torque = self._torque_of(self.u)

    @property
    def adaptive(self) -> bool:
        return hasattr(self.model, "observe")

    # --- helpers ---
    def _twist_samples(self, u):
        return self._twist_matrix @ u

    def twist_peak_rad(self, u) -> float:
        return float(np.max(np.abs(self._twist_samples(u))))

    def _torque_of(self, u):
        return None if self.inverse is None else self.inverse.torque_nm(u)

    def limit_step(self, u_start, u_new):
        """Scale the step u_start -> u_new back into the twist/torque limits; (u, message)."""
        notes, s = [], 1.0
        du = u_new - u_start
        if self.twist_peak_rad(u_new) > self.limits.max_twist_rad:
            s_t = feasible_fraction(self._twist_samples(u_start), self._twist_samples(du), self.limits.max_twist_rad)
            notes.append(f"twist peak (torsion coordinates) {np.rad2deg(self.twist_peak_rad(u_new)):.4f} deg > limit "
                         f"{np.rad2deg(self.limits.max_twist_rad):.4f} deg")
            s = min(s, s_t)
        if self.inverse is not None and np.isfinite(self.limits.max_torque_nm):
            t_new = self.inverse.torque_nm(u_new)
            if np.max(np.abs(t_new)) > self.limits.max_torque_nm:
                t_start = self.inverse.torque_nm(u_start)
                s_q = feasible_fraction(t_start, t_new - t_start, self.limits.max_torque_nm)
                notes.append(f"torque peak {np.max(np.abs(t_new)):.4g} N m > limit {self.limits.max_torque_nm:.4g} N m")
                s = min(s, s_q)
        if not notes:
            return u_new, ""
        return u_start + s * du, "limited: " + "; ".join(notes) + f"; step scaled by {s:.4f}"

    def _feasible_start(self, u):
        ok = self.twist_peak_rad(u) <= self.limits.max_twist_rad * (1 + 1e-12)
        if ok and self.inverse is not None and np.isfinite(self.limits.max_torque_nm):
            ok = np.max(np.abs(self.inverse.torque_nm(u))) <= self.limits.max_torque_nm * (1 + 1e-12)
        return u if ok else np.zeros(self.n_u)

    def _result(self, t_start, **kw):
        self._torque = self._torque_of(self.u)
        kw.setdefault("converged", False)
        return StepResult(control_step=self.step_index, u_rad=self.u.copy(), torque_nm=self._torque,
                          azimuth_rad=None if self.inverse is None else self.inverse.azimuth_rad,
                          step_compute_s=time.perf_counter() - t_start, **kw)

    # --- the step ---
    def step(self, z_db, last: bool = False) -> StepResult:
        """Take the output measured with the command in force, return the next command. last=True: the loop
        allows no further measurement, so the command is the best measured point, not a new trial."""
        t_start = time.perf_counter()
        self.step_index += 1
        z, why = check_output(z_db, self.n_z)
        if z is None:
            return self._result(t_start, z_db=np.full(self.n_z, np.nan), cost=np.nan, state=ControlState.REJECTED,
                                message=why + "; last command stays in force", rejected=True)
        u_now = self.u.copy()
        j_now = cost(z, u_now, self.wz, self.wu)
        parts = dict(cost_output=float(z @ self.wz @ z), cost_control=float(u_now @ self.wu @ u_now))
        msgs, updated = [], False
        if self.adaptive and self._last is not None:
            updated, note = self.model.observe(*self._last, u_now, z, self.wz, self.wu)
            msgs.append(note)
        self._last = (u_now, z)
        best, pending = self._best, self._pending
        dj_rel = np.nan if best is None else abs(j_now - best[2]) / max(abs(best[2]), 1e-300)
        rho, undone = np.nan, False
        if best is None or self.trust is None:
            self._best = (u_now, z, j_now)
        else:
            rho = reduction_ratio(best[2], j_now, pending.predicted_cost)
            tr = self.trust
            accept = rho >= tr.accept_ratio if np.isfinite(rho) else j_now <= best[2]
            if not (np.isfinite(rho) and rho >= tr.shrink_ratio):
                self.radius = max(tr.shrink_factor * pending.length_rad, 1e-300)
            elif rho > tr.expand_ratio and pending.on_boundary:
                self.radius = min(2.0 * self.radius, tr.max_radius_rad)
            if accept:
                self._best = (u_now, z, j_now)
            else:
                undone = True
                msgs.append(f"step undone: J {j_now:.6g} measured, {pending.predicted_cost:.6g} predicted from the best "
                            f"point's {best[2]:.6g} (ratio {rho:.3g} < {tr.accept_ratio:g}); trust radius "
                            f"{np.rad2deg(self.radius):.4g} deg")
        u_b, z_b, j_b = self._best
        t_matrix = np.asarray(self.model.gradient(u_b), dtype=float)
        common = dict(z_db=z, cost=j_now, cost_ratio=rho, best_cost=j_b, gradient_updated=bool(updated),
                      step_undone=undone, **parts)
        if t_matrix.shape != (self.n_z, self.n_u) or not np.all(np.isfinite(t_matrix)):
            return self._result(t_start, state=ControlState.FAULT, **common,
                                message=f"gradient model returned shape {t_matrix.shape} or non-finite values; "
                                        "last command stays in force")
        g, h = model_terms(u_b, z_b, t_matrix, self.wz, self.wu)
        stationary = self.trust is not None and self.radius < self.du_tol_rad
        if last or stationary:
            u_new, lim_msg, on_boundary = u_b.copy(), "", False
            # Choice: the paper's law (no trust region) ends at the point it stands on, the last one measured: it
            # keeps no best point, and the study compares that law as the paper states it
            msgs.append("trust radius below du_tol: the best measured point is kept" if stationary else
                        f"last step: the last measured point (J {j_b:.6g}) stays in force (the paper's law keeps no "
                        "best point)" if self.trust is None else
                        f"last step: the best measured point (J {j_b:.6g}) is commanded")
        else:
            try:
                du_law, on_boundary = bounded_step(g, h, self.radius)  # radius inf: the paper's full Eq. 6 step
                u_new, lim_msg = self.limit_step(self._feasible_start(u_b), u_b + du_law)
            except np.linalg.LinAlgError:
                return self._result(t_start, state=ControlState.FAULT, **common,
                                    message="T'Wz T + Wu is singular: add control weight Wu or check T; "
                                            "last command stays in force")
            except SafetyError as exc:
                return self._result(t_start, state=ControlState.FAULT, **common,
                                    message=f"{exc}; last command stays in force")
        if lim_msg:
            msgs.append(lim_msg)
        step_rad = u_new - u_b
        j_pred = predicted_cost(j_b, g, h, step_rad)
        self._pending = _Trial(j_pred, float(np.linalg.norm(step_rad)), bool(on_boundary or lim_msg))
        du = float(np.linalg.norm(u_new - u_now))
        converged = stationary or (not undone and du < self.du_tol_rad and dj_rel < self.dj_tol_rel)
        self.u = u_new
        return self._result(t_start, converged=bool(converged),
                            state=(ControlState.CONVERGED if converged else
                                   ControlState.STEP_UNDONE if undone else ControlState.CONTROLLING),
                            message="; ".join(m for m in msgs if m) or "ok", limited=bool(lim_msg), du_norm_rad=du,
                            cost_change_rel=float(dj_rel), gradient=t_matrix, predicted_cost=j_pred,
                            trust_radius_rad=np.inf if self.trust is None else self.radius, **common)

    def reset(self, u0=None, gradient_model=None):
        """Start again from u0 (default 0), optionally with a new gradient model (re-identified T)."""
        if gradient_model is not None:
            self.model = ConstantGradient(gradient_model) if isinstance(gradient_model, np.ndarray) else gradient_model
        self.u = np.zeros(self.n_u) if u0 is None else check_u(u0, self.window).copy()
        self._restart()

    @property
    def torque_nm(self):
        return self._torque
