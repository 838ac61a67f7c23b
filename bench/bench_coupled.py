"""Trimmed, converged free-wake aeroelastic solution (solve_rotor + FreeWakeInflow) and re-solves
after an ATR torque change from the converged state, as the rotor node and the plant do it:
- the controller's commands at its limits (controller.yaml: 1 deg peak twist increment of every torsion
  coordinate, 300 N m peak torque), the largest torque change the rotor node re-solves from its
  converged baseline: each of the 8 inputs alone and 2 combined (fixed random signs), scaled onto the
  limits by the controller's own step limiter, torques from the torsion inverse;
- one identification case (0.2 deg on the first control input);
- a stress case the controller never commands: a 50 N m 24/rev torque over the whole revolution
  (2.3 deg peak-to-peak tip twist at the paper's resolution, beyond the 1 deg limit).

Full run: the default case (paper resolution) with the only-torsion model; --quick: the coarse case
(its controller-limit sweep: the first input only).
Standalone: python3 bench/bench_coupled.py [--full] [--model full|torsion_only] [--torque-nm 50]
"""
import itertools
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
from bvi_rotor_sim.response import RotorResponse  # noqa: E402
from bvi_rotor_sim.torsion_only import torsion_operator  # noqa: E402


def _peak_rss_gib():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 ** 2


def _wake_log(label):
    """Progress printer of one solve; it holds no reference to the inflow (a cycle through it would keep
    every re-solve's refactored blade systems, 3.6 GB each at the paper's resolution, until a gc pass)."""
    count = itertools.count(1)

    def log(h):
        print(f"[{label}] wake iteration {next(count)}: d_mu {h['d_mu']:.2e} d_wake {h['d_wake']:.2e} (older spirals {h['d_wake_old']:.2e}) "
              f"(sweeps {h['bem_s']:.1f} s, wake {h['wake_s']:.1f} s)", flush=True)
    return log


def _controller_and_inverse(case, base):
    """The configured controller (controller.yaml, a zero gradient: only its limits are used) and the
    torsion inverse of this baseline, as the plant builds it."""
    from bvi_atr_controller.config import load_config, make_controller
    from bvi_atr_controller.inverse import TorsionInverse
    cfg = load_config()
    inverse = TorsionInverse(torsion_operator(case, base), cfg.window, cfg.include_baseline_residual)
    return make_controller(cfg, np.zeros((cfg.n_outputs, cfg.window.n_controls)), inverse), inverse


def identification_torque_nm(ctrl, inverse, input_index=0, amplitude_deg=0.2):
    """Torques of one identification case: u_j = amplitude (controller defaults), via the torsion inverse."""
    u = np.zeros(ctrl.n_u)
    u[input_index] = np.radians(amplitude_deg)
    return inverse.torque_nm(u)


def controller_limit_torque_nm(ctrl, inverse, direction):
    """(torques, u, message) of the command u along direction, scaled onto the controller's limits
    (controller.yaml: peak twist increment of every torsion coordinate, peak torque) by its own step
    limiter from u = 0: the largest torque change the rotor node re-solves from its converged baseline."""
    d = np.asarray(direction, float)
    u, message = ctrl.limit_step(np.zeros(ctrl.n_u), d * (10 * ctrl.limits.max_twist_rad / np.abs(d).max()))
    return inverse.torque_nm(u), u, message


def resolve(response, torque, label="re-solve"):
    """Re-solve through the rotor node's and the plant's path (RotorResponse: baseline state copied)
    (solution, stats)."""
    seen = {}

    def prepare(fw):
        fw.progress = _wake_log(label)
        seen["n0"], seen["history"] = len(fw.history), fw.history  # the list only: no reference to the inflow
    t0 = time.perf_counter()
    sol = response.solve(torque, prepare=prepare)
    base = response.baseline
    tip = np.degrees(sol.tip_torsion_rad - base.tip_torsion_rad)
    return sol, dict(wall_s=time.perf_counter() - t0, passes=len(sol.inflow_history),
                     wake_iterations=len(seen["history"]) - seen["n0"], converged=sol.converged, message=sol.message,
                     tip_p2p_deg=float(tip.max() - tip.min()), torque_max_nm=float(np.abs(torque).max()))


def solve_pair(case, model="torsion_only", torque_amplitude_nm=50.0):
    """(the RotorResponse with its baseline solved, baseline stats) and the re-solve (solution, stats)
    after a torque change. The baseline is always solved here (never from the cache: its cost is measured)."""
    def new_inflow():
        fw = FreeWakeInflow.from_case(case)
        fw.progress = _wake_log("baseline")
        made.append((fw.history, fw))
        return fw
    made = []
    response = RotorResponse(case, model, "free_wake", new_inflow=new_inflow)
    t0 = time.perf_counter()
    base = response.baseline
    t_base = time.perf_counter() - t0
    history, fw = made.pop()
    stats = dict(wall_s=t_base, passes=len(base.inflow_history), wake_iterations=len(history),
                 factorisations=fw.n_factorisations, converged=base.converged, thrust_n=base.thrust_n,
                 message=base.message, inflow_history=base.inflow_history)
    del fw  # the response keeps its own copy of the converged state
    psi = base.azimuth_rad
    torque = torque_amplitude_nm * np.stack([np.cos(24 * psi), np.sin(24 * psi)])
    sol, re = resolve(response, torque)
    return response, stats, sol, re


