"""Shared baseline (bvi_rotor_sim.baseline_cache): solved once, loaded identically, keyed, locked."""
import multiprocessing
import pickle
from pathlib import Path

import numpy as np
import pytest

from bvi_rotor_sim.baseline_cache import baseline_key, solved_baseline
from bvi_rotor_sim.case import load_case
from bvi_rotor_sim.inflow import UniformInflow
from bvi_rotor_sim.solver import solve_rotor

ROOT = Path(__file__).resolve().parents[2]
CASE = ROOT / "src/bvi_rotor_sim/config/hart2_default.yaml"


def _counting_solve(log_path):
    def solve(case, model, inflow):
        with open(log_path, "a") as fh:
            fh.write("solve\n")
        return solve_rotor(case, model=model, inflow=inflow)
    return solve


def _worker(cache_dir, log_path, out_path):
    case = load_case(CASE)
    sol, _ = solved_baseline(case, "torsion_only", "uniform", lambda: UniformInflow(case), _counting_solve(log_path),
                             cache_dir=cache_dir, log=lambda _: None)
    np.save(out_path, sol.cn_m2)


def test_second_call_loads_the_same_solution(tmp_path):
    case = load_case(CASE)
    log = tmp_path / "solves.txt"
    make = lambda: UniformInflow(case)
    first, _ = solved_baseline(case, "torsion_only", "uniform", make, _counting_solve(log), cache_dir=tmp_path)
    second, inflow = solved_baseline(case, "torsion_only", "uniform", make, _counting_solve(log), cache_dir=tmp_path)
    assert log.read_text().count("solve") == 1
    np.testing.assert_array_equal(first.cn_m2, second.cn_m2)
    np.testing.assert_array_equal(first.state["q"], second.state["q"])
    assert isinstance(inflow, UniformInflow)


def test_key_covers_case_model_and_inflow(tmp_path):
    case = load_case(CASE)
    other = case.replace(trim={"thrust_n": case.trim.thrust_n + 1.0})
    keys = {baseline_key(case, "torsion_only", "uniform"), baseline_key(other, "torsion_only", "uniform"),
            baseline_key(case, "full", "uniform"), baseline_key(case, "torsion_only", "free_wake")}
    assert len(keys) == 4
    # A file holding another key is not trusted: solved again.
    log = tmp_path / "solves.txt"
    make = lambda: UniformInflow(case)
    solved_baseline(case, "torsion_only", "uniform", make, _counting_solve(log), cache_dir=tmp_path)
    path = tmp_path / f"{baseline_key(case, 'torsion_only', 'uniform')}.pkl"
    stored = pickle.loads(path.read_bytes())
    stored["key"] = "baseline-something-else"
    path.write_bytes(pickle.dumps(stored))
    solved_baseline(case, "torsion_only", "uniform", make, _counting_solve(log), cache_dir=tmp_path)
    assert log.read_text().count("solve") == 2


