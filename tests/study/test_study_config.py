"""Study config: a stage's own controller_overrides (validation, its own controller file, the stage hash).

No ROS, no launches: load_study, study.controller_yaml, controller_path, stage_hash and study.main up to the
config check. Every test's docstring names the bug (mutation) it catches.
"""
import pytest
import yaml

from bvi_cli import study
from bvi_cli.processes import ROOT
from bvi_cli.study_config import (FULL_CONFIG, QUICK_CONFIG, StudyConfigError, controller_path, load_study,
                                  stage_hash)

PAPER_LAW = {"trust_region.step_control": "paper", "adaptive.gradient_update": "fixed"}
STAGE = "{name: law, kind: closed_loop, model: full, identification_model: torsion_only, controller_overrides: %s}"


def _write(tmp_path, stage, study_overrides="{}"):
    p = tmp_path / "study.yaml"
    p.write_text(f"case: src/bvi_rotor_sim/config/hart2_coarse.yaml\ncontroller_overrides: {study_overrides}\n"
                 f"stages:\n  - {{name: plain, kind: closed_loop, model: full}}\n  - {stage}\n")
    return p


def test_shipped_configs_have_the_paper_law_stage_after_control_full():
    """Both study configs: control_full_paper_law right after control_full, the complete rotor with T from the
    only-torsion model, the paper's law as its own overrides; max_steps 0 / timeout 10800 s in the full study,
    3 steps in the quick one. Mutations: the stage missing or misplaced, its overrides at the study level
    (every stage), other settings than control_full's."""
    for path, steps, timeout in ((FULL_CONFIG, 0, 10800.0), (QUICK_CONFIG, 3, 1800.0)):
        cfg = load_study(path)
        names = [s.name for s in cfg.stages]
        assert names[names.index("control_full") + 1] == "control_full_paper_law"
        s = cfg.stage("control_full_paper_law")
        assert (s.kind, s.model, s.identification_model, s.max_steps, s.timeout_s) == (
            "closed_loop", "full", "torsion_only", steps, timeout)
        assert s.controller_overrides == PAPER_LAW
        assert all(not t.controller_overrides for t in cfg.stages
                   if t.name not in ("control_full_paper_law", "control_both_sides", "control_aft_mics"))
        assert not set(PAPER_LAW) & set(cfg.controller_overrides)


