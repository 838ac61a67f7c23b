"""BVISPL / OASPL maps on an observer plane and controlled-minus-baseline difference maps (paper Figs 7, 8, 11, 12)."""
from dataclasses import dataclass, replace

import numpy as np

from .spectra import bpf_spectrum, bvispl_db, oaspl_db


@dataclass
class NoiseMap:
    """Levels on a plane (NoiseMap message fields); arrays (N_y, N_x), plane coordinates in m."""

    plane_z_m: float
    x_m: np.ndarray
    y_m: np.ndarray
    bvispl_db: np.ndarray
    oaspl_db: np.ndarray
    name: str = ""
    frame: str = "hub"
    is_difference: bool = False


def levels(pressure_pa, n_blades):
    """(harmonics, spl_db, bvispl_db, oaspl_db) of one revolution per observer; all BPF harmonics
    up to the grid's Nyquist (which of them are resolved is PressureSignals.max_resolved_harmonic)."""
    h, spl = bpf_spectrum(pressure_pa, n_blades)
    return h, spl, bvispl_db(spl, h), oaspl_db(spl, h)


def noise_map(plane, pressure_pa, n_blades) -> NoiseMap:
    """NoiseMap from the total pressure at plane.points_m() (row-major N_y x N_x)."""
    _, _, bvi, oa = levels(pressure_pa, n_blades)
    return NoiseMap(plane.plane_z_m, plane.x_m, plane.y_m, bvi.reshape(plane.shape), oa.reshape(plane.shape),
                    plane.name, plane.frame)


def difference_map(controlled: NoiseMap, baseline: NoiseMap) -> NoiseMap:
    """Controlled minus baseline levels (dB) on the same grid."""
    if not (np.allclose(controlled.x_m, baseline.x_m) and np.allclose(controlled.y_m, baseline.y_m)
            and np.isclose(controlled.plane_z_m, baseline.plane_z_m)):
        raise ValueError("difference_map: controlled and baseline maps are on different planes/grids")
    return replace(controlled, bvispl_db=controlled.bvispl_db - baseline.bvispl_db,
                   oaspl_db=controlled.oaspl_db - baseline.oaspl_db, is_difference=True)
