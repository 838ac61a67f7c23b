"""Trim: Newton (finite-difference Jacobian, then Broyden updates) on collective and cyclic pitch
so that thrust = target and the mean hub roll and pitch moments vanish."""
from dataclasses import dataclass, field

import numpy as np


@dataclass
class TrimResult:
    controls_rad: np.ndarray
    residual: np.ndarray  # [thrust - target (N), Mx (N m), My (N m)]
    converged: bool
    history: list = field(default_factory=list)  # (controls, residual) per iteration
    jacobian: np.ndarray = None  # last d(residual)/d(controls) estimate (reusable for a warm start)


class TrimError(RuntimeError):
    """Trim did not converge; carries the residual history."""

    def __init__(self, message, history):
        super().__init__(message)
        self.history = history


def trim_newton(evaluate, controls0, tol_thrust_n, tol_moment_nm, max_iter, progress=None,
                delta_rad=(2e-3, 1e-3, 1e-3), jacobian=None):
    """evaluate(controls) -> residual (3,). Returns TrimResult (converged False: history attached).
    jacobian: an initial estimate (e.g. from a previous trim); finite differences otherwise."""
    x = np.array(controls0, dtype=float)
    r = np.asarray(evaluate(x), dtype=float)
    history = [(x.copy(), r.copy())]
    tol = np.array([tol_thrust_n, tol_moment_nm, tol_moment_nm])
    jac = None if jacobian is None else np.array(jacobian, dtype=float)
    for it in range(max_iter + 1):
        if progress is not None:
            progress({"iteration": it, "controls_rad": x.copy(), "residual": r.copy()})
        if np.all(np.abs(r) < tol):
            return TrimResult(x, r, True, history, jac)
        if it == max_iter:
            break
        if jac is None:
            jac = np.empty((3, 3))
            for k in range(3):
                xp = x.copy()
                xp[k] += delta_rad[k]
                jac[:, k] = (np.asarray(evaluate(xp)) - r) / delta_rad[k]
        dx = -np.linalg.solve(jac, r)
        x_new = x + dx
        r_new = np.asarray(evaluate(x_new), dtype=float)
        jac += np.outer((r_new - r) - jac @ dx, dx) / (dx @ dx)  # Broyden rank-one update
        x, r = x_new, r_new
        history.append((x.copy(), r.copy()))
    return TrimResult(x, r, False, history, jac)
