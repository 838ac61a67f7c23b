"""Several control windows and several microphones in J (the controller's layout, harmonics.ControlLayout and
config outputs.microphones): the layout algebra, the config, the plant key, the loop's z, and synthetic
closed loops where one window cannot reach the other side's microphone."""
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from bvi_atr_controller.config import ConfigError, load_config, make_controller
from bvi_atr_controller.harmonics import ControlLayout, HarmonicsError, WindowSpec, basis, coordinate_matrix, twist_increment
from bvi_atr_controller.loop import ClosedLoop, Revolution
from bvi_atr_controller.multicyclic import cost

RETREATING = WindowSpec(260.0, 320.0, (4, 5), 2)
ADVANCING = WindowSpec(40.0, 100.0, (4, 5), 2)
BOTH = ControlLayout((RETREATING, ADVANCING), ("retreating", "advancing"))
BOTH_SIDES = {  # the study's control_both_sides stage (config/study.yaml)
    "windows": [{"label": "retreating", "start_deg": 260.0, "end_deg": 320.0, "harmonics": [4, 5], "n_coordinates": 2},
                {"label": "advancing", "start_deg": 40.0, "end_deg": 100.0, "harmonics": [4, 5], "n_coordinates": 2}],
    "outputs.microphones": ["controller_mic", "right_skid_mic"],
    "weights.microphone_weights": [1.0, 1.0]}


def test_one_window_layout_is_the_window():
    psi = np.linspace(0, 2 * np.pi, 181)[:-1]
    one = ControlLayout.of(RETREATING)
    assert one.names() == RETREATING.names() and one.n_controls == 8
    for d in (0, 1, 2):
        assert np.array_equal(basis(psi, one, d), basis(psi, RETREATING, d))
    assert np.array_equal(coordinate_matrix(one), coordinate_matrix(RETREATING))


def test_two_windows_concatenate_and_their_increments_add():
    psi = np.linspace(0, 2 * np.pi, 361)[:-1]
    rng = np.random.default_rng(4)
    u = rng.normal(size=16) * 1e-3
    both = twist_increment(u, psi, BOTH)
    apart = twist_increment(u[:8], psi, RETREATING) + twist_increment(u[8:], psi, ADVANCING)
    assert np.allclose(both, apart, atol=1e-15)
    assert BOTH.names()[0] == "retreating.phiI_4C" and BOTH.names()[8] == "advancing.phiI_4C"
    # each window's inputs act inside that window only
    deg = np.rad2deg(psi)
    adv_only = twist_increment(np.r_[np.zeros(8), u[8:]], psi, BOTH)
    assert np.all(adv_only[(deg > 105) & (deg < 355)] == 0) and np.abs(adv_only[(deg > 45) & (deg < 95)]).max() > 0
    fine = np.rad2deg(BOTH.fine_azimuths_rad(5))
    assert np.allclose(fine, [260.0, 275.0, 290.0, 305.0, 320.0, 40.0, 55.0, 70.0, 85.0, 100.0], atol=1e-12)


@pytest.mark.parametrize("windows,labels,needle", [
    ((RETREATING, WindowSpec(300.0, 340.0)), ("a", "b"), "overlap"),
    ((WindowSpec(10.0, 30.0), WindowSpec(350.0, 60.0)), ("a", "b"), "overlap"),  # inside one that wraps through 0
    ((RETREATING, WindowSpec(40.0, 100.0, (4, 5), 3)), ("a", "b"), "the same torsional coordinates"),
    ((RETREATING, ADVANCING), ("a", "a"), "distinct non-empty names"),
    ((RETREATING, ADVANCING), ("a",), "need one label each"),
])
def test_bad_layouts_named(windows, labels, needle):
    with pytest.raises(HarmonicsError, match=needle):
        ControlLayout(windows, labels)


def test_windows_that_only_touch_are_allowed():
    ControlLayout((RETREATING, WindowSpec(320.0, 20.0)), ("a", "b"))


def test_both_sides_config():
    cfg = load_config(overrides=BOTH_SIDES)
    assert cfg.window == BOTH and cfg.window.n_controls == 16 and cfg.n_outputs == 24
    assert cfg.z_labels()[12] == "right_skid_mic.bpf6" and len(cfg.z_labels()) == 24
    # the identification design: each input alone at +-0.1 and +-0.2 deg, 4 combined cases, the baseline
    assert len(cfg.design.cases()) == 1 + 16 * 2 * 2 + 4
    ctrl = make_controller(cfg, np.ones((24, 16)))
    assert ctrl.n_u == 16 and ctrl.n_z == 24


def test_retired_window_section_named(tmp_path):
    from bvi_atr_controller.config import DEFAULT_CONFIG
    old = tmp_path / "old.yaml"
    text = DEFAULT_CONFIG.read_text().replace("windows:", "window:\n  start_deg: 260.0\nwindows:", 1)
    old.write_text(text)
    with pytest.raises(ConfigError, match="old.yaml: section 'window' is no longer read: the control windows are a list"):
        load_config(old)


def test_microphone_weights_scale_their_block_of_wz():
    cfg = load_config(overrides={**BOTH_SIDES, "weights.microphone_weights": [1.0, 0.25], "weights.wz_per_db2": 2.0})
    assert np.array_equal(cfg.wz_diagonal(), np.r_[np.full(12, 2.0), np.full(12, 0.5)])
    with pytest.raises(ConfigError, match=r"weights.microphone_weights=\[0.0, 0.0\]: need 2 values >= 0"):
        load_config(overrides={**BOTH_SIDES, "weights.microphone_weights": [0.0, 0.0]})


