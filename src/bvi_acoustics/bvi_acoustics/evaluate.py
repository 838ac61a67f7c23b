"""The acoustics pipeline, the one path from a source to levels: F1A at the microphones (signals, BPF
spectra, BVISPL/OASPL, the controller's z) and on a noise plane. The acoustics node, the controller's
identification plant and the standalone driver all call it, so the database and the live loop hear the
same microphones through the same code."""
import dataclasses
import warnings
from dataclasses import dataclass
from typing import Optional

import numpy as np

from .f1a import PressureSignals, compute_pressure, source_kinematics
from .maps import NoiseMap, levels, noise_map
from .observers import Microphones, load_microphones, load_plane
from .spectra import CONTROLLER_HARMONICS, controller_outputs

_WARNED = set()  # (n_azimuth, z harmonics) already warned about: once per process


@dataclass
class MicrophoneLevels:
    """What MicrophoneSignals and BpfHarmonics carry, and z; controller microphone first."""

    names: list
    position_m: np.ndarray  # (N_m, 3)
    signals: PressureSignals
    bpf_hz: float
    harmonics: np.ndarray  # (N_h,) 1..N_s/(2 N_b); trust up to max_resolved_harmonic
    spl_db: np.ndarray  # (N_m, N_h) total (thickness + loading)
    bvispl_db: np.ndarray  # (N_m,)
    oaspl_db: np.ndarray  # (N_m,)
    z_db: Optional[np.ndarray]  # SPL of the z harmonics at the controller microphone (None: not asked for)
    max_resolved_harmonic: int


@dataclass
class AcousticResult(MicrophoneLevels):
    """MicrophoneLevels plus the plane's NoiseMap."""

    map: Optional[NoiseMap] = None
    plane_signals: Optional[PressureSignals] = None


def _radiate(source, points_m, kinematics, n_samples, upsample, loading):
    kw = {"kinematics": kinematics, "loading": loading}
    if n_samples:
        kw["n_samples"] = n_samples
    if upsample:
        kw["upsample"] = upsample
    return compute_pressure(source, points_m, **kw)


def _warn_above_bandwidth(source, signals, z_harmonics):
    """z harmonics above the source bandwidth N_psi / (2 N_b) carry solver noise, not BVI: say so once."""
    above = [k for k in range(z_harmonics[0], z_harmonics[1] + 1) if k > signals.source_bandwidth_harmonic]
    if above and (source.n_azimuth, tuple(z_harmonics)) not in _WARNED:
        _WARNED.add((source.n_azimuth, tuple(z_harmonics)))
        warnings.warn(f"outputs.bpf_harmonics {list(z_harmonics)}: harmonics {above} lie above the source bandwidth "
                      f"of this case, N_psi / (2 N_b) = {signals.source_bandwidth_harmonic:g} BPF harmonics "
                      f"({source.n_azimuth} azimuth steps): give them zero weight (weights.wz_per_db2) or use a "
                      f"finer case", RuntimeWarning, stacklevel=3)


def microphone_levels(source, microphones: Microphones, *, z_harmonics=CONTROLLER_HARMONICS, n_samples=None,
                      upsample=None, loading="surface", kinematics=None) -> MicrophoneLevels:
    """F1A at the microphones -> signals, BPF spectra, BVISPL/OASPL and z (harmonics z_harmonics = (first,
    last) at the first microphone; None: no z). kinematics: source_kinematics(source, upsample) to reuse."""
    kin = kinematics if kinematics is not None else source_kinematics(source, upsample)
    sig = _radiate(source, microphones.position_m, kin, n_samples, upsample, loading)
    h, spl, bvi, oa = levels(sig.total_pa, source.n_blades)
    z = None
    if z_harmonics is not None:
        _warn_above_bandwidth(source, sig, z_harmonics)
        z = controller_outputs(spl[0], h, z_harmonics)
    return MicrophoneLevels(list(microphones.names), np.asarray(microphones.position_m), sig, source.bpf_hz, h, spl,
                            bvi, oa, z, sig.max_resolved_harmonic)


# The source arrays a rotor command moves (reduced.SURFACE_FIELDS); the others must be equal on a segment.
MOVING_FIELDS = ("pressure_pa", "panel_centroid_m", "panel_normal")
FIXED_FIELDS = ("azimuth_rad", "panel_area_m2")
# Choice: 3e-4 of each field's RMS. A settling rotor blends its fields linearly and renormalises the normals,
# which leaves the line by the normals' change squared: 5e-5 for a 1 deg twist change, 2e-4 for 2 deg, 1e-3
# for 5 deg. F1A is linear in the pressure and smooth in the geometry: interpolated z differs from F1A by
# 0.003 dB at 1 deg and 0.008 dB at 2 deg (tests/acoustics/test_segment.py); beyond, F1A is run.
SEGMENT_TOLERANCE = 3e-4


