"""Hover free wake at the paper's blade grid (hart2_default.yaml: 15 + 15 chordwise, 18 spanwise, 180
steps), 1 free spiral + 8 closure spirals (bem/hover.py). Kept apart from the unit tests (not in CI):
about 12 min on the 2-core machine.

Choice: the wake's self-convection core is 2.5 x the tip marker spacing (0.17 m, the coarse test's
absolute value): with 1 x (0.07 m at 180 steps) the TE jumps grow from iteration 7 on and the iteration
diverges (measured d_mu 0.036, 0.041, 0.057, 0.098, 0.235 at iterations 6-10); on the coarse blade
grid with 180 steps the same 2.5 x converges in 11 iterations.
Measured (2026-12-14, 722 s): converged in 11 iterations, kappa 1.131 at T = 2272 N; tip r/R 0.945,
0.892, 0.816 against Landgrebe's 0.933, 0.887, 0.832 at 90, 180, 360 deg; descent 0.010, 0.053,
0.226 R against 0.013, 0.094, 0.255 R.

    python3 bvi.py test validation
"""
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def hover_default():
    from bvi_rotor_sim.bem.free_wake import settings_from_case
    from bvi_rotor_sim.bem.hover import HOVER_SETTINGS, induced_power_factor, solve_hover
    from bvi_rotor_sim.case import load_case

    case = load_case(ROOT / "src/bvi_rotor_sim/config/hart2_default.yaml")
    st = settings_from_case(case, **HOVER_SETTINGS, sheet_core_factor=2.5, max_iterations=16)
    fw = solve_hover(case, st, progress=lambda h: print(f"hover iteration {h['iteration']}: d_mu {h['d_mu']:.4f} "
                                                        f"d_wake {h['d_wake']:.4f}", flush=True))
    return fw, st, case, induced_power_factor(fw)


def test_hover_converges(hover_default):
    fw, st, _, _ = hover_default
    assert fw.converged, [(round(h["d_mu"], 4), round(h["d_wake"], 4)) for h in fw.history]


def test_induced_power_factor_vs_momentum(hover_default):
    """Issue: kappa in 1.10-1.20 (Leishman, Ch. 3)."""
    kappa, thrust_n = hover_default[3]
    print(f"kappa {kappa:.3f} at T = {thrust_n:.0f} N")
    assert 1.10 <= kappa <= 1.20


def test_wake_contracts_and_descends_as_landgrebe(hover_default):
    """Tolerances as the coarse test: 0.03 R on the radius, 0.05 R on the descent at 90, 180, 360 deg."""
    from bvi_rotor_sim.bem.hover import tip_path_against_landgrebe
    fw, _, case, (_, thrust_n) = hover_default
    (r, z), (r_ref, z_ref) = tip_path_against_landgrebe(fw, thrust_n, case.rotor.twist_deg)
    print("r/R", np.round(r, 3), "Landgrebe", np.round(r_ref, 3))
    print("z/R", np.round(z, 3), "Landgrebe", np.round(z_ref, 3))
    assert np.all(np.abs(r - r_ref) < 0.03)
    assert np.all(np.abs(z - z_ref) < 0.05) and np.all(np.diff(z) < 0)
