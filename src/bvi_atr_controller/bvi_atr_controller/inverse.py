"""Torsion inverse problem (paper Sec. 3.3): the ATR torques that realise the commanded torsional coordinates.

Eq. (2), M_T q'' + C_T q' + K_T q = f_aer,T + m, with periodic matrices, in harmonic-balance form on the
uniform azimuth grid (Fourier collocation: time derivatives are exact for the trigonometric interpolant,
d/dt = Omega d/dpsi, products with M(t), C(t), K(t) taken pointwise). The generalized torques are
m_i(t) = sum_a Phi[i, a] Q_a(t), Phi = mode_shape_at_actuators (n, 2), Q the two concentrated torques.
The commanded coordinates are q_c = baseline + windowed increment (harmonics.py) for the first two modes.
With n > 2 modes the remaining n - 2 coordinates are not commanded: they respond freely (choice: the two
torques realise the two commanded coordinates exactly, Q = Phi_c^-1 (L_c[q] - f_c), and the higher modes
obey their own equations with that Q, solved together; a least-squares fit of all n equations would
realise none of them exactly).
"""
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .harmonics import WindowSpec, basis, check_u, coordinate_matrix

ATTRIBUTES = ("psi_rad", "mass", "damping", "stiffness", "forcing", "mode_shape_at_actuators", "omega_rad_s",
              "baseline_modal")


class InverseError(ValueError):
    """Operator with wrong shapes, a non-uniform grid or actuators that cannot drive the commanded modes."""