def controller_limit_directions(n_u, n_combined=2, seed=6):
    """(name, direction) of the limit sweep: each input alone, then combined with fixed random signs."""
    rng = np.random.default_rng(seed)
    return ([(f"u_{j + 1}", np.eye(n_u)[j]) for j in range(n_u)]
            + [(f"combined #{k + 1}", rng.choice([-1.0, 1.0], n_u)) for k in range(n_combined)])


def run(quick: bool = True, model: str = "torsion_only", torque_nm: float = 50.0):
    name = "hart2_coarse" if quick else "hart2_default"
    case = load_case(_ROOT / "src" / "bvi_rotor_sim" / "config" / f"{name}.yaml")
    response, st, sol, re = solve_pair(case, model, torque_nm)
    del sol
    base = response.baseline
    ctrl, inverse = _controller_and_inverse(case, base)
    _, ident = resolve(response, identification_torque_nm(ctrl, inverse), "identification case")
    sweep = []
    for label, direction in controller_limit_directions(ctrl.n_u)[:1 if quick else None]:
        torque, _, _ = controller_limit_torque_nm(ctrl, inverse, direction)
        _, r = resolve(response, torque, f"controller limit {label}")
        sweep.append(dict(r, label=label))
    target = "" if quick else "; target < 10 min"

    def resolve_note(r):
        return (f"from the converged state: {r['passes']} passes, {r['wake_iterations']} wake iterations, "
                f"converged {r['converged']}, peak torque {r['torque_max_nm']:.1f} N m, tip twist change "
                f"{r['tip_p2p_deg']:.2f} deg peak-to-peak" + ("" if quick else "; target < 2 min")
                + (f"; {r['message']}" if r["message"] else ""))
    walls = np.array([r["wall_s"] for r in sweep])
    worst = sweep[int(walls.argmax())]
    each = ", ".join(f"{r['label']} {r['wall_s']:.0f} s ({r['passes']}/{r['wake_iterations']}, "
                     f"{r['tip_p2p_deg']:.2f} deg, {r['torque_max_nm']:.0f} N m{'' if r['converged'] else ', NOT converged'})"
                     for r in sweep)
    rows = [dict(name=f"{name} {model}: trimmed converged free-wake solution", value=st["wall_s"], unit="s",
                 note=f"{st['passes']} coupling passes, {st['wake_iterations']} wake iterations, "
                      f"{st['factorisations']} LU factorisations, converged {st['converged']}, thrust "
                      f"{st['thrust_n']:.1f} N, inflow change {np.round(st['inflow_history'], 4).tolist()}{target}"
                      + (f"; {st['message']}" if st["message"] else "")),
            dict(name=f"{name} {model}: re-solve of a controller command at its limits, slowest of {len(sweep)}",
                 value=float(walls.max()), unit="s",
                 note=f"{worst['label']}: " + resolve_note(worst) + f"; {sum(r['converged'] for r in sweep)} of "
                      f"{len(sweep)} converged")]
    if len(sweep) > 1:
        rows.append(dict(name=f"{name} {model}: re-solve of a controller command at its limits, median of {len(sweep)}",
                         value=float(np.median(walls)), unit="s",
                         note="name wall (passes/wake iterations, tip twist change peak-to-peak, peak torque): " + each))
    rows += [
        dict(name=f"{name} {model}: re-solve of one identification case (u_1 = 0.2 deg)", value=ident["wall_s"],
             unit="s", note=resolve_note(ident)),
        dict(name=f"{name} {model}: re-solve after a {torque_nm:g} N m 24/rev torque over the whole revolution "
                  "(stress case beyond the controller's limits)", value=re["wall_s"], unit="s",
             note=resolve_note(re)),
        dict(name=f"{name} {model}: peak memory", value=_peak_rss_gib(), unit="GiB",
             note="peak RSS of the process (solver + one deep copy for the re-solve)"
                  + ("" if quick else "; target < 8 GiB"))]
    return rows


if __name__ == "__main__":
    model = sys.argv[sys.argv.index("--model") + 1] if "--model" in sys.argv else "torsion_only"
    torque = float(sys.argv[sys.argv.index("--torque-nm") + 1]) if "--torque-nm" in sys.argv else 50.0
    for row in run(quick="--full" not in sys.argv, model=model, torque_nm=torque):
        print(f"{row['name']:70s} {row['value']:10.4g} {row['unit']:4s} {row['note']}")
