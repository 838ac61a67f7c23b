"""Hover free wake at the default collective (coarse preset, 1 spiral; slow, ~1 min).

The one free spiral is closed by 8 prescribed copies of itself (BemSettings.far_wake_closure_spirals):
the hover wake stays under the disc, and a wake truncated after one revolution lacks a third of the
induced velocity. Choices here (measured, coarse): the wake velocity at blade points uses a 0.5 c
Rankine core for wake older than 45 deg (BemSettings.blade_core_chords, blade_core_min_age_deg): the
previous blade's tip vortex passes ~2 cm under the next blade (Landgrebe: ~2.4 cm at this thrust) as a
chain of 1.4 c straight segments, and with the physical 0.1 c core its upwash on the tip strips gives
kappa 1.06; a 0.5 c core on every age also damps the blade's own tip legs (kappa 1.08). Wake relaxation
0.3, TE jumps under-relaxed (0.5, 3 sweeps): the forward-flight default of 1 sweep without
under-relaxation does not settle in hover (d_wake 0.13 -> 0.11 in 12 iterations, measured).
"""
import dataclasses
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def hover():
    from bvi_rotor_sim.bem.free_wake import FreeWakeInflow
    from bvi_rotor_sim.bem.rigid import rigid_kinematics
    from bvi_rotor_sim.bem.settings import BemRotor, BemSettings
    from bvi_rotor_sim.case import load_case

    case = load_case(ROOT / "src/bvi_rotor_sim/config/hart2_coarse.yaml")
    rotor = dataclasses.replace(BemRotor.from_case(case), freestream_velocity_m_s=(0.0, 0.0, 0.0))
    st = BemSettings.coarse(blade_core_chords=0.5, blade_core_min_age_deg=45.0, wake_relaxation=0.3,
                            max_iterations=20, bem_sweeps=3, circulation_relaxation=0.5, far_wake_closure_spirals=8)
    kin = rigid_kinematics(rotor, st.n_azimuth, collective_rad=case.initial_controls_rad[0],
                           twist_rad=np.radians(case.twist_deg), precone_rad=case.precone_rad,
                           thrust_n=case.thrust_target_n)
    fw = FreeWakeInflow(rotor, st)
    fw.update(kin)
    return fw, rotor, st, case


@pytest.mark.slow
def test_hover_iteration_converges(hover):
    """The wake and the TE jumps reach the free wake's own tolerance (measured: 11 iterations; before
    the far-wake closure kept its radius, d_mu grew from iteration 9 on and the iteration diverged)."""
    fw, _, st, _ = hover
    dw = np.array([h["d_wake"] for h in fw.history])
    dm = np.array([h["d_mu"] for h in fw.history])
    assert np.all(np.isfinite(fw.wake.markers)) and np.all(np.isfinite(fw.wake.mu))
    assert fw.converged and len(fw.history) < st.max_iterations
    assert max(dw[-1], dm[-1]) < st.tolerance and dw[-1] < 0.1 * dw[0]


def _landgrebe_tip_path(age_rad, thrust_coefficient, solidity, twist_deg, n_blades):
    """Landgrebe's generalised hover wake (Leishman, Principles of Helicopter Aerodynamics, Sec. 10.4):
    r/R = A + (1 - A) exp(-lambda psi_w), z/R = k1 psi_w up to the first blade passage, then k2."""
    a, lam = 0.78, 0.145 + 27.0 * thrust_coefficient
    k1 = -0.25 * (thrust_coefficient / solidity + 0.001 * twist_deg)
    k2 = -(1.41 + 0.0141 * twist_deg) * np.sqrt(thrust_coefficient / 2.0)
    psi_b = 2 * np.pi / n_blades
    r = a + (1 - a) * np.exp(-lam * age_rad)
    z = np.where(age_rad <= psi_b, k1 * age_rad, k1 * psi_b + k2 * (age_rad - psi_b))
    return r, z


@pytest.mark.slow
def test_wake_contracts_and_descends_as_landgrebe(hover):
    """Tip path against Landgrebe's wake at the computed C_T (measured: r/R 0.945, 0.893, 0.815 against
    0.934, 0.888, 0.833 at ages 90, 180, 360 deg; descent below the tip 0.010 R, 0.054 R, 0.222 R
    against 0.012 R, 0.091 R, 0.248 R). Tolerances: 0.03 R on the radius, 0.05 R on the descent."""
    fw, rotor, st, case = hover
    n = st.n_azimuth
    tip = fw.tip_vortex_path_m(0)
    ages = np.array([n // 4, n // 2, n])
    age_rad = 2 * np.pi * ages / n
    area = np.pi * rotor.radius_m ** 2
    ct = fw.lifting_line_loads()["thrust_n"] / (rotor.density_kg_m3 * area * (rotor.omega_rad_s * rotor.radius_m) ** 2)
    sigma = rotor.n_blades * rotor.chord_m / (np.pi * rotor.radius_m)
    r_ref, z_ref = _landgrebe_tip_path(age_rad, ct, sigma, case.twist_deg, rotor.n_blades)
    r_over_r = np.hypot(tip[ages, 0], tip[ages, 1]) / rotor.radius_m
    z_over_r = (tip[ages, 2] - tip[0, 2]) / rotor.radius_m
    assert np.all(np.abs(r_over_r - r_ref) < 0.03), (r_over_r, r_ref)
    assert np.all(np.abs(z_over_r - z_ref) < 0.05) and np.all(np.diff(z_over_r) < 0), (z_over_r, z_ref)


@pytest.mark.slow
def test_induced_power_factor_vs_momentum(hover):
    """Issue: P_i = kappa T^1.5 / sqrt(2 rho A) with kappa in 1.10-1.20 (Leishman, Ch. 3); measured 1.147
    at T = 2149 N (C_T = 0.0030; simple blade-element momentum theory with kappa 1.15 gives ~2160 N)."""
    fw, rotor, _, _ = hover
    ll = fw.lifting_line_loads()
    area = np.pi * rotor.radius_m ** 2
    ideal = ll["thrust_n"] ** 1.5 / np.sqrt(2 * rotor.density_kg_m3 * area)
    assert ll["thrust_n"] > 0
    assert 1.10 <= ll["induced_power_w"] / ideal <= 1.20
