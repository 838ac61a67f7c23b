"""Airfoil constants for the quasi-steady sectional theory (NACA 23012 by default)."""
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Airfoil:
    name: str
    lift_slope_per_rad: float  # incompressible lift-curve slope
    zero_lift_angle_rad: float
    cm0: float  # quarter-chord moment coefficient at zero lift (incompressible)
    cd0: float  # profile drag coefficient

    @classmethod
    def from_case(cls, case) -> "Airfoil":
        return cls(case.airfoil.name, case.airfoil.lift_slope_per_rad,
                   float(np.deg2rad(case.airfoil.zero_lift_angle_deg)), case.airfoil.cm0, case.airfoil.cd0)


def naca23012() -> Airfoil:
    """NACA 23012: alpha_0 = -1.2 deg, cm_c/4 = -0.010 (Abbott & von Doenhoff), thin-airfoil slope."""
    return Airfoil("NACA 23012", 2.0 * np.pi, float(np.deg2rad(-1.2)), -0.010, 0.008)
