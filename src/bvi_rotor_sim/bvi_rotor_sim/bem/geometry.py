"""Blade-1 surface mesh on the azimuth grid, following the blade kinematics (pitch, deformation)."""
import numpy as np

from .mesh import blade_nodes, cap_quads, section_coordinates, section_frames, spanwise_stations
from .panels import grid_quads


def periodic_resample(values, psi_from, n_to):
    """Linear periodic interpolation along axis 0 from azimuths psi_from to 2 pi i / n_to."""
    psi_from = np.asarray(psi_from, dtype=float)
    n = psi_from.size
    psi_to = 2 * np.pi * np.arange(n_to) / n_to
    if n == n_to and np.allclose(np.mod(psi_from, 2 * np.pi), psi_to, atol=1e-9):
        return np.asarray(values)
    p = np.mod(psi_from, 2 * np.pi)
    order = np.argsort(p)
    p, v = p[order], np.asarray(values)[order]
    p_ext = np.concatenate([p[-1:] - 2 * np.pi, p, p[:1] + 2 * np.pi])
    v_ext = np.concatenate([v[-1:], v, v[:1]])
    k = np.clip(np.searchsorted(p_ext, psi_to) - 1, 0, p_ext.size - 2)
    w = (psi_to - p_ext[k]) / (p_ext[k + 1] - p_ext[k])
    w = w.reshape((-1,) + (1,) * (v.ndim - 1))
    return v_ext[k] * (1 - w) + v_ext[k + 1] * w


class BladeGeometry:
    """Blade 1 at the BEM azimuth steps psi_i = 2 pi i / N (hub axes).

    nodes (N, 2Nc+1, Ns+1, 3); body panels (N, P, 4, 3) with P = 2Nc * Ns in the order
    chordwise-major (index c * Ns + s); caps (N, 2Nc, 4, 3) root then tip (half each).
    """

    def __init__(self, kinematics, rotor, settings):
        settings.validate(rotor.n_blades)
        n = settings.n_azimuth
        self.n_azimuth = n
        self.dt_s = 2 * np.pi / n / rotor.omega_rad_s
        self.psi_rad = 2 * np.pi * np.arange(n) / n
        self.nc = 2 * settings.n_chordwise_per_side
        self.ns = settings.n_spanwise
        self.r_nodes_m = spanwise_stations(rotor.root_cutout_m, rotor.radius_m, self.ns)
        k = kinematics
        pos = periodic_resample(k.section_position_m, k.psi_rad, n)
        cd = periodic_resample(k.chord_dir, k.psi_rad, n)
        nd = periodic_resample(k.normal_dir, k.psi_rad, n)
        qc, cd, nd = section_frames(self.r_nodes_m, k.r_m, pos, cd, nd)
        self.quarter_chord_m = qc  # (N, Ns+1, 3)
        xz = section_coordinates(settings.airfoil, settings.n_chordwise_per_side)
        self.nodes = blade_nodes(qc, cd, nd, rotor.chord_m, xz)  # (N, 2Nc+1, Ns+1, 3)
        self.te_m = self.nodes[:, 0]  # (N, Ns+1, 3)
        self.body = np.stack([grid_quads(x) for x in self.nodes])
        self.caps = np.stack([np.concatenate([cap_quads(x, False), cap_quads(x, True)])
                              for x in self.nodes])
        # Node velocities by periodic central differences in time (includes pitch and elastic rates).
        vel = (np.roll(self.nodes, -1, axis=0) - np.roll(self.nodes, 1, axis=0)) / (2 * self.dt_s)
        self.body_velocity_m_s = grid_quads_mean(vel)  # (N, P, 3)
        cap_vel = (np.roll(self.caps, -1, axis=0) - np.roll(self.caps, 1, axis=0)) / (2 * self.dt_s)
        self.cap_velocity_m_s = cap_vel.mean(axis=2)
        self.te_lower = np.arange(self.ns)  # panel indices of the TE strips
        self.te_upper = (self.nc - 1) * self.ns + np.arange(self.ns)
        self.section_r_m = np.asarray(k.r_m, dtype=float)
        self.section_qc_m = pos  # (N, N_r, 3) kinematics sections on the BEM grid

    @property
    def n_body(self):
        return self.nc * self.ns

    def blade_step(self, i, k, n_blades):
        """Azimuth step of blade 1 whose geometry blade k has at step i."""
        return (i + k * self.n_azimuth // n_blades) % self.n_azimuth


def grid_quads_mean(values):
    """Mean of the 4 corner values of each quad of grids (..., n0+1, n1+1, 3)."""
    v = values
    m = 0.25 * (v[..., :-1, :-1, :] + v[..., 1:, :-1, :] + v[..., 1:, 1:, :] + v[..., :-1, 1:, :])
    return m.reshape(m.shape[:-3] + (-1, 3))
