"""Post-processing of a RotorSolution: station interpolation, per-rev filtering, RotorInfo fields."""
import numpy as np

from .structure import natural_modes


def at_radius(field, radius_m, r_m):
    """Linear interpolation of a (N_psi, N_r) field to radius r_m -> (N_psi,)."""
    radius_m = np.asarray(radius_m)
    if not radius_m[0] <= r_m <= radius_m[-1]:
        raise ValueError(f"r = {r_m} m outside the stations [{radius_m[0]}, {radius_m[-1]}] m")
    return np.array([np.interp(r_m, radius_m, row) for row in np.asarray(field)])


def high_pass_per_rev(signal, min_harmonic=7):
    """Content at harmonics >= min_harmonic per rev of a periodic signal on the azimuth grid (axis 0)."""
    sig = np.asarray(signal, dtype=float)
    c = np.fft.rfft(sig, axis=0)
    c[:min_harmonic] = 0.0
    return np.fft.irfft(c, n=sig.shape[0], axis=0)


def rotor_info_fields(case) -> dict:
    """RotorInfo message fields of a case (rotating natural frequencies from the structural model)."""
    first = {}
    for mode in natural_modes(case):
        first.setdefault(mode.name, mode.frequency_hz)
    names = list(first)
    return dict(case_name=case.name, n_blades=case.rotor.n_blades, radius_m=case.rotor.radius_m, chord_m=case.rotor.chord_m,
                root_cutout_m=case.rotor.root_cutout_m, omega_rad_s=case.rotor.omega_rad_s, precone_rad=float(case.precone_rad),
                shaft_tilt_rad=float(case.shaft_tilt_rad), mode_name=names,
                natural_frequency_hz=[float(first[n]) for n in names],
                freestream_velocity_m_s=[float(v) for v in case.freestream_velocity_m_s],
                speed_of_sound_m_s=case.air.speed_of_sound_m_s, density_kg_m3=case.air.density_kg_m3,
                actuator_radius_m=[float(r) for r in case.actuators.radius_m], n_azimuth=case.discretisation.n_azimuth)
