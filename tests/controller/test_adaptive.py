"""Adaptive gradient (RLS on T) on synthetic plants whose true T differs from the identified one: it reaches
the true optimum where the fixed-T loop stalls or diverges; its guards reject bad updates."""
import numpy as np
import pytest

from bvi_atr_controller.adaptive import AdaptiveError, AdaptiveGradient, RlsSettings
from bvi_atr_controller.multicyclic import Controller, cost
from bvi_atr_controller.safety import SafetyLimits
from bvi_atr_controller.trust_region import TrustRegion

NO_LIMITS = SafetyLimits(max_twist_rad=np.inf)
WIDE = TrustRegion(initial_radius_rad=1.0, max_radius_rad=10.0)
WZ, WU = np.eye(12), 1e4 * np.eye(8)


def plant(seed=0):
    rng = np.random.default_rng(seed)
    z0, t = 90.0 + 10.0 * rng.random(12), 800.0 * rng.standard_normal((12, 8))
    u_star = -np.linalg.solve(t.T @ WZ @ t + WU, t.T @ WZ @ z0)
    return z0, t, u_star, cost(z0 + t @ u_star, u_star, WZ, WU)


def loop(model, z_of_u, trust, n=40):
    c = Controller(model, WZ, WU, limits=NO_LIMITS, du_tol_rad=1e-9, dj_tol_rel=1e-10, trust_region=trust)
    hist = []
    for _ in range(n):
        hist.append(c.step(z_of_u(c.u)))
        if hist[-1].converged:
            break
    return c, hist


@pytest.mark.parametrize("mismatch", [0.4, 0.8])
def test_rls_reaches_the_true_optimum_where_fixed_t_does_not(mismatch):
    """T0 = T (I + mismatch R): measured, the fixed-T paper loop diverges (J x 1e46 at 40 steps), fixed T with the
    trust region stays near u = 0 (J 3 x J*), the adaptive loop converges to u* (J within 1e-8 of J*)."""
    z0, t, u_star, j_star = plant()
    t0 = t @ (np.eye(8) + mismatch * np.random.default_rng(3).standard_normal((8, 8)))
    truth = lambda u: z0 + t @ u  # noqa: E731
    c_fixed, h_fixed = loop(t0, truth, WIDE)
    assert cost(truth(c_fixed.u), c_fixed.u, WZ, WU) > 1.5 * j_star
    c_paper, h_paper = loop(t0, truth, None)
    assert h_paper[-1].cost > 10 * h_paper[0].cost
    for trust, tol in ((WIDE, 1e-7), (None, 1e-4)):
        model = AdaptiveGradient(t0, 8, RlsSettings(min_step_rad=1e-9))
        c, hist = loop(model, truth, trust)
        assert hist[-1].converged, [r.message for r in hist[-3:]]
        assert cost(truth(c.u), c.u, WZ, WU) == pytest.approx(j_star, rel=tol)
        assert np.linalg.norm(c.u - u_star) < 0.01 * np.linalg.norm(u_star)
        assert model.updates >= 3 and any(r.gradient_updated for r in hist)


def test_rls_on_a_quadratic_plant_with_a_polynomial_model():
    """z = z0 + T u + Q u^2 (per-input quadratic, the identification's pairwise form); the polynomial model has the
    right curvature but 0.6 T: measured, the adaptive loop ends within 3e-5 of the true minimum of J (found by
    scipy), the fixed-T loop 5 % above it."""
    from scipy.optimize import minimize

    from bvi_atr_controller.identification import PolynomialGradient
    z0, t, _, _ = plant()
    q = 2000.0 * np.random.default_rng(7).standard_normal((12, 8))
    truth = lambda u: z0 + t @ u + q @ (u ** 2)  # noqa: E731
    j_of = lambda u: cost(truth(u), u, WZ, WU)  # noqa: E731
    opt = minimize(j_of, np.zeros(8), method="BFGS", options=dict(gtol=1e-8))
    opt = minimize(j_of, opt.x, method="Nelder-Mead", options=dict(xatol=1e-12, fatol=1e-12, maxiter=20000))
    base = PolynomialGradient(np.stack([0.6 * t, q], axis=2), np.zeros((12, 8)), z0, np.ones((12, 8)),
                              np.full(8, 3), np.nan)
    c, hist = loop(AdaptiveGradient(base, 8, RlsSettings(min_step_rad=1e-9)), truth, WIDE, n=60)
    assert hist[-1].converged
    assert j_of(c.u) / opt.fun - 1.0 < 1e-4
    c_fixed, _ = loop(base, truth, WIDE, n=60)
    assert j_of(c_fixed.u) / opt.fun - 1.0 > 1e-2


