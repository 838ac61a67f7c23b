"""Compact-chordwise loading: one point force per spanwise strip (Brentner & Farassat 1998,
compact form of F1A loading), a fast cross-check of the surface loading."""
import numpy as np

from .source import AcousticSource, SourceError, SourceKinematics, periodic_resample


def strip_forces(source: AcousticSource):
    """Per spanwise strip: force on the air F = sum_chord p n dS (N) and its application point
    (quarter chord), each (N_psi, n_spanwise, 3). Panel index i_chord * n_spanwise + i_span,
    chordwise lower TE -> LE -> upper TE (bvi_rotor_sim.bem layout)."""
    n_psi, n_c, n_s = source.n_azimuth, source.n_chordwise, source.n_spanwise
    if n_c * n_s != source.n_panels:
        raise SourceError(f"compact loading: n_chordwise*n_spanwise={n_c * n_s} != {source.n_panels} panels")
    force = (source.pressure_pa[..., None] * source.panel_normal * source.panel_area_m2[None, :, None])
    force = force.reshape(n_psi, n_c, n_s, 3).sum(axis=1)
    # application point: quarter chord between the leading-edge panels (chord indices n_c/2 - 1,
    # n_c/2) and the trailing-edge panels (0, n_c - 1) of the lower TE -> LE -> upper TE layout
    c = source.panel_centroid_m.reshape(n_psi, n_c, n_s, 3)
    le = 0.5 * (c[:, n_c // 2 - 1] + c[:, n_c // 2])
    te = 0.5 * (c[:, 0] + c[:, n_c - 1])
    point = le + 0.25 * (te - le)
    return force, point


def compact_kinematics(source: AcousticSource, n_tau) -> SourceKinematics:
    """Loading-only F1A source samples of the strip forces (q = 0), spectral derivatives."""
    force, point = strip_forces(source)
    om, c0 = source.omega_rad_s, source.speed_of_sound_m_s
    y = periodic_resample(point, n_tau)
    mach = (om * periodic_resample(point, n_tau, 1) - source.freestream_velocity_m_s) / c0
    mach_d = om ** 2 * periodic_resample(point, n_tau, 2) / c0
    load = periodic_resample(force, n_tau)
    load_d = om * periodic_resample(force, n_tau, 1)
    sw = lambda a: np.swapaxes(a, 0, 1)  # (J, N_s, ...) -> (N_s, J, ...)
    zero = np.zeros((y.shape[1], n_tau))
    return SourceKinematics.from_fields(sw(y), sw(mach), sw(mach_d), zero, zero, sw(load), sw(load_d),
                                        source.period_s / n_tau)
