"""Trimmed, converged free-wake aeroelastic solution (solve_rotor + FreeWakeInflow) and re-solves
after an ATR torque change from the converged state, as the rotor node and the plant do it: a 50 N m
24/rev torque on both actuators (2.3 deg peak-to-peak tip twist at the paper's resolution, beyond the
controller's 1 deg limit), and one identification case (0.2 deg on the first control input, the
torques from the torsion inverse, as the plant commands them).

Full run: the default case (paper resolution) with the only-torsion model; --quick: the coarse case.
Standalone: python3 bench/bench_coupled.py [--full] [--model full|torsion_only] [--torque-nm 50]
"""
import copy
import resource
import sys
import time
from pathlib import Path

import numpy as np

_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(_ROOT / "src" / "bvi_rotor_sim"))
sys.path.insert(0, str(_ROOT / "src" / "bvi_atr_controller"))

from bvi_rotor_sim.bem.free_wake import FreeWakeInflow  # noqa: E402
from bvi_rotor_sim.case import load_case  # noqa: E402
from bvi_rotor_sim.solver import solve_rotor  # noqa: E402
from bvi_rotor_sim.torsion_only import torsion_operator  # noqa: E402


def _peak_rss_gib():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 ** 2


def _wake_log(fw, label):
    def log(h):
        print(f"[{label}] wake iteration {len(fw.history)}: d_mu {h['d_mu']:.2e} d_wake {h['d_wake']:.2e} (older spirals {h['d_wake_old']:.2e}) "
              f"(sweeps {h['bem_s']:.1f} s, wake {h['wake_s']:.1f} s)", flush=True)
    return log


def identification_torque_nm(case, base, input_index=0, amplitude_deg=0.2):
    """Torques of one identification case: u_j = amplitude (controller defaults), via the torsion inverse."""
    from bvi_atr_controller.harmonics import WindowSpec
    from bvi_atr_controller.inverse import TorsionInverse
    window = WindowSpec()
    u = np.zeros(2 * len(window.harmonics) * window.n_coordinates)
    u[input_index] = np.radians(amplitude_deg)
    return TorsionInverse(torsion_operator(case, base), window, True).torque_nm(u)


def resolve(case, base, fw, torque, model="torsion_only", label="re-solve"):
    """Re-solve from a copy of the converged state (solution, stats)."""
    fw2 = copy.deepcopy(fw)
    n0 = len(fw2.history)
    fw2.progress = _wake_log(fw2, label)
    t0 = time.perf_counter()
    sol = solve_rotor(case, model=model, torque_nm=torque, inflow=fw2, initial=base)
    tip = np.degrees(sol.tip_torsion_rad - base.tip_torsion_rad)
    return sol, dict(wall_s=time.perf_counter() - t0, passes=len(sol.inflow_history),
                     wake_iterations=len(fw2.history) - n0, converged=sol.converged, message=sol.message,
                     tip_p2p_deg=float(tip.max() - tip.min()), torque_max_nm=float(np.abs(torque).max()))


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
    sol, re = resolve(case, base, fw, torque, model)
    return base, fw, stats, sol, re


def run(quick: bool = True, model: str = "torsion_only", torque_nm: float = 50.0):
    name = "hart2_coarse" if quick else "hart2_default"
    case = load_case(_ROOT / "src" / "bvi_rotor_sim" / "config" / f"{name}.yaml")
    base, fw, st, sol, re = solve_pair(case, model, torque_nm)
    del sol
    _, ident = resolve(case, base, fw, identification_torque_nm(case, base), model, "identification case")
    target = "" if quick else "; target < 10 min"

    def resolve_note(r):
        return (f"from the converged state: {r['passes']} passes, {r['wake_iterations']} wake iterations, "
                f"converged {r['converged']}, peak torque {r['torque_max_nm']:.1f} N m, tip twist change "
                f"{r['tip_p2p_deg']:.2f} deg peak-to-peak" + ("" if quick else "; target < 2 min")
                + (f"; {r['message']}" if r["message"] else ""))
    rows = [dict(name=f"{name} {model}: trimmed converged free-wake solution", value=st["wall_s"], unit="s",
                 note=f"{st['passes']} coupling passes, {st['wake_iterations']} wake iterations, "
                      f"{st['factorisations']} LU factorisations, converged {st['converged']}, thrust "
                      f"{st['thrust_n']:.1f} N, inflow change {np.round(st['inflow_history'], 4).tolist()}{target}"
                      + (f"; {st['message']}" if st["message"] else "")),
            dict(name=f"{name} {model}: re-solve after an ATR torque change ({torque_nm:g} N m 24/rev)", value=re["wall_s"],
                 unit="s", note=resolve_note(re)),
            dict(name=f"{name} {model}: re-solve of one identification case (u_1 = 0.2 deg)", value=ident["wall_s"],
                 unit="s", note=resolve_note(ident)),
            dict(name=f"{name} {model}: peak memory", value=_peak_rss_gib(), unit="GiB",
                 note="peak RSS of the process (solver + one deep copy for the re-solve)"
                      + ("" if quick else "; target < 8 GiB"))]
    return rows


if __name__ == "__main__":
    model = sys.argv[sys.argv.index("--model") + 1] if "--model" in sys.argv else "torsion_only"
    torque = float(sys.argv[sys.argv.index("--torque-nm") + 1]) if "--torque-nm" in sys.argv else 50.0
    for row in run(quick="--full" not in sys.argv, model=model, torque_nm=torque):
        print(f"{row['name']:70s} {row['value']:10.4g} {row['unit']:4s} {row['note']}")