def test_unknown_stage_override_key_is_refused_naming_file_stage_and_key(tmp_path, monkeypatch, capsys):
    """A stage override key the controller YAML lacks: one line naming the study file, the stage and the key;
    study.main stops with status 2 before any stage runs or any file is written. Mutations: stage overrides
    not validated (silently ignored), the message without the stage, the key checked only at the launch."""
    p = _write(tmp_path, STAGE % "{trust_region.colour: red}")
    cfg = load_study(p)
    with pytest.raises(StudyConfigError) as exc:
        study.controller_yaml(cfg, cfg.stage("law"))
    msg = str(exc.value)
    assert "\n" not in msg and str(p) in msg and "stage law" in msg and "'trust_region.colour'" in msg
    assert study.controller_yaml(cfg, cfg.stage("plain"))  # the other stage is fine
    monkeypatch.setattr("signal.signal", lambda *args: None)
    assert study.main(["--config", str(p), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("study: ") and "stage law" in err and "trust_region.colour" in err
    assert not (tmp_path / "out").exists()


def test_stage_overrides_must_be_a_mapping(tmp_path):
    """controller_overrides of a stage that is not a mapping is refused at load, naming the stage.
    Mutation: a list passed on (TypeError deep in apply_dotted)."""
    with pytest.raises(StudyConfigError, match=r"stages\[1\] \(law\): controller_overrides must be a mapping"):
        load_study(_write(tmp_path, STAGE % "[paper]"))


def test_stage_overrides_go_on_top_of_the_study_level_ones(tmp_path):
    """The stage's controller YAML = package defaults + study-level overrides + the stage's (the stage wins on
    a common key); a stage without overrides gets the study-level text byte for byte.
    Mutations: the stage's overrides replacing the study's, the study's applied last, the shared text changed."""
    p = _write(tmp_path, STAGE % "{trust_region.step_control: paper, weights.wu_per_rad2: 7.0}",
               "{weights.wu_per_rad2: 5.0, identification.n_combined: 3}")
    cfg = load_study(p)
    d = yaml.safe_load(study.controller_yaml(cfg, cfg.stage("law")))
    assert (d["trust_region"]["step_control"], d["weights"]["wu_per_rad2"], d["identification"]["n_combined"]) == (
        "paper", 7.0, 3)
    assert d["adaptive"]["gradient_update"] == "rls"  # not overridden: the package's value
    assert study.controller_yaml(cfg, cfg.stage("plain")) == study.controller_yaml(cfg)
    assert yaml.safe_load(study.controller_yaml(cfg))["trust_region"]["step_control"] == "trust_region"


def test_controller_file_per_stage_with_overrides(tmp_path):
    """A stage with overrides runs <bag_root>/controller_<stage>.yaml; one without the shared controller.yaml.
    Mutations: one file for all stages, the shared file renamed."""
    cfg = load_study(_write(tmp_path, STAGE % "{trust_region.step_control: paper}"))
    cfg.bag_root = tmp_path / "bags"
    assert controller_path(cfg, cfg.stage("plain")) == tmp_path / "bags" / "controller.yaml"
    assert controller_path(cfg, cfg.stage("law")) == tmp_path / "bags" / "controller_law.yaml"


# stage_hash(cfg, stage, "a: 1", "code1", "case: 1") of the shipped stages as computed by the code before
# stages had controller_overrides (commit bd7e418): their finished bags stay reusable. The quick
# control_torsion_only's is of its max_steps 6 (commit 29dea44: a stage setting changed, not the code); the full
# study's closed-loop stages' are of their timeout_s 10800 (2026-12-18: 5400 s timed out during the loop).
HASHES_BEFORE = {(FULL_CONFIG, "baseline_full"): "810f7703afde7113",
                 (FULL_CONFIG, "control_torsion_only"): "eb60b12aa1d4cfdc",
                 (FULL_CONFIG, "control_full"): "d9665dd4bf7565b9",
                 (QUICK_CONFIG, "baseline_full"): "d3d9f99f90af6f56",
                 (QUICK_CONFIG, "control_torsion_only"): "39ba4de7e6ecfc11",
                 (QUICK_CONFIG, "control_full"): "ffbb87b49e159503"}


@pytest.mark.parametrize("path, name", list(HASHES_BEFORE))
def test_hash_of_a_stage_without_overrides_is_unchanged(path, name):
    """The hash of a stage without controller_overrides is the one it had before the key existed (and its
    stamped settings carry no such key), so --reuse-finished and the hash keep its finished bag.
    Mutation: the empty overrides hashed / stamped (every finished stage rerun after the upgrade)."""
    cfg = load_study(path)
    stage = cfg.stage(name)
    assert stage_hash(cfg, stage, "a: 1", "code1", "case: 1") == HASHES_BEFORE[(path, name)]
    assert "controller_overrides" not in stage.settings()


def test_hash_follows_the_stage_overrides_and_its_controller_text():
    """The paper-law stage's hash changes with its overrides and with its effective controller YAML, and
    differs from control_full's (same settings otherwise). Mutations: overrides left out of settings(), the
    shared controller text hashed for every stage (main)."""
    cfg = load_study(QUICK_CONFIG)
    law = cfg.stage("control_full_paper_law")
    h = stage_hash(cfg, law, "a: 1", "code1", "case: 1")
    assert h != stage_hash(cfg, cfg.stage("control_full"), "a: 1", "code1", "case: 1")
    assert h != stage_hash(cfg, law, "a: 2", "code1", "case: 1")
    assert law.settings()["controller_overrides"] == PAPER_LAW
    law.controller_overrides = {"trust_region.step_control": "paper"}
    assert h != stage_hash(cfg, law, "a: 1", "code1", "case: 1")
    texts = {s.name: study.controller_yaml(cfg, s) for s in cfg.stages}
    assert texts["control_full_paper_law"] != texts["control_full"] == study.controller_yaml(cfg)


def test_every_stage_of_the_full_study_has_a_valid_controller_config(tmp_path):
    """Each stage's effective controller YAML (study.controller_yaml) loads, with the stage's observer file
    as the launcher passes it: both sides = 16 inputs and 24 outputs, the aft stage 12 outputs per microphone
    of its observer file. Mutations: a stage's windows or microphones that the controller refuses (a
    microphone the default observers lack, overlapping windows), the observers key not passed on."""
    from bvi_atr_controller.config import load_config
    cfg = load_study(FULL_CONFIG)
    shapes = {}
    for stage in cfg.stages:
        if stage.kind != "closed_loop":
            continue
        f = tmp_path / f"{stage.name}.yaml"
        f.write_text(study.controller_yaml(cfg, stage))
        over = {"plant.observers_file": str(ROOT / stage.observers)} if stage.observers else {}
        c = load_config(f, over)
        shapes[stage.name] = (c.window.n_controls, c.n_outputs, len(c.design.cases()))
    assert shapes["control_both_sides"] == (16, 24, 1 + 16 * 4 + 4)
    assert shapes["control_aft_mics"] == (8, 48, 1 + 8 * 4 + 4)
    assert shapes["control_torsion_only"] == (8, 12, 37)
    aft = cfg.stage("control_aft_mics")
    assert "--observers" in study._run_args(cfg, aft, "b", "c.yaml", "torsion_only", "rotor,controller", 10.0)
    assert "observers" not in cfg.stage("control_full").settings()
