"""Greenberg quasi-steady loads against the thin-airfoil / Theodorsen (C(k) = 1) limits."""
import numpy as np
import pytest

from bvi_rotor_sim.airfoil import Airfoil, naca23012
from bvi_rotor_sim.sectional_aero import section_loads

RHO, C0, CHORD = 1.2055, 341.7, 0.121
FLAT = Airfoil("flat plate", 2 * np.pi, 0.0, 0.0, 0.0)


def theodorsen_qs(u, h_d, h_dd, al, al_d, al_dd, a):
    """Theodorsen (NACA 496) lift (up) and moment about the axis at a semichords, C(k) = 1, h down."""
    b = CHORD / 2
    q = u * al + h_d + b * (0.5 - a) * al_d
    lift = np.pi * RHO * b * b * (h_dd + u * al_d - b * a * al_dd) + 2 * np.pi * RHO * u * b * q
    mom = (-np.pi * RHO * b * b * (b * (0.5 - a) * u * al_d + b * b * (0.125 + a * a) * al_dd - a * b * h_dd)
           + 2 * np.pi * RHO * u * b * b * (a + 0.5) * q)
    return lift, mom


def loads(u, h_d=0.0, h_dd=0.0, al=0.0, al_d=0.0, al_dd=0.0, ea=0.25, airfoil=FLAT, c0=1e12):
    # in Theodorsen's linear variables the normal relative air velocity is v_n = U alpha + dh/dt
    return section_loads(np.array(u), np.array(u * al + h_d), np.array(u * al_d + h_dd), np.array(al_d),
                         np.array(al_dd), chord_m=CHORD, ea_chord=ea, airfoil=airfoil, density_kg_m3=RHO,
                         speed_of_sound_m_s=c0)


@pytest.mark.parametrize("ea", [0.25, 0.4])
@pytest.mark.parametrize("case", [
    dict(al_d=3.0), dict(h_d=0.7), dict(h_dd=40.0), dict(al_dd=500.0), dict(al=1e-3, al_d=2.0, h_d=-0.3)])
def test_greenberg_matches_theodorsen_quasi_steady(case, ea):
    u = 150.0
    got = loads(u, ea=ea, **case)
    a = 2 * ea - 1
    lift, mom = theodorsen_qs(u, case.get("h_d", 0.0), case.get("h_dd", 0.0), case.get("al", 0.0),
                              case.get("al_d", 0.0), case.get("al_dd", 0.0), a)
    assert float(got.lift_n_m) == pytest.approx(lift, rel=1e-12, abs=1e-12)
    assert float(got.moment_ea_nm_m) == pytest.approx(mom, rel=1e-12, abs=1e-12)


def test_steady_lift_slope_with_prandtl_glauert():
    u, al = 200.0, 1e-3
    got = loads(u, al=al, c0=C0)
    mach = np.hypot(u, u * al) / C0
    cl = float(got.lift_n_m) / (0.5 * RHO * u * u * CHORD)
    assert cl == pytest.approx(2 * np.pi * al / np.sqrt(1 - mach ** 2), rel=1e-12)


def test_steady_quarter_chord_moment_is_cm0_and_zero_lift_angle():
    af = naca23012()
    u = 100.0
    got = loads(u, al=af.zero_lift_angle_rad, airfoil=af.__class__(af.name, af.lift_slope_per_rad,
                                                                          af.zero_lift_angle_rad, af.cm0, 0.0))
    assert float(got.lift_n_m) == pytest.approx(0.0, abs=1e-9 * RHO * u * u * CHORD)
    assert float(got.cm) == pytest.approx(af.cm0, rel=1e-9)
    # Cm about c/4 independent of the elastic axis position in steady flow
    g2 = loads(u, al=0.05, ea=0.4, airfoil=af)
    assert float(g2.cm) == pytest.approx(af.cm0 / np.sqrt(1 - (float(g2.mach)) ** 2), rel=1e-9)


def test_cn_m2_is_normal_force_over_rho_c_a2():
    got = loads(180.0, al=0.04, c0=C0, airfoil=naca23012())
    assert float(got.cn_m2) == pytest.approx(float(got.normal_n_m) / (0.5 * RHO * CHORD * C0 ** 2), rel=1e-12)
