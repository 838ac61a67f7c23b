"""The converged uncontrolled solution and its inflow state, solved once and shared between processes.

The rotor node, the controller's plant and every identification worker start from the same baseline.
With a cache folder (RotorResponse passes it: its argument, or the environment variable BVI_BASELINE_CACHE
that `bvi.py` sets for the nodes it starts) the first process solves it under a file lock and the others
wait and load it, instead of all solving it at once on the same cores. The key covers the whole case,
the model, the inflow model and the rotor package's source code. The zero command's re-solve from the
baseline (the uncontrolled solution on the path of every command) is shared the same way.
"""
import fcntl
import shutil
import hashlib
import json
import os
import pickle
import time
from contextlib import contextmanager
from pathlib import Path

from .provenance import package_sources, source_digest

CACHE_ENV = "BVI_BASELINE_CACHE"  # read by response.RotorResponse, set by the launcher


def core_source_files() -> list:
    """The rotor package's Python sources that take part in a solution (also the controller's database key)."""
    import bvi_rotor_sim
    return package_sources(bvi_rotor_sim)


def code_hash() -> str:
    """Digest of the numerical core's Python sources (a change there invalidates every cached baseline)."""
    return source_digest(core_source_files())


def baseline_key(case, model: str, inflow_name: str) -> str:
    from .case import case_values
    blob = json.dumps({"case": case_values(case), "model": model, "inflow": inflow_name, "code": code_hash()},
                      sort_keys=True, default=str)
    return f"baseline-{model}-{inflow_name}-" + hashlib.sha256(blob.encode()).hexdigest()[:20]


@contextmanager
def _exclusive(folder: Path, key: str):
    """Hold `<key>.lock` in folder (created): one process computes, the others wait here, then load.
    Yields the seconds waited for the lock."""
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / f"{key}.lock", "w") as lock:
        t0 = time.perf_counter()
        fcntl.flock(lock, fcntl.LOCK_EX)
        yield time.perf_counter() - t0


def _load(path: Path, key: str, log, what: str = "baseline"):
    """The dict stored at path under key, or None (said in the log) if absent, of another key or unreadable."""
    if not path.exists():
        return None
    try:
        with open(path, "rb") as fh:
            stored = pickle.load(fh)
        if stored.get("key") == key:
            return stored
        log(f"{what}: {path} holds key {stored.get('key')!r}, not {key!r}: solving again")
    except (OSError, EOFError, pickle.UnpicklingError, AttributeError, KeyError) as exc:
        log(f"{what}: {path} unreadable ({type(exc).__name__}: {exc}): solving again")
    return None


def _store(path: Path, payload: dict):
    """Write payload to path atomically (a reader never sees half a file)."""
    tmp = path.with_suffix(f".tmp{os.getpid()}")
    with open(tmp, "wb") as fh:
        pickle.dump(payload, fh, protocol=pickle.HIGHEST_PROTOCOL)
    os.replace(tmp, path)


def solved_baseline(case, model: str, inflow_name: str, make_inflow, solve, cache_dir=None, log=print):
    """(solution, inflow) of the uncontrolled case: solve(case, model=, inflow=make_inflow()), or the
    cached result for the same key. The returned inflow is the converged state (LU factors rebuilt)."""
    if not cache_dir:
        inflow = make_inflow()
        return solve(case, model=model, inflow=inflow), inflow
    folder = Path(cache_dir)
    key = baseline_key(case, model, inflow_name)
    path = folder / f"{key}.pkl"
    with _exclusive(folder, key) as waited:
        stored = _load(path, key, log)
        if stored is not None:
            inflow = stored["inflow"]
            _factors(inflow, folder, key)
            log(f"baseline: loaded {path} (waited {waited:.1f} s for the lock)")
            return stored["solution"], inflow
        inflow = make_inflow()
        solution = solve(case, model=model, inflow=inflow)
        inflow = inflow.portable() if hasattr(inflow, "portable") else inflow  # what the model stores of itself
        _store(path, {"key": key, "solution": solution, "inflow": inflow})
        _factors(inflow, folder, key)  # as the loading processes do: the same state everywhere
        log(f"baseline: solved and stored {path}")
        return solution, inflow


def uncontrolled_solution(case, model: str, inflow_name: str, solve_zero, cache_dir, log=print):
    """The zero command's solution, solve_zero() (the re-solve from the baseline that every command takes),
    once per cache folder: the rotor node, the plant and the workers of a run all need it at their start,
    and it is the same computation in each."""
    folder = Path(cache_dir)
    key = baseline_key(case, model, inflow_name) + "-zero-command"
    path = folder / f"{key}.pkl"
    with _exclusive(folder, key) as waited:
        stored = _load(path, key, log, "uncontrolled solution")
        if stored is not None:
            log(f"uncontrolled solution: loaded {path} (waited {waited:.1f} s for the lock)")
            return stored["solution"]
        solution = solve_zero()
        _store(path, {"key": key, "solution": solution})
        log(f"uncontrolled solution: solved and stored {path}")
        return solution


def _factors(inflow, folder: Path, key: str):
    """Give a loaded inflow state its factored systems (a free wake's LU factors, the bulk of its memory):
    memory-mapped from `<key>.factors/` beside the pickle, shared read-only by every process of the host;
    the first process (under the lock) factors them and writes the folder."""
    if getattr(inflow, "geometry", None) is None or not hasattr(inflow, "factor_systems"):
        return
    where = folder / f"{key}.factors"
    if inflow.map_factors(where):
        return
    inflow.factor_systems()
    tmp = folder / f"{key}.factors.tmp{os.getpid()}"
    inflow.save_factors(tmp)
    shutil.rmtree(where, ignore_errors=True)
    os.replace(tmp, where)
    inflow.map_factors(where)  # this process shares the mapped copy too (its private factors are dropped)
