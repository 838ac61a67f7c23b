"""Stationary sources against closed-form fields (near and far; amplitude and phase within 1 %).

Pulsating sphere (monopole) and oscillating sphere (dipole): the exact linear fields
p = Re[A h_l(kr) P_l(cos theta) e^{i w t}] (h_l spherical Hankel, 2nd kind), with the FW-H surface
on the sphere r = a carrying rho0 u_n (thickness) and p' n (loading) of that field; F1A (kernel,
M = 0) must rebuild the exact field outside. Compact dipole: point force F(t) against
p = [r.dF/dt / (c r) + r.F / r^2] / (4 pi r) at the retarded time.
"""
import numpy as np
import pytest
from scipy.special import spherical_jn, spherical_yn

from bvi_acoustics.f1a import radiate
from bvi_acoustics.source import SourceKinematics

C0, RHO0 = 340.0, 1.2
A_M = 0.1  # sphere radius
K = 10.0  # wavenumber: ka = 1
OMEGA = K * C0
PERIOD = 2 * np.pi / OMEGA
J = 64  # source samples per period (periodic)


def hankel2(order, x, derivative=False):
    return spherical_jn(order, x, derivative) - 1j * spherical_yn(order, x, derivative)


def sphere_quadrature(n_theta=24, n_phi=48):
    """Gauss-Legendre in cos(theta) x uniform phi: points (N, 3), outward normals, weights (m^2)."""
    mu, w_mu = np.polynomial.legendre.leggauss(n_theta)
    phi = 2 * np.pi * np.arange(n_phi) / n_phi
    mm, pp = np.meshgrid(mu, phi, indexing="ij")
    st = np.sqrt(1 - mm ** 2)
    nrm = np.stack([st * np.cos(pp), st * np.sin(pp), mm], -1).reshape(-1, 3)
    w = (w_mu[:, None] * np.full(n_phi, 2 * np.pi / n_phi)[None, :]).reshape(-1) * A_M ** 2
    return A_M * nrm, nrm, w


def _harmonic_kin(pos, q_complex, load_complex):
    """Stationary points with q(t) = Re[q e^{iwt}], L(t) = Re[L e^{iwt}], sampled over one period."""
    tau = np.arange(J) * PERIOD / J
    e = np.exp(1j * OMEGA * tau)
    n_p = pos.shape[0]
    q = np.real(q_complex[:, None] * e)
    qd = np.real(1j * OMEGA * q_complex[:, None] * e)
    load = np.real(load_complex[:, None, :] * e[None, :, None])
    load_d = np.real(1j * OMEGA * load_complex[:, None, :] * e[None, :, None])
    zero = np.zeros((n_p, J, 3))
    return SourceKinematics.from_fields(np.repeat(pos[:, None, :], J, 1), zero, zero, q, qd, load, load_d,
                                        PERIOD / J)


def _first_harmonic(sig):
    return 2 * np.fft.rfft(sig, axis=-1)[:, 1] / sig.shape[-1]


@pytest.mark.parametrize("order", [0, 1])
def test_pulsating_and_oscillating_sphere_match_exact_field(order):
    pos, nrm, w = sphere_quadrature()
    amp = 100.0  # Pa
    cos_t = nrm[:, 2]
    ang = np.ones_like(cos_t) if order == 0 else cos_t
    p_s = amp * hankel2(order, K * A_M) * ang
    u_n = 1j * amp * hankel2(order, K * A_M, derivative=True) * ang / (RHO0 * C0)  # i w rho0 u = -dp/dr
    kin = _harmonic_kin(pos, RHO0 * u_n * w, p_s[:, None] * nrm * w[:, None])
    dirs = np.array([[0.6, 0.0, 0.8], [0.0, -0.6, 0.8], [1.0, 0.0, 0.0]])
    obs, exact = [], []
    for r in (2 * A_M, 5.0):  # near (kr = 2) and far (kr = 50)
        for d in dirs:
            obs.append(r * d)
            exact.append(amp * hankel2(order, K * r) * (1.0 if order == 0 else d[2]))
    obs, exact = np.array(obs), np.array(exact)
    t = np.arange(128) * PERIOD / 128
    thick, load = radiate(kin, obs, np.zeros(3), C0, t, periodic=True, period_s=PERIOD)
    got = _first_harmonic(thick + load)
    nonzero = np.abs(exact) > 1e-6 * np.max(np.abs(exact))
    assert np.all(np.abs(np.abs(got[nonzero]) / np.abs(exact[nonzero]) - 1) < 0.01)
    assert np.all(np.abs(np.angle(got[nonzero] / exact[nonzero])) < 0.01)
    assert np.all(np.abs(got[~nonzero]) < 1e-3 * np.max(np.abs(exact)))  # dipole node


def test_compact_oscillating_dipole_matches_closed_form_near_and_far():
    f0 = np.array([0.0, 0.3, 1.0]) * 50.0  # N
    kin = _harmonic_kin(np.zeros((1, 3)), np.zeros(1, complex), f0[None, :].astype(complex))
    obs = np.array([[0.0, 0.0, 0.05], [0.03, 0.02, -0.04], [0.0, 0.0, 20.0], [8.0, 6.0, -10.0]])
    t = np.arange(128) * PERIOD / 128
    thick, load = radiate(kin, obs, np.zeros(3), C0, t, periodic=True, period_s=PERIOD)
    r = np.linalg.norm(obs, axis=1)
    fr = (obs / r[:, None]) @ f0
    exact = fr * (1j * K / r + 1 / r ** 2) * np.exp(-1j * K * r) / (4 * np.pi)
    got = _first_harmonic(load)
    assert np.all(np.abs(np.abs(got) / np.abs(exact) - 1) < 0.01)
    assert np.all(np.abs(np.angle(got / exact)) < 0.01)
    assert np.max(np.abs(thick)) == 0.0
