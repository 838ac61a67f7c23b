"""Hover free wake at the default collective (coarse preset, 1 free spiral + 8 closure spirals; slow,
~1 min). The hover settings and the measurements behind them: bvi_rotor_sim/bem/hover.py."""
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def hover():
    from bvi_rotor_sim.bem.hover import HOVER_SETTINGS, induced_power_factor, solve_hover
    from bvi_rotor_sim.bem.settings import BemSettings
    from bvi_rotor_sim.case import load_case

    case = load_case(ROOT / "src/bvi_rotor_sim/config/hart2_coarse.yaml")
    st = BemSettings.coarse(**HOVER_SETTINGS, max_iterations=20)
    fw = solve_hover(case, st)
    return fw, st, case, induced_power_factor(fw)


@pytest.mark.slow
def test_hover_iteration_converges(hover):
    """The wake and the TE jumps reach the free wake's own tolerance (measured: 11 iterations; before
    the far-wake closure kept its radius, d_mu grew from iteration 9 on and the iteration diverged)."""
    fw, st, _, _ = hover
    dw = np.array([h["d_wake"] for h in fw.history])
    dm = np.array([h["d_mu"] for h in fw.history])
    assert np.all(np.isfinite(fw.wake.markers)) and np.all(np.isfinite(fw.wake.mu))
    assert fw.converged and len(fw.history) < st.max_iterations
    assert max(dw[-1], dm[-1]) < st.tolerance and dw[-1] < 0.1 * dw[0]


@pytest.mark.slow
def test_wake_contracts_and_descends_as_landgrebe(hover):
    """Tip path against Landgrebe's wake at the computed C_T (measured: r/R 0.945, 0.893, 0.815 against
    0.934, 0.888, 0.833 at ages 90, 180, 360 deg; descent below the tip 0.010 R, 0.054 R, 0.222 R
    against 0.012 R, 0.091 R, 0.248 R). Tolerances: 0.03 R on the radius, 0.05 R on the descent."""
    from bvi_rotor_sim.bem.hover import tip_path_against_landgrebe
    fw, _, case, (_, thrust_n) = hover
    (r, z), (r_ref, z_ref) = tip_path_against_landgrebe(fw, thrust_n, case.rotor.twist_deg)
    assert np.all(np.abs(r - r_ref) < 0.03), (r, r_ref)
    assert np.all(np.abs(z - z_ref) < 0.05) and np.all(np.diff(z) < 0), (z, z_ref)


@pytest.mark.slow
def test_induced_power_factor_vs_momentum(hover):
    """P_i = kappa T^1.5 / sqrt(2 rho A) with kappa in 1.10-1.20 (Leishman, Ch. 3); measured 1.147 at
    T = 2149 N (C_T = 0.0030). Simple blade-element momentum theory with kappa 1.15 gives about 2160 N at
    the same collective: the thrust within 5 % of it."""
    kappa, thrust_n = hover[3]
    assert 0.95 * 2160.0 < thrust_n < 1.05 * 2160.0
    assert 1.10 <= kappa <= 1.20
