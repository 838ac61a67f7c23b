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
