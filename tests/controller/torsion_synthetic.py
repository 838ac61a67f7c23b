"""Synthetic periodic torsion operator (rotor-like numbers) and an independent Floquet forward solve."""
import numpy as np
from scipy.integrate import solve_ivp

from bvi_atr_controller.synthetic import SyntheticTorsionOperator as Operator  # the one TorsionOperator stand-in

OMEGA = 109.12
# cantilever torsion modes sin((2k-1) pi r / 2R) at r = 0.75 R and 0.90 R
PHI = np.array([[np.sin((2 * k - 1) * np.pi * r / 2) for r in (0.75, 0.90)] for k in (1, 2, 3)])


class Coefficients:
    """M, C, K, f as band-limited periodic functions of psi (modal mass 1e-4 kg m^2, aero coupling 1-2/rev)."""

    def __init__(self, n=3):
        self.n = n
        i0 = 1e-4
        w = OMEGA * np.array([5.13, 14.2, 23.5])[:n]
        self.m0 = i0 * np.eye(n)
        self.m1 = i0 * 0.04 * (np.ones((n, n)) - np.eye(n))
        self.c0 = i0 * np.diag(2 * 0.04 * w)
        self.ca = i0 * 0.02 * OMEGA * np.fromfunction(lambda i, j: 1.0 / (1 + i + j), (n, n))
        self.k0 = i0 * np.diag(w ** 2)
        self.ka = i0 * 0.3 * OMEGA ** 2 * np.fromfunction(lambda i, j: (-1.0) ** (i + j) / (1 + i + 2 * j), (n, n))
        self.f = i0 * OMEGA ** 2 * np.array([0.02, -0.004, 0.001])[:n]

    def at(self, psi):
        mu = 0.15
        s = np.sin(psi)
        m = self.m0 + self.m1 * np.cos(psi)
        c = self.c0 + self.ca * (1 + mu * s)
        k = self.k0 + self.ka * (1 + mu * s) ** 2
        f = self.f * (1 + 0.8 * np.cos(psi) + 0.3 * np.sin(2 * psi) + 0.1 * np.cos(3 * psi))
        return m, c, k, f

    def operator(self, n_psi=180, phi=None, baseline=None):
        psi = 2 * np.pi * np.arange(n_psi) / n_psi
        mats = [self.at(p) for p in psi]
        phi = PHI[: self.n] if phi is None else phi
        op = Operator(psi, np.array([x[0] for x in mats]), np.array([x[1] for x in mats]),
                      np.array([x[2] for x in mats]), np.array([x[3] for x in mats]), phi, OMEGA,
                      np.zeros((n_psi, self.n)))
        op.baseline_modal = floquet_response(self, op, np.zeros((2, n_psi))) if baseline is None else baseline
        return op


def trig_interpolant(samples):
    """Callable psi -> values of the trigonometric interpolant of (..., N) periodic samples."""
    s = np.asarray(samples, dtype=float)
    n = s.shape[-1]
    c = np.fft.rfft(s, axis=-1) / n
    k = np.arange(c.shape[-1])
    w = np.full(k.size, 2.0)
    w[0] = 1.0
    if n % 2 == 0:
        w[-1] = 1.0
    c = c * w

    def f(psi):
        return np.real(c @ np.exp(1j * k * psi))
    return f


def floquet_response(coef, op, torque_nm, rtol=1e-10):
    """Periodic solution of M q'' + C q' + K q = f + Phi Q by time marching (DOP853) + monodromy (Floquet)."""
    n, period = coef.n, 2 * np.pi / OMEGA
    q_of = trig_interpolant(torque_nm)
    phi = np.asarray(op.mode_shape_at_actuators)

    def system(t):
        m, c, k, f = coef.at(OMEGA * t)
        mi = np.linalg.inv(m)
        a = np.block([[np.zeros((n, n)), np.eye(n)], [-mi @ k, -mi @ c]])
        b = np.r_[np.zeros(n), mi @ (f + phi @ q_of(OMEGA * t))]
        return a, b

    def rhs(t, y):
        a, b = system(t)
        x, big = y[: 2 * n], y[2 * n:].reshape(2 * n, 2 * n)
        return np.r_[a @ x + b, (a @ big).reshape(-1)]

    y0 = np.r_[np.zeros(2 * n), np.eye(2 * n).reshape(-1)]
    sol = solve_ivp(rhs, (0, period), y0, method="DOP853", rtol=rtol, atol=1e-14)
    xp, mono = sol.y[: 2 * n, -1], sol.y[2 * n:, -1].reshape(2 * n, 2 * n)
    x0 = np.linalg.solve(np.eye(2 * n) - mono, xp)
    t_eval = op.psi_rad / OMEGA
    sol = solve_ivp(lambda t, x: system(t)[0] @ x + system(t)[1], (0, period), x0, method="DOP853",
                    rtol=rtol, atol=1e-14, t_eval=t_eval)
    return sol.y[:n].T
