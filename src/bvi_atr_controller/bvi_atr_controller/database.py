"""Open-loop identification database (paper Sec. 3.3 step i): design, generation, storage.

Each case is keyed by a hash of every input that affects its result (the plant's key, the model and
u); a database is an .npz (arrays) plus a .json (keys, labels, design, metadata) with the same stem.
"""
import hashlib
import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np


class DatabaseError(ValueError):
    """Missing case, inconsistent file or a failed evaluation."""


@dataclass(frozen=True)
class Case:
    index: int
    label: str
    u_rad: np.ndarray


@dataclass(frozen=True)
class DatabaseDesign:
    """Each input alone at +-each amplitude, the baseline, and a few combined inputs (fixed sign patterns)."""

    n_inputs: int = 8
    amplitudes_rad: tuple = (np.deg2rad(0.1), np.deg2rad(0.2))
    n_combined: int = 4
    combined_amplitude_rad: float = np.deg2rad(0.1)
    combined_seed: int = 6
    names: tuple = ()

    def __post_init__(self):
        if self.n_inputs < 1:
            raise DatabaseError(f"design.n_inputs={self.n_inputs}: must be >= 1")
        amps = np.asarray(self.amplitudes_rad, dtype=float)
        if amps.size == 0 or np.any(~(amps > 0)) or np.unique(amps).size != amps.size:
            raise DatabaseError(f"design.amplitudes_rad={list(amps)}: need distinct positive values")
        if self.n_combined < 0 or not self.combined_amplitude_rad > 0:
            raise DatabaseError(f"design.n_combined={self.n_combined}, combined_amplitude_rad="
                                f"{self.combined_amplitude_rad}: need n >= 0 and amplitude > 0")
        if self.names and len(self.names) != self.n_inputs:
            raise DatabaseError(f"design.names has {len(self.names)} entries, expected {self.n_inputs}")

    def cases(self):
        names = self.names or tuple(f"u{j}" for j in range(self.n_inputs))
        out = [Case(0, "baseline", np.zeros(self.n_inputs))]
        for j in range(self.n_inputs):
            for a in self.amplitudes_rad:
                for sign in (1.0, -1.0):
                    u = np.zeros(self.n_inputs)
                    u[j] = sign * a
                    out.append(Case(len(out), f"{names[j]}={np.rad2deg(u[j]):+.4f}deg", u))
        signs = np.random.default_rng(self.combined_seed).choice((-1.0, 1.0), size=(self.n_combined, self.n_inputs))
        for c in range(self.n_combined):
            out.append(Case(len(out), f"combined_{c + 1}", signs[c] * self.combined_amplitude_rad))
        return out

    def to_dict(self):
        d = asdict(self)
        d["amplitudes_rad"] = [float(a) for a in self.amplitudes_rad]
        d["names"] = list(self.names)
        return d


def case_key(plant_key: str, model: str, u_rad) -> str:
    """sha256 (first 24 hex) of the plant key, the model and the exact u (float hex)."""
    u = [float(x).hex() for x in np.asarray(u_rad, dtype=float).reshape(-1)]
    blob = json.dumps({"plant": plant_key, "model": model, "u_rad": u}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:24]


@dataclass
class Progress:
    n_done: int
    n_total: int
    label: str
    case_s: float
    elapsed_s: float
    remaining_s: float
    cached: bool = False

    def line(self) -> str:
        tag = " (cached)" if self.cached else ""
        return (f"case {self.n_done} of {self.n_total} {self.label}{tag}: {self.case_s:.2f} s, "
                f"elapsed {self.elapsed_s:.1f} s, about {self.remaining_s:.1f} s left")


