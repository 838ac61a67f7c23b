"""Wall time, coupling passes and wake iterations of the default case solved from rest and of re-solves from its
converged state: identification cases (single inputs, the database's amplitudes) and the command at the
controller's limits (the slowest direction of bench_coupled). Prints one line per solve.

    .venv/bin/python bench/resolve_cases.py [--case FILE] [--setting NAME=VALUE ...] [--cache DIR]
        [--resolve-setting NAME=VALUE ...]   (bvi.py env first)

Without --setting the baseline comes from (or goes to) cache/baselines, as the nodes share it; with a BemSettings
change it is solved here (the cache key does not know the settings), or taken from --cache DIR, a folder of its own.
--resolve-setting changes BemSettings fields of the converged baseline state only, which is then factored again
(timed): the re-solves of one baseline side by side, e.g. factor_precision=float64 against float32.
"""
import argparse
import copy
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

CASES = ((0, 0.1), (3, 0.2), (5, -0.1))  # (input, amplitude deg): identification cases of DatabaseDesign


def main(argv=None) -> int:
    import yaml
    from bench.bench_coupled import _controller_and_inverse, controller_limit_directions, controller_limit_torque_nm
    from bvi_rotor_sim.baseline_cache import solved_baseline
    from bvi_rotor_sim.bem.free_wake import FreeWakeInflow, settings_from_case
    from bvi_rotor_sim.case import load_case
    from bvi_rotor_sim.solver import solve_rotor
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default=str(ROOT / "src/bvi_rotor_sim/config/hart2_default.yaml"))
    ap.add_argument("--setting", action="append", default=[], metavar="NAME=VALUE", help="a BemSettings field")
    ap.add_argument("--cache", help="baseline cache folder (default: cache/baselines without --setting, none with)")
    ap.add_argument("--resolve-setting", action="append", default=[], metavar="NAME=VALUE",
                    help="a BemSettings field of the baseline state the re-solves start from")
    a = ap.parse_args(argv)
    case = load_case(a.case)
    changed = {k: yaml.safe_load(v) for k, _, v in (item.partition("=") for item in a.setting)}
    cache = a.cache or (None if changed else str(ROOT / "cache" / "baselines"))
    t0 = time.perf_counter()
    base, fw = solved_baseline(case, "torsion_only", "free_wake",
                               lambda: FreeWakeInflow.from_case(case, settings_from_case(case, **changed)), solve_rotor,
                               cache_dir=cache, log=lambda text: print(text, flush=True))
    print(f"baseline: {time.perf_counter() - t0:.1f} s here (solved in {base.solve_wall_s:.1f} s), "
          f"{len(base.inflow_history)} passes, {len(fw.history)} wake iterations, converged {base.converged}", flush=True)
    again = {k: yaml.safe_load(v) for k, _, v in (item.partition("=") for item in a.resolve_setting)}
    if again:
        import dataclasses
        fw.settings = dataclasses.replace(fw.settings, **again)
        t = time.perf_counter()
        fw.factor_systems()
        print(f"baseline state with {again}: factored again in {time.perf_counter() - t:.1f} s", flush=True)
    ctrl, inverse = _controller_and_inverse(case, base)
    solves = []
    for j, amp in CASES:
        u = np.zeros(ctrl.n_u)
        u[j] = np.deg2rad(amp)
        solves.append((f"identification case u_{j} = {amp:+.1f} deg", inverse.torque_nm(u)))
    torque, _, _ = controller_limit_torque_nm(ctrl, inverse, controller_limit_directions(ctrl.n_u)[0][1])
    solves.append((f"command at the limits (u_1 direction, peak torque {np.abs(torque).max():.0f} N m)", torque))
    for label, torque_nm in solves:
        inflow = copy.deepcopy(fw)
        n0 = len(inflow.history)
        t = time.perf_counter()
        sol = solve_rotor(case, model="torsion_only", torque_nm=torque_nm, inflow=inflow, initial=base)
        print(f"{label}: {time.perf_counter() - t:.1f} s, {len(sol.inflow_history)} passes, "
              f"{len(inflow.history) - n0} wake iterations, converged {sol.converged}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
