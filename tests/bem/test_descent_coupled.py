"""Coupled trimmed descent (HART II-like, coarse preset) with the free-wake BEM inflow (slow).

The issue's criteria are for the default case; at the default resolution one solve takes far
longer than a test may (see bench_bem), so this runs the coarse case and states what it shows.
"""
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


def _hf(signal):
    c = np.fft.rfft(signal)
    c[:7] = 0.0  # >= 7/rev content
    return np.fft.irfft(c, n=signal.size)


@pytest.fixture(scope="module")
def coupled():
    from bvi_rotor_sim.bem.free_wake import FreeWakeInflow, sectional_loads
    from bvi_rotor_sim.bem.settings import BemSettings
    from bvi_rotor_sim.case import load_case
    from bvi_rotor_sim.solver import solve_rotor

    case = load_case(ROOT / "src/bvi_rotor_sim/config/hart2_coarse.yaml")
    assert case.bem_coupling_tolerance == 2e-2  # the case's free-wake coupling tolerance, used by solve_rotor
    fw = FreeWakeInflow.from_case(case, BemSettings.coarse(n_azimuth=case.n_azimuth, max_iterations=8))
    sol = solve_rotor(case, inflow=fw)
    rb, _, cnb = sectional_loads(sol.surface, fw.geometry, fw.rotor)
    return case, sol, rb, cnb


@pytest.mark.slow
def test_bvi_events_both_sides(coupled):
    case, sol, _, _ = coupled
    k = int(np.argmin(np.abs(sol.radius_m - 0.87 * case.radius_m)))
    hf = _hf(sol.cn_m2[:, k])
    n = hf.size
    assert np.ptp(hf[: n // 2]) >= 0.01  # advancing side, psi 0-180 deg
    assert np.ptp(hf[n // 2:]) >= 0.01  # retreating side
    assert abs(sol.thrust_n - case.thrust_target_n) < 5.0


@pytest.mark.slow
def test_mean_cn_m2_order_009(coupled):
    """Issue: mean Cn M^2 at 0.87 R 'of the order of 0.09'; taken as within 30 %.
    Measured (coarse): 0.090 (Greenberg with the BEM inflow); BEM pressure at 0.905 R: 0.064."""
    case, sol, _, _ = coupled
    k = int(np.argmin(np.abs(sol.radius_m - 0.87 * case.radius_m)))
    assert sol.cn_m2[:, k].mean() == pytest.approx(0.09, rel=0.3)