def test_plant_key_of_one_window_unchanged_and_of_two_new():
    """The paper's layout hashes as its WindowSpec (cached databases stay valid); a second window or a second
    microphone is another plant."""
    from bvi_atr_controller.plant import plant_key
    from bvi_rotor_sim.case import load_case
    case = load_case(Path(__file__).resolve().parents[2] / "src/bvi_rotor_sim/config/hart2_coarse.yaml")
    mic = np.array([0.6, -1.64, -1.2])
    k_window = plant_key(case, "torsion_only", RETREATING, mic, True)
    assert plant_key(case, "torsion_only", ControlLayout.of(RETREATING), mic, True) == k_window
    assert plant_key(case, "torsion_only", BOTH, mic, True) != k_window
    assert plant_key(case, "torsion_only", RETREATING, np.array([mic, -mic]), True) != k_window
    assert dataclasses.asdict(RETREATING) == {"start_deg": 260.0, "end_deg": 320.0, "harmonics": (4, 5), "n_coordinates": 2}


def test_loop_measures_z_of_every_microphone_in_order():
    cfg = load_config(overrides=BOTH_SIDES)
    loop = ClosedLoop(make_controller(cfg, np.ones((24, 16))), cfg.z_harmonics, settling_revolutions=0, max_steps=3)
    h = np.arange(1, 41)
    spl = np.vstack([100.0 + h, 50.0 + h])
    z, rev = loop.settled([Revolution(0, 0, h, spl, 106.0)])
    assert rev.revolution == 0 and np.array_equal(z, np.r_[106.0 + np.arange(12), 56.0 + np.arange(12)])


def _linear_sides(seed=2):
    """z = z0 + T u with T block diagonal: the retreating window's inputs move only the retreating microphone's
    harmonics, the advancing window's only the advancing one's (each block ~1e3 dB/rad)."""
    rng = np.random.default_rng(seed)
    t = np.zeros((24, 16))
    t[:12, :8] = rng.normal(size=(12, 8)) * 1e3
    t[12:, 8:] = rng.normal(size=(12, 8)) * 1e3
    z0 = np.r_[np.full(12, 100.0), np.full(12, 95.0)]
    return z0, t


def _run(cfg, t, z0, n_u, steps=40):
    """The configured controller (trust region, fixed or RLS T) on the linear plant with its exact gradient."""
    ctrl = make_controller(cfg, t[:, :n_u])
    u = np.zeros(n_u)
    for _ in range(steps):
        r = ctrl.step(z0 + t[:, :n_u] @ u)
        u = r.u_rad
        if r.converged:
            break
    return u


def test_both_windows_reach_both_sides_and_one_window_only_its_own():
    z0, t = _linear_sides()
    over = {**BOTH_SIDES, "weights.wu_per_rad2": 1.0e6, "adaptive.gradient_update": "fixed",
            "safety.max_twist_deg": 5.0, "safety.max_torque_nm": 1e9}
    cfg = load_config(overrides=over)
    wz, wu = np.diag(cfg.wz_diagonal()), 1.0e6 * np.eye(16)
    u_star = -np.linalg.solve(t.T @ wz @ t + wu, t.T @ wz @ z0)  # the analytic optimum of J on this plant
    u = _run(cfg, t, z0, 16)
    assert np.allclose(u, u_star, rtol=0.02, atol=np.abs(u_star).max() * 0.02)
    z = z0 + t @ u
    assert np.linalg.norm(z[:12]) < 0.9 * np.linalg.norm(z0[:12]) and np.linalg.norm(z[12:]) < 0.9 * np.linalg.norm(z0[12:])
    # the paper's one window hearing both microphones: the advancing side does not move
    one = load_config(overrides={**over, "windows": BOTH_SIDES["windows"][:1]})
    assert one.window.n_controls == 8 and one.n_outputs == 24
    u1 = _run(one, t, z0, 8)
    z1 = z0 + t[:, :8] @ u1
    assert np.allclose(z1[12:], z0[12:]) and np.linalg.norm(z1[:12]) < 0.9 * np.linalg.norm(z0[:12])
    # a microphone of weight 0 is not controlled: its window's inputs stay at 0
    quiet = load_config(overrides={**over, "weights.microphone_weights": [1.0, 0.0]})
    u0 = _run(quiet, t, z0, 16)
    assert np.abs(u0[8:]).max() < 1e-9 * np.abs(u0[:8]).max()
    assert cost(z0 + t @ u, u, wz, wu) < cost(z1, np.r_[u1, np.zeros(8)], wz, wu)


def test_dotted_overrides_index_lists_and_set_null_keys():
    """apply_dotted: a number indexes a list ("windows.1.start_deg"), a key whose value is null can be set,
    an index past the list or a key the mapping lacks is refused by name. Mutations: a null value read as a
    missing key, list indices refused or wrapped around."""
    from bvi_atr_controller.config import apply_dotted
    d = {"a": {"b": None, "c": [1, {"x": 2}]}}
    apply_dotted(d, {"a.b": 3, "a.c.1.x": 5, "a.c.0": 9}, "t")
    assert d == {"a": {"b": 3, "c": [9, {"x": 5}]}}
    for bad in ("a.z", "a.c.2", "a.c.x", "a.c.-1"):
        with pytest.raises(ConfigError, match=f"t: override key '{bad}': no such key"):
            apply_dotted(d, {bad: 1}, "t")
