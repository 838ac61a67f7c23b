"""Acoustics benchmarks at the paper's resolution (4 blades x 540 panels x 180 steps, synthetic HART II-like
geometry): stages of one revolution at the controller microphone, F1A kernel throughput, 17 x 13 HART II plane.

Before/after side by side: the acoustics package as of BASELINE_COMMIT (before the fast kinematics path) is
extracted from git into a cache folder and timed in the same run, alternating with the current code."""
import os
import subprocess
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
import scipy.fft  # noqa: E402

from bvi_acoustics import f1a  # noqa: E402
from bvi_acoustics.evaluate import evaluate  # noqa: E402
from bvi_acoustics.observers import load_microphones, load_plane  # noqa: E402
from bvi_acoustics.synthetic import synthetic_source  # noqa: E402

REVOLUTION_S = 2 * np.pi / 109.12  # 57.6 ms
BASELINE_COMMIT = "2df4603"  # last commit before the fast kinematics / clearance / blocked kernel
_BASELINE_MODULES = ("__init__", "compact", "evaluate", "f1a", "maps", "observers", "retarded_time", "source",
                     "spectra", "synthetic")


def _baseline_package():
    """bvi_acoustics at BASELINE_COMMIT as package `bvi_acoustics_baseline` (None if git cannot give it)."""
    root = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "bvi_bench" / f"acoustics_{BASELINE_COMMIT}"
    pkg = root / "bvi_acoustics_baseline"
    try:
        if not (pkg / "f1a.py").exists():
            pkg.mkdir(parents=True, exist_ok=True)
            (root / "config").mkdir(exist_ok=True)
            show = lambda p: subprocess.run(["git", "-C", str(_ROOT), "show", f"{BASELINE_COMMIT}:{p}"],
                                            check=True, capture_output=True).stdout
            (root / "config" / "observers.yaml").write_bytes(show("src/bvi_acoustics/config/observers.yaml"))
            for m in _BASELINE_MODULES:
                (pkg / f"{m}.py").write_bytes(show(f"src/bvi_acoustics/bvi_acoustics/{m}.py"))
    except (OSError, subprocess.CalledProcessError):
        return None
    if str(root) not in sys.path:
        sys.path.insert(0, str(root))
    import importlib
    return {m: importlib.import_module(f"bvi_acoustics_baseline.{m}") for m in ("f1a", "evaluate", "synthetic")}


def _paired(fns, repeats, clock=time.perf_counter):
    """Median seconds of each callable, runs alternating (same machine load for all), after one warm call."""
    for fn in fns:
        fn()
    times = [[] for _ in fns]
    for _ in range(repeats):
        for i, fn in enumerate(fns):
            t = clock()
            fn()
            times[i].append(clock() - t)
    return [float(np.median(t)) for t in times]


def _one_thread(fn):
    def run():
        n = numba.get_num_threads()
        numba.set_num_threads(1)
        try:
            fn()
        finally:
            numba.set_num_threads(n)
    return run


def run(quick: bool = False):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # none expected at the default resolution
        return _run(quick)


def _row(rows, name, value, unit, note):
    rows.append(dict(name=name, value=value, unit=unit, note=note))


def _before_after(rows, name, old_s, new_s, unit_scale, unit, note="", target_s=None):
    """Rows [before] (if the baseline ran) and [after] of one measurement; ratios in the after row."""
    if old_s is not None:
        _row(rows, f"{name} [before, {BASELINE_COMMIT}]", old_s * unit_scale, unit,
             note + (f"; before/target {old_s / target_s:.2f}" if target_s else ""))
    extra = f"; before/after {old_s / new_s:.2f}x" if old_s is not None else ""
    extra += f"; after/target {new_s / target_s:.2f}" if target_s else ""
    _row(rows, f"{name} [after]", new_s * unit_scale, unit, note + extra)


