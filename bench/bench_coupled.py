"""Trimmed, converged free-wake aeroelastic solution (solve_rotor + FreeWakeInflow) and a re-solve
after an ATR torque change from the converged state, as the rotor node and the plant do it.

Full run: the default case (paper resolution) with the only-torsion model; --quick: the coarse case.
Standalone: python3 bench/bench_coupled.py [--full] [--model full|torsion_only]
"""
import copy
import resource
import sys
import time
from pathlib import Path

import numpy as np

_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(_ROOT / "src" / "bvi_rotor_sim"))

from bvi_rotor_sim.bem.free_wake import FreeWakeInflow  # noqa: E402
from bvi_rotor_sim.case import load_case  # noqa: E402
from bvi_rotor_sim.solver import solve_rotor  # noqa: E402


def _peak_rss_gib():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 ** 2


def _wake_log(fw, label):
    def log(h):
        print(f"[{label}] wake iteration {len(fw.history)}: d_mu {h['d_mu']:.2e} d_wake {h['d_wake']:.2e} (older spirals {h['d_wake_old']:.2e}) "
              f"(sweeps {h['bem_s']:.1f} s, wake {h['wake_s']:.1f} s)", flush=True)
    return log


def solve_pair(case, model="torsion_only", torque_amplitude_nm=50.0):
    """(baseline solution, its inflow, stats) and the re-solve (solution, stats) after a torque change."""
    fw = FreeWakeInflow.from_case(case)
    fw.progress = _wake_log(fw, "baseline")
    t0 = time.perf_counter()
    base = solve_rotor(case, model=model, inflow=fw)
    t_base = time.perf_counter() - t0
    stats = dict(wall_s=t_base, passes=len(base.inflow_history), wake_iterations=len(fw.history),
                 factorisations=fw.n_factorisations, converged=base.converged, thrust_n=base.thrust_n,
                 message=base.message, inflow_history=base.inflow_history)
    psi = base.azimuth_rad
    torque = torque_amplitude_nm * np.stack([np.cos(24 * psi), np.sin(24 * psi)])
    fw2 = copy.deepcopy(fw)
    n0 = len(fw2.history)
    fw2.progress = _wake_log(fw2, "re-solve")
    t0 = time.perf_counter()
    sol = solve_rotor(case, model=model, torque_nm=torque, inflow=fw2, initial=base)
    re = dict(wall_s=time.perf_counter() - t0, passes=len(sol.inflow_history),
              wake_iterations=len(fw2.history) - n0, converged=sol.converged, message=sol.message)
    return base, fw, stats, sol, re


def run(quick: bool = True, model: str = "torsion_only"):
    name = "hart2_coarse" if quick else "hart2_default"
    case = load_case(_ROOT / "src" / "bvi_rotor_sim" / "config" / f"{name}.yaml")
    _, _, st, _, re = solve_pair(case, model)
    target = "" if quick else "; target < 10 min"
    rows = [dict(name=f"{name} {model}: trimmed converged free-wake solution", value=st["wall_s"], unit="s",
                 note=f"{st['passes']} coupling passes, {st['wake_iterations']} wake iterations, "
                      f"{st['factorisations']} LU factorisations, converged {st['converged']}, thrust "
                      f"{st['thrust_n']:.1f} N, inflow change {np.round(st['inflow_history'], 4).tolist()}{target}"
                      + (f"; {st['message']}" if st["message"] else "")),
            dict(name=f"{name} {model}: re-solve after an ATR torque change (50 N m 24/rev)", value=re["wall_s"],
                 unit="s", note=f"from the converged state: {re['passes']} passes, {re['wake_iterations']} wake "
                                f"iterations, converged {re['converged']}" + ("" if quick else "; target < 2 min")
                                + (f"; {re['message']}" if re["message"] else "")),
            dict(name=f"{name} {model}: peak memory", value=_peak_rss_gib(), unit="GiB",
                 note="peak RSS of the process (solver + one deep copy for the re-solve)"
                      + ("" if quick else "; target < 8 GiB"))]
    return rows


if __name__ == "__main__":
    model = sys.argv[sys.argv.index("--model") + 1] if "--model" in sys.argv else "torsion_only"
    for row in run(quick="--full" not in sys.argv, model=model):
        print(f"{row['name']:70s} {row['value']:10.4g} {row['unit']:4s} {row['note']}")