def test_guards_reject_bad_updates_and_leave_t_unchanged():
    z0, t, _, _ = plant()
    m = AdaptiveGradient(t, 8, RlsSettings(max_relative_change=0.5))
    u1 = np.full(8, 1e-3)
    ok, why = m.observe(np.zeros(8), z0, u1, z0 + np.nan, WZ, WU)
    assert not ok and "non-finite" in why
    ok, why = m.observe(np.zeros(8), z0, np.full(8, 1e-8), z0, WZ, WU)
    assert not ok and "no excitation" in why
    ok, why = m.observe(np.zeros(8), z0, u1, z0 + 1e3, WZ, WU)  # an outlier: 1000 dB on a 0.16 deg step
    assert not ok and "rejected: correction" in why
    assert np.all(m.correction == 0.0) and m.updates == 0 and np.allclose(m.covariance, m.p0)
    ok, why = m.observe(np.zeros(8), z0, u1, z0 + 1.1 * t @ u1, WZ, WU)  # a plausible 10 % gradient error
    assert ok and m.updates == 1
    # the secant residual falls by du'P du / (lam + du'P du) = 92 % (P0 = 1 / (0.05 deg)^2, |du| 0.16 deg)
    resid = np.linalg.norm(m.gradient(u1) @ u1 - 1.1 * t @ u1) / np.linalg.norm(0.1 * t @ u1)
    assert 0.07 < resid < 0.09
    assert np.trace(m.covariance) <= np.trace(m.p0) * (1 + 1e-12)


def test_no_update_from_a_step_whose_change_is_below_the_noise():
    """With the identification's noise estimate (noise_db) the update needs |T du|_W >= min_signal_to_noise x
    sqrt(2) |sigma|_W (4.9 dB for sigma = 0.5 dB on 12 outputs): a 0.005 deg step (|T du| 0.24 dB) is skipped,
    a 0.2 deg step (9.5 dB) is used; without an estimate (a constant T), or with the gate off, the small one
    updates."""
    from types import SimpleNamespace
    z0, t, _, _ = plant()
    noisy_base = SimpleNamespace(gradient=lambda u: t, noise_db=np.full(12, 0.5))
    m = AdaptiveGradient(noisy_base, 8, RlsSettings(min_step_rad=1e-9))
    small = np.deg2rad(0.005) / np.sqrt(8) * np.ones(8)
    ok, why = m.observe(np.zeros(8), z0, small, z0 + 1.1 * t @ small, WZ, WU)
    assert not ok and "noise of a measured difference" in why and m.updates == 0
    big = np.deg2rad(0.2) / np.sqrt(8) * np.ones(8)
    ok, why = m.observe(np.zeros(8), z0, big, z0 + 1.1 * t @ big, WZ, WU)
    assert ok and m.updates == 1
    plain = AdaptiveGradient(t, 8, RlsSettings(min_step_rad=1e-9))
    assert plain.observe(np.zeros(8), z0, small, z0 + 1.1 * t @ small, WZ, WU)[0]
    off = AdaptiveGradient(noisy_base, 8, RlsSettings(min_step_rad=1e-9, min_signal_to_noise=0.0))
    assert off.observe(np.zeros(8), z0, small, z0 + 1.1 * t @ small, WZ, WU)[0]


def test_condition_guard():
    t = np.zeros((12, 8))
    t[:, 0] = 1.0  # T of rank 1: with Wu = 0, T'Wz T is singular
    m = AdaptiveGradient(t + 1e-3 * np.eye(12, 8), 8, RlsSettings(max_condition=1e6, max_relative_change=100.0))
    u1 = np.zeros(8)
    u1[1] = 1e-2
    ok, why = m.observe(np.zeros(8), np.zeros(12), u1, -1e-5 * np.ones(12), np.eye(12), np.zeros((8, 8)))
    assert not ok and "cond" in why


@pytest.mark.parametrize("kw, word", [(dict(forgetting=0.3), "forgetting"), (dict(min_step_rad=0.0), "min_step"),
                                      (dict(max_condition=-1.0), "max_condition"),
                                      (dict(min_signal_to_noise=-1.0), "min_signal_to_noise")])
def test_bad_settings_are_named(kw, word):
    with pytest.raises(AdaptiveError, match=word):
        RlsSettings(**kw)
