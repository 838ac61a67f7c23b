"""Controller configuration: config/controller.yaml -> validated ControllerConfig (SI inside)."""
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from .adaptive import GRADIENT_UPDATES, AdaptiveError, RlsSettings
from .database import DatabaseDesign
from .harmonics import ControlLayout, HarmonicsError, WindowSpec
from .safety import SafetyError, SafetyLimits
from .trust_region import TrustRegion, TrustRegionError

# Keys of earlier configs that no longer mean anything: refused by name, so a stale file is not half-applied.
RETIRED_KEYS = {"safety.max_cost_increase": "the step control is trust_region.* (step acceptance on the predicted J)",
                "safety.max_halvings": "the step control is trust_region.* (step acceptance on the predicted J)"}
RETIRED_SECTIONS = {"window": "the control windows are a list, windows: [{label, start_deg, end_deg, harmonics, "
                              "n_coordinates}, ...]"}

DEFAULT_CONFIG = Path(__file__).resolve().parent.parent / "config" / "controller.yaml"


class ConfigError(ValueError):
    """A controller config value is missing, of the wrong type or out of range."""


@dataclass
class ControllerConfig:
    window: ControlLayout  # the control windows (one: the paper's retreating side)
    z_harmonics: tuple  # (first, last) BPF harmonic of z
    wz: np.ndarray  # scalar or diagonal
    wu: np.ndarray
    du_tol_rad: float
    dj_tol_rel: float
    max_steps: int
    limits: SafetyLimits
    degree: int
    design: DatabaseDesign
    database_path: Path
    include_baseline_residual: bool
    model: str
    source: str
    observers_file: str = ""  # the acoustics' observer YAML: its first microphone is the plant's (empty: default)
    trust_region: TrustRegion = None  # None: the paper's unbounded Eq. (6) step
    gradient_update: str = "fixed"  # fixed: the identified T (the paper); rls: adaptive.AdaptiveGradient
    rls: RlsSettings = RlsSettings()
    microphones: tuple = ("controller_mic",)  # z = the BPF harmonics of each, concatenated in this order
    microphone_weights: tuple = (1.0,)  # one per microphone: scales its block of Wz

    @property
    def n_harmonics(self) -> int:
        return self.z_harmonics[1] - self.z_harmonics[0] + 1

    @property
    def n_outputs(self) -> int:
        return len(self.microphones) * self.n_harmonics

    def z_labels(self) -> list:
        """One per entry of z: "<microphone>.bpf<k>"."""
        return [f"{m}.bpf{k}" for m in self.microphones for k in range(self.z_harmonics[0], self.z_harmonics[1] + 1)]

    def wz_diagonal(self) -> np.ndarray:
        """Wz's diagonal: weights.wz_per_db2 (scalar or one per entry of z) times each microphone's weight."""
        if self.wz.size not in (1, self.n_outputs):
            raise ConfigError(f"{self.source}: weights.wz_per_db2 has {self.wz.size} values: need 1 or {self.n_outputs} "
                              f"({len(self.microphones)} microphones x {self.n_harmonics} harmonics)")
        base = np.broadcast_to(self.wz.astype(float).reshape(-1), (self.n_outputs,))
        return base * np.repeat(np.asarray(self.microphone_weights, dtype=float), self.n_harmonics)


def _get(d, dotted, path, kind=float, lo=None, hi=None, default=None):
    node = d
    for part in dotted.split("."):
        if isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        elif isinstance(node, dict) and part in node:
            node = node[part]
        elif default is not None:
            return default
        else:
            raise ConfigError(f"{path}: missing key {dotted}")
    try:
        if kind is list:
            val = [float(v) for v in (node if isinstance(node, (list, tuple)) else [node])]
            arr = np.asarray(val)
        else:
            val = kind(node)
            arr = np.asarray([val]) if kind in (float, int) else None
    except (TypeError, ValueError):
        raise ConfigError(f"{path}: {dotted}={node!r} is not a {kind.__name__}") from None
    if arr is not None and ((lo is not None and np.any(arr < lo)) or (hi is not None and np.any(arr > hi))):
        raise ConfigError(f"{path}: {dotted}={node!r} out of range [{lo}, {hi}]")
    return val


