"""Acoustics benchmarks at the paper's resolution (4 blades x 540 panels x 180 steps, synthetic HART II-like
geometry): F1A kernel throughput, controller microphone per revolution, 17 x 13 HART II plane."""
import os
import sys
import time
import warnings
from pathlib import Path

import numpy as np

_ROOT = Path(__file__).resolve().parent.parent
for _pkg in ("bvi_rotor_sim", "bvi_acoustics", "bvi_atr_controller"):
    if str(_ROOT / "src" / _pkg) not in sys.path:
        sys.path.insert(0, str(_ROOT / "src" / _pkg))

import numba  # noqa: E402

from bvi_acoustics.evaluate import evaluate  # noqa: E402
from bvi_acoustics.f1a import compute_pressure, default_upsample, radiate  # noqa: E402
from bvi_acoustics.observers import load_microphones, load_plane  # noqa: E402
from bvi_acoustics.synthetic import synthetic_source  # noqa: E402

REVOLUTION_S = 2 * np.pi / 109.12  # 57.6 ms


def _median_s(fn, repeats):
    fn()  # warm (numba cache load, allocations)
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def _median_cpu_s(fn, repeats):
    """Process CPU time (all threads): less sensitive than wall time to other jobs on a shared machine."""
    fn()
    times = []
    for _ in range(repeats):
        t = time.process_time()
        fn()
        times.append(time.process_time() - t)
    return float(np.median(times))


def run(quick: bool = False):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # none expected at the default resolution
        return _run(quick)


def _run(quick):
    rep = 3 if quick else 7
    src = synthetic_source(n_azimuth=180, n_chordwise=30, n_spanwise=18)
    n_tau = default_upsample(src.n_azimuth, src.n_blades) * src.n_azimuth
    mic = load_microphones().position_m[:1]
    plane = load_plane("hart2", freestream_velocity_m_s=src.freestream_velocity_m_s)
    kin = src.kinematics(n_tau)
    t_obs = np.arange(n_tau) * src.period_s / n_tau
    args = (src.freestream_velocity_m_s, src.speed_of_sound_m_s, t_obs)
    load = f"threads {numba.get_num_threads()}, load average {os.getloadavg()[0]:.1f} at start"
    rows = []
    t_kin = _median_s(lambda: src.kinematics(n_tau), rep)
    rows.append(dict(name="source kinematics (Fourier upsampling 180 -> 720, spectral derivatives)", value=t_kin * 1e3,
                     unit="ms", note=f"540 panels, 17 channels; {load}"))
    t_rad = _median_s(lambda: radiate(kin, mic, *args, periodic=True, period_s=src.period_s), rep)
    rows.append(dict(name="F1A kernel, controller mic, one revolution (kinematics reused)", value=t_rad * 1e3,
                     unit="ms", note=f"540 panels x {n_tau} emission samples, blade 1 + exact time-shift sum"))
    t_mic = _median_s(lambda: compute_pressure(src, mic), rep)
    rows.append(dict(name="controller mic, one revolution, compute_pressure total", value=t_mic * 1e3, unit="ms",
                     note=f"target < {REVOLUTION_S * 1e3:.1f} ms (one revolution); ratio {t_mic / REVOLUTION_S:.2f}"))
    cpu_mic = _median_cpu_s(lambda: compute_pressure(src, mic), rep)
    rows.append(dict(name="controller mic, one revolution, CPU time (all threads)", value=cpu_mic * 1e3, unit="ms",
                     note="sum over threads, includes the OpenMP layer's spin-waiting"))
    n_thr = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        cpu_1 = _median_cpu_s(lambda: compute_pressure(src, mic), rep)
        obs8 = np.repeat(mic, 8, axis=0)
        cpu_k = _median_cpu_s(lambda: radiate(kin, obs8, *args, periodic=True, period_s=src.period_s), rep)
    finally:
        numba.set_num_threads(n_thr)
    rows.append(dict(name="controller mic, one revolution, CPU time with 1 thread", value=cpu_1 * 1e3, unit="ms",
                     note="the work itself (no spin-waiting), least sensitive to other jobs on the machine"))
    rows.append(dict(name="F1A kernel throughput, 1 thread, CPU time", value=8 * src.n_panels * n_tau / cpu_k / 1e6,
                     unit="M source-observer evaluations/s", note="emission + cubic deposit per evaluation"))
    pts = plane.points_m()
    t_pl_rad = _median_s(lambda: radiate(kin, pts, *args, periodic=True, period_s=src.period_s), 1 if quick else 3)
    evals = pts.shape[0] * src.n_panels * n_tau
    rows.append(dict(name="F1A kernel throughput (HART II plane)", value=evals / t_pl_rad / 1e6,
                     unit="M source-observer evaluations/s",
                     note=f"{pts.shape[0]} observers x {src.n_panels} panels x {n_tau} samples; {load}"))
    t_plane = _median_s(lambda: evaluate(src, plane=plane), 1 if quick else 3)
    rows.append(dict(name="HART II plane 17 x 13 + 2 mics, evaluate() total", value=t_plane, unit="s",
                     note="target < 5 s; includes kinematics, spectra, BVISPL/OASPL maps"))
    res = evaluate(src)
    rows.append(dict(name="max resolved BPF harmonic at default upsampling", value=res.max_resolved_harmonic,
                     unit="harmonic", note=f"n_tau = n_samples = {n_tau}; >= 4 samples per period; BVISPL needs 40"))
    return rows


if __name__ == "__main__":
    for row in run(quick="--quick" in sys.argv):
        print(f"{row['name']}: {row['value']:.4g} {row['unit']} ({row['note']})")
