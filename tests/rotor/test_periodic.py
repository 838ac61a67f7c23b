"""Spectral collocation (harmonic balance) building blocks."""
import numpy as np
import pytest

from bvi_rotor_sim.hub_loads import harmonic_amplitude, sum_blades
from bvi_rotor_sim.periodic import fourier_interpolate, solve_periodic, spectral_derivative_matrix


def test_spectral_derivative_exact_on_trig_polynomials():
    n = 36
    psi = 2 * np.pi * np.arange(n) / n
    d = spectral_derivative_matrix(n)
    f = 0.3 + np.cos(3 * psi) - 2 * np.sin(17 * psi)
    assert np.allclose(d @ f, -3 * np.sin(3 * psi) - 34 * np.cos(17 * psi), atol=1e-11)


def test_fourier_interpolation_off_grid():
    n = 24
    psi = 2 * np.pi * np.arange(n) / n
    f = np.stack([np.cos(5 * psi), 1 + np.sin(2 * psi)], 1)
    x = np.array([0.1, 1.234, 5.0])
    assert np.allclose(fourier_interpolate(f, x), np.stack([np.cos(5 * x), 1 + np.sin(2 * x)], 1), atol=1e-12)


def test_newton_periodic_duffing_like_oscillator_matches_harmonic_solution():
    # q'' + 2 z w q' + w^2 q = F cos(t): linear part, exact steady-state amplitude and phase
    n, om = 32, 1.0
    d1 = om * spectral_derivative_matrix(n)
    d2 = d1 @ d1
    t = 2 * np.pi * np.arange(n) / n
    w, z, f = 2.3, 0.05, 1.7

    def res(q, qd, qdd):
        r = qdd + 2 * z * w * qd + w * w * q - f * np.cos(t)[:, None]
        return r, np.linalg.norm(f * np.cos(t))

    def blocks(q, qd, qdd, r):
        one = np.ones((n, 1, 1))
        return w * w * one, 2 * z * w * one, one

    out, _ = solve_periodic(res, blocks, np.zeros((n, 1)), d1, d2, 1e-12, 5)
    h = f / (w * w - 1 + 2j * z * w)
    assert out.converged
    assert np.allclose(out.q[:, 0], (h * np.exp(1j * t)).real, atol=1e-12)


def test_blade_sum_and_nbrev_amplitude():
    n, nb = 72, 4
    psi = 2 * np.pi * np.arange(n) / n
    blade1 = np.zeros((n, 6))
    blade1[:, 2] = 10 + 3 * np.cos(psi) + 2 * np.cos(4 * psi + 0.3) + np.sin(5 * psi)
    hub = sum_blades(blade1, nb)
    assert np.allclose(hub[:, 2], 40 + 8 * np.cos(4 * psi + 0.3), atol=1e-12)
    assert harmonic_amplitude(hub, nb)[2] == pytest.approx(8.0, rel=1e-12)
