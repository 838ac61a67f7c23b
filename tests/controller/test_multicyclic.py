"""Eq. (6) on linear synthetic plants z = z0 + T u: analytic minimiser, step counts, safety behaviour."""
import numpy as np
import pytest

from bvi_atr_controller.multicyclic import Controller, cost, gains
from bvi_atr_controller.safety import SafetyLimits

NO_LIMITS = SafetyLimits(max_twist_rad=np.inf)


def plant(seed=0, n_z=12, n_u=8):
    rng = np.random.default_rng(seed)
    return 90.0 + 10.0 * rng.random(n_z), 800.0 * rng.standard_normal((n_z, n_u))


def test_gains_are_eq6():
    z0, t = plant()
    wz, wu = np.diag(np.linspace(1, 2, 12)), 1e3 * np.eye(8)
    gu, gz = gains(t, wz, wu)
    d = np.linalg.inv(t.T @ wz @ t + wu)
    assert np.allclose(gu, d @ t.T @ wz @ t, rtol=1e-10) and np.allclose(gz, d @ t.T @ wz, rtol=1e-10)


def test_linear_plant_reaches_analytic_minimiser_in_one_update():
    z0, t = plant()
    wz, wu = np.eye(12), 1e4 * np.eye(8)
    u_star = -np.linalg.solve(t.T @ wz @ t + wu, t.T @ wz @ z0)  # dJ/du = 0 for J = z'Wz z + u'Wu u
    c = Controller(t, wz, wu, limits=NO_LIMITS, du_tol_rad=1e-9, dj_tol_rel=1e-9)
    flags = []
    u = c.u
    for _ in range(4):
        r = c.step(z0 + t @ u)
        u = r.u_rad
        flags.append(r.converged)
        assert np.allclose(u, u_star, rtol=1e-9, atol=1e-14)  # exact T: the first update is the minimiser
    # converged is declared at the 3rd call: step 2 still sees the J change from u0 to u1, step 3 none
    assert flags == [False, False, True, True]
    j_star = cost(z0 + t @ u_star, u_star, wz, wu)
    assert r.cost == pytest.approx(j_star, rel=1e-12)
    for _ in range(5):  # u* is the minimum of J
        du = 1e-4 * np.random.default_rng(1).standard_normal(8)
        assert cost(z0 + t @ (u_star + du), u_star + du, wz, wu) > j_star


def test_inexact_gradient_converges_at_predicted_rate():
    """With T_hat != T the error obeys e_n = A e_(n-1), A = I - D_hat (Wu + T_hat'Wz T), towards
    u_inf = -(Wu + T_hat'Wz T)^-1 T_hat'Wz z0; the controller follows this recurrence step by step."""
    z0, t = plant(2)
    t_hat = t @ (np.eye(8) + 0.1 * np.random.default_rng(3).standard_normal((8, 8)))
    wz, wu = np.eye(12), 1e4 * np.eye(8)
    d_hat = np.linalg.inv(t_hat.T @ wz @ t_hat + wu)
    a = np.eye(8) - d_hat @ (wu + t_hat.T @ wz @ t)
    rho = max(abs(np.linalg.eigvals(a)))
    assert 0.05 < rho < 0.9
    u_inf = -np.linalg.solve(wu + t_hat.T @ wz @ t, t_hat.T @ wz @ z0)
    du_tol, dj_tol = 1e-7, 1e-8
    # predicted sequence u_0 = 0, u_n = u_inf + A^n (u_0 - u_inf) and the call at which the criterion holds
    us = [u_inf + np.linalg.matrix_power(a, n) @ (-u_inf) for n in range(200)]
    js = [cost(z0 + t @ u, u, wz, wu) for u in us]
    n_pred = next(n for n in range(2, 200) if np.linalg.norm(us[n] - us[n - 1]) < du_tol
                  and abs(js[n - 1] - js[n - 2]) / js[n - 2] < dj_tol)
    c = Controller(t_hat, wz, wu, limits=NO_LIMITS, du_tol_rad=du_tol, dj_tol_rel=dj_tol)
    for n in range(1, 200):
        r = c.step(z0 + t @ c.u)
        assert np.allclose(r.u_rad, us[n], atol=1e-12 + 1e-9 * np.linalg.norm(u_inf))
        if r.converged:
            break
    assert n == n_pred and n > 5
    # the fixed point with a wrong T is not the minimiser of J: the bias stays (why T is re-identified)
    u_star = -np.linalg.solve(t.T @ wz @ t + wu, t.T @ wz @ z0)
    assert np.linalg.norm(u_inf - u_star) > 1e-3 * np.linalg.norm(u_star)


