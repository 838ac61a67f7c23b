"""The loop's step control on linear synthetic plants z = z0 + T u: what it reports (cost parts, predicted J,
measured/predicted ratio), the trust-region bound, undoing a step that missed its prediction, keeping the
best point at the step limit, convergence when no step is confirmed."""
import numpy as np
import pytest

from bvi_atr_controller.multicyclic import Controller, cost
from bvi_atr_controller.safety import SafetyLimits
from bvi_atr_controller.states import ControlState
from bvi_atr_controller.trust_region import (TrustRegion, TrustRegionError, bounded_step, model_terms,
                                             predicted_cost, reduction_ratio)

NO_LIMITS = SafetyLimits(max_twist_rad=np.inf)
WIDE = TrustRegion(initial_radius_rad=1.0, max_radius_rad=10.0)  # radius far above |u*| ~ 0.2 rad


def plant(seed=0, n_z=12, n_u=8):
    rng = np.random.default_rng(seed)
    return 90.0 + 10.0 * rng.random(n_z), 800.0 * rng.standard_normal((n_z, n_u))


def run(ctrl, z_of_u, n):
    out = []
    for _ in range(n):
        out.append(ctrl.step(z_of_u(ctrl.u)))
        if out[-1].converged:
            break
    return out


def test_reported_cost_parts_and_prediction_on_a_regularised_optimum():
    """Wu large: the optimum of J is not the noise optimum. The status splits J into z'Wz z and u'Wu u, and
    with the exact T the predicted J of each command is the J then measured (ratio 1)."""
    z0, t = plant()
    wz, wu = np.eye(12), 3e5 * np.eye(8)
    u_noise = -np.linalg.lstsq(t, z0, rcond=None)[0]  # min z'z (12 outputs, 8 inputs)
    u_star = -np.linalg.solve(t.T @ t + wu, t.T @ z0)
    c = Controller(t, wz, wu, limits=NO_LIMITS, du_tol_rad=1e-9, dj_tol_rel=1e-9, trust_region=WIDE)
    hist = run(c, lambda u: z0 + t @ u, 6)
    for r0, r1 in zip(hist, hist[1:]):
        assert r1.cost == pytest.approx(r1.cost_output + r1.cost_control, rel=1e-12)
        assert r1.cost == pytest.approx(r0.predicted_cost, rel=1e-9)
    assert hist[1].cost_ratio == pytest.approx(1.0, abs=1e-6)
    assert np.isnan(hist[0].cost_ratio)
    final = hist[-1]
    assert np.allclose(c.u, u_star, rtol=1e-8, atol=1e-12)
    z_noise = z0 + t @ u_noise
    # the regularised optimum gives up noise (a larger z'Wz z) for less control effort, and a lower J
    assert final.cost_output > z_noise @ z_noise + 1.0
    assert final.cost_control > 0.0
    assert final.cost < cost(z_noise, u_noise, wz, wu)


def test_bounded_step_is_the_constrained_minimiser():
    rng = np.random.default_rng(1)
    a = rng.standard_normal((8, 8))
    h, g = a @ a.T + 0.1 * np.eye(8), rng.standard_normal(8)
    full = -np.linalg.solve(h, g)
    du, edge = bounded_step(g, h, 2.0 * np.linalg.norm(full))
    assert not edge and np.allclose(du, full)
    radius = 0.3 * np.linalg.norm(full)
    du, edge = bounded_step(g, h, radius)
    assert edge and np.linalg.norm(du) == pytest.approx(radius, rel=1e-9)
    m = lambda d: predicted_cost(0.0, g, h, d)  # noqa: E731
    for _ in range(200):  # no point of the ball is lower (random points scaled onto the ball)
        d = rng.standard_normal(8)
        d *= radius * rng.random() ** (1 / 8) / np.linalg.norm(d)
        assert m(d) >= m(du) - 1e-12
    assert m(du) < m(np.zeros(8))


def test_first_step_bounded_by_the_radius_and_radius_grows_on_good_steps():
    z0, t = plant()
    tr = TrustRegion(initial_radius_rad=0.02, max_radius_rad=1.0)
    c = Controller(t, 1.0, 1e4, limits=NO_LIMITS, trust_region=tr, du_tol_rad=1e-9, dj_tol_rel=1e-9)
    u_star = -np.linalg.solve(t.T @ t + 1e4 * np.eye(8), t.T @ z0)
    assert np.linalg.norm(u_star) > 4 * 0.02
    hist = run(c, lambda u: z0 + t @ u, 12)
    assert np.linalg.norm(hist[0].u_rad) == pytest.approx(0.02, rel=1e-9)
    radii = [r.trust_radius_rad for r in hist]
    assert radii[1] == pytest.approx(0.04) and radii[2] == pytest.approx(0.08)  # exact model: ratio 1, doubled
    assert all(r.cost_ratio == pytest.approx(1.0, abs=1e-6) for r in hist[1:4])
    assert hist[-1].converged and np.allclose(c.u, u_star, atol=1e-9)


