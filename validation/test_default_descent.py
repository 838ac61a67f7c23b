"""HART II-class descent at the paper's resolution (hart2_default.yaml, only-torsion model, free wake):
the issue's BVI criteria on Cn M^2 at 0.87 R. Kept apart from the unit tests (not in CI): the first
run solves the baseline (16 min on the 2-core machine, 2026-12-18, beside tests: 16 coupling passes, 45 wake
iterations), later runs load it from cache/baselines.

    python3 bvi.py test validation
"""
from pathlib import Path

import numpy as np
import pytest

from bvi_rotor_sim.bvi_content import bvi_content

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def default_descent():
    from bvi_rotor_sim.baseline_cache import solved_baseline
    from bvi_rotor_sim.bem.free_wake import FreeWakeInflow
    from bvi_rotor_sim.case import GUST_AIRLOADS, load_case
    from bvi_rotor_sim.postprocess import high_pass_per_rev
    from bvi_rotor_sim.solver import solve_rotor

    case = load_case(ROOT / "src/bvi_rotor_sim/config/hart2_default.yaml").replace(**GUST_AIRLOADS)
    sol, _ = solved_baseline(case, "torsion_only", "free_wake", lambda: FreeWakeInflow.from_case(case), solve_rotor,
                             cache_dir=ROOT / "cache" / "baselines")
    k = int(np.argmin(np.abs(sol.radius_m - 0.87 * case.rotor.radius_m)))
    return case, sol, sol.cn_m2[:, k], high_pass_per_rev(sol.cn_m2[:, k], 7)


def test_converged_and_trimmed(default_descent):
    case, sol, _, _ = default_descent
    assert sol.converged, sol.message
    assert abs(sol.thrust_n - case.trim.thrust_n) < case.trim.thrust_tolerance_n


def test_bvi_events_on_both_sides(default_descent):
    """>= 10/rev content of Cn M^2 at 0.87 R: peak-to-peak 0.015-0.06 on the advancing (psi 0-180 deg) and
    the retreating (180-360 deg) side (HART II baseline: about 0.02 and 0.03; the point-sampled quasi-steady
    model gave 0.29 and 0.28; measured 2026-12-18: 0.041 and 0.027; without the roll-up 0.020 and 0.017)."""
    _, sol, cn, _ = default_descent
    m = bvi_content(sol.azimuth_rad, cn)
    assert 0.015 <= m["ptp10_advancing"] <= 0.06, m
    assert 0.015 <= m["ptp10_retreating"] <= 0.06, m


def test_bvi_events_where_measured(default_descent):
    """The largest >= 10/rev event: advancing side at psi 30-90 deg, retreating at 270-330 deg (HART II
    baseline: near 50 and 305 deg; the point-sampled model put them at 0 and 352 deg, the unrolled sheet at 2
    and 318 deg; measured 2026-12-18: 58 and 320 deg)."""
    _, sol, cn, _ = default_descent
    m = bvi_content(sol.azimuth_rad, cn)
    assert 30.0 <= m["peak_psi_advancing_deg"] <= 90.0, m
    assert 270.0 <= m["peak_psi_retreating_deg"] <= 330.0, m


def test_bvi_energy_not_above_45_per_rev(default_descent):
    """< 15 % of the >= 7/rev energy lies above 45/rev (HART II: ~6 %; the point-sampled model: 71 %;
    measured 2026-12-18: 7.4 %; without the roll-up 9.2 %)."""
    _, sol, cn, _ = default_descent
    m = bvi_content(sol.azimuth_rad, cn)
    assert m["share_above_45"] < 0.15, m


def test_bvi_loads_not_sampling_noise(default_descent):
    """Smooth events, not step-to-step noise: the >= 7/rev increments change sign at < 40 % of the steps
    on the active sides (0-90, 250-360 deg). Measured 2026-12-18: 31 %; the unrolled sheet 40.4 %, the
    point-sampled model 73 %."""
    _, sol, cn, _ = default_descent
    m = bvi_content(sol.azimuth_rad, cn)
    assert m["sign_change_fraction"] < 0.40, m


def test_mean_cn_m2_of_the_order_of_009(default_descent):
    """Issue: mean Cn M^2 at 0.87 R 'of the order of 0.09'; taken as within 30 % (as the coarse test)."""
    _, _, cn, _ = default_descent
    assert cn.mean() == pytest.approx(0.09, rel=0.3)


def test_noise_maximum_advancing_outboard_and_a_retreating_lobe(default_descent):
    """BVISPL on the plane 2.3 m below the hub: the maximum on the advancing side outboard (y > 1.2 m; the
    measurement of this class: ~113.5 dB near y 1.8 m) and a retreating-side lobe (y < 0, x > 0) within 10 dB
    of it. Measured 2026-12-18: 125.4 dB at (-0.5, 1.35) m, retreating 120.7 dB at (0.5, -0.45) m; the
    unrolled sheet 118.9 dB at (1.0, 1.35) m, retreating 115.6 dB at (1.5, -0.9) m; the point-sampled model:
    120.2 dB at (0.5, 0.45) m, inside the disc. The levels lie 5-12 dB above the measurement's."""
    import sys
    sys.path.insert(0, str(ROOT))
    from validation.hhc_sweep import maxima, plane_map
    case, sol, _, _ = default_descent
    m = maxima(plane_map(case, sol.surface))
    assert m["plane"]["y_m"] > 1.2, m
    assert m["retreating"]["x_m"] > 0.0 and m["retreating"]["bvispl_db"] > m["plane"]["bvispl_db"] - 10.0, m
