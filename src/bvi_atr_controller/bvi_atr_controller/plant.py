"""The controlled plant: u -> inverse torques -> rotor simulator -> FW-H at the controller microphone -> z.

Composes bvi_rotor_sim.solver.solve_rotor, bvi_rotor_sim.torsion_only.torsion_operator, the torsion
inverse and bvi_acoustics (compute_pressure, bpf spectrum) as documented in docs/INTERFACES.md.
The baseline (u = 0, no torque) is solved once; its torsion operator defines the inverse for every u.
"""
import copy
import dataclasses
import hashlib
import json
import warnings
from dataclasses import dataclass


import numpy as np

from .harmonics import WindowSpec, check_u
from .inverse import TorsionInverse


_WARNED = set()  # (n_azimuth, z harmonics) already warned about


class PlantError(RuntimeError):
    """A rotor or acoustics evaluation that cannot give z."""


@dataclass
class PlantOutput:
    u_rad: np.ndarray
    z_db: np.ndarray  # SPL of the configured BPF harmonics at the controller microphone
    bvispl_db: float
    oaspl_db: float
    torque_nm: np.ndarray  # (2, N_psi) applied
    solution: object  # the RotorSolution


@dataclass
class Baseline:
    solution: object
    operator: object
    inverse: TorsionInverse
    output: PlantOutput = None


def _default_solver():
    from bvi_rotor_sim.solver import solve_rotor
    return solve_rotor


def _default_inflow(case):
    """The free-wake BEM (it also gives the surface pressure FW-H needs)."""
    try:
        from bvi_rotor_sim.bem.free_wake import FreeWakeInflow
    except ImportError as exc:
        raise PlantError("bvi_rotor_sim.bem.free_wake.FreeWakeInflow is not available: no surface pressure "
                         "for the acoustics") from exc
    return FreeWakeInflow.from_case(case)


def _default_operator():
    from bvi_rotor_sim.torsion_only import torsion_operator
    return torsion_operator


def acoustic_outputs(case, solution, mic_position_m, z_harmonics=(6, 17), upsample=None):
    """(z_db, bvispl_db, oaspl_db) at one microphone from a RotorSolution's surface pressure (FW-H F1A)."""
    from bvi_acoustics.f1a import compute_pressure
    from bvi_acoustics.source import AcousticSource
    from bvi_acoustics.spectra import bpf_harmonics, bvispl_db, oaspl_db
    if getattr(solution, "surface", None) is None:
        raise PlantError("rotor solution has no surface pressure (no BEM ran): cannot compute the microphone SPL")
    src = AcousticSource.from_surface(solution.surface, case.n_blades, case.omega_rad_s, case.freestream_velocity_m_s,
                                      case.speed_of_sound_m_s, case.density_kg_m3)
    sig = compute_pressure(src, np.asarray(mic_position_m, dtype=float).reshape(1, 3), upsample=upsample)
    above = [k for k in range(z_harmonics[0], z_harmonics[1] + 1) if k > sig.source_bandwidth_harmonic]
    if above and (src.n_azimuth, tuple(z_harmonics)) not in _WARNED:  # they carry solver noise, not BVI
        _WARNED.add((src.n_azimuth, tuple(z_harmonics)))
        warnings.warn(f"outputs.bpf_harmonics {list(z_harmonics)}: harmonics {above} lie above the source bandwidth "
                      f"of this case, N_psi / (2 N_b) = {sig.source_bandwidth_harmonic:g} BPF harmonics "
                      f"({src.n_azimuth} azimuth steps): give them zero weight (weights.wz_per_db2) or use a finer "
                      f"case", RuntimeWarning, stacklevel=2)
    harmonics, spl = bpf_harmonics(sig, case.n_blades)
    h = list(np.asarray(harmonics))
    want = list(range(z_harmonics[0], z_harmonics[1] + 1))
    missing = [k for k in want if k not in h]
    if missing:
        raise PlantError(f"acoustics resolves BPF harmonics {h[0]}..{h[-1]}; z needs {missing}: raise the upsampling")
    z = np.array([spl[0, h.index(k)] for k in want])
    return z, float(bvispl_db(spl, harmonics)[0]), float(oaspl_db(spl, harmonics)[0])


def plant_key(case, model: str, window: WindowSpec, mic_position_m, include_baseline_residual: bool, upsample=None) -> str:
    """Hash of every input that affects z(u) besides u: the whole rotor case, model, window, mic, inverse and FW-H options."""
    from bvi_rotor_sim.case import case_values
    blob = json.dumps({"case": case_values(case), "model": model, "window": dataclasses.asdict(window),
                       "mic_m": [float(x) for x in np.asarray(mic_position_m).reshape(-1)],
                       "baseline_residual": bool(include_baseline_residual), "upsample": upsample},
                      sort_keys=True, default=str)
    return "rotor-" + hashlib.sha256(blob.encode()).hexdigest()[:20]


