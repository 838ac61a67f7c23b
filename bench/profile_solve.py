"""Where a trimmed free-wake solve spends its time, by phase: one baseline solve from nothing and one
re-solve of a controller command at its limits from the converged state, under cProfile. Prints a
markdown table (inclusive wall time of each phase's function, calls, share of the solve).

    .venv/bin/python bench/profile_solve.py [--case FILE] [--model torsion_only|full]   (bvi.py env first)

The phases nest (the sweeps include the boundary-condition velocities and, after a large blade motion,
the factorisations; the trim Newton includes the structural solves); the table says which.
"""
import argparse
import cProfile
import pstats
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

# phase label, (file suffix, function name), what it contains
PHASES = [
    ("free-wake update (one per coupling pass)", ("bem/free_wake.py", "update"), "sweeps + wake"),
    ("  LU builds: blade systems built + factored", ("bem/free_wake.py", "factor_systems"), "inside the sweeps"),
    ("  BEM sweeps", ("bem/free_wake.py", "_bem_sweep"), "incl. LU builds and BC velocities"),
    ("    far-wake velocity at the panels (BC)", ("bem/free_wake.py", "_bc_velocity"), "inside the sweeps"),
    ("  marker velocities", ("bem/free_wake.py", "_wake_velocities"), ""),
    ("  wake relaxation", ("bem/wake.py", "relax"), "excl. the marker velocities"),
    ("  blade-point inflow: sections (attached wake + gust sub-steps)", ("bem/free_wake.py", "_strip_inflow_parts"),
     "gust model"),
    ("  blade-point inflow: sections, point sample", ("bem/free_wake.py", "_strip_inflow_at_sections"),
     "paper's model"),
    ("  surface pressure", ("bem/free_wake.py", "surface_pressure"), ""),
    ("trim Newton (structural solves inside)", ("bvi_rotor_sim/trim.py", "trim_newton"), "incl. the structure"),
    ("  periodic structural solve", ("bvi_rotor_sim/solver.py", "solve"), "_Problem.solve"),
]


def phase_table(stats: pstats.Stats, total_s: float) -> list:
    rows = ["| phase | wall (s) | calls | share | note |", "|---|---|---|---|---|"]
    for label, (suffix, func), note in PHASES:
        cum, calls = 0.0, 0
        for (file, _, name), (cc, nc, tt, ct, callers) in stats.stats.items():
            if name == func and file.replace("\\", "/").endswith(suffix):
                cum, calls = cum + ct, calls + nc
        rows.append(f"| {label} | {cum:.1f} | {calls} | {100 * cum / total_s:.0f} % | {note} |")
    return rows


def profiled(fn):
    prof = cProfile.Profile()
    t0 = time.perf_counter()
    prof.enable()
    out = fn()
    prof.disable()
    return out, time.perf_counter() - t0, pstats.Stats(prof)


def main(argv=None) -> int:
    from bench.bench_coupled import _controller_and_inverse, controller_limit_directions, controller_limit_torque_nm
    from bvi_rotor_sim.bem.free_wake import FreeWakeInflow
    from bvi_rotor_sim.case import load_case
    from bvi_rotor_sim.solver import solve_rotor
    import copy
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default=str(ROOT / "src/bvi_rotor_sim/config/hart2_default.yaml"))
    ap.add_argument("--model", default="torsion_only", choices=("torsion_only", "full"))
    a = ap.parse_args(argv)
    case = load_case(a.case)
    fw = FreeWakeInflow.from_case(case)
    base, t_base, st_base = profiled(lambda: solve_rotor(case, model=a.model, inflow=fw))
    ctrl, inverse = _controller_and_inverse(case, base)
    torque, _, _ = controller_limit_torque_nm(ctrl, inverse, controller_limit_directions(ctrl.n_u)[0][1])  # u_1, the slowest of the sweep
    fw2 = copy.deepcopy(fw)
    n0 = len(fw2.history)
    sol, t_re, st_re = profiled(lambda: solve_rotor(case, model=a.model, torque_nm=torque, inflow=fw2, initial=base))
    print(f"case {case.name} ({a.case}), model {a.model}, gust model {case.aero.gust_model}, core {case.bem.core_model}")
    print(f"\nbaseline: {t_base:.1f} s, {len(base.inflow_history)} coupling passes, {len(fw.history)} wake iterations, "
          f"{fw.n_factorisations} factorisations, converged {base.converged}\n")
    print("\n".join(phase_table(st_base, t_base)))
    print(f"\nre-solve of a command at the controller's limits (peak torque {np.abs(torque).max():.0f} N m): {t_re:.1f} s, "
          f"{len(sol.inflow_history)} passes, {len(fw2.history) - n0} wake iterations, converged {sol.converged}\n")
    print("\n".join(phase_table(st_re, t_re)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
