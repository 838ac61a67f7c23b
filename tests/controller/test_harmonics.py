"""Hann-windowed control variables: layout, continuity at the window edges, extraction, spectrum."""
import numpy as np
import pytest
from bvi_rotor_sim.postprocess import high_pass_per_rev

from bvi_atr_controller.harmonics import (HarmonicsError, WindowSpec, basis, fit_window_harmonics, hann_window,
                                          twist_increment, window_spectrum)

SPEC = WindowSpec()
U = np.deg2rad([-0.229, 0.001, 0.024, 0.035, 0.144, -0.048, 0.042, -0.002])  # paper Table 2


def test_layout_is_table_2():
    assert SPEC.names() == ["phiI_4C", "phiI_4S", "phiII_4C", "phiII_4S", "phiI_5C", "phiI_5S", "phiII_5C", "phiII_5S"]
    assert SPEC.n_controls == 8


def test_increment_zero_outside_and_formula_inside():
    psi = np.deg2rad(np.arange(0.0, 360.0, 0.5))
    inc = twist_increment(U, psi, SPEC)
    out = (np.rad2deg(psi) < 260) | (np.rad2deg(psi) > 320)
    assert np.all(inc[out] == 0.0)
    x = (np.rad2deg(psi) - 260.0) / 60.0
    w = np.sin(np.pi * x) ** 2
    ref_i = w * (U[0] * np.cos(8 * np.pi * x) + U[1] * np.sin(8 * np.pi * x)
                 + U[4] * np.cos(10 * np.pi * x) + U[5] * np.sin(10 * np.pi * x))
    assert np.allclose(inc[~out, 0], ref_i[~out], atol=1e-15)


@pytest.mark.parametrize("edge_deg", [260.0, 320.0])
def test_increment_and_slope_continuous_at_edges(edge_deg):
    """Inside, at distance h from an edge: value = (pi h/W)^2 sum u_C + O(h^3), slope = +-2 pi^2 h/W^2 sum u_C + O(h^2),
    so both tend to the zero outside (C1); the second derivative jumps to 2 pi^2/W^2 sum u_C (Hann: C1 only)."""
    side = 1.0 if edge_deg == 260.0 else -1.0
    w = SPEC.width_rad
    sum_c = np.array([U[0] + U[4], U[2] + U[6]])  # cosine terms of phiI, phiII at x = 0 or 1
    for h in (1e-4, 1e-6):
        psi = [np.deg2rad(edge_deg) + side * h]
        v = twist_increment(U, psi, SPEC)[0]
        d = twist_increment(U, psi, SPEC, derivative=1)[0]
        assert np.allclose(v / h ** 2, (np.pi / w) ** 2 * sum_c, rtol=1e-2)
        assert np.allclose(d / h, side * 2 * np.pi ** 2 / w ** 2 * sum_c, rtol=1e-2)
    outside = [np.deg2rad(edge_deg) - side * 1e-9]
    assert np.all(twist_increment(U, outside, SPEC) == 0) and np.all(twist_increment(U, outside, SPEC, 1) == 0)
    d2 = twist_increment(U, [np.deg2rad(edge_deg) + side * 1e-9], SPEC, derivative=2)[0]
    assert np.allclose(d2, 2 * np.pi ** 2 / w ** 2 * sum_c, rtol=1e-6)


def test_analytic_derivatives_match_finite_differences():
    psi = np.deg2rad(np.linspace(262, 318, 57))
    h = 1e-6
    for der in (1, 2):
        b = basis(psi, SPEC, der)
        fd = (basis(psi + h, SPEC, der - 1) - basis(psi - h, SPEC, der - 1)) / (2 * h)
        assert np.allclose(b, fd, rtol=1e-6, atol=1e-5 * np.abs(b).max())


def test_extraction_inverts_increment_and_rejects_bad_input():
    psi = 2 * np.pi * np.arange(180) / 180
    inc = twist_increment(U, psi, SPEC)
    assert np.allclose(fit_window_harmonics(psi, inc, SPEC), U, atol=1e-14)
    with pytest.raises(HarmonicsError, match="8"):
        twist_increment(U[:7], psi, SPEC)
    with pytest.raises(HarmonicsError, match="NaN"):
        twist_increment(np.r_[U[:7], np.nan], psi, SPEC)


def test_window_across_zero_azimuth():
    spec = WindowSpec(start_deg=340.0, end_deg=20.0)
    psi = np.deg2rad([330.0, 350.0, 0.0, 10.0, 30.0])
    w = hann_window(psi, spec)
    assert np.allclose(w, [0.0, np.sin(np.pi * 0.25) ** 2, 1.0, np.sin(np.pi * 0.75) ** 2, 0.0])


def test_window_spectrum_finds_the_window_harmonic():
    """A 24/rev cosine inside a 60 deg Hann window: window-harmonic 4 dominates with amplitude 1/2."""
    psi = 2 * np.pi * np.arange(720) / 720
    sig = np.cos(24 * (psi - SPEC.start_rad)) + 0.3 * np.cos(2 * psi)
    hp = high_pass_per_rev(sig, 7)
    assert np.allclose(hp, np.cos(24 * (psi - SPEC.start_rad)), atol=1e-12)
    _, _, k, amp = window_spectrum(psi, hp, SPEC, 10)
    assert k[np.argmax(amp)] == 4
    assert amp[4] == pytest.approx(0.5, rel=1e-3)  # Hann coherent gain 1/2
    assert amp[3] == pytest.approx(0.25, rel=1e-3) and amp[6] < 1e-3


def test_cn_m2_window_spectrum_on_a_synthetic_bvi_pulse():
    """A 30/rev burst at 0.87 R inside the window, low harmonics elsewhere: the 5th window harmonic dominates."""
    from bvi_atr_controller.harmonics import cn_m2_window_spectrum
    psi = 2 * np.pi * np.arange(360) / 360
    r = np.linspace(0.44, 2.0, 12)
    burst = np.cos(30 * (psi - SPEC.start_rad))
    cn = 0.08 + 0.02 * np.cos(psi)[:, None] + np.outer(burst, r / 2.0) * 0.01
    out = cn_m2_window_spectrum(psi, r, cn, 0.87 * 2.0)
    assert out["harmonics"][np.argmax(out["amplitude"])] == 5
    assert out["amplitude"][5] == pytest.approx(0.5 * 0.01 * 0.87, rel=1e-3)
    assert out["psi_window_deg"][0] == pytest.approx(260.0) and out["psi_window_deg"][-1] == pytest.approx(320.0)
    with pytest.raises(HarmonicsError, match="outside the radial stations"):
        cn_m2_window_spectrum(psi, r, cn, 2.5)
