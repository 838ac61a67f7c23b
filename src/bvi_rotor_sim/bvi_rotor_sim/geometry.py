"""Azimuth grid and aerodynamic stations of a case (one definition for all modules)."""
import numpy as np


def azimuth_grid(case) -> np.ndarray:
    """psi_rad = 2 pi i / N_psi, blade 1."""
    return 2.0 * np.pi * np.arange(case.discretisation.n_azimuth) / case.discretisation.n_azimuth


def aero_stations(case):
    """Mid-points and widths of n_radial equal strips from the root cutout to the tip."""
    edges = np.linspace(case.rotor.root_cutout_m, case.rotor.radius_m, case.discretisation.n_radial + 1)
    return 0.5 * (edges[1:] + edges[:-1]), np.diff(edges)


def hub_rotation(psi_rad) -> np.ndarray:
    """(..., 3, 3) rotation from blade-1 rotating axes (radial, lead, up) to hub axes."""
    c, s = np.cos(psi_rad), np.sin(psi_rad)
    z, o = np.zeros_like(c), np.ones_like(c)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)
