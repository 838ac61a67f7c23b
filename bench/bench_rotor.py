"""Rotor benchmarks: trimmed periodic solution (uniform inflow), both models: wall time and peak memory.
Targets: full model < 10 s, only-torsion < 2 s on the default case."""
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

_ROOT = Path(__file__).resolve().parent.parent
for _pkg in ("bvi_rotor_sim", "bvi_acoustics", "bvi_atr_controller"):
    if str(_ROOT / "src" / _pkg) not in sys.path:
        sys.path.insert(0, str(_ROOT / "src" / _pkg))

from bvi_rotor_sim.case import COARSE_CASE, load_case  # noqa: E402
from bvi_rotor_sim.inflow import UniformInflow  # noqa: E402
from bvi_rotor_sim.solver import solve_rotor  # noqa: E402


def _solve(case, model, initial=None, torque=None):
    return solve_rotor(case, model, torque_nm=torque, inflow=UniformInflow(case), initial=initial)


def _median_s(fn, repeats):
    """Median wall and CPU (process) seconds; CPU time shows the cost when the 2 cores are shared."""
    fn()  # warm-up (imports, caches)
    wall, cpu = [], []
    for _ in range(repeats):
        t, p = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t)
        cpu.append(time.process_time() - p)
    return float(np.median(wall)), float(np.median(cpu))


def _peak_mib(fn):
    tracemalloc.start()
    fn()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak / 2 ** 20


def run(quick: bool = False):
    case = load_case(COARSE_CASE if quick else None)
    repeats = 1 if quick else 3
    rows = []
    for model, target in (("full", 10.0), ("torsion_only", 2.0)):
        sol = _solve(case, model)
        wall, cpu = _median_s(lambda: _solve(case, model), repeats)
        note = (f"{case.name}, N_psi {case.discretisation.n_azimuth}, trimmed, uniform inflow, cold start; "
                f"target < {target} s (default case); converged {sol.converged}, residual {sol.residual:.1e}")
        rows.append(dict(name=f"solve_rotor {model}", value=wall, unit="s", note=note))
        rows.append(dict(name=f"solve_rotor {model} CPU time", value=cpu, unit="s",
                         note="process time of the same solves (all threads)"))
        rows.append(dict(name=f"solve_rotor {model} peak memory", value=_peak_mib(lambda: _solve(case, model)),
                         unit="MiB", note="tracemalloc peak of Python/numpy allocations during one solve"))
        psi = sol.azimuth_rad
        torque = np.stack([5.0 * np.cos(24 * psi), 5.0 * np.sin(30 * psi)])
        warm = _median_s(lambda: _solve(case, model, initial=sol, torque=torque), repeats)[0]
        rows.append(dict(name=f"solve_rotor {model}, warm start after a torque change", value=warm, unit="s",
                         note="re-solve with a 24/30-per-rev torque law from the baseline (controller use)"))
    return rows


if __name__ == "__main__":
    for row in run(quick="--quick" in sys.argv):
        print(f"{row['name']:60s} {row['value']:10.3f} {row['unit']:4s} {row['note']}")
