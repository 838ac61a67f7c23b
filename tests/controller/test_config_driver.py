"""Config validation and the standalone driver on the synthetic plant."""
import json

import numpy as np
import pytest

from bvi_atr_controller.config import ConfigError, load_config, make_controller
from bvi_atr_controller.driver import closed_loop, ensure_database, main
from bvi_atr_controller.identification import identify
from bvi_atr_controller.synthetic import QuadraticPlant


def test_defaults_are_the_paper_choices():
    cfg = load_config()
    (window,) = cfg.window.windows
    assert (window.start_deg, window.end_deg, window.harmonics) == (260.0, 320.0, (4, 5))
    assert cfg.microphones == ("controller_mic",) and cfg.z_labels()[0] == "controller_mic.bpf6"
    assert cfg.n_outputs == 12 and cfg.degree == 2 and cfg.window.n_controls == 8
    assert len(cfg.design.cases()) == 1 + 8 * 2 * 2 + 4
    # beyond the paper (its Sec. 5 outlook): trust-region step control and the adaptive T, each switchable
    assert cfg.trust_region.initial_radius_rad == pytest.approx(np.deg2rad(0.2)) and cfg.gradient_update == "rls"
    paper = load_config(overrides={"trust_region.step_control": "paper", "adaptive.gradient_update": "fixed"})
    assert paper.trust_region is None and paper.gradient_update == "fixed"
    ctrl = make_controller(cfg, np.ones((12, 8)))
    assert ctrl.adaptive and ctrl.trust is cfg.trust_region
    assert not make_controller(paper, np.ones((12, 8))).adaptive


@pytest.mark.parametrize("key,value,needle", [
    ("safety.max_twist_deg", -1.0, "safety.max_twist_deg=-1.0 out of range"),
    ("identification.degree", 9, "identification.degree=9 out of range"),
    ("plant.model", "rigid", "plant.model='rigid'"),
    ("outputs.bpf_harmonics", [17, 6], "need [first, last]"),
    ("windows.0.end_deg", 260.0, "width must be in (0, 360)"),
    ("windows.0.harmonics", [0], "windows.0.harmonics=[0] out of range"),
    ("outputs.microphones", ["nose_mic"], "outputs.microphones=['nose_mic']: ['nose_mic'] not in the observer file"),
    ("outputs.microphones", [], "outputs.microphones=[]: need a list of distinct microphone names"),
    ("weights.microphone_weights", [1.0, 1.0], "weights.microphone_weights=[1.0, 1.0]: need 1 values"),
    ("weights.wz_per_db2", [1.0, 2.0], "weights.wz_per_db2 has 2 values: need 1 or 12"),
    ("trust_region.step_control", "halving", "trust_region.step_control='halving'"),
    ("trust_region.initial_radius_deg", 2.0, "trust_region.initial_radius_deg=2: allowed (0, max_radius_deg=1]"),
    ("trust_region.accept_ratio", 0.5, "need 0 <= accept <= shrink < expand < 1"),
    ("adaptive.gradient_update", "kalman", "adaptive.gradient_update='kalman': allowed fixed, rls"),
    ("adaptive.forgetting", 0.2, "adaptive.forgetting=0.2 out of range"),
])
def test_bad_config_values_named(key, value, needle):
    with pytest.raises(ConfigError, match=None) as exc:
        load_config(overrides={key: value})
    assert needle in str(exc.value) and "controller.yaml" in str(exc.value)


def test_retired_key_named(tmp_path):
    from bvi_atr_controller.config import DEFAULT_CONFIG
    old = tmp_path / "old.yaml"
    old.write_text(DEFAULT_CONFIG.read_text().replace("safety:\n", "safety:\n  max_cost_increase: 1.5\n"))
    with pytest.raises(ConfigError, match="old.yaml: safety.max_cost_increase is no longer read: the step control"):
        load_config(old)


def test_database_reused_and_loop_converges(tmp_path):
    # Wu sized for this synthetic plant (|T| ~ 1e3 dB/rad): its optimum stays inside the safety limits (the
    # default is tuned on the paper-resolution rotor's ~7100 dB/rad, --quick's 1e8 on the coarse ~3600 dB/rad).
    cfg = load_config(overrides={"weights.wu_per_rad2": 1.0e8})
    plant = QuadraticPlant(12, 8, seed=3)
    db = ensure_database(cfg, plant, plant.key, tmp_path / "db")
    calls = []
    again = ensure_database(cfg, lambda u: calls.append(u) or plant(u), plant.key, tmp_path / "db")
    assert not calls and np.array_equal(again.z_db, db.z_db)
    ctrl = make_controller(cfg, identify(again, cfg.degree))
    hist = closed_loop(ctrl, plant, cfg.max_steps)
    assert hist[-1].converged and hist[-1].cost < hist[0].cost
    # the converged point is stationary for the true J (the fixed point of Eq. 6 with the exact local T)
    u = hist[-1].u_rad
    grad = 2 * plant.gradient(u).T @ plant(u) + 2 * cfg.wu[0] * u
    assert np.linalg.norm(grad) < 1e-2 * np.linalg.norm(2 * plant.gradient(u).T @ plant(u))


def test_driver_main_writes_results(tmp_path, capsys):
    assert main(["--plant", "synthetic", "--out", str(tmp_path / "run")]) == 0
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["converged"] and summary["cost_final"] < summary["cost_first"]
    data = np.load(tmp_path / "run" / "controller_history.npz")
    assert data["torque_nm"].shape == (2, 180) and data["u_rad"].shape[1] == 8
    assert "case 37 of 37" in capsys.readouterr().out


def test_worker_plant_defers_the_baseline_until_a_case_arrives():
    from pathlib import Path
    from bvi_atr_controller.driver import build_plant
    case = Path(__file__).resolve().parents[2] / "src" / "bvi_rotor_sim" / "config" / "hart2_coarse.yaml"
    plant, key, inverse = build_plant("rotor", load_config(), str(case), need_inverse=False)
    assert inverse is None and plant._baseline is None and key == plant.key and key.startswith("rotor-")