def apply_dotted(d: dict, overrides: dict, where: str, what: str = "override", error=ConfigError) -> dict:
    """Set dotted keys ("weights.wu_per_rad2") of a nested mapping in place; a key the mapping does not
    have is refused (error names where, what and the key), so a typo is not silently ignored."""
    for dotted, value in (overrides or {}).items():
        node = d
        *parents, leaf = str(dotted).split(".")
        for part in parents:  # a number indexes a list ("windows.0.end_deg")
            child = _child(node, part)
            if not isinstance(child, (dict, list)):
                raise error(f"{where}: {what} key {dotted!r}: '{part}' is not a section")
            node = child
        if not (leaf in node if isinstance(node, dict) else leaf.isdigit() and int(leaf) < len(node)):
            raise error(f"{where}: {what} key {dotted!r}: no such key")
        node[int(leaf) if isinstance(node, list) else leaf] = value
    return d


def _child(node, part):
    if isinstance(node, list):
        return node[int(part)] if part.isdigit() and int(part) < len(node) else None
    return node.get(part) if isinstance(node, dict) else None


def load_config(path=None, overrides: dict = None) -> ControllerConfig:
    """Read and validate the controller YAML; `overrides` are dotted keys, e.g. {"weights.wu_per_rad2": 0}."""
    path = Path(path) if path else DEFAULT_CONFIG
    try:
        d = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"controller config {path} not found") from None
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise ConfigError(f"controller config {path}: not a readable YAML file ({type(exc).__name__})") from None
    if not isinstance(d, dict):
        raise ConfigError(f"controller config {path}: expected a mapping of sections")
    apply_dotted(d, overrides, str(path), "config_overrides")
    for dotted, why in RETIRED_KEYS.items():
        section, key = dotted.split(".")
        if isinstance(d.get(section), dict) and key in d[section]:
            raise ConfigError(f"{path}: {dotted} is no longer read: {why}; remove it")
    for section, why in RETIRED_SECTIONS.items():
        if section in d:
            raise ConfigError(f"{path}: section '{section}' is no longer read: {why}")
    g = lambda *a, **k: _get(d, *a, path=path, **k)  # noqa: E731
    window = _windows(d, path, g)
    zh = g("outputs.bpf_harmonics", kind=list, lo=1, hi=200)
    if len(zh) != 2 or zh[1] < zh[0]:
        raise ConfigError(f"{path}: outputs.bpf_harmonics={zh}: need [first, last] with last >= first")
    observers_file = _observers_file(d, path)
    microphones, mic_weights = _microphones(d, path, g, observers_file)
    try:
        limits = SafetyLimits(np.deg2rad(g("safety.max_twist_deg", lo=0)), g("safety.max_torque_nm", lo=0))
    except SafetyError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    step_control = g("trust_region.step_control", kind=str)
    if step_control not in ("trust_region", "paper"):
        raise ConfigError(f"{path}: trust_region.step_control={step_control!r}: allowed 'trust_region', 'paper'")
    try:
        trust = TrustRegion(np.deg2rad(g("trust_region.initial_radius_deg", lo=1e-9, hi=10)),
                            np.deg2rad(g("trust_region.max_radius_deg", lo=1e-9, hi=10)),
                            g("trust_region.accept_ratio", lo=0, hi=1), g("trust_region.shrink_ratio", lo=0, hi=1),
                            g("trust_region.expand_ratio", lo=0, hi=1), g("trust_region.shrink_factor", lo=1e-6, hi=1))
        update = g("adaptive.gradient_update", kind=str)
        if update not in GRADIENT_UPDATES:
            raise ConfigError(f"{path}: adaptive.gradient_update={update!r}: allowed {', '.join(GRADIENT_UPDATES)}")
        rls = RlsSettings(g("adaptive.forgetting", lo=0.5, hi=1), 1.0 / np.deg2rad(g("adaptive.prior_step_deg", lo=1e-6, hi=10)) ** 2,
                          np.deg2rad(g("adaptive.min_step_deg", lo=1e-9, hi=10)),
                          g("adaptive.max_relative_change", lo=1e-9, hi=100), g("adaptive.max_condition", lo=1, hi=1e300),
                          g("adaptive.min_signal_to_noise", lo=0, hi=100))
    except (TrustRegionError, AdaptiveError) as exc:
        raise ConfigError(f"{path}: {exc}") from None
    design = DatabaseDesign(window.n_controls, tuple(np.deg2rad(g("identification.amplitudes_deg", kind=list, lo=1e-6, hi=5))),
                            g("identification.n_combined", kind=int, lo=0, hi=1000),
                            np.deg2rad(g("identification.combined_amplitude_deg", lo=1e-6, hi=5)),
                            g("identification.combined_seed", kind=int), tuple(window.names()))
    model = g("plant.model", kind=str)
    if model not in ("full", "torsion_only"):
        raise ConfigError(f"{path}: plant.model={model!r}: allowed 'full', 'torsion_only'")
    cfg = ControllerConfig(
        window, (int(zh[0]), int(zh[1])), np.asarray(g("weights.wz_per_db2", kind=list, lo=0)),
        np.asarray(g("weights.wu_per_rad2", kind=list, lo=0)), g("convergence.du_tol_rad", lo=1e-15),
        g("convergence.dj_tol_rel", lo=1e-15), g("convergence.max_steps", kind=int, lo=1, hi=10000), limits,
        g("identification.degree", kind=int, lo=1, hi=6), design, Path(g("identification.database", kind=str)),
        bool(g("inverse.include_baseline_residual", kind=bool)), model, str(path),
        observers_file, trust if step_control == "trust_region" else None, update, rls, microphones, mic_weights)
    cfg.wz_diagonal()  # checks the weights' length against z
    return cfg