def test_wu_zero_square_invertible_t_drives_z_to_zero():
    rng = np.random.default_rng(4)
    t = 500.0 * rng.standard_normal((8, 8)) + 2000.0 * np.eye(8)
    z0 = 5.0 * rng.standard_normal(8)
    c = Controller(t, 1.0, 0.0, limits=NO_LIMITS)
    r = c.step(z0)
    assert np.allclose(z0 + t @ r.u_rad, 0.0, atol=1e-10)
    r = c.step(z0 + t @ r.u_rad)
    assert abs(r.cost) < 1e-18


def test_bad_z_rejected_last_command_stays():
    z0, t = plant()
    c = Controller(t, 1.0, 1e4, limits=NO_LIMITS)
    u1 = c.step(z0).u_rad
    bad = z0 + t @ u1
    bad[3] = np.nan
    r = c.step(bad)
    assert r.rejected and r.state == "rejected" and "non-finite values at indices [3]" in r.message
    assert np.array_equal(r.u_rad, u1)
    r = c.step(np.r_[z0, 1.0])
    assert r.rejected and "13 values, expected 12" in r.message and np.array_equal(r.u_rad, u1)
    r = c.step(z0 + t @ u1)  # a good z continues the loop
    assert not r.rejected and r.state in ("controlling", "converged")


def test_twist_limit_applied_and_flagged():
    z0, t = plant()
    limits = SafetyLimits(max_twist_rad=np.deg2rad(0.05))
    c = Controller(t, 1.0, 1e2, limits=limits)
    r = c.step(z0)
    assert r.limited and "twist peak" in r.message
    assert c.twist_peak_rad(r.u_rad) == pytest.approx(limits.max_twist_rad, rel=1e-9)
    u_free = Controller(t, 1.0, 1e2, limits=NO_LIMITS).step(z0).u_rad
    assert np.allclose(r.u_rad / np.linalg.norm(r.u_rad), u_free / np.linalg.norm(u_free))  # scaled, same direction


class LinearInverse:
    """Stand-in for the inverse: torque = A u (affine law of a linear operator)."""

    def __init__(self, a):
        self.a = a
        self.azimuth_rad = 2 * np.pi * np.arange(a.shape[0] // 2) / (a.shape[0] // 2)

    def torque_nm(self, u):
        return (self.a @ u).reshape(2, -1)


def test_torque_limit_applied_and_flagged():
    z0, t = plant()
    inv = LinearInverse(np.random.default_rng(5).standard_normal((360, 8)) * 100.0)
    peak_free = np.abs(Controller(t, 1.0, 1e2, limits=NO_LIMITS, inverse=inv).step(z0).torque_nm).max()
    limits = SafetyLimits(max_twist_rad=np.inf, max_torque_nm=0.5 * peak_free)
    r = Controller(t, 1.0, 1e2, limits=limits, inverse=inv).step(z0)
    assert r.limited and "torque peak" in r.message
    assert np.abs(r.torque_nm).max() == pytest.approx(0.5 * peak_free, rel=1e-9)
    assert r.torque_nm.shape == (2, 180) and r.azimuth_rad.shape == (180,)


def test_reset_restarts_the_loop():
    z0, t = plant()
    c = Controller(t, 1.0, 1e4, limits=NO_LIMITS)
    u1 = c.step(z0).u_rad
    c.step(z0 + t @ u1)
    c.reset()
    assert c.step_index == 0 and np.all(c.u == 0)
    assert np.allclose(c.step(z0).u_rad, u1)


def test_twist_limit_covers_free_torsion_modes():
    """With an inverse attached the limit also holds the predicted response of the uncommanded third mode."""
    from bvi_atr_controller.inverse import TorsionInverse
    from bvi_atr_controller.synthetic import synthetic_torsion_operator
    inv = TorsionInverse(synthetic_torsion_operator(n_psi=180, n_modes=3))
    z0, t = plant()
    free = Controller(t, 1.0, 1e2, limits=NO_LIMITS, inverse=inv).step(z0).u_rad
    peak3 = np.abs(inv.modal_increment(free)[:, 2]).max()
    limit = 0.5 * peak3
    r = Controller(t, 1.0, 1e2, limits=SafetyLimits(max_twist_rad=limit), inverse=inv).step(z0)
    assert r.limited and np.abs(inv.modal_increment(r.u_rad)).max() <= limit * (1 + 1e-9)
    res = inv.solve(r.u_rad)
    assert np.allclose(inv.modal_increment(r.u_rad), res.modal_rad - inv.solve(np.zeros(8)).modal_rad, atol=1e-12)
