"""Synthetic stand-ins for the rotor + acoustics plant (driver demos, benchmarks): not physics results."""
from dataclasses import dataclass

import numpy as np


class QuadraticPlant:
    """z_i = z0_i + sum_j (a_ij u_j + b_ij u_j^2) in dB (u in rad), seeded; dB levels and slopes of BVI-noise size."""

    def __init__(self, n_z: int = 12, n_u: int = 8, seed: int = 0):
        rng = np.random.default_rng(seed)
        self.z0 = 95.0 + 10.0 * rng.random(n_z)
        self.a = 1.0e3 * rng.standard_normal((n_z, n_u))
        self.b = 5.0e4 * rng.standard_normal((n_z, n_u))
        self.key = f"synthetic-quadratic-{n_z}x{n_u}-seed{seed}"

    def __call__(self, u_rad):
        u = np.asarray(u_rad, dtype=float)
        return self.z0 + self.a @ u + self.b @ u ** 2

    def gradient(self, u_rad):
        return self.a + 2.0 * self.b * np.asarray(u_rad, dtype=float)[None, :]


@dataclass
class SyntheticTorsionOperator:
    """TorsionOperator attributes (docs/INTERFACES.md) of a uniform cantilever with periodic aero terms."""

    psi_rad: np.ndarray
    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    forcing: np.ndarray
    mode_shape_at_actuators: np.ndarray
    omega_rad_s: float
    baseline_modal: np.ndarray


def synthetic_torsion_operator(n_psi: int = 180, n_modes: int = 3, omega_rad_s: float = 109.12,
                               inertia_kg_m2: float = 1e-4, mu: float = 0.15) -> SyntheticTorsionOperator:
    """Modes sin((2k-1) pi r/2R) at r = 0.75 R, 0.90 R; frequencies 5.13, 14.2, 23.5 /rev; baseline = 0."""
    psi = 2 * np.pi * np.arange(n_psi) / n_psi
    w = omega_rad_s * np.array([5.13, 14.2, 23.5, 32.8, 42.1, 51.4])[:n_modes]
    s = 1.0 + mu * np.sin(psi)
    eye = np.eye(n_modes)
    coupling = np.fromfunction(lambda i, j: (-1.0) ** (i + j) / (1 + i + 2 * j), (n_modes, n_modes))
    mass = inertia_kg_m2 * (eye + 0.04 * np.cos(psi)[:, None, None] * (1 - eye))
    damping = inertia_kg_m2 * (np.diag(0.08 * w) + 0.02 * omega_rad_s * s[:, None, None] * coupling)
    stiffness = inertia_kg_m2 * (np.diag(w ** 2) + 0.3 * omega_rad_s ** 2 * (s ** 2)[:, None, None] * coupling)
    phi = np.array([[np.sin((2 * k - 1) * np.pi * r / 2) for r in (0.75, 0.90)] for k in range(1, n_modes + 1)])
    return SyntheticTorsionOperator(psi, mass, damping, stiffness, np.zeros((n_psi, n_modes)), phi, omega_rad_s,
                                    np.zeros((n_psi, n_modes)))
