"""One-call acoustics of a source: microphone signals, BPF spectra, BVISPL/OASPL, controller z, plane map."""
from dataclasses import dataclass
from typing import Optional

import numpy as np

from .f1a import PressureSignals, compute_pressure, source_kinematics
from .maps import NoiseMap, levels, noise_map
from .observers import Microphones, load_microphones, load_plane
from .spectra import controller_outputs


@dataclass
class AcousticResult:
    """Everything MicrophoneSignals, BpfHarmonics and NoiseMap carry; controller mic first."""

    names: list
    position_m: np.ndarray  # (N_m, 3)
    signals: PressureSignals
    bpf_hz: float
    harmonics: np.ndarray  # (N_h,) 1..N_s/(2 N_b); trust up to max_resolved_harmonic
    spl_db: np.ndarray  # (N_m, N_h) total (thickness + loading)
    bvispl_db: np.ndarray  # (N_m,)
    oaspl_db: np.ndarray  # (N_m,)
    z_db: np.ndarray  # (12,) BPF 6-17 at the controller mic
    max_resolved_harmonic: int
    map: Optional[NoiseMap] = None
    plane_signals: Optional[PressureSignals] = None


def evaluate(source, microphones: Optional[Microphones] = None, plane=None, n_samples=None, upsample=None,
             loading="surface", keep_plane_signals=False, kinematics=None) -> AcousticResult:
    """Radiate `source` to the microphones (default config/observers.yaml) and optionally a plane
    (an ObserverPlane or a plane name from the config, frame taken from the source's freestream).
    kinematics: source_kinematics(source, upsample) to reuse; else computed here, once for all observers."""
    mics = microphones if microphones is not None else load_microphones()
    if isinstance(plane, str):
        plane = load_plane(plane, freestream_velocity_m_s=source.freestream_velocity_m_s)
    n_m = len(mics.names)
    obs = mics.position_m if plane is None else np.vstack([mics.position_m, plane.points_m()])
    kin = kinematics if kinematics is not None else source_kinematics(source, upsample)
    sig = compute_pressure(source, obs, n_samples=n_samples, upsample=upsample, loading=loading, kinematics=kin)
    mic_sig = PressureSignals(sig.t_s, sig.thickness_pa[:n_m], sig.loading_pa[:n_m], sig.sample_rate_hz,
                              sig.max_resolved_harmonic, sig.source_bandwidth_harmonic, sig.n_tau)
    h_max = sig.max_resolved_harmonic
    h, spl, bvi, oa = levels(mic_sig.total_pa, source.n_blades)
    z = controller_outputs(spl[0], h)
    nmap, psig = None, None
    if plane is not None:
        psig = PressureSignals(sig.t_s, sig.thickness_pa[n_m:], sig.loading_pa[n_m:], sig.sample_rate_hz,
                               h_max, sig.source_bandwidth_harmonic, sig.n_tau)
        nmap = noise_map(plane, psig.total_pa, source.n_blades)
    return AcousticResult(list(mics.names), np.asarray(mics.position_m), mic_sig, source.bpf_hz, h, spl, bvi, oa,
                          z, h_max, nmap, psig if keep_plane_signals else None)
