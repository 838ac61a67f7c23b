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
    from bvi_rotor_sim.bem.free_wake import FreeWakeInflow, sectional_loads, settings_from_case
    from bvi_rotor_sim.case import GUST_AIRLOADS, load_case
    from bvi_rotor_sim.solver import solve_rotor

    case = load_case(ROOT / "src/bvi_rotor_sim/config/hart2_coarse.yaml").replace(**GUST_AIRLOADS)
    assert case.bem.coupling_tolerance == 2e-2  # the case's free-wake coupling tolerance, used by solve_rotor
    # the BVI airload model (gust, sub-steps, Vatistas core) on the coarse preset's panels and 1 spiral
    st = settings_from_case(case, n_chordwise_per_side=6, n_spanwise=8, n_spirals=1, wake_velocity_stride=1,
                            wake_velocity_stride_old=1, max_iterations=8)
    fw = FreeWakeInflow.from_case(case, st)
    sol = solve_rotor(case, inflow=fw)
    rb, _, cnb = sectional_loads(sol.surface, fw.geometry, fw.rotor)
    return case, sol, rb, cnb, fw


@pytest.mark.slow
def test_bvi_events_both_sides(coupled):
    case, sol, *_ = coupled
    k = int(np.argmin(np.abs(sol.radius_m - 0.87 * case.rotor.radius_m)))
    hf = _hf(sol.cn_m2[:, k])
    n = hf.size
    # Two-sided: HART II measured 0.02 (advancing) and 0.03 (retreating) peak to peak at 0.87 R; the point-
    # sampled quasi-steady model gave 0.34 / 0.13 (>= 10/rev) on this case, the gust model 0.029 / 0.029 here
    # without the tip-vortex roll-up (>= 7/rev; measured 2026-12-17); the upper bound fails an airload 3x too
    # large.
    assert 0.01 <= np.ptp(hf[: n // 2]) <= 0.08  # advancing side, psi 0-180 deg
    assert 0.01 <= np.ptp(hf[n // 2:]) <= 0.08  # retreating side
    assert abs(sol.thrust_n - case.trim.thrust_n) < 5.0


@pytest.mark.slow
def test_mean_cn_m2_order_009(coupled):
    """Issue: mean Cn M^2 at 0.87 R 'of the order of 0.09'; taken as within 30 %.
    Measured (coarse): 0.090 (Greenberg with the BEM inflow); BEM pressure at 0.905 R: 0.064."""
    case, sol, *_ = coupled
    k = int(np.argmin(np.abs(sol.radius_m - 0.87 * case.rotor.radius_m)))
    assert sol.cn_m2[:, k].mean() == pytest.approx(0.09, rel=0.3)


def _cn_m2_at(case, sol, induced, gust):
    """Cn M^2 (N_psi, N_r) of the solved blade motion under another section inflow (no re-solve)."""
    from bvi_rotor_sim.aeroelastic import AeroelasticBlade
    b = AeroelasticBlade(case, sol.model)
    b.set_inflow(induced, gust)
    q = sol.state["q"]
    _, _, out = b.evaluate(q, b.d1 @ q, b.d2 @ q, sol.trim_controls_rad, full=True)
    return out["loads"].cn_m2


@pytest.mark.slow
def test_section_gust_converges_in_substeps(coupled):
    """Convergence in time at a fixed (converged) wake: the Cn M^2 spectrum at 0.87 R up to 30/rev (the coarse
    grid's Nyquist limit is 36/rev) with 8 sub-steps per step (the case's) against 16 changes by < 10 %, and
    the point sample (1 sub-step) differs from 16 by more than 8 does (what the sub-steps are for).
    Measured 2026-12-17: 8 vs 16 0.26 %, 16 vs 32 0.09 %, 1 vs 16 24 %."""
    from bvi_rotor_sim.bvi_content import spectrum_change
    case, sol, _, _, fw = coupled
    k = int(np.argmin(np.abs(sol.radius_m - 0.87 * case.rotor.radius_m)))
    base = fw.settings
    cn = {}
    try:
        for n_sub in (1, 8, 16):
            fw.settings = base.with_(inflow_substeps=n_sub)
            cn[n_sub] = _cn_m2_at(case, sol, *fw.section_fields())[:, k]
    finally:
        fw.settings = base
    d8, d1 = spectrum_change(cn[16], cn[8], 30), spectrum_change(cn[16], cn[1], 30)
    assert d8 < 0.10, (d8, d1)
    assert d1 > 5.0 * d8, (d8, d1)


@pytest.mark.slow
@pytest.mark.parametrize("rollup_age_deg", [30.0, -1.0])
def test_tip_vortex_rollup_converges_on_the_coarse_case(rollup_age_deg):
    """The roll-up (bem.rollup_age_deg 30, the default: tip vortex at the blade points and in the markers' own
    convection) and the unrolled sheet (-1, the paper's) on the coarse case: the coupled solution converges,
    trimmed, with BVI events on both sides within the same two-sided bounds. Measured 2026-12-18: 6 passes
    either way; >= 10/rev peak-to-peak 0.048 / 0.033 rolled up, 0.031 / 0.029 unrolled; largest events at psi
    20 and 325 deg rolled up, 10 and 325 unrolled (the default case's: docs/AIRLOADS.md)."""
    from bvi_rotor_sim.bem.free_wake import FreeWakeInflow, settings_from_case
    from bvi_rotor_sim.bvi_content import bvi_content
    from bvi_rotor_sim.case import GUST_AIRLOADS, load_case
    from bvi_rotor_sim.solver import solve_rotor

    case = load_case(ROOT / "src/bvi_rotor_sim/config/hart2_coarse.yaml").replace(**GUST_AIRLOADS)
    st = settings_from_case(case, n_chordwise_per_side=6, n_spanwise=8, n_spirals=1, wake_velocity_stride=1,
                            wake_velocity_stride_old=1, max_iterations=8, rollup_age_deg=rollup_age_deg)
    sol = solve_rotor(case, inflow=FreeWakeInflow.from_case(case, st))
    assert sol.converged, sol.message
    assert abs(sol.thrust_n - case.trim.thrust_n) < 5.0
    k = int(np.argmin(np.abs(sol.radius_m - 0.87 * case.rotor.radius_m)))
    m = bvi_content(sol.azimuth_rad, sol.cn_m2[:, k])
    assert 0.01 <= m["ptp10_advancing"] <= 0.08, m
    assert 0.01 <= m["ptp10_retreating"] <= 0.08, m
