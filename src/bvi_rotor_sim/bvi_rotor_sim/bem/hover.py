"""Hover free wake of the rigid rotor at the case's collective, and its references: momentum theory
(induced-power factor) and Landgrebe's generalised wake (tip-vortex path).

Settings for hover (HOVER_SETTINGS, measured on the coarse grid, tests/bem/test_hover.py):
- one free spiral closed by 8 translated copies (far_wake_closure_spirals): the hover wake stays
  under the disc; with two free spirals the older one goes unstable (d_mu 0.008 at iteration 7, then
  0.10, 0.58, 1.2), as the far hover wake does in relaxation schemes (Bhagwat & Leishman, J. AHS
  45(3), 2000);
- 0.5 c core at blade points on wake older than 45 deg: the previous blade's vortex passes ~2 cm
  under the next blade (Landgrebe: 2.4 cm at this thrust) as a chain of straight segments; with the
  physical 0.1 c core its upwash on the tip strips gives kappa 1.06, a 0.5 c core on every age also
  damps the blade's own tip legs (kappa 1.08);
- wake relaxation 0.3, TE jumps under-relaxed (0.5, 3 sweeps): the forward-flight 1 sweep without
  under-relaxation does not settle (d_wake 0.13 -> 0.11 in 12 iterations).
"""
import dataclasses

import numpy as np

from .free_wake import FreeWakeInflow
from .rigid import rigid_kinematics
from .settings import BemRotor

HOVER_SETTINGS = dict(n_spirals=1, far_wake_closure_spirals=8, blade_core_chords=0.5, blade_core_min_age_deg=45.0,
                      wake_relaxation=0.3, bem_sweeps=3, circulation_relaxation=0.5)


def solve_hover(case, settings, progress=None) -> FreeWakeInflow:
    """Free wake of the rigid rotor of `case` in hover (no freestream) at its initial collective."""
    rotor = dataclasses.replace(BemRotor.from_case(case), freestream_velocity_m_s=(0.0, 0.0, 0.0))
    kin = rigid_kinematics(rotor, settings.n_azimuth, collective_rad=case.initial_controls_rad[0],
                           twist_rad=np.radians(case.rotor.twist_deg), precone_rad=case.precone_rad,
                           thrust_n=case.trim.thrust_n)
    fw = FreeWakeInflow(rotor, settings, progress=progress)
    fw.update(kin)
    return fw


def thrust_coefficient(thrust_n, rotor: BemRotor):
    return thrust_n / (rotor.density_kg_m3 * np.pi * rotor.radius_m ** 2 * (rotor.omega_rad_s * rotor.radius_m) ** 2)


def induced_power_factor(fw: FreeWakeInflow):
    """(kappa, thrust_n): P_i = kappa T^1.5 / sqrt(2 rho A) (Leishman, Principles of Helicopter
    Aerodynamics, Ch. 3), P_i and T from the lifting-line loads."""
    rotor = fw.rotor
    ll = fw.lifting_line_loads()
    ideal = max(ll["thrust_n"], 0.0) ** 1.5 / np.sqrt(2 * rotor.density_kg_m3 * np.pi * rotor.radius_m ** 2)
    return ll["induced_power_w"] / max(ideal, 1e-12), ll["thrust_n"]


def landgrebe_tip_path(age_rad, thrust_coefficient, solidity, twist_deg, n_blades):
    """Landgrebe's generalised hover wake (Leishman, Sec. 10.4): r/R = A + (1 - A) exp(-lambda psi_w),
    z/R = k1 psi_w up to the first blade passage (2 pi / N_b), k2 beyond; (r/R, z/R below the tip)."""
    a, lam = 0.78, 0.145 + 27.0 * thrust_coefficient
    k1 = -0.25 * (thrust_coefficient / solidity + 0.001 * twist_deg)
    k2 = -(1.41 + 0.0141 * twist_deg) * np.sqrt(thrust_coefficient / 2.0)
    psi_b = 2 * np.pi / n_blades
    age_rad = np.asarray(age_rad, float)
    r = a + (1 - a) * np.exp(-lam * age_rad)
    z = np.where(age_rad <= psi_b, k1 * age_rad, k1 * psi_b + k2 * (age_rad - psi_b))
    return r, z


def tip_path_against_landgrebe(fw: FreeWakeInflow, thrust_n, twist_deg, age_deg=(90.0, 180.0, 360.0)):
    """(r/R, z/R) of blade 1's tip markers at step 0 and Landgrebe's at the same ages and at the C_T
    of thrust_n (the computed thrust, from induced_power_factor)."""
    rotor, n = fw.rotor, fw.settings.n_azimuth
    ages = np.rint(np.asarray(age_deg) / 360.0 * n).astype(int)
    tip = fw.tip_vortex_path_m(0)
    ct = thrust_coefficient(thrust_n, rotor)
    sigma = rotor.n_blades * rotor.chord_m / (np.pi * rotor.radius_m)
    ref = landgrebe_tip_path(2 * np.pi * ages / n, ct, sigma, twist_deg, rotor.n_blades)
    own = (np.hypot(tip[ages, 0], tip[ages, 1]) / rotor.radius_m, (tip[ages, 2] - tip[0, 2]) / rotor.radius_m)
    return own, ref
