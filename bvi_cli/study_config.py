"""Study configuration (config/study.yaml, config/study_quick.yaml) -> validated StudyConfig; stage input hash."""
import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from .processes import ROOT

FULL_CONFIG = ROOT / "config" / "study.yaml"
QUICK_CONFIG = ROOT / "config" / "study_quick.yaml"
KINDS = ("open_loop", "closed_loop")
MODELS = ("full", "torsion_only")
# What a stage's result depends on besides its own settings: the cores, the nodes, the launcher.
CODE_PATHS = ("src/bvi_rotor_sim", "src/bvi_acoustics", "src/bvi_atr_controller", "src/bvi_msgs", "src/bvi_ros",
              "bvi_cli/launch.py", "bvi_cli/processes.py", "bvi_cli/recorder.py")


class StudyConfigError(ValueError):
    """A study config value is missing, of the wrong type or out of range (the message names it)."""


@dataclass
class Stage:
    name: str
    kind: str
    model: str
    identification_model: str = "torsion_only"
    spectra: int = 2
    max_steps: int = 0
    timeout_s: float = 3600.0
    controller_overrides: dict = field(default_factory=dict)  # dotted keys on top of the study-level ones
    observers: str = ""  # observer YAML of the stage's acoustics and plant (empty: the acoustics package's)

    def settings(self) -> dict:
        """The stage's settings as stamped and hashed; without controller_overrides / observers when it has
        none, so that a stage without them hashes as before the keys existed (its finished bags stay reusable)."""
        d = dict(self.__dict__)
        for key in ("controller_overrides", "observers"):
            if not d[key]:
                del d[key]
        return d

    @property
    def split(self) -> bool:
        """Identification model differs from the rotor's (Sec. 4.3): controller launched apart."""
        return self.kind == "closed_loop" and self.identification_model != self.model


@dataclass
class StudyConfig:
    path: Path
    case: Path
    bag_root: Path
    workers: int
    controller_overrides: dict
    stages: list = field(default_factory=list)
    case_overrides: dict = field(default_factory=dict)
    source_case: Path = None  # the case file named in the config when cfg.case is the generated one

    def stage(self, name: str) -> Stage:
        for s in self.stages:
            if s.name == name:
                return s
        raise StudyConfigError(f"{self.path}: no stage named {name!r}; stages: {[s.name for s in self.stages]}")


def _need(d, key, path, kind):
    if key not in d:
        raise StudyConfigError(f"{path}: missing key '{key}'")
    try:
        return kind(d[key])
    except (TypeError, ValueError):
        raise StudyConfigError(f"{path}: {key}={d[key]!r} is not a {kind.__name__}") from None


def _stage(d, path, i) -> Stage:
    where = f"{path}: stages[{i}]"
    if not isinstance(d, dict):
        raise StudyConfigError(f"{where}: expected a mapping, got {d!r}")
    unknown = sorted(set(d) - set(Stage.__dataclass_fields__))
    if unknown:
        raise StudyConfigError(f"{where}: unknown key(s) {unknown}; allowed {sorted(Stage.__dataclass_fields__)}")
    s = Stage(name=_need(d, "name", where, str), kind=_need(d, "kind", where, str),
              model=_need(d, "model", where, str),
              identification_model=str(d.get("identification_model", d.get("model"))),
              spectra=int(d.get("spectra", 2)), max_steps=int(d.get("max_steps", 0)),
              timeout_s=float(d.get("timeout_s", 3600.0)), controller_overrides=d.get("controller_overrides") or {},
              observers=str(d.get("observers") or ""))
    if s.observers and not (ROOT / s.observers).is_file():
        raise StudyConfigError(f"{where} ({s.name}): observers={s.observers!r}: no such file (paths are relative to "
                               "the repository root)")
    if not isinstance(s.controller_overrides, dict):
        raise StudyConfigError(f"{where} ({s.name}): controller_overrides must be a mapping of dotted keys, "
                               f"got {s.controller_overrides!r}")
    if s.kind not in KINDS:
        raise StudyConfigError(f"{where} ({s.name}): kind={s.kind!r}, allowed {list(KINDS)}")
    for key in ("model", "identification_model"):
        if getattr(s, key) not in MODELS:
            raise StudyConfigError(f"{where} ({s.name}): {key}={getattr(s, key)!r}, allowed {list(MODELS)}")
    if not 1 <= s.spectra <= 100:
        raise StudyConfigError(f"{where} ({s.name}): spectra={s.spectra}, allowed 1..100")
    if not 0 <= s.max_steps <= 1000:
        raise StudyConfigError(f"{where} ({s.name}): max_steps={s.max_steps}, allowed 0..1000")
    if not 10.0 <= s.timeout_s <= 86400.0:
        raise StudyConfigError(f"{where} ({s.name}): timeout_s={s.timeout_s}, allowed 10..86400")
    return s


