"""Rigid-blade kinematics (pitch from collective, cyclic and linear twist; precone) for BEM
tests, benchmarks and stand-alone runs without the structural solver."""
import numpy as np

from ..kinematics import BladeKinematics


def rigid_kinematics(rotor, n_azimuth, n_radial=40, collective_rad=0.0, cyclic_cos_rad=0.0,
                     cyclic_sin_rad=0.0, twist_rad=0.0, precone_rad=0.0, thrust_n=0.0):
    """BladeKinematics of a rigid blade: theta = theta0 + twist (r/R - 0.75) + thc cos + ths sin."""
    psi = 2 * np.pi * np.arange(n_azimuth) / n_azimuth
    r = np.linspace(rotor.root_cutout_m, rotor.radius_m, n_radial)
    theta = (collective_rad + twist_rad * (r[None, :] / rotor.radius_m - 0.75)
             + cyclic_cos_rad * np.cos(psi)[:, None] + cyclic_sin_rad * np.sin(psi)[:, None])
    e_r = np.stack([np.cos(psi), np.sin(psi), 0 * psi], axis=-1)[:, None, :]
    e_t = np.stack([-np.sin(psi), np.cos(psi), 0 * psi], axis=-1)[:, None, :]
    z = np.array([0.0, 0.0, 1.0])
    span = np.cos(precone_rad) * e_r + np.sin(precone_rad) * z
    up = -np.sin(precone_rad) * e_r + np.cos(precone_rad) * z
    th = theta[..., None]
    chord_dir = -(np.cos(th) * e_t + np.sin(th) * up)  # leading edge -> trailing edge
    normal_dir = -np.sin(th) * e_t + np.cos(th) * up
    pos = r[None, :, None] * span
    vel = rotor.omega_rad_s * np.cross(z, pos)
    return BladeKinematics(psi_rad=psi, r_m=r, section_position_m=np.broadcast_to(pos, (n_azimuth, n_radial, 3)).copy(),
                           chord_dir=chord_dir, normal_dir=normal_dir, section_velocity_m_s=vel,
                           pitch_rad=theta, circulation_m2_s=np.zeros_like(theta), thrust_n=thrust_n)
