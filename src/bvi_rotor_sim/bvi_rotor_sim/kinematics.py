"""Blade section kinematics over one periodic revolution: what an inflow model needs."""
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass
class BladeKinematics:
    """Blade 1 on the azimuth grid, hub axes (x aft, y starboard, z up)."""

    psi_rad: np.ndarray  # (N_psi,) azimuth of blade 1
    r_m: np.ndarray  # (N_r,) radial stations (undeformed)
    section_position_m: np.ndarray  # (N_psi, N_r, 3) quarter-chord point, deformed
    chord_dir: np.ndarray  # (N_psi, N_r, 3) unit, leading edge -> trailing edge
    normal_dir: np.ndarray  # (N_psi, N_r, 3) unit section normal (lift side)
    section_velocity_m_s: np.ndarray  # (N_psi, N_r, 3) section velocity relative to the hub
    pitch_rad: np.ndarray  # (N_psi, N_r) geometric pitch incl. twist and elastic torsion
    circulation_m2_s: np.ndarray  # (N_psi, N_r) bound circulation from the sectional loads
    thrust_n: float
    case: Any = None  # the RotorCase these came from

    @property
    def n_azimuth(self) -> int:
        return int(self.psi_rad.size)

    @property
    def n_radial(self) -> int:
        return int(self.r_m.size)