def load_study(path) -> StudyConfig:
    path = Path(path)
    try:
        d = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise StudyConfigError(f"{path}: cannot read ({exc})") from None
    except yaml.YAMLError as exc:
        raise StudyConfigError(f"{path}: not YAML ({exc})") from None
    if not isinstance(d, dict):
        raise StudyConfigError(f"{path}: expected a mapping at the top level")
    case = ROOT / _need(d, "case", path, str)
    if not case.is_file():
        raise StudyConfigError(f"{path}: case={d['case']!r}: no such file ({case})")
    workers = int(d.get("workers", 2))
    if not 1 <= workers <= 64:
        raise StudyConfigError(f"{path}: workers={workers}, allowed 1..64")
    overrides = d.get("controller_overrides") or {}
    if not isinstance(overrides, dict):
        raise StudyConfigError(f"{path}: controller_overrides must be a mapping of dotted keys, got {overrides!r}")
    case_overrides = d.get("case_overrides") or {}
    if not isinstance(case_overrides, dict):
        raise StudyConfigError(f"{path}: case_overrides must be a mapping of dotted keys, got {case_overrides!r}")
    raw = d.get("stages")
    if not isinstance(raw, list) or not raw:
        raise StudyConfigError(f"{path}: 'stages' must be a non-empty list")
    stages = [_stage(s, path, i) for i, s in enumerate(raw)]
    names = [s.name for s in stages]
    if len(set(names)) != len(names):
        raise StudyConfigError(f"{path}: duplicate stage names in {names}")
    return StudyConfig(path=path, case=case, bag_root=ROOT / str(d.get("bag_root", "bags/study")),
                       workers=workers, controller_overrides=overrides, stages=stages, case_overrides=case_overrides)


def code_version() -> str:
    """Digest (bvi_rotor_sim.provenance, the one every cache key uses) of the sources, configs and interfaces
    under CODE_PATHS, as they are in the working tree."""
    from bvi_rotor_sim.provenance import source_digest
    files = []
    for c in CODE_PATHS:
        path = ROOT / c
        candidates = [path] if path.is_file() else sorted(path.rglob("*"))
        files += [p for p in candidates if p.is_file() and p.suffix in (".py", ".yaml", ".msg", ".srv")
                  and "__pycache__" not in p.parts]
    return source_digest(files)


def apply_overrides(d: dict, overrides: dict, where: str, what: str) -> dict:
    """Set dotted keys of a nested mapping; a key that does not exist already is refused."""
    from bvi_atr_controller.config import apply_dotted
    return apply_dotted(d, overrides, where, what, error=StudyConfigError)


def case_text(cfg: StudyConfig) -> str:
    """The case file the stages run: cfg.case with cfg.case_overrides applied (YAML text, validated)."""
    if not cfg.case_overrides:
        return cfg.case.read_text()
    from bvi_rotor_sim.case import CaseError, case_from_dict
    d = apply_overrides(yaml.safe_load(cfg.case.read_text()), cfg.case_overrides, str(cfg.path),
                        f"case_overrides (on {cfg.case.name})")
    try:
        case_from_dict(d, f"{cfg.case} + case_overrides of {cfg.path}")
    except CaseError as exc:
        raise StudyConfigError(str(exc)) from None
    header = (f"# Generated by bvi.py study from {cfg.case.name} with case_overrides of "
              f"{cfg.path.name}: {json.dumps(cfg.case_overrides)}\n")
    return header + yaml.safe_dump(d, sort_keys=False)


def controller_path(cfg: StudyConfig, stage: Stage) -> Path:
    """The controller file a stage runs: its own under the bag root when it has controller_overrides, else
    the shared <bag_root>/controller.yaml."""
    return cfg.bag_root / (f"controller_{stage.name}.yaml" if stage.controller_overrides else "controller.yaml")


def stage_hash(cfg: StudyConfig, stage: Stage, controller_yaml: str, code: str, case_yaml: str) -> str:
    """Hash of every input of a stage: case file text, stage settings, the stage's effective controller
    config, code version."""
    blob = json.dumps({"case": case_yaml, "stage": stage.settings(), "workers": cfg.workers,
                       "controller": controller_yaml, "code": code}, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]
