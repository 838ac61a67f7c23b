"""Safety checks of the controller: output validation and limits on a step (never silent: callers flag them)."""
from dataclasses import dataclass

import numpy as np


class SafetyError(ValueError):
    """A limit that cannot be met at all (e.g. violated already at u = 0)."""


@dataclass(frozen=True)
class SafetyLimits:
    """Limits applied to each new command; inf disables one."""

    max_twist_rad: float = np.deg2rad(1.0)  # peak |increment| of each torsional coordinate (free modes too, with an inverse)
    max_torque_nm: float = np.inf  # peak |torque| of each actuator over the revolution

    def __post_init__(self):
        for name in ("max_twist_rad", "max_torque_nm"):
            v = getattr(self, name)
            if not v > 0.0:
                raise SafetyError(f"safety.{name}={v}: must be > 0 (inf disables)")


def check_output(z, n_expected: int):
    """(z as float array or None, message): None with the reason when z has the wrong length or NaN/inf."""
    try:
        arr = np.asarray(z, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        return None, f"z rejected: not numeric ({exc})"
    if arr.size != n_expected:
        return None, f"z rejected: {arr.size} values, expected {n_expected}"
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        return None, f"z rejected: non-finite values at indices {bad.tolist()} ({arr[bad].tolist()})"
    return arr, ""


def feasible_fraction(start, delta, limit: float) -> float:
    """Largest s in [0, 1] with max|start + s delta| <= limit (elementwise affine path; start must be feasible)."""
    a = np.asarray(start, dtype=float).reshape(-1)
    b = np.asarray(delta, dtype=float).reshape(-1)
    if not np.isfinite(limit):
        return 1.0
    if np.max(np.abs(a), initial=0.0) > limit * (1 + 1e-12):
        raise SafetyError(f"start point already violates the limit {limit}: peak {np.max(np.abs(a))}")
    s = 1.0
    pos, neg = b > 0, b < 0
    if pos.any():
        s = min(s, float(np.min((limit - a[pos]) / b[pos])))
    if neg.any():
        s = min(s, float(np.min((-limit - a[neg]) / b[neg])))
    return max(0.0, s)