class RotorPlant:
    """Callable u -> z over the rotor simulator; `key` identifies it for the database."""

    def __init__(self, case, model: str = "torsion_only", window: WindowSpec = WindowSpec(), mic_position_m=None,
                 z_harmonics=(6, 17), include_baseline_residual: bool = True, upsample=None,
                 solve=None, operator_fn=None, outputs_fn=None, inflow_fn=_default_inflow):
        if model not in ("full", "torsion_only"):
            raise PlantError(f"model={model!r}: allowed 'full', 'torsion_only'")
        if mic_position_m is None:
            from bvi_acoustics.observers import load_microphones
            mic_position_m = load_microphones().position_m[0]
        self.case, self.model, self.window = case, model, window
        self.mic_position_m = np.asarray(mic_position_m, dtype=float)
        self.z_harmonics, self.upsample = tuple(z_harmonics), upsample
        self.include_baseline_residual = include_baseline_residual
        self._solve = solve or _default_solver()
        self._inflow_fn = inflow_fn
        # The real rotor with the free wake shares its baseline with the other processes (baseline_cache).
        self._shared_baseline = solve is None and inflow_fn is _default_inflow
        # Every case warm-starts from a copy of the same converged baseline wake: order-independent results,
        # ~10x cheaper than a fresh free wake (measured coarse case: 36-52 s against 624 s).
        self._baseline_inflow = None
        self._operator_fn = operator_fn or _default_operator()
        self._outputs = outputs_fn or (lambda sol: acoustic_outputs(case, sol, self.mic_position_m, self.z_harmonics,
                                                                    upsample))
        self.key = plant_key(case, model, window, self.mic_position_m, include_baseline_residual, upsample)
        self._baseline = None

    @classmethod
    def from_case_file(cls, case_path, cfg, **kw):
        from bvi_rotor_sim.case import load_case
        return cls(load_case(case_path), cfg.model, cfg.window, z_harmonics=cfg.z_harmonics,
                   include_baseline_residual=cfg.include_baseline_residual, **kw)

    @classmethod
    def key_for(cls, case_path, cfg) -> str:
        """The plant key of a case file and config without solving anything."""
        return cls.from_case_file(case_path, cfg).key

    @property
    def baseline(self) -> Baseline:
        """Uncontrolled solution, its torsion operator (Eq. 2 linearised about it) and the inverse."""
        if self._baseline is None:
            if self._shared_baseline:
                from bvi_rotor_sim.baseline_cache import solved_baseline
                sol, inflow = solved_baseline(self.case, self.model, "free_wake", lambda: self._inflow_fn(self.case),
                                              self._solve)
                self._baseline_inflow = copy.deepcopy(inflow)
            else:
                inflow = self._inflow()
                sol = self._solve(self.case, model=self.model, **inflow)
                self._baseline_inflow = copy.deepcopy(inflow.get("inflow"))
            op = self._operator_fn(self.case, sol)
            inv = TorsionInverse(op, self.window, self.include_baseline_residual)
            self._baseline = Baseline(sol, op, inv)
        return self._baseline

    def _inflow(self):
        """The baseline's fresh inflow; after the baseline, a copy of its converged state."""
        if self._baseline_inflow is not None:
            return {"inflow": copy.deepcopy(self._baseline_inflow)}
        return {} if self._inflow_fn is None else {"inflow": self._inflow_fn(self.case)}

    @property
    def inverse(self) -> TorsionInverse:
        return self.baseline.inverse

    def evaluate(self, u_rad) -> PlantOutput:
        """Rotor + acoustics for u. Choice: u = 0 is re-solved from the baseline like every other u (same
        warm start and iteration path; the fresh baseline differs by the free wake's convergence noise,
        up to 0.3 dB at BPF 6-11 on the coarse case, as large as the effect of 0.2 deg of twist)."""
        u = check_u(u_rad, self.window)
        base = self.baseline
        if not np.any(u) and base.output is not None:
            return base.output
        torque = base.inverse.torque_nm(u)
        sol = self._solve(self.case, model=self.model, torque_nm=torque, initial=base.solution, **self._inflow())
        z, bvispl, oaspl = self._outputs(sol)
        out = PlantOutput(u, np.asarray(z, dtype=float), bvispl, oaspl, torque, sol)
        if not np.any(u):
            base.output = out
        return out

    def __call__(self, u_rad):
        return self.evaluate(u_rad).z_db


_PLANTS = {}


def evaluate_control(case, model, u, baseline=None, **plant_options):
    """z (dB) for u on the rotor simulator; `baseline` is a RotorPlant to reuse (else one is cached per plant key)."""
    plant = baseline
    if plant is None:
        plant = RotorPlant(case, model, **plant_options)
        plant = _PLANTS.setdefault(plant.key, plant)
    return plant(u)
