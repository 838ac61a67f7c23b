"""Processes on one host loading the same cached free-wake baseline (the rotor node, the controller's plant,
the identification workers): the LU-factored blade systems memory-mapped from the cache and shared, against
every process factoring its own copy (what each process did before the factors were stored).

Two loader processes run at once, as the two workers of a demo do; each loads the baseline through
baseline_cache.solved_baseline, touches every factor (one solve per instant, as a BEM sweep does) and reports
its load time and its proportional set size (Pss: shared pages counted once over the processes sharing them).
The baseline itself is solved once into the project's cache folder (cache/baselines) if it is not there.
Full run: the default case; --quick: the coarse case.
Standalone: python3 bench/bench_shared_baseline.py [--full]
"""
import multiprocessing
import sys
import time
from pathlib import Path

import numpy as np

_ROOT = Path(__file__).resolve().parents[1]
for _pkg in ("bvi_rotor_sim",):
    if str(_ROOT / "src" / _pkg) not in sys.path:
        sys.path.insert(0, str(_ROOT / "src" / _pkg))

CACHE = _ROOT / "cache" / "baselines"


def _smaps_mib() -> dict:
    """Pss and private bytes of this process (MiB), from /proc/self/smaps_rollup."""
    out = {}
    for line in Path("/proc/self/smaps_rollup").read_text().splitlines()[1:]:
        name, value = line.split(":")[0], line.split()[1]
        out[name] = int(value) / 1024
    return {"pss": out["Pss"], "private": out["Private_Clean"] + out["Private_Dirty"]}


def _loader(case_path, mode, queue, barrier):
    from bvi_rotor_sim.baseline_cache import solved_baseline
    from bvi_rotor_sim.bem.free_wake import FreeWakeInflow
    from bvi_rotor_sim.case import load_case
    from bvi_rotor_sim.solver import solve_rotor
    case = load_case(case_path)
    if mode == "private":  # each process factors its own copy, as before the factors were stored
        import bvi_rotor_sim.baseline_cache as baseline_cache
        baseline_cache._factors = lambda inflow, folder, key: inflow.factor_systems()
    t0 = time.perf_counter()
    _, inflow = solved_baseline(case, "torsion_only", "free_wake", lambda: FreeWakeInflow.from_case(case),
                                solve_rotor, cache_dir=CACHE, log=lambda _: None)
    load_s = time.perf_counter() - t0
    for sysm in inflow._systems:  # every factor paged in, as a BEM sweep reads them
        sysm["solver"].solve(np.zeros(sysm["solver"].b.shape[1]))
    barrier.wait(600)  # both loaded and paged in before either measures
    queue.put(dict(load_s=load_s, **_smaps_mib(),
                   factors_mib=sum(s["solver"].b.nbytes + s["solver"].lu[0].nbytes for s in inflow._systems) / 2 ** 20))
    barrier.wait(600)  # both alive until both have measured


def _two_loaders(case_path, mode):
    ctx = multiprocessing.get_context("spawn")
    queue, barrier = ctx.Queue(), ctx.Barrier(2)
    procs = [ctx.Process(target=_loader, args=(str(case_path), mode, queue, barrier)) for _ in range(2)]
    for p in procs:
        p.start()
    results = [queue.get(timeout=3600) for _ in procs]
    for p in procs:
        p.join(60)
    return results


def run(quick: bool = True):
    from bvi_rotor_sim.baseline_cache import solved_baseline
    from bvi_rotor_sim.bem.free_wake import FreeWakeInflow
    from bvi_rotor_sim.case import COARSE_CASE, DEFAULT_CASE, load_case
    from bvi_rotor_sim.solver import solve_rotor
    case_path = COARSE_CASE if quick else DEFAULT_CASE
    case = load_case(case_path)
    t0 = time.perf_counter()
    solved_baseline(case, "torsion_only", "free_wake", lambda: FreeWakeInflow.from_case(case), solve_rotor,
                    cache_dir=CACHE, log=print)  # solved (and its factors written) once, or loaded
    prep_s = time.perf_counter() - t0
    rows = []
    side = {mode: _two_loaders(case_path, mode) for mode in ("private", "mapped")}
    label = f"{case.name}, 2 loader processes at once"
    for mode, res in side.items():
        rows += [dict(name=f"baseline load, factors {mode}", value=float(np.median([r["load_s"] for r in res])),
                      unit="s", note=f"{label}: median of the two (factors {res[0]['factors_mib']:.0f} MiB per process"
                                     f"{'' if mode == 'mapped' else ', factored in each'})"),
                 dict(name=f"baseline memory of 2 loaders, factors {mode}", value=float(sum(r["pss"] for r in res)),
                      unit="MiB", note=f"{label}: sum of Pss after touching every factor; private MiB "
                                       + ", ".join(f"{r['private']:.0f}" for r in res) + " MiB")]
    rows.append(dict(name="baseline prepared in this run", value=prep_s, unit="s",
                     note="solved and factored once if not in cache/baselines, else loaded (not part of the ratio)"))
    return rows


if __name__ == "__main__":
    for row in run(quick="--full" not in sys.argv):
        print(row)
