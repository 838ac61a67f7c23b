"""The rotor's periodic response to an actuator torque command, the one path from a command to a solution.

The uncontrolled baseline is solved once (shared between the processes of a run through baseline_cache
when a cache folder is given); every command is then re-solved from the baseline solution and a copy of
its converged inflow state (warm start). The copy policy makes each result independent of the order of
the commands (a free wake left behind by one command never seeds the next) and is ~10x cheaper than a
fresh free wake (coarse case, measured: 36-52 s against 624 s). The rotor node and the controller's
identification plant both use this object, so a command gives in the loop the solution the
identification database was built from.
"""
import copy
import os

import numpy as np

from .baseline_cache import CACHE_ENV, solved_baseline, uncontrolled_solution
from .inflow import make_inflow


class RotorResponse:
    """torque_nm (2, N_psi) or None -> RotorSolution of `case` under `model` with the `inflow` model.

    cache_dir: folder of solved baselines shared by the processes of a run; None takes the environment
    variable BVI_BASELINE_CACHE (what the launcher sets for every node it starts), unset = no cache.
    solve, new_inflow: stand-ins for solve_rotor(case, model=, torque_nm=, initial=, inflow=) and for the
    inflow model's constructor (() -> inflow object, or None to let the solver choose), for tests;
    with either the baseline is solved here, never cached (the cache key knows only the real solver).
    """

    def __init__(self, case, model: str = "torsion_only", inflow: str = "free_wake", *, solve=None,
                 new_inflow=None, cache_dir=None, log=print):
        self.case, self.model, self.inflow_name = case, model, inflow
        if solve is None:
            from .solver import solve_rotor
            self._solve = solve_rotor
        else:
            self._solve = solve
        self._new_inflow = new_inflow or (lambda: make_inflow(inflow, case))
        stand_in = solve is not None or new_inflow is not None
        self.cache_dir = None if stand_in else (cache_dir if cache_dir is not None else os.environ.get(CACHE_ENV))
        self._log = log
        self._baseline = None
        self._baseline_inflow = None  # the converged baseline state, copied for every command

    @property
    def baseline(self):
        """The uncontrolled solution (solved, or loaded from the cache, on first use)."""
        if self._baseline is None:
            if self.cache_dir:
                solution, inflow = solved_baseline(self.case, self.model, self.inflow_name, self._new_inflow,
                                                   self._solve, cache_dir=self.cache_dir, log=self._log)
            else:
                inflow = self._new_inflow()
                solution = self._solve(self.case, model=self.model, **self._inflow_kw(inflow))
            self._baseline_inflow = copy.deepcopy(inflow)
            self._baseline = solution
        return self._baseline

    @staticmethod
    def _inflow_kw(inflow) -> dict:
        return {} if inflow is None else {"inflow": inflow}

    def solve(self, torque_nm, prepare=None):
        """The periodic solution under torque_nm, warm-started from the baseline and a copy of its inflow.
        prepare(inflow): called with that copy before the solve (a benchmark's progress hook and counters).
        With a cache folder the zero command is solved once and shared (baseline_cache.uncontrolled_solution)."""
        if prepare is None and self.cache_dir and torque_nm is not None and not np.any(torque_nm):
            return uncontrolled_solution(self.case, self.model, self.inflow_name,
                                         lambda: self._resolve(torque_nm), self.cache_dir, log=self._log)
        return self._resolve(torque_nm, prepare)

    def _resolve(self, torque_nm, prepare=None):
        base = self.baseline
        inflow = None if self._baseline_inflow is None else copy.deepcopy(self._baseline_inflow)
        if prepare is not None and inflow is not None:
            prepare(inflow)
        return self._solve(self.case, model=self.model, torque_nm=torque_nm, initial=base,
                           **self._inflow_kw(inflow))
