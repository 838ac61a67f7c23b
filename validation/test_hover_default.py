"""Hover free wake at the default collective at the paper's resolution (hart2_default.yaml BEM grid:
15 + 15 chordwise, 18 spanwise tip-refined, 180 steps, 2 free spirals closed by 8 prescribed copies).
Kept apart from the unit tests (not in CI, ~10 min on the 2-core machine); the coarse twin is
tests/bem/test_hover.py. The hover iteration settings are the coarse test's (wake relaxation 0.3,
3 sweeps, TE jumps under-relaxed 0.5), with the physical 0.1 c core at the blade points.

    python3 bvi.py test validation
"""
import dataclasses
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def hover_default():
    from bvi_rotor_sim.bem.free_wake import FreeWakeInflow, settings_from_case
    from bvi_rotor_sim.bem.rigid import rigid_kinematics
    from bvi_rotor_sim.bem.settings import BemRotor
    from bvi_rotor_sim.case import load_case

    case = load_case(ROOT / "src/bvi_rotor_sim/config/hart2_default.yaml")
    rotor = dataclasses.replace(BemRotor.from_case(case), freestream_velocity_m_s=(0.0, 0.0, 0.0))
    st = settings_from_case(case, wake_relaxation=0.3, max_iterations=16, bem_sweeps=3, circulation_relaxation=0.5,
                            far_wake_closure_spirals=8)
    kin = rigid_kinematics(rotor, st.n_azimuth, collective_rad=case.initial_controls_rad[0],
                           twist_rad=np.radians(case.twist_deg), precone_rad=case.precone_rad,
                           thrust_n=case.thrust_target_n)
    fw = FreeWakeInflow(rotor, st, progress=lambda h: print(h, flush=True))
    fw.update(kin)
    return fw, rotor, st


def test_hover_iteration_settles(hover_default):
    fw, _, _ = hover_default
    dw = np.array([h["d_wake"] for h in fw.history])
    assert np.all(np.isfinite(fw.wake.markers)) and np.all(np.isfinite(fw.wake.mu))
    assert dw[-1] < 0.3 * dw[0] and dw[-1] < 0.03


def test_wake_contracts_and_descends(hover_default):
    fw, rotor, st = hover_default
    n = st.n_azimuth
    tip = fw.tip_vortex_path_m(0)
    assert np.hypot(tip[n // 2, 0], tip[n // 2, 1]) / rotor.radius_m < 0.98  # contraction (Landgrebe ~0.92 R)
    assert tip[n, 2] < tip[0, 2] - 0.02  # below the trailing edge after one revolution (m)


def test_induced_power_factor_vs_momentum(hover_default):
    """Issue: P_i = kappa T^1.5 / sqrt(2 rho A), kappa in 1.10-1.20 (Leishman, Ch. 3), A = pi R^2."""
    fw, rotor, _ = hover_default
    ll = fw.lifting_line_loads()
    ideal = ll["thrust_n"] ** 1.5 / np.sqrt(2 * rotor.density_kg_m3 * np.pi * rotor.radius_m ** 2)
    print(f"hover at the paper's resolution: thrust {ll['thrust_n']:.1f} N, induced power {ll['induced_power_w']:.1f} W, "
          f"kappa {ll['induced_power_w'] / ideal:.3f}")
    assert ll["thrust_n"] > 0
    assert 1.10 <= ll["induced_power_w"] / ideal <= 1.20