@dataclass
class Database:
    u_rad: np.ndarray  # (N, n_u)
    z_db: np.ndarray  # (N, n_z)
    keys: list
    labels: list
    plant_key: str = ""
    model: str = ""
    meta: dict = field(default_factory=dict)

    def __len__(self):
        return len(self.keys)

    @classmethod
    def assemble(cls, cases, z_by_key: dict, plant_key: str, model: str, meta=None) -> "Database":
        """Database in design order from results keyed by case key (serial and farmed runs both end here)."""
        keys = [case_key(plant_key, model, c.u_rad) for c in cases]
        missing = [c.label for c, k in zip(cases, keys) if k not in z_by_key]
        if missing:
            raise DatabaseError(f"{len(missing)} of {len(cases)} cases have no result: {missing[:5]}")
        z = np.array([np.asarray(z_by_key[k], dtype=float).reshape(-1) for k in keys])
        return cls(np.array([c.u_rad for c in cases]), z, keys, [c.label for c in cases], plant_key, model,
                   dict(meta or {}))

    def lookup(self, u_rad):
        k = case_key(self.plant_key, self.model, u_rad)
        try:
            return self.z_db[self.keys.index(k)]
        except ValueError:
            raise DatabaseError(f"database (plant {self.plant_key!r}, model {self.model!r}) has no case "
                                f"for u_rad={np.asarray(u_rad).tolist()} (key {k})") from None

    def require(self, cases):
        """Raise DatabaseError naming the design cases this database lacks."""
        have = set(self.keys)
        missing = [c.label for c in cases if case_key(self.plant_key, self.model, c.u_rad) not in have]
        if missing:
            src = self.meta.get("path", "database")
            raise DatabaseError(f"{src}: {len(missing)} of {len(cases)} design cases missing: {missing[:8]}")

    def save(self, path) -> Path:
        stem = Path(path).with_suffix("")
        stem.parent.mkdir(parents=True, exist_ok=True)
        np.savez(stem.with_suffix(".npz"), u_rad=self.u_rad, z_db=self.z_db)
        info = {"keys": self.keys, "labels": self.labels, "plant_key": self.plant_key, "model": self.model,
                "meta": {k: v for k, v in self.meta.items() if k != "path"}}
        stem.with_suffix(".json").write_text(json.dumps(info, indent=1))
        return stem.with_suffix(".npz")

    @classmethod
    def load(cls, path) -> "Database":
        stem = Path(path).with_suffix("")
        for p in (stem.with_suffix(".npz"), stem.with_suffix(".json")):
            if not p.exists():
                raise DatabaseError(f"database file {p} not found")
        info = json.loads(stem.with_suffix(".json").read_text())
        with np.load(stem.with_suffix(".npz")) as data:
            u, z = data["u_rad"], data["z_db"]
        if not (len(info["keys"]) == u.shape[0] == z.shape[0]):
            raise DatabaseError(f"{stem}: {len(info['keys'])} keys but u_rad {u.shape}, z_db {z.shape}")
        for i, k in enumerate(info["keys"]):
            if case_key(info["plant_key"], info["model"], u[i]) != k:
                raise DatabaseError(f"{stem}: case {i} ({info['labels'][i]}) key {k} does not match its u_rad")
        meta = dict(info.get("meta", {}), path=str(stem))
        return cls(u, z, list(info["keys"]), list(info["labels"]), info["plant_key"], info["model"], meta)


def run_database(evaluate, cases, progress=None, plant_key: str = "", model: str = "", existing=None,
                 meta=None) -> Database:
    """Serial generation: z = evaluate(u) for each case not already in `existing`; progress(Progress) per case."""
    cases = list(cases.cases() if isinstance(cases, DatabaseDesign) else cases)
    have = {}
    if existing is not None:
        if (existing.plant_key, existing.model) == (plant_key, model):
            have = dict(zip(existing.keys, existing.z_db))
    results, t0, n_run, t_run = {}, time.perf_counter(), 0, 0.0
    n_todo = sum(case_key(plant_key, model, c.u_rad) not in have for c in cases)
    for i, c in enumerate(cases):
        k = case_key(plant_key, model, c.u_rad)
        tc = time.perf_counter()
        cached = k in have
        if cached:
            z = have[k]
        else:
            try:
                z = np.asarray(evaluate(c.u_rad.copy()), dtype=float).reshape(-1)
            except Exception as exc:
                raise DatabaseError(f"case {i} ({c.label}, key {k}) failed: {exc}") from exc
            if not np.all(np.isfinite(z)):
                raise DatabaseError(f"case {i} ({c.label}, key {k}) returned non-finite z {z.tolist()}")
            n_run += 1
            t_run += time.perf_counter() - tc
        results[k] = z
        if progress is not None:
            left = (n_todo - n_run) * (t_run / n_run if n_run else 0.0)
            progress(Progress(i + 1, len(cases), c.label, time.perf_counter() - tc, time.perf_counter() - t0, left, cached))
    sizes = {np.asarray(z).size for z in results.values()}
    if len(sizes) > 1:
        raise DatabaseError(f"cases returned z of different lengths {sorted(sizes)}")
    return Database.assemble(cases, results, plant_key, model, meta)


def plant_chain_files() -> list:
    """The Python sources whose code a database case executes: the rotor core and the acoustics core (each
    package's own declaration, OUTSIDE_RESULTS) and the controller's PLANT_CHAIN."""
    import bvi_acoustics
    import bvi_atr_controller
    from bvi_rotor_sim.baseline_cache import core_source_files
    from bvi_rotor_sim.provenance import package_sources
    controller = Path(bvi_atr_controller.__file__).resolve().parent
    chain = [controller / name for name in bvi_atr_controller.PLANT_CHAIN]
    return core_source_files() + package_sources(bvi_acoustics) + chain


def core_code_digest() -> str:
    """Digest of plant_chain_files(): a worker running other code, or a changed solver, must not be mixed in."""
    from bvi_rotor_sim.provenance import source_digest
    return source_digest(plant_chain_files())


def wire_key(plant_key: str) -> str:
    """The plant key plus the cores' code digest: what a request carries and a worker checks, and what
    keys the database (choice: a worker running other code, or a changed solver, must not be mixed in)."""
    return f"{plant_key}@code-{core_code_digest()}"
