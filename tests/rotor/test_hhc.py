"""Higher-harmonic root pitch (HHC) input: theta_HHC = A cos(n psi - phase) added to the trim controls.

Verified against its closed form (the pitch and its rates at the sections), as a case-file input with
range checks, and through the solver: with the pitch schedule frozen (no trim), the blade's rigid pitch
carries exactly the HHC harmonic and the solution differs from the baseline at that harmonic.
"""
import numpy as np
import pytest

from bvi_rotor_sim.aeroelastic import AeroelasticBlade
from bvi_rotor_sim.case import COARSE_CASE, CaseError, case_from_dict, load_case


@pytest.fixture(scope="module")
def case():
    return load_case(COARSE_CASE)


def test_hhc_pitch_is_the_closed_form_and_off_by_default(case):
    assert case.hhc.amplitude_deg == 0.0  # the shipped cases: the uncontrolled baseline
    base = AeroelasticBlade(case, "torsion_only")
    hhc = AeroelasticBlade(case.replace(hhc={"harmonic": 3, "amplitude_deg": 0.8, "phase_deg": 300.0}), "torsion_only")
    controls = np.deg2rad([6.0, 1.0, -2.0])
    psi = base.psi
    th0 = base.pitch(controls, psi, "a")
    th1 = hhc.pitch(controls, psi, "a")
    a, n, phi, om = np.deg2rad(0.8), 3, np.deg2rad(300.0), case.rotor.omega_rad_s
    arg = n * psi[:, None] - phi
    np.testing.assert_allclose(th1[0] - th0[0], np.broadcast_to(a * np.cos(arg), th0[0].shape), atol=1e-15)
    np.testing.assert_allclose(th1[1] - th0[1], np.broadcast_to(-a * n * om * np.sin(arg), th0[0].shape),
                               rtol=0, atol=1e-12 * a * n * om)
    np.testing.assert_allclose(th1[2] - th0[2], np.broadcast_to(-a * (n * om) ** 2 * np.cos(arg), th0[0].shape),
                               rtol=0, atol=1e-12 * a * (n * om) ** 2)
    # the rates are the time derivatives of the pitch (spectral derivative on the periodic grid)
    np.testing.assert_allclose(base.d1 @ (th1[0] - th0[0]), th1[1] - th0[1], atol=1e-9 * a * n * om)


def test_hhc_is_a_case_file_input_with_ranges(case):
    import yaml
    data = yaml.safe_load(COARSE_CASE.read_text())
    data["hhc"] = {"harmonic": 3, "amplitude_deg": 0.8, "phase_deg": 180.0}
    c = case_from_dict(data, "hhc.yaml")
    assert (c.hhc.harmonic, c.hhc.amplitude_deg, c.hhc.phase_deg) == (3, 0.8, 180.0)
    data["hhc"]["amplitude_deg"] = 9.0
    with pytest.raises(CaseError, match=r"hhc.yaml: key 'hhc.amplitude_deg' = 9.0: out of the allowed range"):
        case_from_dict(data, "hhc.yaml")


def test_solution_carries_the_hhc_harmonic(case):
    """Untrimmed (the same collective and cyclic) with uniform inflow: at 0.75 R the 3/rev change of the
    section pitch is the HHC input plus the elastic torsion it excites (the root pitch acceleration drives
    the first torsion mode at 5.1/rev: a real, in-phase amplification, here about 1.5x), and the 3/rev
    change of Cn M^2 is the quasi-steady thin-airfoil lift of that pitch, 2 pi dtheta M^2 / sqrt(1 - M^2)
    at the station's mean Mach number, within 20 % (the rest: pitch-rate terms, the 1/rev Mach variation).
    The 1/rev variation of M^2 at 0.75 R, (1 + mu / 0.75 sin psi)^2 with mu = 0.15, modulates the 3/rev
    into 2/rev and 4/rev sidebands of about mu / 0.75 = 0.2 of it each: between 0.1 and 0.35."""
    from bvi_rotor_sim.inflow import UniformInflow
    from bvi_rotor_sim.postprocess import at_radius
    from bvi_rotor_sim.solver import solve_rotor
    fixed = case.replace(trim={"enabled": False})
    hhc = fixed.replace(hhc={"amplitude_deg": 0.8, "phase_deg": 300.0})
    cn, tors = [], []
    for c in (fixed, hhc):
        s = solve_rotor(c, "torsion_only", inflow=UniformInflow(c))
        assert s.converged, s.message
        cn.append(at_radius(s.cn_m2, s.radius_m, 0.75 * c.rotor.radius_m))
        tors.append(at_radius(s.torsion_rad, s.radius_m, 0.75 * c.rotor.radius_m))
    n = cn[0].size
    d_cn = np.fft.rfft(cn[1] - cn[0]) * 2 / n
    d_pitch = np.deg2rad(0.8) * np.exp(-1j * np.deg2rad(300.0)) + np.fft.rfft(tors[1] - tors[0])[3] * 2 / n
    assert 1.1 * np.deg2rad(0.8) < abs(d_pitch) < 2.0 * np.deg2rad(0.8)  # the torsion amplifies, in phase
    mach = case.tip_mach * 0.75
    expect = 2 * np.pi * d_pitch * mach ** 2 / np.sqrt(1 - mach ** 2)
    assert abs(d_cn[3] - expect) < 0.2 * abs(expect), (d_cn[3], expect)
    for side in (2, 4):
        assert 0.1 * abs(d_cn[3]) < abs(d_cn[side]) < 0.35 * abs(d_cn[3]), (side, abs(d_cn[side]), abs(d_cn[3]))
