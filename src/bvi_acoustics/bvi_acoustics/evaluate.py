"""The acoustics pipeline, the one path from a source to levels: F1A at the microphones (signals, BPF
spectra, BVISPL/OASPL, the controller's z) and on a noise plane. The acoustics node, the controller's
identification plant and the standalone driver all call it, so the database and the live loop hear the
same microphones through the same code."""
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
