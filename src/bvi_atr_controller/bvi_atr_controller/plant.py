"""The controlled plant: u -> inverse torques -> rotor simulator -> FW-H at the controller microphone -> z.

Composes bvi_rotor_sim.response.RotorResponse (the rotor node's path from a command to a solution),
bvi_rotor_sim.torsion_only.torsion_operator, the torsion inverse and bvi_acoustics.evaluate (the
acoustics node's pipeline), as documented in docs/INTERFACES.md. The baseline (u = 0, no torque) is
solved once; its torsion operator defines the inverse for every u.
"""
import dataclasses
import hashlib
import json
from dataclasses import dataclass

import numpy as np

from .harmonics import ControlLayout, WindowSpec, check_u
from .inverse import TorsionInverse


class PlantError(RuntimeError):
    """A rotor or acoustics evaluation that cannot give z."""


@dataclass
class PlantOutput:
    u_rad: np.ndarray
    z_db: np.ndarray  # SPL of the configured BPF harmonics at each configured microphone, concatenated
    bvispl_db: float  # at the first configured microphone
    oaspl_db: float
    torque_nm: np.ndarray  # (2, N_psi) applied
    solution: object  # the RotorSolution


@dataclass
class Baseline:
    solution: object
    operator: object
    inverse: TorsionInverse
    output: PlantOutput = None


_FREE_WAKE = "free_wake"  # the default inflow: the BEM with its free wake (it gives the surface pressure)


def _default_operator():
    from bvi_rotor_sim.torsion_only import torsion_operator
    return torsion_operator


def acoustic_outputs(case, solution, mic_position_m, z_harmonics=(6, 17), upsample=None):
    """(z_db, bvispl_db, oaspl_db) from a RotorSolution's surface pressure, through the acoustics node's
    pipeline (bvi_acoustics.evaluate.microphone_levels): z concatenates the z harmonics of every microphone
    of mic_position_m ((3,) or (N_m, 3)), the levels are the first microphone's."""
    from bvi_acoustics.evaluate import microphone_levels
    from bvi_acoustics.observers import Microphones
    from bvi_acoustics.source import AcousticSource
    from bvi_acoustics.spectra import stacked_outputs
    if getattr(solution, "surface", None) is None:
        raise PlantError("rotor solution has no surface pressure (no BEM ran): cannot compute the microphone SPL")
    src = AcousticSource.from_surface(solution.surface, case.rotor.n_blades, case.rotor.omega_rad_s, case.freestream_velocity_m_s,
                                      case.air.speed_of_sound_m_s, case.air.density_kg_m3)
    pos = np.asarray(mic_position_m, dtype=float).reshape(-1, 3)
    mic = Microphones([f"mic{i}" for i in range(len(pos))], pos)
    try:
        res = microphone_levels(src, mic, z_harmonics=tuple(z_harmonics), upsample=upsample)
        z = stacked_outputs(res.spl_db, res.harmonics, tuple(z_harmonics))
    except ValueError as exc:  # z harmonics beyond the resolved spectrum
        raise PlantError(f"{exc}: raise the upsampling") from None
    return z, float(res.bvispl_db[0]), float(res.oaspl_db[0])


def plant_key(case, model: str, window, mic_position_m, include_baseline_residual: bool, upsample=None) -> str:
    """Hash of every input that affects z(u) besides u: the whole rotor case, model, windows, microphones,
    inverse and FW-H options. One window hashes as its WindowSpec alone, so the paper's layout keeps its key."""
    from bvi_rotor_sim.case import case_values
    layout = ControlLayout.of(window)
    windows = (dataclasses.asdict(layout.windows[0]) if len(layout.windows) == 1
               else [{"label": l, **dataclasses.asdict(w)} for w, l in zip(layout.windows, layout.labels)])
    blob = json.dumps({"case": case_values(case), "model": model, "window": windows,
                       "mic_m": [float(x) for x in np.asarray(mic_position_m).reshape(-1)],
                       "baseline_residual": bool(include_baseline_residual), "upsample": upsample},
                      sort_keys=True, default=str)
    return "rotor-" + hashlib.sha256(blob.encode()).hexdigest()[:20]


class RotorPlant:
    """Callable u -> z over the rotor simulator; `key` identifies it for the database."""

    def __init__(self, case, model: str = "torsion_only", window: WindowSpec = WindowSpec(), mic_position_m=None,
                 z_harmonics=(6, 17), include_baseline_residual: bool = True, upsample=None,
                 solve=None, operator_fn=None, outputs_fn=None, inflow_fn=_FREE_WAKE):
        if model not in ("full", "torsion_only"):
            raise PlantError(f"model={model!r}: allowed 'full', 'torsion_only'")
        if mic_position_m is None:
            from bvi_acoustics.observers import load_microphones
            mic_position_m = load_microphones().position_m[0]
        self.case, self.model, self.window = case, model, window
        self.mic_position_m = np.asarray(mic_position_m, dtype=float)
        self.z_harmonics, self.upsample = tuple(z_harmonics), upsample
        self.include_baseline_residual = include_baseline_residual
        # The rotor node's path from a command to a solution (baseline once, shared with the other processes;
        # every case from a copy of the converged baseline wake). solve / inflow_fn: stand-ins for tests.
        from bvi_rotor_sim.response import RotorResponse
        new_inflow = None if inflow_fn == _FREE_WAKE else (lambda: inflow_fn(case) if inflow_fn else None)
        self.response = RotorResponse(case, model, _FREE_WAKE, solve=solve, new_inflow=new_inflow)
        self._operator_fn = operator_fn or _default_operator()
        self._outputs = outputs_fn or (lambda sol: acoustic_outputs(case, sol, self.mic_position_m, self.z_harmonics,
                                                                    upsample))
        self.key = plant_key(case, model, window, self.mic_position_m, include_baseline_residual, upsample)
        self._baseline = None

    @classmethod
    def from_case_file(cls, case_path, cfg, **kw):
        """The plant of a case file and controller config; it hears the config's microphones
        (outputs.microphones, in the observer file plant.observers_file, as the acoustics node does)."""
        from bvi_acoustics.observers import load_microphones
        from bvi_rotor_sim.case import load_case
        mics = load_microphones(cfg.observers_file or None)
        pos = np.array([mics.position_m[mics.names.index(m)] for m in cfg.microphones])
        kw.setdefault("mic_position_m", pos[0] if len(pos) == 1 else pos)  # one microphone: its (3,) position
        return cls(load_case(case_path), cfg.model, cfg.window, z_harmonics=cfg.z_harmonics,
                   include_baseline_residual=cfg.include_baseline_residual, **kw)

    @property
    def baseline(self) -> Baseline:
        """Uncontrolled solution, its torsion operator (Eq. 2 linearised about it) and the inverse."""
        if self._baseline is None:
            sol = self.response.baseline
            op = self._operator_fn(self.case, sol)
            inv = TorsionInverse(op, self.window, self.include_baseline_residual)
            self._baseline = Baseline(sol, op, inv)
        return self._baseline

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
        sol = self.response.solve(torque)
        z, bvispl, oaspl = self._outputs(sol)
        out = PlantOutput(u, np.asarray(z, dtype=float), bvispl, oaspl, torque, sol)
        if not np.any(u):
            base.output = out
        return out

    def __call__(self, u_rad):
        return self.evaluate(u_rad).z_db
