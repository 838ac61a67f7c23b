"""Inflow models: the wake-induced velocity that corrects the sectional downwash."""
import abc

import numpy as np

from .kinematics import BladeKinematics


class InflowModel(abc.ABC):
    """Wake-induced velocity at the blade sections over one periodic revolution."""

    @abc.abstractmethod
    def update(self, kinematics: BladeKinematics) -> float:
        """Recompute the induced field for the given blade motion; return its relative change."""

    @abc.abstractmethod
    def induced_velocity_m_s(self) -> np.ndarray:
        """(N_psi, N_r, 3) induced velocity at each section, hub axes."""

    def gust_velocity_m_s(self):
        """The part of induced_velocity_m_s() that reaches the sections as a gust (circulatory lift through
        the indicial response, case.aero.gust_model 'indicial'), or None: all of it is attached inflow."""
        return None


def momentum_area_m2(case):
    """Choice: the actuator disk is the thrust-carrying annulus from the root cutout to the tip
    (the cutout, 0.22 R by default, carries no load; Johnson, Helicopter Theory, effective disk area)."""
    return np.pi * (case.rotor.radius_m ** 2 - case.rotor.root_cutout_m ** 2)


def _momentum_induced_velocity(thrust_n, case):
    """Glauert momentum theory: v = T / (2 rho A sqrt(V_x^2 + (v - V_z)^2)), V_z the free-stream
    component up through the disk (shaft axes). Returns the mean induced velocity (down positive)."""
    from scipy.optimize import brentq

    vinf = case.freestream_velocity_m_s
    vx, vz = float(np.hypot(vinf[0], vinf[1])), float(vinf[2])
    t = abs(float(thrust_n))
    if t == 0.0:
        return 0.0
    k = 2.0 * case.air.density_kg_m3 * momentum_area_m2(case)

    def g(v):
        return k * v * np.sqrt(vx * vx + (v - vz) ** 2) - t

    hi = np.sqrt(t / k) + abs(vz) + 1.0
    while g(hi) < 0:
        hi *= 2.0
    return float(np.sign(thrust_n) * brentq(g, 0.0, hi, xtol=1e-13, rtol=1e-14))


class UniformInflow(InflowModel):
    """Uniform momentum-theory inflow along -z (shaft axis), from the current rotor thrust."""

    def __init__(self, case, thrust_n=None):
        from .geometry import aero_stations, azimuth_grid

        self.case = case
        self.psi_rad = azimuth_grid(case)
        self.r_m = aero_stations(case)[0]
        self.mean_induced_m_s = _momentum_induced_velocity(
            case.trim.thrust_n if thrust_n is None else thrust_n, case)
        self._last = None  # (induced velocity used, momentum value it produced)

    def _distribution(self):
        return np.ones((self.psi_rad.size, self.r_m.size))

    def update(self, kinematics: BladeKinematics) -> float:
        old = self.induced_velocity_m_s()
        self.psi_rad, self.r_m = np.asarray(kinematics.psi_rad), np.asarray(kinematics.r_m)
        used = self.mean_induced_m_s
        target = _momentum_induced_velocity(kinematics.thrust_n, self.case)
        # secant on the fixed point v = v_momentum(T(v)) (plain substitution contracts slowly in hover)
        new_v = target
        if self._last is not None:
            (v0, g0), h1 = self._last, target - used
            h0 = g0 - v0
            if abs(h1 - h0) > 1e-15 and used != v0:
                new_v = used - h1 * (used - v0) / (h1 - h0)
        self._last = (used, target)
        self.mean_induced_m_s = float(new_v)
        new = self.induced_velocity_m_s()
        scale = max(np.abs(new).max(), 1e-12)
        return float(np.abs(new - old).max() / scale) if old.shape == new.shape else 1.0

    def induced_velocity_m_s(self) -> np.ndarray:
        field = np.zeros((self.psi_rad.size, self.r_m.size, 3))
        field[..., 2] = -self.mean_induced_m_s * self._distribution()
        return field


class DreesInflow(UniformInflow):
    """Linear inflow (Drees 1949): v = v0 (1 + k_x (r/R) cos psi + k_y (r/R) sin psi), with
    k_x = 4/3 (1 - cos chi - 1.8 mu^2) / sin chi, k_y = -2 mu, wake skew tan chi = mu / lambda."""

    def coefficients(self):
        c = self.case
        vinf = c.freestream_velocity_m_s
        mu = np.hypot(vinf[0], vinf[1]) / c.tip_speed_m_s
        lam = (self.mean_induced_m_s - vinf[2]) / c.tip_speed_m_s  # net inflow through the disk, down positive
        chi = np.arctan2(mu, lam) if (mu > 0 or lam != 0) else 0.0
        kx = 0.0 if abs(np.sin(chi)) < 1e-12 else 4.0 / 3.0 * (1 - np.cos(chi) - 1.8 * mu * mu) / np.sin(chi)
        return float(kx), float(-2.0 * mu)

    def _distribution(self):
        kx, ky = self.coefficients()
        x = self.r_m[None, :] / self.case.rotor.radius_m
        return 1.0 + x * (kx * np.cos(self.psi_rad)[:, None] + ky * np.sin(self.psi_rad)[:, None])


INFLOW_MODELS = ("free_wake", "uniform", "drees")  # the registry of make_inflow


def make_inflow(name: str, case) -> InflowModel:
    """The inflow model `name` of INFLOW_MODELS for a case: 'free_wake' (the BEM with its free wake, the
    only one that gives the surface pressure the acoustics needs), 'uniform' or 'drees'."""
    if name == "free_wake":
        from .bem.free_wake import FreeWakeInflow  # numba kernels: imported only when used
        return FreeWakeInflow.from_case(case)
    models = {"uniform": UniformInflow, "drees": DreesInflow}
    if name not in models:
        raise ValueError(f"inflow = {name!r}: allowed {list(INFLOW_MODELS)}")
    return models[name](case)
