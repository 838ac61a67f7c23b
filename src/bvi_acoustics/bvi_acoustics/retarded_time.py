"""Retarded time for an observer moving uniformly relative to the hub in a uniform stream."""
import numpy as np
from numba import njit


@njit(cache=True, fastmath=True, error_model="numpy", inline="always")
def retarded_delay(dx, dy, dz, vx, vy, vz, c0):
    """Delay s = t - tau > 0 of |D - V s| = c0 s (closed form, the positive root of
    s^2 (c0^2 - |V|^2) + 2 s D.V - |D|^2 = 0; notes/fwh-verification.md), D = x(tau) - y(tau) in
    hub axes, V = medium velocity relative to the observer (|V| < c0). Radiation vector: D - V s."""
    a = c0 * c0 - (vx * vx + vy * vy + vz * vz)
    b = dx * vx + dy * vy + dz * vz
    d2 = dx * dx + dy * dy + dz * dz
    sq = np.sqrt(b * b + a * d2)
    neg = b <= 0.0  # b > 0: the same root as d2 / (b + sq), without cancellation; selects, no branch (SIMD)
    return (sq - b if neg else d2) / (a if neg else b + sq)


def retarded_delay_np(d_m, v_m_s, c0):
    """NumPy version of retarded_delay for arrays of D (..., 3); for tests and cold paths."""
    d_m = np.asarray(d_m, dtype=float)
    v = np.asarray(v_m_s, dtype=float)
    a = c0 ** 2 - v @ v
    b = d_m @ v
    d2 = np.einsum("...k,...k->...", d_m, d_m)
    sq = np.sqrt(b * b + a * d2)
    return np.where(b <= 0, (sq - b) / a, d2 / np.where(b > 0, b + sq, 1.0))