def _run(quick):
    rep = 3 if quick else 9
    rep_plane = 1 if quick else 3
    n_thr = numba.get_num_threads()
    load0 = os.getloadavg()
    src = synthetic_source(n_azimuth=180, n_chordwise=30, n_spanwise=18)
    n_tau = f1a.n_source_times(src)
    mic = load_microphones().position_m[:1]
    plane = load_plane("hart2", freestream_velocity_m_s=src.freestream_velocity_m_s)
    pts = plane.points_m()
    t_obs = np.arange(n_tau) * src.period_s / n_tau
    args = (src.freestream_velocity_m_s, src.speed_of_sound_m_s, t_obs)
    kin = src.kinematics(n_tau)
    base = _baseline_package()
    old_src = base["synthetic"].synthetic_source(n_azimuth=180, n_chordwise=30, n_spanwise=18) if base else None
    rows = []
    env = f"{n_thr} numba threads, {os.cpu_count()} CPUs, load average {load0[0]:.1f} at start"
    _row(rows, "machine", load0[0], "load average (1 min)", env + ("" if base else "; baseline unavailable (git)"))

    def pair(new_fn, old_fn, repeats, clock=time.perf_counter):
        if old_fn is None:
            return None, _paired([new_fn], repeats, clock)[0]
        return tuple(_paired([old_fn, new_fn], repeats, clock))

    cpu = time.process_time
    # --- stages of one revolution at the controller microphone (1 thread, CPU time: the work itself)
    o, n = pair(_one_thread(lambda: src.kinematics(n_tau)),
                _one_thread(lambda: old_src.kinematics(n_tau)) if base else None, rep, cpu)
    _before_after(rows, "stage: source kinematics (Fourier 180 -> 720, 17 channels), 1 thread CPU", o, n, 1e3, "ms",
                  "540 panels")
    spec = np.zeros((src.n_panels, 17, n_tau // 2 + 1), dtype=complex)
    spec[..., :91] = 1.0
    t_fft = _paired([_one_thread(lambda: scipy.fft.irfft(spec, n=n_tau, axis=-1, workers=1))], rep, cpu)[0]
    _row(rows, "stage: of which the batched irfft alone (540 x 17 x 720), 1 thread CPU", t_fft * 1e3, "ms",
         "pocketfft floor of the kinematics: 9180 real transforms of length 720")
    o, n = pair(lambda: f1a.check_observer_clearance(src, mic),
                (lambda: base["f1a"].check_observer_clearance(old_src, mic)) if base else None, rep, cpu)
    _before_after(rows, "stage: observer clearance check (1 mic), CPU", o, n, 1e3, "ms", "bounding box of 97200 points")
    radiate = lambda mod, k, obs: mod.radiate(k, obs, *args, periodic=True, period_s=src.period_s)
    old_kin = old_src.kinematics(n_tau) if base else None
    o, n = pair(_one_thread(lambda: radiate(f1a, kin, mic)),
                _one_thread(lambda: radiate(base["f1a"], old_kin, mic)) if base else None, rep, cpu)
    _before_after(rows, "stage: F1A kernel + checks, 1 mic (kinematics reused), 1 thread CPU", o, n, 1e3, "ms",
                  f"540 panels x {n_tau} emission samples")
    # --- one revolution at the controller microphone, end to end
    o, n = pair(_one_thread(lambda: f1a.compute_pressure(src, mic)),
                _one_thread(lambda: base["f1a"].compute_pressure(old_src, mic)) if base else None, rep, cpu)
    _before_after(rows, "controller mic, one revolution, compute_pressure, 1 thread CPU", o, n, 1e3, "ms",
                  f"target < {REVOLUTION_S * 1e3:.1f} ms (wall); the work itself", REVOLUTION_S)
    o, n = pair(lambda: f1a.compute_pressure(src, mic),
                (lambda: base["f1a"].compute_pressure(old_src, mic)) if base else None, rep)
    _before_after(rows, f"controller mic, one revolution, compute_pressure, wall ({n_thr} threads)", o, n, 1e3, "ms",
                  f"target < {REVOLUTION_S * 1e3:.1f} ms; wall time on a shared machine (load "
                  f"{os.getloadavg()[0]:.1f})", REVOLUTION_S)
    t_mic_kin = _paired([lambda: f1a.compute_pressure(src, mic, kinematics=kin)], rep)[0]
    _row(rows, "controller mic, one revolution, kinematics reused (plane shares them), wall", t_mic_kin * 1e3, "ms",
         "compute_pressure(..., kinematics=source_kinematics(src))")
    # --- kernel throughput
    obs8 = pts[:8]
    t_k1 = _paired([_one_thread(lambda: radiate(f1a, kin, obs8))], rep, cpu)[0]
    _row(rows, "F1A kernel throughput, 8 observers, 1 thread, CPU time", 8 * src.n_panels * n_tau / t_k1 / 1e6,
         "M source-observer evaluations/s", "emission + cubic deposit per evaluation")
    # --- HART II plane
    o, n = pair(lambda: radiate(f1a, kin, pts),
                (lambda: radiate(base["f1a"], old_kin, pts)) if base else None, rep_plane)
    evals = pts.shape[0] * src.n_panels * n_tau
    note = f"{pts.shape[0]} observers x {src.n_panels} panels x {n_tau} samples"
    if o is not None:
        _row(rows, f"F1A kernel throughput, HART II plane, wall [before, {BASELINE_COMMIT}]", evals / o / 1e6,
             "M source-observer evaluations/s", note)
    _row(rows, "F1A kernel throughput, HART II plane, wall [after]", evals / n / 1e6, "M source-observer evaluations/s",
         note + (f"; after/before {o / n:.2f}x" if o is not None else ""))
    o, n = pair(lambda: evaluate(src, plane=plane),
                (lambda: base["evaluate"].evaluate(old_src, plane=plane)) if base else None, rep_plane)
    _before_after(rows, "HART II plane 17 x 13 + 2 mics, evaluate(), wall", o, n, 1.0, "s",
                  f"target < 5 s; kinematics once for mics + plane; load {os.getloadavg()[0]:.1f}", 5.0)
    o, n = pair(_one_thread(lambda: evaluate(src, plane=plane)),
                _one_thread(lambda: base["evaluate"].evaluate(old_src, plane=plane)) if base else None, rep_plane, cpu)
    _before_after(rows, "HART II plane 17 x 13 + 2 mics, evaluate(), 1 thread CPU", o, n, 1.0, "s",
                  "the work itself (target is wall < 5 s)", 5.0)
    res = evaluate(src)
    _row(rows, "max resolved BPF harmonic at default upsampling", res.max_resolved_harmonic, "harmonic",
         f"n_tau = n_samples = {n_tau}; >= 4 samples per period; BVISPL needs 40")
    _row(rows, "machine, end", os.getloadavg()[0], "load average (1 min)", env)
    return rows


if __name__ == "__main__":
    for row in run(quick="--quick" in sys.argv):
        print(f"{row['name']}: {row['value']:.4g} {row['unit']} ({row['note']})")