def segment_coordinate(a, b, new, tol: float = SEGMENT_TOLERANCE) -> Optional[float]:
    """c such that source `new` = a + c (b - a) in every moving field (MOVING_FIELDS) within tol of that
    field's RMS, the fixed fields and the rotor equal; None where `new` is not on the segment (or a == b).
    c from the pressures by least squares (the loading noise is linear in them)."""
    if any(getattr(x, f) != getattr(a, f) for x in (b, new) for f in ("n_chordwise", "n_spanwise", "n_blades",
                                                                         "omega_rad_s", "speed_of_sound_m_s",
                                                                         "density_kg_m3")):
        return None
    for f in FIXED_FIELDS + ("freestream_velocity_m_s",):
        if not (np.array_equal(getattr(a, f), getattr(b, f)) and np.array_equal(getattr(a, f), getattr(new, f))):
            return None
    dp = b.pressure_pa - a.pressure_pa
    norm2 = float(np.vdot(dp, dp))
    if norm2 == 0.0:
        return None
    c = float(np.vdot(new.pressure_pa - a.pressure_pa, dp)) / norm2
    for f in MOVING_FIELDS:
        va, vb, vn = getattr(a, f), getattr(b, f), getattr(new, f)
        rms = float(np.sqrt(np.mean(vn ** 2)))
        if float(np.sqrt(np.mean((vn - va - c * (vb - va)) ** 2))) > tol * max(rms, 1e-300):
            return None
    return c


def segment_levels(mic_a: MicrophoneLevels, mic_b: MicrophoneLevels, c: float, n_blades: int,
                   z_harmonics=None) -> MicrophoneLevels:
    """The microphone levels of the source a + c (b - a) from those of a and b: the signals interpolated (F1A is
    linear in the pressure), the spectra and levels of the interpolated signals (not interpolated dB); z of
    z_harmonics = (first, last) at the first microphone, None: no z (as microphone_levels)."""
    sa, sb = mic_a.signals, mic_b.signals
    if sa.t_s.shape != sb.t_s.shape or not np.array_equal(sa.t_s, sb.t_s) or mic_a.names != mic_b.names:
        raise ValueError("segment_levels: the two results are of other microphones or reception times")
    sig = dataclasses.replace(sa, thickness_pa=sa.thickness_pa + c * (sb.thickness_pa - sa.thickness_pa),
                              loading_pa=sa.loading_pa + c * (sb.loading_pa - sa.loading_pa))
    h, spl, bvi, oa = levels(sig.total_pa, n_blades)
    z = None if z_harmonics is None else controller_outputs(spl[0], h, z_harmonics)
    return dataclasses.replace(mic_a, signals=sig, harmonics=h, spl_db=spl, bvispl_db=bvi, oaspl_db=oa, z_db=z)


def plane_levels(source, plane, *, n_samples=None, upsample=None, loading="surface", kinematics=None):
    """(NoiseMap, PressureSignals) of F1A on an ObserverPlane's grid."""
    kin = kinematics if kinematics is not None else source_kinematics(source, upsample)
    sig = _radiate(source, plane.points_m(), kin, n_samples, upsample, loading)
    return noise_map(plane, sig.total_pa, source.n_blades), sig


def evaluate(source, microphones: Optional[Microphones] = None, plane=None, n_samples=None, upsample=None,
             loading="surface", keep_plane_signals=False, kinematics=None,
             z_harmonics=CONTROLLER_HARMONICS) -> AcousticResult:
    """Microphones (default config/observers.yaml) and optionally a plane (an ObserverPlane or a plane
    name from the config, frame taken from the source's freestream), the source kinematics shared."""
    mics = microphones if microphones is not None else load_microphones()
    if isinstance(plane, str):
        plane = load_plane(plane, freestream_velocity_m_s=source.freestream_velocity_m_s)
    kin = kinematics if kinematics is not None else source_kinematics(source, upsample)
    opts = dict(n_samples=n_samples, upsample=upsample, loading=loading, kinematics=kin)
    mic = microphone_levels(source, mics, z_harmonics=z_harmonics, **opts)
    nmap, psig = plane_levels(source, plane, **opts) if plane is not None else (None, None)
    return AcousticResult(**vars(mic), map=nmap, plane_signals=psig if keep_plane_signals else None)