def _windows(d, path, g) -> ControlLayout:
    """windows: a non-empty list of {label, start_deg, end_deg, harmonics, n_coordinates}."""
    ws = d.get("windows")
    if not isinstance(ws, list) or not ws or not all(isinstance(w, dict) for w in ws):
        raise ConfigError(f"{path}: windows={ws!r}: need a non-empty list of windows "
                          "({label, start_deg, end_deg, harmonics, n_coordinates})")
    try:
        specs = tuple(WindowSpec(g(f"windows.{i}.start_deg", lo=0, hi=360), g(f"windows.{i}.end_deg", lo=0, hi=360),
                                 tuple(int(k) for k in g(f"windows.{i}.harmonics", kind=list, lo=1, hi=50)),
                                 g(f"windows.{i}.n_coordinates", kind=int, lo=1, hi=6)) for i in range(len(ws)))
        return ControlLayout(specs, tuple(str(g(f"windows.{i}.label", kind=str)) for i in range(len(ws))))
    except HarmonicsError as exc:
        raise ConfigError(f"{path}: windows: {exc}") from None


def _microphones(d, path, g, observers_file):
    """outputs.microphones (names in the observer file, at least one) and weights.microphone_weights (one
    per microphone, >= 0, not all 0; absent: all 1)."""
    names = (d.get("outputs") or {}).get("microphones")
    if not isinstance(names, list) or not names or not all(isinstance(n, str) and n for n in names) \
            or len(set(names)) != len(names):
        raise ConfigError(f"{path}: outputs.microphones={names!r}: need a list of distinct microphone names")
    from bvi_acoustics.observers import ObserverError, load_microphones
    try:
        known = load_microphones(observers_file or None).names
    except ObserverError as exc:
        raise ConfigError(f"{path}: plant.observers_file: {exc}") from None
    missing = [n for n in names if n not in known]
    if missing:
        raise ConfigError(f"{path}: outputs.microphones={names}: {missing} not in the observer file "
                          f"{observers_file or 'bvi_acoustics/config/observers.yaml'} (it has {', '.join(known)})")
    weights = g("weights.microphone_weights", kind=list, lo=0, default=[1.0] * len(names))
    if len(weights) != len(names) or not sum(weights) > 0:
        raise ConfigError(f"{path}: weights.microphone_weights={weights}: need {len(names)} values >= 0 "
                          f"(one per outputs.microphones), not all 0")
    return tuple(names), tuple(float(w) for w in weights)


def _observers_file(d, path) -> str:
    """plant.observers_file: optional (empty = bvi_acoustics' config/observers.yaml); a file that exists."""
    value = (d.get("plant") or {}).get("observers_file") or ""
    if not isinstance(value, str):
        raise ConfigError(f"{path}: plant.observers_file={value!r} is not a path")
    if value and not Path(value).is_file():
        raise ConfigError(f"{path}: plant.observers_file={value!r}: no such file")
    return value


def make_controller(cfg: ControllerConfig, gradient_model, inverse=None, u0=None):
    """A Controller with the configured weights, tolerances, limits, step control and gradient update."""
    from .adaptive import AdaptiveGradient
    from .multicyclic import Controller
    if cfg.gradient_update == "rls":
        gradient_model = AdaptiveGradient(gradient_model, cfg.window.n_controls, cfg.rls)
    wz = cfg.wz_diagonal()
    wu = cfg.wu[0] if cfg.wu.size == 1 else cfg.wu
    return Controller(gradient_model, wz, wu, n_outputs=cfg.n_outputs, u0=u0, window=cfg.window, limits=cfg.limits,
                      du_tol_rad=cfg.du_tol_rad, dj_tol_rel=cfg.dj_tol_rel, inverse=inverse,
                      trust_region=cfg.trust_region)