def spectral_derivative_matrices(n_psi: int):
    """D1, D2 (N, N): d/dpsi and d2/dpsi2 of the trigonometric interpolant (Nyquist term dropped, D2 = D1 D1)."""
    k = np.fft.fftfreq(n_psi, 1.0 / n_psi)
    if n_psi % 2 == 0:
        k[n_psi // 2] = 0.0
    eye = np.eye(n_psi)
    d1 = np.real(np.fft.ifft(1j * k[:, None] * np.fft.fft(eye, axis=0), axis=0))
    return d1, d1 @ d1


def check_operator(op, n_commanded: int = 2):
    """Validate a TorsionOperator-like object (attributes of docs/INTERFACES.md); returns (N_psi, n)."""
    missing = [a for a in ATTRIBUTES if not hasattr(op, a)]
    if missing:
        raise InverseError(f"torsion operator lacks attribute(s) {missing}")
    psi = np.asarray(op.psi_rad, dtype=float)
    n_psi = psi.size
    if n_psi < 8 or not np.allclose(psi, 2 * np.pi * np.arange(n_psi) / n_psi, atol=1e-9):
        raise InverseError(f"operator.psi_rad: need the uniform grid 2 pi i / N_psi (N_psi >= 8), got {n_psi} points")
    n = np.asarray(op.mass).shape[-1]
    shapes = {"mass": (n_psi, n, n), "damping": (n_psi, n, n), "stiffness": (n_psi, n, n), "forcing": (n_psi, n),
              "baseline_modal": (n_psi, n), "mode_shape_at_actuators": (n, n_commanded)}
    for name, shape in shapes.items():
        a = np.asarray(getattr(op, name), dtype=float)
        if a.shape != shape:
            raise InverseError(f"operator.{name}: shape {a.shape}, expected {shape}")
        if not np.all(np.isfinite(a)):
            raise InverseError(f"operator.{name}: contains NaN/inf")
    if n < n_commanded:
        raise InverseError(f"operator has {n} torsion modes, the control commands {n_commanded}")
    if not float(op.omega_rad_s) > 0:
        raise InverseError(f"operator.omega_rad_s={op.omega_rad_s}: must be > 0")
    return n_psi, n


def torque_harmonics(torque_nm, n_harmonics=None):
    """(harmonic, cos_nm, sin_nm) per rev of (2, N_psi) histories: Q(psi) = sum_k cos_k cos(k psi) + sin_k sin(k psi)."""
    q = np.asarray(torque_nm, dtype=float)
    n_psi = q.shape[-1]
    c = np.fft.rfft(q, axis=-1) / n_psi
    scale = np.full(c.shape[-1], 2.0)
    scale[0] = 1.0
    if n_psi % 2 == 0:
        scale[-1] = 1.0
    c = c * scale
    k = np.arange(c.shape[-1])
    if n_harmonics is not None:
        k, c = k[: n_harmonics + 1], c[..., : n_harmonics + 1]
    return k, c.real, -c.imag


@dataclass
class InverseResult:
    azimuth_rad: np.ndarray  # (N_psi,)
    torque_nm: np.ndarray  # (2, N_psi) concentrated torques at the two actuators
    generalized_torque_nm: np.ndarray  # (N_psi, n) m = Phi Q
    modal_rad: np.ndarray  # (N_psi, n) torsional coordinates: commanded ones + free response of the others
    baseline_torque_nm: np.ndarray  # (2, N_psi) torque at u = 0 (residual of the baseline in the operator)


class TorsionInverse:
    """Precomputed affine map u -> torque_nm (2, N_psi) for one operator (one baseline rotor state)."""

    def __init__(self, operator, window: WindowSpec = WindowSpec(), include_baseline_residual: bool = True,
                 max_condition: float = 1e8):
        n_c = window.n_coordinates
        self.n_psi, self.n = check_operator(operator, n_c)
        self.window, self.n_c = window, n_c
        self.azimuth_rad = np.asarray(operator.psi_rad, dtype=float).copy()
        self.omega_rad_s = float(operator.omega_rad_s)
        phi = np.asarray(operator.mode_shape_at_actuators, dtype=float)
        self._phi = phi
        phi_c = phi[:n_c]
        cond = np.linalg.cond(phi_c)
        if not cond < max_condition:
            raise InverseError(f"mode_shape_at_actuators[:{n_c}] has condition number {cond:.3g} (> {max_condition:.0e}): "
                               "the actuators sit near nodes of the commanded modes")
        self._phi_c_inv = np.linalg.inv(phi_c)
        self._p = phi[n_c:] @ self._phi_c_inv  # (n_h, n_c): higher-mode share of the commanded torques
        d1, d2 = spectral_derivative_matrices(self.n_psi)
        om = self.omega_rad_s
        self._d1, self._d2 = om * d1, om * om * d2  # time derivatives on the grid
        self._m = np.asarray(operator.mass, dtype=float)
        self._c = np.asarray(operator.damping, dtype=float)
        self._k = np.asarray(operator.stiffness, dtype=float)
        self._f = np.asarray(operator.forcing, dtype=float)
        self._baseline = np.asarray(operator.baseline_modal, dtype=float)
        self._lu = self._factor_free_modes() if self.n > n_c else None
        # affine map: torque = t0 + G u (exact: the operator is linear)
        inc = basis(self.azimuth_rad, window)  # (N, n_u)
        s = coordinate_matrix(window)
        cols, qcols = [], []
        for j in range(window.n_controls):
            qc = np.outer(inc[:, j], s[:, j])  # (N, n_c)
            res = self._solve(qc, forcing=False)
            cols.append(res.torque_nm.reshape(-1))
            qcols.append(res.modal_rad.reshape(-1))
        self._g = np.array(cols).T  # (2 N, n_u)
        self._gq = np.array(qcols).T  # (N n, n_u): increments of all coordinates, free modes included
        base = self._solve(self._baseline[:, :n_c], forcing=True)
        self.baseline_residual = base
        self._t0 = base.torque_nm.reshape(-1) if include_baseline_residual else np.zeros(2 * self.n_psi)
        self.include_baseline_residual = include_baseline_residual

    # L_xy[q_y] = M_xy q_y'' + C_xy q_y' + K_xy q_y, pointwise in time
    def _apply(self, rows, cols, q):
        return (np.einsum("tij,tj->ti", self._m[:, rows][:, :, cols], self._d2 @ q)
                + np.einsum("tij,tj->ti", self._c[:, rows][:, :, cols], self._d1 @ q)
                + np.einsum("tij,tj->ti", self._k[:, rows][:, :, cols], q))

    def _factor_free_modes(self):
        """LU of (L_hh - P L_ch) acting on the free coordinates, an (n_h N) square collocation matrix."""
        c, h, n_h, n_psi = slice(0, self.n_c), slice(self.n_c, self.n), self.n - self.n_c, self.n_psi
        a = np.zeros((n_psi * n_h, n_psi * n_h))
        mats = []
        for mat in (self._m, self._c, self._k):
            mats.append(mat[:, h, h] - np.einsum("ha,tab->thb", self._p, mat[:, c, h]))  # (N, n_h, n_h)
        for r in range(n_h):
            for q in range(n_h):
                blk = (mats[0][:, r, q][:, None] * self._d2 + mats[1][:, r, q][:, None] * self._d1
                       + np.diag(mats[2][:, r, q]))
                a[r * n_psi:(r + 1) * n_psi, q * n_psi:(q + 1) * n_psi] = blk
        return sla.lu_factor(a)

    def _solve(self, q_c, forcing: bool) -> InverseResult:
        """Torques and free-mode response for commanded q_c (N, n_c); forcing=False drops f (increment part)."""
        c, h = slice(0, self.n_c), slice(self.n_c, self.n)
        f = self._f if forcing else np.zeros_like(self._f)
        q = np.zeros((self.n_psi, self.n))
        q[:, c] = q_c
        if self._lu is not None:
            rhs = (f[:, h] - f[:, c] @ self._p.T) - (self._apply(h, c, q_c) - self._apply(c, c, q_c) @ self._p.T)
            q[:, h] = sla.lu_solve(self._lu, rhs.T.reshape(-1)).reshape(self.n - self.n_c, self.n_psi).T
        gen_c = self._apply(c, slice(0, self.n), q) - f[:, c]  # m_c = L_c[q] - f_c
        torque = (gen_c @ self._phi_c_inv.T).T  # (2, N): 2 x 2 solve at every sample
        return InverseResult(self.azimuth_rad, torque, torque.T @ self._phi.T, q, np.zeros_like(torque))

    def torque_nm(self, u_rad):
        """(2, N_psi) torque histories for u (the per-step hot path: one (2N x 8) product)."""
        return (self._t0 + self._g @ check_u(u_rad, self.window)).reshape(2, self.n_psi)

    @property
    def modal_increment_matrix(self):
        """(N_psi n, n_u): flattened modal_increment(u) = this @ u."""
        return self._gq

    def modal_increment(self, u_rad):
        """(N_psi, n) increment of every torsion coordinate for u: commanded ones and the free modes' response."""
        return (self._gq @ check_u(u_rad, self.window)).reshape(self.n_psi, self.n)

    def solve(self, u_rad) -> InverseResult:
        """Full solve (torques, generalized torques, modal response) for u, independent of the affine map."""
        u = check_u(u_rad, self.window)
        inc = basis(self.azimuth_rad, self.window) @ (coordinate_matrix(self.window) * u).T
        res = self._solve(self._baseline[:, : self.n_c] + inc, forcing=True)
        if not self.include_baseline_residual:
            t0 = self.baseline_residual
            res.torque_nm = res.torque_nm - t0.torque_nm
            res.generalized_torque_nm = res.generalized_torque_nm - t0.generalized_torque_nm
        res.baseline_torque_nm = self.baseline_residual.torque_nm
        return res


def forward_response(operator, torque_nm):
    """Periodic response q (N_psi, n) of Eq. (2) to given torques by the same harmonic balance (collocation)."""
    n_psi, n = check_operator(operator, np.asarray(operator.mode_shape_at_actuators).shape[1])
    d1, d2 = spectral_derivative_matrices(n_psi)
    om = float(operator.omega_rad_s)
    a = np.zeros((n * n_psi, n * n_psi))
    for i in range(n):
        for j in range(n):
            a[i * n_psi:(i + 1) * n_psi, j * n_psi:(j + 1) * n_psi] = (
                np.asarray(operator.mass)[:, i, j][:, None] * om * om * d2
                + np.asarray(operator.damping)[:, i, j][:, None] * om * d1 + np.diag(np.asarray(operator.stiffness)[:, i, j]))
    rhs = np.asarray(operator.forcing) + np.asarray(torque_nm, dtype=float).T @ np.asarray(operator.mode_shape_at_actuators).T
    return np.linalg.solve(a, rhs.T.reshape(-1)).reshape(n, n_psi).T
