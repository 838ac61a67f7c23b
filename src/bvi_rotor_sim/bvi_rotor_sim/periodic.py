"""Periodic response on the azimuth grid: spectral time collocation (harmonic balance with all
N/2 harmonics of the grid) + Newton-Raphson, as the paper's harmonic balance approach."""
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import lu_factor, lu_solve


def spectral_derivative_matrix(n: int) -> np.ndarray:
    """d/dpsi of the trigonometric interpolant on psi_j = 2 pi j / n (n even; Trefethen, Spectral
    Methods in MATLAB, ch. 3): D_jk = (-1)^(j-k) cot((psi_j - psi_k)/2) / 2."""
    if n % 2:
        raise ValueError(f"n = {n}: the azimuth grid must have an even number of steps")
    j = np.arange(n)
    diff = j[:, None] - j[None, :]
    with np.errstate(divide="ignore"):
        d = 0.5 * (-1.0) ** diff / np.tan(np.pi * diff / n)
    d[diff == 0] = 0.0
    return d


def fourier_interpolate(values, psi_rad):
    """Trigonometric interpolant of grid samples values (N, ...) at azimuths psi_rad (B,)
    (Nyquist term split evenly, consistent with spectral_derivative_matrix)."""
    v = np.asarray(values)
    n = v.shape[0]
    c = np.fft.rfft(v, axis=0) / n
    k = np.arange(c.shape[0])
    wgt = np.where((k == 0) | (k == n // 2), 1.0, 2.0)
    ph = np.exp(1j * np.outer(np.asarray(psi_rad, dtype=float), k))  # (B, K)
    coef = c * wgt.reshape((-1,) + (1,) * (v.ndim - 1))
    out = np.tensordot(ph, coef, axes=(1, 0)).real
    return out


def assemble_jacobian(k_blocks, c_blocks, m_blocks, d1, d2):
    """Dense Jacobian of R_i(q_i, qd_i, qdd_i) with qd = d1 q, qdd = d2 q: (N n, N n)."""
    n_t, n, _ = k_blocks.shape
    jac = (np.einsum("ik,iab->iakb", d1, c_blocks) + np.einsum("ik,iab->iakb", d2, m_blocks))
    idx = np.arange(n_t)
    jac[idx, :, idx, :] += k_blocks
    return jac.reshape(n_t * n, n_t * n)


@dataclass
class PeriodicResult:
    q: np.ndarray  # (N_psi, n)
    residual: float  # relative harmonic-balance residual ||R|| / ||forces||
    step: float  # relative size of the last Newton update
    converged: bool
    history: list = field(default_factory=list)
    n_jacobians: int = 0


def solve_periodic(residual_fn, blocks_fn, q0, d1, d2, tol, max_iter, lu=None):
    """Newton on R(q, d1 q, d2 q) = 0. residual_fn(q, qd, qdd) -> (R, scale);
    blocks_fn(q, qd, qdd, R) -> (dR/dq, dR/dqd, dR/dqdd) per step (N, n, n).
    The Jacobian is refreshed when the residual stops falling fast (modified Newton)."""
    q = np.array(q0, dtype=float)
    history = []
    n_jac = 0
    step = np.inf
    for _ in range(max_iter + 1):
        qd, qdd = d1 @ q, d2 @ q
        r, scale = residual_fn(q, qd, qdd)
        rel = float(np.linalg.norm(r) / max(scale, 1e-300))
        history.append(rel)
        if rel < tol:
            return PeriodicResult(q, rel, step, True, history, n_jac), lu
        if len(history) > max_iter:
            break
        if lu is None or (len(history) > 1 and rel > 0.05 * history[-2]):
            lu = lu_factor(assemble_jacobian(*blocks_fn(q, qd, qdd, r), d1, d2), check_finite=False)
            n_jac += 1
        dq = lu_solve(lu, -r.ravel(), check_finite=False).reshape(q.shape)
        step = float(np.linalg.norm(dq) / max(np.linalg.norm(q + dq), 1e-300))
        q = q + dq
    return PeriodicResult(q, history[-1], step, False, history, n_jac), lu
