"""`bvi.py study`: config validation, resumability hash, report from bags (synthetic), and the --quick run."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bvi_cli.study_config import QUICK_CONFIG, FULL_CONFIG, StudyConfigError, load_study, stage_hash

ROOT = Path(__file__).resolve().parents[2]


def _write(tmp_path, text):
    p = tmp_path / "study.yaml"
    p.write_text(text)
    return p


def test_shipped_configs_load():
    for path, extra in ((FULL_CONFIG, ["control_both_sides", "control_aft_mics"]), (QUICK_CONFIG, [])):
        cfg = load_study(path)
        assert [s.name for s in cfg.stages] == ["baseline_full", "control_torsion_only", "control_full",
                                                "control_full_paper_law"] + extra
        for name in ("control_full", "control_full_paper_law"):
            full = cfg.stage(name)
            assert full.model == "full" and full.identification_model == "torsion_only" and full.split
        assert not cfg.stage("control_torsion_only").split
        assert cfg.stage("control_full_paper_law").controller_overrides == {
            "trust_region.step_control": "paper", "adaptive.gradient_update": "fixed"}


@pytest.mark.parametrize("stage, needle", [
    ("{name: a, kind: loop, model: full}", "kind='loop'"),
    ("{name: a, kind: open_loop, model: rigid}", "model='rigid'"),
    ("{name: a, kind: open_loop, model: full, spectra: 0}", "spectra=0"),
    ("{name: a, kind: open_loop, model: full, colour: red}", "unknown key(s) ['colour']"),
    ("{kind: open_loop, model: full}", "missing key 'name'"),
])
def test_bad_stage_is_named(tmp_path, stage, needle):
    p = _write(tmp_path, f"case: src/bvi_rotor_sim/config/hart2_coarse.yaml\nstages:\n  - {stage}\n")
    with pytest.raises(StudyConfigError) as exc:
        load_study(p)
    assert needle in str(exc.value) and str(p) in str(exc.value)


def test_missing_case_file_is_named(tmp_path):
    p = _write(tmp_path, "case: nowhere.yaml\nstages:\n  - {name: a, kind: open_loop, model: full}\n")
    with pytest.raises(StudyConfigError, match="nowhere.yaml"):
        load_study(p)


def test_stage_hash_follows_every_input():
    cfg = load_study(QUICK_CONFIG)
    s = cfg.stage("control_full")
    h = stage_hash(cfg, s, "a: 1", "code1", "case: 1")
    assert h == stage_hash(cfg, s, "a: 1", "code1", "case: 1")
    assert h != stage_hash(cfg, s, "a: 2", "code1", "case: 1")
    assert h != stage_hash(cfg, s, "a: 1", "code2", "case: 1")
    assert h != stage_hash(cfg, s, "a: 1", "code1", "case: 2")
    s.max_steps += 1
    assert h != stage_hash(cfg, s, "a: 1", "code1", "case: 1")


def test_case_overrides_generate_a_valid_case(tmp_path):
    import yaml
    from bvi_cli.study_config import case_text
    cfg = load_study(QUICK_CONFIG)
    cfg.case_overrides = {"solver.inflow_tolerance": 0.02, "solver.max_inflow_iterations": 6}
    d = yaml.safe_load(case_text(cfg))
    assert d["solver"]["inflow_tolerance"] == 0.02 and d["solver"]["max_inflow_iterations"] == 6
    cfg.case_overrides = {"solver.max_inflow_iterations": 0}  # out of the case loader's range
    with pytest.raises(StudyConfigError, match="max_inflow_iterations"):
        case_text(cfg)
    cfg.case_overrides = {"solver.colour": 1}
    with pytest.raises(StudyConfigError, match="solver.colour"):
        case_text(cfg)


def test_controller_overrides_applied_and_unknown_key_refused(tmp_path):
    import yaml
    from bvi_cli.study import controller_yaml
    cfg = load_study(QUICK_CONFIG)
    d = yaml.safe_load(controller_yaml(cfg))
    assert d["identification"]["amplitudes_deg"] == [0.2] and d["identification"]["n_combined"] == 2
    cfg.controller_overrides = {"identification.colour": 1}
    with pytest.raises(StudyConfigError, match="identification.colour"):
        controller_yaml(cfg)


@pytest.mark.ros
def test_report_from_synthetic_bags(tmp_path):
    """Every figure and table of the report from bags alone; the numbers are the ones put into the bags."""
    import rclpy  # noqa: F401  required: the bags are written and read with rclpy's CDR serialisation
    from bvi_cli.study_report import write_report
    from bvi_cli.study import controller_yaml
    from bvi_cli.study_config import controller_path
    from tests.study.synthetic_bag import write_linear_database, write_stage_bag
    cfg = load_study(QUICK_CONFIG)
    cfg.bag_root = tmp_path / "bags"
    cfg.bag_root.mkdir()
    for stage in cfg.stages:  # as the study writes them: the shared file and each stage's own
        controller_path(cfg, stage).write_text(controller_yaml(cfg, stage))
    t = np.random.default_rng(1).normal(size=(12, 8)) * 300.0
    db = write_linear_database(tmp_path / "db", t)
    stamps = {}
    for stage, steps in (("baseline_full", 0), ("control_torsion_only", 2), ("control_full", 1),
                         ("control_full_paper_law", 1)):
        write_stage_bag(cfg.bag_root / stage, n_steps=steps, reduction=0.5)
        stamps[stage] = {"outcome": "finished", "wall_s": 60.0, "commands": [f"python3 bvi.py run ({stage})"],
                         "database": str(db)}
    report = write_report(cfg, stamps, tmp_path / "report", quick=True, run_wall_s=1.0)
    text = report.read_text()
    pngs = sorted(p.name for p in report.parent.glob("*.png"))
    for fig in ("fig03", "fig04", "fig05", "fig06", "fig07", "fig08", "fig09", "fig10", "fig11", "fig12"):
        assert any(p.startswith(fig) for p in pngs), f"{fig} missing from {pngs}"
        assert f"Fig. {int(fig[3:])}" in text
    assert all(f"({p})" in text for p in pngs)
    assert "## Problems" not in text
    assert "Table 2" in text and "Table 3" in text and "+0.144" in text and "-0.092" in text
    numbers = json.loads((report.parent / "numbers.json").read_text())["numbers"]
    base = numbers["baseline_full"]["uncontrolled"]
    assert sorted(base["dominant_window_harmonics"]) == [4, 5]
    ctrl = numbers["control_torsion_only"]
    # synthetic: BVISPL map -2 dB per step aft of x = 2 m, 2 steps -> -4 dB; controller mic -4 dB
    assert ctrl["map_stats"]["bvispl_db"]["min_db"] == pytest.approx(-4.0)
    assert ctrl["map_stats"]["bvispl_db"]["behind_mean_db"] == pytest.approx(-4.0)
    assert ctrl["controlled"]["mic_bvispl_db"] - ctrl["uncontrolled"]["mic_bvispl_db"] == pytest.approx(-4.0)
    # window harmonics scaled by 0.5^2
    w0, w1 = ctrl["uncontrolled"]["window_amplitude"]["4"], ctrl["controlled"]["window_amplitude"]["4"]
    assert w1 / w0 == pytest.approx(0.25, rel=1e-6)
    assert ctrl["u_deg"]["phiI_4C"] == pytest.approx(np.rad2deg(2e-3))
    assert "| yes | yes | yes |" in text
    q = ctrl["identification"]
    assert q["n_cases"] == 19 and q["r2_min"] == pytest.approx(1.0) and q["combined_rms_db"] < 1e-9
    assert q["t_norm_db_per_deg"] == pytest.approx(np.linalg.norm(t) * np.deg2rad(1.0))


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.skipif(os.environ.get("BVI_SKIP_STUDY") == "1", reason="BVI_SKIP_STUDY=1")
def test_quick_study_end_to_end(tmp_path):
    """`bvi.py study --quick` through the ROS system: every figure and table, finite numbers, and the
    closed loops lower BVISPL at the controller microphone with tip twist under 1 deg peak-to-peak
    (about 3 min after tests/ros/test_closed_loop.py has filled cache/; 6 min from nothing)."""
    out = tmp_path / "report"
    log = tmp_path / "study.log"
    with open(log, "w") as fh:
        proc = subprocess.Popen([sys.executable, str(ROOT / "bvi.py"), "study", "--quick", "--out", str(out)],
                                cwd=ROOT, stdout=fh, stderr=subprocess.STDOUT)
        try:
            code = proc.wait(timeout=1500)
        except subprocess.TimeoutExpired:
            proc.terminate()  # SIGTERM: the study stops its running launches
            proc.wait(timeout=180)
            code = "timeout"
    assert code == 0, log.read_text()[-6000:]
    text = (out / "REPORT.md").read_text()
    assert "## Problems" not in text, text[:3000]
    for fig in ("fig03", "fig04", "fig05", "fig06", "fig07", "fig08", "fig09", "fig10", "fig11", "fig12"):
        assert list(out.glob(f"{fig}_*.png")), fig
    numbers = json.loads((out / "numbers.json").read_text())["numbers"]
    for stage in ("control_torsion_only", "control_full", "control_full_paper_law"):
        assert np.all(np.isfinite(list(numbers[stage]["u_deg"].values())))
        assert 0.0 <= numbers[stage]["tip_torsion_difference_p2p_deg"] < 1.0, numbers[stage]
    # The only-torsion loop on its own T lowers the microphone's BVISPL, by about what the demo measured
    # (-2.26 dB, tests/ros/test_closed_loop.py); a sign or scale bug in z or u would leave [-6, -0.3] dB.
    d = {s: numbers[s]["controlled"]["mic_bvispl_db"] - numbers[s]["uncontrolled"]["mic_bvispl_db"]
         for s in ("control_torsion_only", "control_full")}
    assert -6.0 < d["control_torsion_only"] < -0.3, numbers["control_torsion_only"]
    assert 0.02 < numbers["control_torsion_only"]["tip_torsion_difference_p2p_deg"], numbers["control_torsion_only"]
    # The complete rotor with the only-torsion T: measured on the coarse case, every step the T proposes raises
    # J there and the trust region stays at the best measured point; it must not end worse than it began
    # (0.3 dB: the free wake's convergence noise at these harmonics, plant.py).
    assert d["control_full"] < 0.3, numbers["control_full"]
    j = numbers["control_full"]["cost_history"]
    assert numbers["control_full"]["steps"][-1]["best_cost"] <= j[0]
    # Regression pin (not a physics bound): every headline number against the recorded run named in the pin
    from bvi_cli.study_pin import compare
    pin = json.loads((ROOT / "tests/study/quick_study_pin.json").read_text())
    moved = compare(numbers, pin)
    assert not moved, (f"headline numbers moved from the pin of {pin['commit']} (a change that means it writes a "
                       "new pin, `python3 -m bvi_cli.study_pin`, and says why in its commit):\n" + "\n".join(moved))


def test_identification_quality_counts_only_the_weighted_outputs(tmp_path):
    """Prediction numbers over the harmonics J weighs: an unweighted output with a large model error
    must not enter them (it did before: the quick report's 19.6 dB rms came from harmonics 10-17)."""
    from bvi_atr_controller.database import DatabaseDesign, run_database
    from bvi_cli.study_analysis import identification_quality

    rng = np.random.default_rng(3)
    a = 200.0 * rng.standard_normal((3, 2))
    db = run_database(lambda u: 100.0 + a @ u, DatabaseDesign(n_inputs=2, n_combined=1), plant_key="p", model="s")
    stem = db.save(tmp_path / "db").with_suffix("")
    u = np.array([1e-3, -2e-3])
    measured = 100.0 + a @ u
    measured[2] += 30.0  # output 2: the plant moved far from the fit there
    q_all = identification_quality(stem, 2, u, measured)
    q_w = identification_quality(stem, 2, u, measured, wz_per_db2=[1.0, 1.0, 0.0])
    assert q_w["weighted_outputs"] == [0, 1]
    assert q_w["prediction_rms_error_db"] < 1e-6 < q_all["prediction_rms_error_db"]
    assert q_w["measured_mean_dz_db"] == pytest.approx(np.mean((a @ u)[:2]), abs=1e-9)
    with pytest.raises(ValueError, match="wz_per_db2 has 2 values"):
        identification_quality(stem, 2, u, measured, wz_per_db2=[1.0, 1.0])
    # the default controller.yaml gives one value for all outputs (the default study failed on it)
    q_scalar = identification_quality(stem, 2, u, measured, wz_per_db2=1.0)
    assert q_scalar["weighted_outputs"] == [0, 1, 2]
    assert q_scalar["prediction_rms_error_db"] == pytest.approx(q_all["prediction_rms_error_db"])
