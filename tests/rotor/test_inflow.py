"""Uniform (momentum) and Drees inflow."""
import numpy as np
import pytest

from bvi_rotor_sim.case import load_case
from bvi_rotor_sim.inflow import DreesInflow, UniformInflow, make_inflow, momentum_area_m2


def test_hover_uniform_inflow_is_momentum_value():
    c = load_case().replace(flight={"advance_ratio": 0.0, "shaft_tilt_deg": 0.0})
    v = UniformInflow(c, thrust_n=3300.0).induced_velocity_m_s()
    assert v.shape == (c.discretisation.n_azimuth, c.discretisation.n_radial, 3)
    assert np.allclose(v[..., 2], -np.sqrt(3300.0 / (2 * c.air.density_kg_m3 * momentum_area_m2(c))), rtol=1e-12)
    assert np.all(v[..., :2] == 0)


def test_forward_flight_glauert_momentum_balance():
    c = load_case()
    inflow = UniformInflow(c, thrust_n=3300.0)
    v = inflow.mean_induced_m_s
    vinf = c.freestream_velocity_m_s
    thrust = 2 * c.air.density_kg_m3 * momentum_area_m2(c) * v * np.hypot(vinf[0], v - vinf[2])
    assert thrust == pytest.approx(3300.0, rel=1e-10)


def test_drees_coefficients_and_mean():
    c = load_case()
    d = DreesInflow(c, thrust_n=3300.0)
    kx, ky = d.coefficients()
    mu = c.flight.advance_ratio
    # Drees (Leishman, Principles of Helicopter Aerodynamics, Sec. 10.3): kx = 4/3 (1 - cos chi - 1.8 mu^2)
    # / sin chi, ky = -2 mu, chi = atan(mu / lambda) with lambda the net inflow through the disk from
    # Glauert's momentum theory, solved here on its own: T = 2 rho A v sqrt(V_x^2 + (v - V_z)^2).
    from scipy.optimize import brentq
    vinf, area = c.freestream_velocity_m_s, momentum_area_m2(c)
    v = brentq(lambda v: 2 * c.air.density_kg_m3 * area * v * np.hypot(vinf[0], v - vinf[2]) - 3300.0, 1e-6, 100.0,
               xtol=1e-14)
    lam = (v - vinf[2]) / c.tip_speed_m_s
    chi = np.arctan2(mu, lam)
    assert ky == pytest.approx(-2 * mu, rel=1e-12)
    assert kx == pytest.approx(4.0 / 3.0 * (1 - np.cos(chi) - 1.8 * mu ** 2) / np.sin(chi), rel=1e-9)
    assert 1.2 < kx < 4.0 / 3.0  # 1.263: in this descent the wake is skewed nearly edgewise (chi near 90 deg)
    vz = d.induced_velocity_m_s()[..., 2]
    assert vz.mean(0) == pytest.approx(np.full(c.discretisation.n_radial, -d.mean_induced_m_s), rel=1e-12)
    # larger inflow at the rear of the disk (psi = 0 points aft)
    assert -vz[0, -1] > -vz[c.discretisation.n_azimuth // 2, -1]


def test_unknown_inflow_name_is_refused():
    with pytest.raises(ValueError, match="allowed"):
        make_inflow("vortex", load_case())
