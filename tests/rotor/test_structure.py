"""Blade structural dynamics: shape functions, rotating beam frequencies, Table 1."""
import numpy as np
import pytest

from bvi_rotor_sim.case import load_case
from bvi_rotor_sim.structure import bending_shapes, first_frequencies_hz, gauss_with_cumulative, natural_modes

# Uniform rotating cantilever, flap, no hub offset: Wright et al. (1982), Banerjee (2000).
WRIGHT = {0: (3.5160, 22.0345), 6: (7.3604, 26.8091), 12: (13.1702, 37.6031)}


def _uniform_beam():
    return load_case().replace(
        rotor={"radius_m": 1.0, "clamp_radius_m": 0.0, "root_cutout_m": 0.2, "twist_deg": 0.0, "precone_deg": 0.0}, actuators={"radius_m": (0.5, 0.9)}, section={"mass_kg_m": 1.0, "flap_stiffness_n_m2": 1.0, "lag_stiffness_n_m2": 1e3, "torsion_stiffness_n_m2": 1e3, "torsional_inertia_kg_m": 1e-3}, structure={"n_flap_modes": 6, "n_lag_modes": 2, "n_torsion_modes": 2})


@pytest.mark.parametrize("lam", sorted(WRIGHT))
def test_rotating_uniform_cantilever_flap_frequencies(lam):
    # omega_bar = omega sqrt(m L^4 / EI), rotation parameter Omega sqrt(m L^4 / EI): m = L = EI = 1
    modes = [m for m in natural_modes(_uniform_beam(), omega_rad_s=max(lam, 1e-9)) if m.name.startswith("flap")]
    got = [2 * np.pi * m.frequency_hz for m in modes[:2]]
    assert got == pytest.approx(WRIGHT[lam], rel=5e-3)


def test_default_blade_matches_table1():
    f = first_frequencies_hz(load_case())
    assert f["lag 1"] == pytest.approx(13.54, rel=0.02)
    assert f["flap 1"] == pytest.approx(20.80, rel=0.02)
    assert f["torsion 1"] == pytest.approx(89.15, rel=0.02)


def test_bending_shapes_meet_cantilever_conditions():
    w0, w1, w2 = bending_shapes(np.array([0.0, 1.0]), 1.0, 6)
    assert np.allclose(w0[:, 0], 0, atol=1e-10) and np.allclose(w1[:, 0], 0, atol=1e-10)
    assert np.allclose(w2[:, 1], 0, atol=1e-7 * np.abs(w2).max())  # zero moment at the tip


def test_cumulative_quadrature_exact_on_polynomials():
    x, w, cum = gauss_with_cumulative(12, 2.0)
    f = 3 * x ** 5 - x ** 2 + 1
    assert np.allclose(cum @ f, 0.5 * x ** 6 - x ** 3 / 3 + x, rtol=1e-12)
    assert w @ f == pytest.approx(0.5 * 64 - 8 / 3 + 2, rel=1e-13)


def test_uniform_rotating_lag_frequency_is_flap_minus_centrifugal_softening():
    # equal EI in both planes: the in-plane equation differs only by -m Omega^2 v, so w_lag^2 = w_flap^2 - Omega^2
    lam = 6.0
    beam = _uniform_beam().replace(section={"lag_stiffness_n_m2": 1.0}, structure={"n_lag_modes": 6})
    modes = natural_modes(beam, omega_rad_s=lam)
    flap = [2 * np.pi * m.frequency_hz for m in modes if m.name.startswith("flap")]
    lag = [2 * np.pi * m.frequency_hz for m in modes if m.name.startswith("lag")]
    assert lag[0] == pytest.approx(np.sqrt(flap[0] ** 2 - lam ** 2), rel=1e-8)
    assert lag[0] == pytest.approx(np.sqrt(7.3604 ** 2 - 36.0), rel=5e-3)


def test_uniform_rotating_torsion_frequency_includes_propeller_moment():
    # sin(pi x / 2L) is exact for a uniform fixed-free shaft: w^2 = (GJ / I)(pi / 2L)^2 + Omega^2 (zero pitch)
    c = load_case().replace(rotor={"twist_deg": 0.0, "precone_deg": 0.0})
    f = first_frequencies_hz(c)["torsion 1"] * 2 * np.pi
    length = c.rotor.radius_m - c.rotor.clamp_radius_m
    expect = np.sqrt(c.section.torsion_stiffness_n_m2 / c.section.torsional_inertia_kg_m * (np.pi / (2 * length)) ** 2
                     + c.rotor.omega_rad_s ** 2)
    assert f == pytest.approx(expect, rel=1e-6)