def test_concurrent_processes_solve_once(tmp_path):
    """Three processes at once: one solves under the lock, the others wait and load the same result."""
    log = tmp_path / "solves.txt"
    ctx = multiprocessing.get_context("spawn")
    procs = [ctx.Process(target=_worker, args=(str(tmp_path / "cache"), str(log), str(tmp_path / f"cn{k}.npy")))
             for k in range(3)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(120)
        assert p.exitcode == 0
    assert log.read_text().count("solve") == 1
    ref = np.load(tmp_path / "cn0.npy")
    for k in (1, 2):
        np.testing.assert_array_equal(np.load(tmp_path / f"cn{k}.npy"), ref)


def _coarse_free_wake_baseline():
    """(case, make, solve, kin) of a short coarse free-wake baseline (two wake relaxations)."""
    from bvi_rotor_sim.bem.free_wake import FreeWakeInflow
    from bvi_rotor_sim.bem.rigid import rigid_kinematics
    from bvi_rotor_sim.bem.settings import BemRotor, BemSettings

    case = load_case(CASE)
    rotor = BemRotor.from_case(case)
    st = BemSettings.coarse(max_iterations=2, iterations_per_pass=1)
    kin = lambda coll: rigid_kinematics(rotor, st.n_azimuth, collective_rad=np.radians(coll),
                                        twist_rad=np.radians(-8.0), thrust_n=3300.0)

    def solve(case, model, inflow):
        inflow.update(kin(4.5))
        return "solution"
    return case, (lambda: FreeWakeInflow(rotor, st)), solve, kin


@pytest.mark.slow
def test_free_wake_state_round_trip(tmp_path):
    """A free-wake inflow stored without its LU factors and loaded (factors mapped from the cache)
    continues exactly like the process that solved it."""
    case, make, solve, kin = _coarse_free_wake_baseline()
    _, solved = solved_baseline(case, "torsion_only", "fw-test", make, solve, cache_dir=tmp_path)
    _, loaded = solved_baseline(case, "torsion_only", "fw-test", make, solve, cache_dir=tmp_path)
    assert loaded is not solved and loaded._systems is not None
    solved.update(kin(4.7))
    loaded.update(kin(4.7))
    np.testing.assert_array_equal(solved.wake.mu, loaded.wake.mu)
    np.testing.assert_array_equal(solved.surface_pressure().pressure_pa, loaded.surface_pressure().pressure_pa)


@pytest.mark.slow
def test_free_wake_factors_are_mapped_read_only_and_solve_alike(tmp_path, monkeypatch):
    """The LU-factored blade systems are written once beside the baseline and memory-mapped read-only by
    every process that loads it (one copy in the page cache per host), without factoring them again; a
    state over the mapped factors continues bit for bit like one that factored its own."""
    import copy

    from bvi_rotor_sim.bem.free_wake import FreeWakeInflow
    case, make, solve, kin = _coarse_free_wake_baseline()
    _, solved = solved_baseline(case, "torsion_only", "fw-test", make, solve, cache_dir=tmp_path)
    folder = tmp_path / f"{baseline_key(case, 'torsion_only', 'fw-test')}.factors"
    assert {p.name for p in folder.iterdir()} == {"b.npy", "lu.npy", "piv.npy", "systems.pkl"}
    own = copy.deepcopy(solved)
    own.factor_systems()  # private factors at the same geometry: the reference
    with monkeypatch.context() as m:
        m.setattr(FreeWakeInflow, "factor_systems", lambda self: pytest.fail("factored again on loading"))
        _, loaded = solved_baseline(case, "torsion_only", "fw-test", make, solve, cache_dir=tmp_path)
    for state in (solved, loaded):
        for sysm in state._systems:
            lu, piv = sysm["solver"].lu
            assert isinstance(lu, np.memmap) and not lu.flags.writeable and lu.flags.f_contiguous
            assert isinstance(sysm["solver"].b, np.memmap)
    for sa, sb in zip(loaded._systems, own._systems):
        np.testing.assert_array_equal(sa["solver"].lu[0], sb["solver"].lu[0])
        np.testing.assert_array_equal(sa["solver"].lu[1], sb["solver"].lu[1])
    for state in (loaded, own):
        state.update(kin(4.7))
    np.testing.assert_array_equal(loaded.wake.mu, own.wake.mu)
    np.testing.assert_array_equal(loaded.surface_pressure().pressure_pa, own.surface_pressure().pressure_pa)


@pytest.mark.slow
def test_free_wake_factors_of_another_geometry_are_not_used(tmp_path):
    """A factors folder that does not belong to the state's geometry (or is unreadable) is refused: the
    loader factors its own and writes the folder again."""
    case, make, solve, kin = _coarse_free_wake_baseline()
    _, solved = solved_baseline(case, "torsion_only", "fw-test", make, solve, cache_dir=tmp_path)
    folder = tmp_path / f"{baseline_key(case, 'torsion_only', 'fw-test')}.factors"
    moved = make()
    moved.update(kin(6.0))
    assert not moved.map_factors(folder)  # another blade position: not these factors
    (folder / "systems.pkl").write_bytes(b"not a pickle")
    assert not solved.map_factors(folder)
    _, loaded = solved_baseline(case, "torsion_only", "fw-test", make, solve, cache_dir=tmp_path)
    assert isinstance(loaded._systems[0]["solver"].lu[0], np.memmap)  # factored, written, mapped again
    assert solved.map_factors(folder)


def test_code_hash_covers_the_numerical_core_not_the_node(tmp_path):
    """The digest of a copy of the package: an edit of the node leaves it, an edit of the wake changes it,
    and the copy's digest equals the original's (files are named inside their package)."""
    import shutil
    from types import SimpleNamespace

    import bvi_rotor_sim
    from bvi_rotor_sim import baseline_cache
    from bvi_rotor_sim.provenance import package_sources, source_digest
    src = Path(bvi_rotor_sim.__file__).resolve().parent
    pkg = tmp_path / "bvi_rotor_sim"
    shutil.copytree(src, pkg, ignore=shutil.ignore_patterns("__pycache__"))
    copy = SimpleNamespace(__file__=str(pkg / "__init__.py"), OUTSIDE_RESULTS=bvi_rotor_sim.OUTSIDE_RESULTS)
    digest = lambda: source_digest(package_sources(copy))
    before = digest()
    assert before == baseline_cache.code_hash()
    (pkg / "node.py").write_text((pkg / "node.py").read_text() + "\n# ROS layer edit\n")
    assert digest() == before
    (pkg / "bem" / "wake.py").write_text((pkg / "bem" / "wake.py").read_text() + "\n# core edit\n")
    assert digest() != before


def test_zero_command_solved_once_per_cache_folder(tmp_path, monkeypatch):
    """RotorResponse.solve(0) with a cache folder: the first process solves the zero command from the baseline
    and stores it, the next loads the same solution; other commands and a response without a folder solve."""
    from bvi_rotor_sim.baseline_cache import CACHE_ENV
    from bvi_rotor_sim.response import RotorResponse
    monkeypatch.delenv(CACHE_ENV, raising=False)
    case = load_case(CASE)
    zero = np.zeros((2, case.discretisation.n_azimuth))
    logs = []
    a = RotorResponse(case, "torsion_only", "uniform", cache_dir=str(tmp_path), log=logs.append).solve(zero)
    b = RotorResponse(case, "torsion_only", "uniform", cache_dir=str(tmp_path), log=logs.append).solve(zero)
    said = [line.split(" /")[0] for line in logs if line.startswith("uncontrolled")]
    assert said == ["uncontrolled solution: solved and stored", "uncontrolled solution: loaded"], logs
    np.testing.assert_array_equal(a.cn_m2, b.cn_m2)
    assert len(list(tmp_path.glob("*-zero-command.pkl"))) == 1
    response = RotorResponse(case, "torsion_only", "uniform", cache_dir=str(tmp_path), log=logs.append)
    pushed = response.solve(zero + 20.0)
    assert len(logs) == 4 and not np.allclose(pushed.cn_m2, a.cn_m2)  # a baseline load, no zero-command line
    uncached = RotorResponse(case, "torsion_only", "uniform", log=logs.append).solve(zero)
    assert len(logs) == 4
    np.testing.assert_allclose(uncached.cn_m2, a.cn_m2, rtol=1e-12, atol=1e-12)
