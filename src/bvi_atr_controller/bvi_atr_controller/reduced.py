"""Reduced-order response of the rotor to the controller's input u, for a loop that answers in real time.

Built from high-fidelity (free-wake) solutions of the same rotor model, the identification cases: every
field the rotor publishes (the BladeState arrays and the SurfacePressure pressure and panel geometry) is,
per input, a quadratic in that input, and the inputs superpose,

    f(u) = f(0) + sum_j (a_j u_j + b_j u_j^2),

the structure of the controller's own pairwise polynomials (paper Sec. 3.3), but on the fields the
acoustics turns into z instead of on z. The coefficients are least squares over the single-input cases;
the combined cases are what the superposition error is measured on.

After a command the published fields move from the state in force to the new prediction over a few
revolutions (Settling): the slowest torsion mode of the only-torsion model (its Floquet multiplier over
one revolution, from the paper's Eq. 2 about the baseline), and a first-order wake lag.
It lives with the identification, whose cases are its data, outside the plant chain that keys the
databases (PLANT_CHAIN): it changes no case's result. No ROS here.
"""
import dataclasses
from pathlib import Path

import numpy as np
from scipy.linalg import expm

# BladeState fields that depend on u (the rest, the grid and the counters, are the base solution's)
STATE_FIELDS = ("cn_m2", "torsion_rad", "flap_m", "lag_m", "torsion_modal", "hub_loads", "hub_loads_nbrev_amplitude",
                "thrust_n", "trim_controls_rad", "cn", "cm", "tip_torsion_rad")
SURFACE_FIELDS = ("pressure_pa", "panel_centroid_m", "panel_normal")
# Choice: the wake lag is one revolution. The vortices the blades meet in BVI were trailed 150-530 deg of age
# earlier (docs/AIRLOADS.md, wake_miss), about one revolution: the wake trailed under a new command reaches them
# over that time; a first-order lag of one revolution is 95 % settled after three.
WAKE_LAG_REVOLUTIONS = 1.0


class ReducedModelError(ValueError):
    """Cases that do not determine the model (an input without two single-input cases, mismatched fields)."""


def fields_of(solution) -> dict:
    """The u-dependent fields of a RotorSolution as float64 arrays ('surface.<name>' for the surface's)."""
    out = {}
    for name in STATE_FIELDS:
        value = getattr(solution, name, None)
        if value is not None:
            out[name] = np.array(value, dtype=float)
    surface = getattr(solution, "surface", None)
    if surface is not None:
        for name in SURFACE_FIELDS:
            out[f"surface.{name}"] = np.array(getattr(surface, name), dtype=float)
    return out


def with_fields(solution, fields: dict, **values):
    """A copy of `solution` with `fields` (as fields_of gives them) in place; panel normals renormalised."""
    state = {k: (float(v) if np.ndim(v) == 0 else v) for k, v in fields.items() if not k.startswith("surface.")}
    surface = solution.surface
    surf = {k.split(".", 1)[1]: v for k, v in fields.items() if k.startswith("surface.")}
    if surface is not None and surf:
        if "panel_normal" in surf:
            n = surf["panel_normal"]
            surf["panel_normal"] = n / np.linalg.norm(n, axis=-1, keepdims=True)
        surface = dataclasses.replace(surface, **surf)
    return dataclasses.replace(solution, surface=surface, **state, **values)


def case_fields_folder(cache_dir) -> Path:
    """Where the identification workers keep each case's fields: <cache_dir>/identification/fields/<case key>.npz
    (the controller's case key: plant key, model and u)."""
    return Path(cache_dir) / "identification" / "fields"