def test_a_step_that_misses_its_prediction_is_undone_and_the_loop_never_walks_away():
    """The model's gradient is 0.3 x the plant's: the Eq. (6) step overshoots 3.3 x. The paper's law
    diverges; the trust region undoes the step, shortens it, and every command's J stays below the start."""
    z0, t = plant()
    wz, wu = np.eye(12), 1e4 * np.eye(8)
    truth = lambda u: z0 + t @ u  # noqa: E731
    paper = Controller(0.3 * t, wz, wu, limits=NO_LIMITS)
    j_paper = [r.cost for r in run(paper, truth, 8)]
    assert j_paper[-1] > 10 * j_paper[0]
    c = Controller(0.3 * t, wz, wu, limits=NO_LIMITS, trust_region=WIDE, du_tol_rad=1e-6, dj_tol_rel=1e-6)
    r0 = c.step(truth(c.u))
    step0 = np.linalg.norm(r0.u_rad)
    r1 = c.step(truth(c.u))
    assert r1.cost > r0.cost and r1.cost_ratio < 0.1
    assert r1.step_undone and r1.state == ControlState.STEP_UNDONE and "step undone" in r1.message
    assert r1.best_cost == r0.cost
    assert np.linalg.norm(r1.u_rad) <= 0.25 * step0 * (1 + 1e-9)  # from the best point (u = 0), shorter
    hist = [r0, r1] + run(c, truth, 20)
    hist.append(c.step(truth(c.u), last=True))
    best = [r.best_cost for r in hist]
    assert all(b1 <= b0 for b0, b1 in zip(best, best[1:]))
    assert best[-1] < 0.5 * r0.cost
    assert cost(truth(c.u), c.u, wz, wu) == pytest.approx(best[-1], rel=1e-12)  # the final command: the best point


def test_last_step_commands_the_best_point():
    z0, t = plant()
    c = Controller(0.3 * t, 1.0, 1e4, limits=NO_LIMITS, trust_region=WIDE)
    c.step(z0)
    r = c.step(z0 + t @ c.u, last=True)  # an overshooting step, judged at the step limit
    assert r.step_undone and np.all(r.u_rad == 0.0) and "best measured point" in r.message


def test_last_step_of_the_paper_law_keeps_the_last_point_and_says_so():
    """Without a trust region the reference is the last measurement: a rising J is not undone, and the last
    step keeps the command in force (the last measured point), named as such, not as the best one."""
    z0, t = plant()
    c = Controller(-0.5 * t, 1.0, 1e4, limits=NO_LIMITS)  # a wrong-sign gradient: J rises at every step
    first = c.step(z0)
    u_last = c.u.copy()
    r = c.step(z0 + t @ c.u, last=True)
    assert r.cost > first.cost and not r.step_undone
    assert np.array_equal(r.u_rad, u_last) and np.any(u_last != 0.0)
    assert "last measured point" in r.message and "best" not in r.message.split("(")[0]


def test_no_confirmed_decrease_converges_at_the_best_point():
    """A wrong-sign gradient: every step raises J, the radius shrinks by 4 each time, and once it is below
    du_tol the loop stops at the best measured point (the baseline)."""
    z0, t = plant()
    tr = TrustRegion(initial_radius_rad=np.deg2rad(0.2))
    c = Controller(-t, 1.0, 1e4, limits=NO_LIMITS, trust_region=tr, du_tol_rad=1e-5)
    hist = run(c, lambda u: z0 + t @ u, 20)
    n_expected = int(np.ceil(np.log(np.deg2rad(0.2) / 1e-5) / np.log(4.0))) + 1
    assert hist[-1].converged and len(hist) == n_expected
    assert np.all(c.u == 0.0) and "best measured point is kept" in hist[-1].message
    assert all(r.step_undone for r in hist[1:])


def test_paper_step_control_is_the_unbounded_eq6_law():
    z0, t = plant()
    t_hat = t @ (np.eye(8) + 0.1 * np.random.default_rng(3).standard_normal((8, 8)))
    a, b = Controller(t_hat, 1.0, 1e4, limits=NO_LIMITS), Controller(t_hat, 1.0, 1e4, limits=NO_LIMITS)
    u = np.zeros(8)
    for _ in range(5):
        z = z0 + t @ u
        u_eq6 = u - np.linalg.solve(t_hat.T @ t_hat + 1e4 * np.eye(8), t_hat.T @ z + 1e4 * u)
        r = a.step(z)
        assert np.allclose(r.u_rad, u_eq6, rtol=1e-10, atol=1e-14) and np.isinf(r.trust_radius_rad)
        u = r.u_rad
    assert b.step(z0).u_rad == pytest.approx(a.reset() or a.step(z0).u_rad)


@pytest.mark.parametrize("kw, word", [(dict(initial_radius_rad=0.0), "initial_radius"),
                                      (dict(initial_radius_rad=2.0, max_radius_rad=1.0), "initial_radius"),
                                      (dict(accept_ratio=0.5), "accept"), (dict(expand_ratio=1.0), "expand"),
                                      (dict(shrink_factor=1.0), "shrink_factor")])
def test_bad_trust_region_settings_are_named(kw, word):
    with pytest.raises(TrustRegionError, match=word):
        TrustRegion(**kw)


def test_reduction_ratio():
    assert reduction_ratio(10.0, 8.0, 6.0) == pytest.approx(0.5)
    assert reduction_ratio(10.0, 12.0, 6.0) == pytest.approx(-0.5)
    assert np.isnan(reduction_ratio(10.0, 9.0, 10.0))
    g, h = model_terms(np.zeros(2), np.ones(3), np.ones((3, 2)), np.eye(3), np.eye(2))
    assert np.allclose(g, [3.0, 3.0]) and np.allclose(h, [[4.0, 3.0], [3.0, 4.0]])
