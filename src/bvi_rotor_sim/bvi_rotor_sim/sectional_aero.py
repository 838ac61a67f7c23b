"""Quasi-steady Greenberg sectional aerodynamics (Greenberg 1947, NACA TN 1326; C(k) = 1).

Inputs are the air velocity relative to the section, resolved in the section frame: u_t along
the chord (leading edge -> trailing edge positive), v_n along the section normal (from below
positive), their time derivative dv_n/dt, and the section pitch rate and acceleration.
In Theodorsen's variables v_n = U alpha + dh/dt (h positive down).
"""
from dataclasses import dataclass

import numpy as np


@dataclass
class SectionLoads:
    lift_n_m: np.ndarray  # Greenberg lift, circulatory + non-circulatory (linear theory)
    normal_n_m: np.ndarray  # force along the section normal
    chordwise_n_m: np.ndarray  # force along the chord, towards the leading edge positive
    moment_ea_nm_m: np.ndarray  # pitching moment about the elastic axis, nose up positive
    circulation_m2_s: np.ndarray  # bound circulation of the circulatory lift
    cn: np.ndarray
    cm: np.ndarray  # quarter-chord moment coefficient
    mach: np.ndarray

    @property
    def cn_m2(self) -> np.ndarray:
        return self.cn * self.mach ** 2


def section_loads(u_t, v_n, vn_dot, alpha_dot, alpha_ddot, *, chord_m, ea_chord, airfoil,
                  density_kg_m3, speed_of_sound_m_s) -> SectionLoads:
    """Quasi-steady Greenberg loads per unit span with Prandtl-Glauert on the circulatory part.

    Lift and moment follow the linear theory exactly; only the split of the forces into
    normal/chordwise components uses the flow angle atan(v_n / u_t) (lift normal to the flow).

    Choice: compressibility (1/beta) scales the circulatory lift and Cm0 only; the
    non-circulatory (apparent-mass) terms are kept incompressible, as usual in comprehensive codes."""
    rho = density_kg_m3
    b = 0.5 * chord_m
    a = 2.0 * ea_chord - 1.0  # elastic axis position in semichords aft of mid-chord
    speed = np.sqrt(u_t * u_t + v_n * v_n)
    mach = speed / speed_of_sound_m_s
    beta = np.sqrt(1.0 - mach * mach)
    # Greenberg's U(t) is the chordwise component u_t (linear theory); 3/4-chord downwash incl.
    # pitch rate and plunge, shifted by the zero-lift angle
    q34 = v_n + b * (0.5 - a) * alpha_dot - u_t * airfoil.zero_lift_angle_rad
    gamma = 0.5 * airfoil.lift_slope_per_rad * chord_m * q34 / beta  # Kutta-Joukowski: L_c = rho U Gamma
    lift_c = rho * u_t * gamma
    lift_nc = np.pi * rho * b * b * (vn_dot - b * a * alpha_ddot)
    drag = 0.5 * rho * speed * speed * chord_m * airfoil.cd0
    sin_a = np.divide(v_n, speed, out=np.zeros_like(speed), where=speed > 0)
    cos_a = np.divide(u_t, speed, out=np.ones_like(speed), where=speed > 0)
    # circulatory lift normal to the relative flow, drag along it, apparent mass normal to the chord
    normal = lift_c * cos_a + drag * sin_a + lift_nc
    chordwise = lift_c * sin_a - drag * cos_a
    m0 = 0.5 * rho * speed * speed * chord_m * chord_m * airfoil.cm0 / beta
    moment_nc = np.pi * rho * b * b * (b * a * vn_dot - 0.5 * u_t * b * alpha_dot
                                       - b * b * (0.125 + a * a) * alpha_ddot)
    moment_ea = lift_c * b * (a + 0.5) + m0 + moment_nc  # Theodorsen Eq. for M_alpha with C = 1
    qdyn_c = 0.5 * rho * speed * speed * chord_m
    safe = np.where(qdyn_c > 0, qdyn_c, 1.0)
    cn = np.where(qdyn_c > 0, normal / safe, 0.0)
    moment_qc = moment_ea - (lift_c + lift_nc) * b * (a + 0.5)  # about the quarter chord (linear theory)
    cm = np.where(qdyn_c > 0, moment_qc / (safe * chord_m), 0.0)
    return SectionLoads(lift_c + lift_nc, normal, chordwise, moment_ea, gamma, cn, cm, mach)