def save_case_fields(path, u_rad, solution) -> Path:
    """One identification case's fields (float32: the model's error is far above its rounding) and u."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.npz")
    np.savez(tmp, u_rad=np.asarray(u_rad, dtype=float),
             **{k: np.asarray(v, dtype=np.float32) for k, v in fields_of(solution).items()})
    tmp.replace(path)  # whole or absent: a reader never sees a half-written case
    return path


def load_case_fields(paths) -> list:
    """[(u_rad, fields)] of the case files `paths` (ReducedModelError naming a missing one)."""
    out = []
    for path in map(Path, paths):
        if not path.exists():
            raise ReducedModelError(f"{path}: no fields saved for this case")
        with np.load(path) as data:
            out.append((np.asarray(data["u_rad"], float),
                        {k: np.asarray(data[k], float) for k in data.files if k != "u_rad"}))
    return out


@dataclasses.dataclass
class ReducedResponse:
    """f(u) = base + sum_j (linear[j] u_j + quadratic[j] u_j^2), field by field (see the module)."""
    base: dict  # name -> array, the u = 0 fields
    linear: dict  # name -> (n_u, *shape)
    quadratic: dict  # name -> (n_u, *shape)
    n_inputs: int

    @classmethod
    def fit(cls, cases) -> "ReducedResponse":
        """From [(u, fields)]: the u = 0 case and, per input, at least two single-input cases at distinct
        amplitudes; combined cases (several inputs at once) are not used."""
        if not cases:
            raise ReducedModelError("no cases")
        n_u = np.asarray(cases[0][0]).size
        zero = [f for u, f in cases if not np.any(u)]
        if not zero:
            raise ReducedModelError("no u = 0 case among the cases")
        base = zero[0]
        names = sorted(base)
        linear, quadratic = {}, {}
        for name in names:
            linear[name] = np.zeros((n_u,) + np.shape(base[name]))
            quadratic[name] = np.zeros_like(linear[name])
        for j in range(n_u):
            single = [(float(u[j]), f) for u, f in cases
                      if np.asarray(u).size == n_u and u[j] != 0 and np.count_nonzero(u) == 1]
            if len({a for a, _ in single}) < 2:
                raise ReducedModelError(f"input {j}: {len(single)} single-input case(s) at distinct amplitudes, "
                                        "need 2 for a quadratic")
            a = np.array([s for s, _ in single])
            basis = np.stack([a, a * a], axis=1)  # (n_cases, 2): the quadratic through the base point
            pinv = np.linalg.pinv(basis)
            for name in names:
                try:
                    d = np.stack([np.asarray(f[name], float) - base[name] for _, f in single])
                except (KeyError, ValueError) as exc:
                    raise ReducedModelError(f"field {name}: missing or of another shape in a case ({exc})") from None
                coef = np.tensordot(pinv, d, axes=1)
                linear[name][j], quadratic[name][j] = coef[0], coef[1]
        return cls({k: np.asarray(base[k], float) for k in names}, linear, quadratic, n_u)

    def predict(self, u_rad) -> dict:
        u = np.asarray(u_rad, dtype=float).reshape(-1)
        if u.size != self.n_inputs:
            raise ReducedModelError(f"u has {u.size} values, the model {self.n_inputs}")
        return {k: self.base[k] + np.tensordot(u, self.linear[k], axes=1) + np.tensordot(u * u, self.quadratic[k], axes=1)
                for k in self.base}

    def errors(self, cases) -> list:
        """Per case: {field: missed_share(prediction, case, base)} (the share of the change it misses)."""
        return [{k: missed_share(pred[k], f[k], self.base[k]) for k in self.base}
                for pred, f in ((self.predict(u), f) for u, f in cases)]


def missed_share(predicted, actual, base) -> float:
    """RMS(predicted - actual) / RMS(actual - base): the share of a field's change from `base` that a
    prediction misses; NaN where the field does not change (nothing to miss)."""
    actual = np.asarray(actual, float)
    change = float(np.sqrt(np.mean((actual - np.asarray(base, float)) ** 2)))
    miss = float(np.sqrt(np.mean((np.asarray(predicted, float) - actual) ** 2)))
    return miss / change if change > 0 else float("nan")


def held_out_z_errors(model: ReducedResponse, plant, held_out) -> list:
    """The reduced model against free-wake cases it was not fitted to: per (u, fields, z_db) of `held_out`,
    the prediction's z at the plant's controller microphone (the plant's own acoustics: plant.acoustic_outputs)
    against the case's z. Rows: u, z_rms_db, z_max_db and the cn_m2 share missed (errors)."""
    from .plant import acoustic_outputs
    base = plant.baseline.solution
    rows = []
    for u, fields, z in held_out:
        predicted = with_fields(base, model.predict(u))
        z_pred = acoustic_outputs(plant.case, predicted, plant.mic_position_m, plant.z_harmonics, plant.upsample)[0]
        dz = np.asarray(z_pred, float) - np.asarray(z, float)
        rows.append(dict(u_rad=[float(x) for x in u], z_rms_db=float(np.sqrt(np.mean(dz ** 2))),
                         z_max_db=float(np.max(np.abs(dz))), cn_m2_missed=model.errors([(u, fields)])[0]["cn_m2"]))
    return rows


def blend(prev: dict, target: dict, settled: float) -> dict:
    """prev + settled (target - prev), field by field (settled in [0, 1])."""
    return {k: prev[k] + settled * (target[k] - prev[k]) for k in target}


def torsion_floquet_multiplier(operator) -> float:
    """Largest Floquet multiplier modulus of the homogeneous only-torsion equation (paper Eq. 2,
    M qdd + C qd + K q = 0, periodic coefficients on the azimuth grid, each held over its step) over one
    revolution: the factor by which the slowest torsion transient decays per revolution (Floquet theory;
    e.g. Johnson, Rotorcraft Aeromechanics, Sec. 16.3)."""
    m, c, k = (np.asarray(a, float) for a in (operator.mass, operator.damping, operator.stiffness))
    n_psi, n = m.shape[0], m.shape[1]
    dt = 2 * np.pi / float(operator.omega_rad_s) / n_psi
    phi = np.eye(2 * n)
    for i in range(n_psi):
        minv = np.linalg.inv(m[i])
        a = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ k[i], -minv @ c[i]]])
        phi = expm(a * dt) @ phi
    return float(np.max(np.abs(np.linalg.eigvals(phi))))


@dataclasses.dataclass(frozen=True)
class Settling:
    """How much of a new command's change has reached the published fields n revolutions after it: the
    torsion transient decays by `torsion_multiplier` per revolution, the wake by a first-order lag of
    `wake_lag_revolutions`; both must have settled, so settled(n) = (1 - rho^n)(1 - exp(-n / tau))."""
    torsion_multiplier: float
    wake_lag_revolutions: float = WAKE_LAG_REVOLUTIONS

    def settled(self, n_revolutions: int) -> float:
        n = max(0, int(n_revolutions))
        return float((1.0 - self.torsion_multiplier ** n) * (1.0 - np.exp(-n / self.wake_lag_revolutions)))

    def revolutions_to(self, fraction: float = 0.99) -> int:
        """Revolutions after a command until `fraction` of its change has settled."""
        if not (0.0 <= self.torsion_multiplier < 1.0 and self.wake_lag_revolutions > 0):
            raise ReducedModelError(f"torsion multiplier {self.torsion_multiplier:g} (needs [0, 1): a stable blade) "
                                    f"or wake lag {self.wake_lag_revolutions:g} revolutions (needs > 0)")
        n = 0
        while self.settled(n) < fraction:
            n += 1
        return n
