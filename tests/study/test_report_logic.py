"""`bvi.py study`'s report logic without ROS or the rotor solver: headline flags, findings, the done-when
check, the headline table, and the resume / stop behaviour of the stages.

The analyses are the dicts `study_analysis.analyse_bag` returns (built by hand here, with the numbers that
tests/study/synthetic_bag.py puts into its bags; `test_hand_built_analysis_has_the_bag_shape` checks the
shape against a real synthetic bag). Figures are stubbed out; the stages' launches are replaced by a fake
`run_stage` that writes the stage's bag folder. Every test's docstring names the bug (mutation) it catches.
"""
import copy
import json
import signal
import sys
import types

import numpy as np
import pytest

from bvi_cli import study, study_analysis, study_figures, study_report
from bvi_cli.study_analysis import HUB_NAMES, U_NAMES, check_finite, dominant_window_harmonics, region_stats
from bvi_cli.study_config import QUICK_CONFIG, controller_path, load_study, stage_hash
from bvi_cli.study_report import PAPER, _findings, _flag, _row

TAGS = {"control_torsion_only": ("4.2 only-torsion", "5", "6", "8"), "control_full": ("4.3 full", "9", "10", "12"),
        "control_full_paper_law": ("4.3 full, paper's law", "9", "10", "12")}
CLOSED = list(TAGS)  # config/study_quick.yaml's closed-loop stages, in order


# --------------------------------------------------------------------------------------------- analyses


def _side(bvispl, oaspl, window, hub_fz):
    return {"dominant_window_harmonics": [4, 5], "cn_m2_hf_peak_to_peak": 0.0123,
            "window_amplitude": window, "hub_nbrev": dict(zip(HUB_NAMES, [1.0, 1.0, hub_fz, 2.0, 2.0, 3.0])),
            "thrust_n": 3300.0, "model": "torsion_only", "converged": True, "residual": 1e-10,
            "trim_controls_deg": [5.7, 0.0, 0.0], "solve_wall_s": 1.0,
            "mic_bvispl_db": bvispl, "mic_oaspl_db": oaspl,
            # the right skid's BVISPL moves half as much as the controller microphone's
            "bvispl_by_mic_db": {"controller_mic": bvispl, "right_skid_mic": 70.0 + 0.5 * (bvispl - 80.0)}}


def _map_stats(min_db, max_db, behind_mean_db):
    return {"min_db": min_db, "max_db": max_db, "mean_db": 0.5 * (min_db + max_db), "behind_min_db": min_db,
            "behind_mean_db": behind_mean_db, "behind_fraction_reduced": 0.75,
            "advancing_mean_db": 0.25 * min_db, "retreating_mean_db": 0.75 * min_db}


def _closed(steps=2, d_mic=-4.0, behind=-4.0, twist=0.2, window_ratio=0.25):
    """A closed-loop stage's analysis: synthetic_bag's numbers after `steps` control steps (mic BVISPL
    80 -> 80 - 2 steps, OASPL 95 -> 95 - 0.5 steps), window harmonics scaled by `window_ratio`, N_b/rev Fz
    20 -> 22 (relative change 0.1; window_ratio: one for both or (harmonic 4, harmonic 5)), the controller's
    u = 1e-3 rad per step on every input."""
    u_rad = np.full(8, 1e-3 * steps)
    r4, r5 = window_ratio if isinstance(window_ratio, tuple) else (window_ratio, window_ratio)
    return {"bag": "b", "res": {"map_uncontrolled": {}}, "final_control_step": steps,
            "uncontrolled": _side(80.0, 95.0, {4: 0.02, 5: 0.016}, 20.0),
            "controlled": _side(80.0 + d_mic, 95.0 - 0.5 * steps, {4: 0.02 * r4, 5: 0.016 * r5},
                                22.0),
            "tip_torsion_difference_p2p_deg": twist, "control_steps": steps,
            "step_compute_s": [0.004, 0.002, 0.009][:max(steps, 1)],
            "cost_history": [100.0 * 0.5 ** k for k in range(steps)] + [10.0],
            "u_final_rad": u_rad.tolist(), "z_final_db": [70.0] * 12,
            "u_deg": dict(zip(U_NAMES, np.rad2deg(u_rad).tolist())),
            "states": ["controlling", "finished"], "messages": ["final measurement"], "identification_messages": [],
            "peak_torque_nm": 12.5,
            "map_stats": {"bvispl_db": _map_stats(-4.0, 0.5, behind), "oaspl_db": _map_stats(-1.0, 0.25, -1.0)},
            "map_uncontrolled_range": {"bvispl_db": [98.0, 104.0], "oaspl_db": [101.0, 107.0]},
            "map_plane_z_m": -2.3}


def _baseline(dom=(4, 5)):
    a = _closed(steps=0)
    a["uncontrolled"]["dominant_window_harmonics"] = list(dom)
    del a["map_stats"]
    a["step_compute_s"], a["states"], a["messages"] = [], [], []
    return a


def _q(predicted=-0.5, measured=-0.4):
    return {"database": "cache/identification/db", "model": "torsion_only", "plant_key": "p", "n_cases": 19,
            "degree": 2, "r2_min": 0.987, "r2_median": 0.999, "combined_rms_db": 0.031, "z_spread_db": 3.0,
            "t_norm_db_per_deg": 61.75, "t_singular_db_per_deg": [40.0, 20.0], "z0_db": [80.0] * 12,
            "weighted_outputs": [0, 1, 2, 3], "prediction_rms_error_db": 0.321,
            "predicted_mean_dz_db": predicted, "measured_mean_dz_db": measured}


@pytest.fixture
def no_figures(monkeypatch):
    for name in dir(study_figures):
        if name.startswith("fig_"):
            monkeypatch.setattr(study_figures, name, lambda *args, **kw: [])


def _report(tmp_path, monkeypatch, analyses, stamps=None, q=None, degrees=None, config=QUICK_CONFIG):
    """write_report on hand-built analyses (bag path -> analysis); returns the REPORT.md text. Every stage's
    controller file (the shared one, or its own with controller_overrides) says degree degrees.get(stage, 2);
    identification_quality's degree argument per call is appended to degrees["read"] when given."""
    cfg = load_study(config)
    cfg.bag_root = tmp_path / "bags"
    cfg.bag_root.mkdir(exist_ok=True)
    degrees = {} if degrees is None else degrees
    for stage in cfg.stages:
        controller_path(cfg, stage).write_text(f"identification: {{degree: {degrees.get(stage.name, 2)}}}\n"
                                               "weights: {wz_per_db2: 1.0}\n")
    by_bag = {str(cfg.bag_root / name): a for name, a in analyses.items()}
    monkeypatch.setattr(study_report, "analyse_bag", lambda bag: copy.deepcopy(by_bag[str(bag)]))

    def quality(stem, degree, *args, **kw):
        degrees.setdefault("read", []).append(degree)
        return q or _q()
    monkeypatch.setattr(study_analysis, "identification_quality", quality)
    if stamps is None:
        stamps = {name: {"outcome": "finished", "wall_s": 600.0, "commands": [f"python3 bvi.py run ({name})"],
                         "database": "db"} for name in analyses}
    return study_report.write_report(cfg, stamps, tmp_path / "report", quick=True, run_wall_s=1.0).read_text()


def _headline(text) -> dict:
    """Headline table: quantity -> the row's cells."""
    body = text.split("## Headline numbers: paper vs ours")[1].split("\n\n")[2]
    rows = {}
    for line in body.splitlines()[2:]:
        cells = [c.strip() for c in line.strip("|").split(" | ")]
        assert cells[0] not in rows, f"row listed twice: {cells[0]}"
        rows[cells[0]] = cells
    return rows


def _side_table(text) -> dict:
    """The Sec. 4.3 side-by-side table: quantity -> (control_full cell, control_full_paper_law cell)."""
    body = text.split("## Sec. 4.3 side by side: our controller and the paper's law")[1].split("\n\n")[2]
    lines = body.splitlines()
    assert lines[0] == "| quantity | control_full | control_full_paper_law |"
    return {cells[0]: tuple(cells[1:]) for cells in
            ([c.strip() for c in line.strip("|").split(" | ")] for line in lines[2:])}


def _checks(text) -> dict:
    body = text.split("## Done-when check")[1].split("\n\n")[1]
    return {cells[0]: cells[1:] for cells in
            ([c.strip() for c in line.strip("|").split(" | ")] for line in body.splitlines()[2:])}


# --------------------------------------------------------------------------------------------- flags


@pytest.mark.parametrize("paper, ours, flag", [
    (0.6, 1.2, "ok"), (0.6, 1.2001, "**x2**"),          # upper factor-2 edge
    (0.6, 0.3, "ok"), (0.6, 0.2999, "**x2**"),          # lower factor-2 edge
    (-7.0, -14.0, "ok"), (-7.0, -14.01, "**x2**"), (-7.0, -3.49, "**x2**"),  # a negative paper value
    (2.5, -0.1, "**sign**"), (-2.7, 0.1, "**sign**"),   # opposite sign wins over the factor
    (0.6, 0.0, "**x2**"),                               # zero is not "the opposite sign", but not within x2
    (0.6, None, "n/a"), (0.6, float("nan"), "n/a"), (None, 1.0, "n/a"),
])
def test_flag_thresholds_both_sides(paper, ours, flag):
    """_flag: factor-2 band is inclusive at exactly 2x and 0.5x, exclusive beyond; opposite sign -> sign.
    Mutations: factor 2 -> 3 or 1.5, `>` -> `>=` at the edge, abs() dropped (negative paper values flag
    wrongly), sign test removed or inverted, NaN treated as a number."""
    assert _flag(paper, ours) == flag


@pytest.mark.parametrize("ours, flag", [(0.0999, "ok (below)"), (0.1, "**above**"), (0.5, "**above**"),
                                        (None, "n/a"), (float("nan"), "n/a")])
def test_limit_row_is_ok_only_strictly_below_the_bound(ours, flag):
    """_row(limit=True): the paper's value is an upper bound, shown as '< bound'; ok strictly below it.
    Mutations: comparison reversed (ok when above), `<` -> `<=`, the factor-2 flag used for a bound,
    NaN shown as ok."""
    cells = _row("q", 0.1, ours, "s", "src", 4, limit=True).strip("|").split(" | ")
    assert cells[1] == "< 0.1000" and cells[5] == flag


def test_row_difference_is_ours_minus_paper_and_paperless_rows_have_no_flag():
    """A row's cells: ours - paper (signed), the unit, the paper's value or 'not given' (no flag then).
    Mutations: difference as paper - ours (sign flipped), digits ignored, a flag computed against a missing
    paper value, columns swapped."""
    cells = [c.strip() for c in _row("tip", 0.6, 0.9, "deg", "src", 3, "[inflow]").strip("|").split(" | ")]
    assert cells == ["tip", "+0.600", "+0.900", "+0.300", "deg", "ok", "[inflow]", "src"]
    cells = [c.strip() for c in _row("mic", None, -4.0, "dB", "src", 2).strip("|").split(" | ")]
    assert cells[1:6] == ["not given", "-4.00", "n/a", "dB", ""]


def test_hub_load_row_flags_a_large_change():
    """A zero paper value gives no factor to compare with: _flag says 'n/a', never 'ok' (it did for any
    number); the report's hub-load row states the paper's 'no influence' as a bound instead (< 0.1, limit row):
    0.5 is above it, 0.05 below. Mutation / bug: a zero paper value silently passes every number."""
    flag = _row("4.2 only-torsion: largest relative change of an N_b/rev hub load", 0.0, 0.5, "-", "src", 4)
    assert flag.strip("|").split(" | ")[5].strip() != "ok"
    for ours, want in ((0.5, "**above**"), (0.05, "ok (below)")):
        row = _row("hub", 0.1, ours, "-", "src", 4, limit=True)
        assert row.strip("|").split(" | ")[5].strip() == want


# --------------------------------------------------------------------------------------------- report


def test_report_lists_every_headline_row(tmp_path, monkeypatch, no_figures):
    """Every headline row, once, in order: 5 baseline rows, 12 per closed-loop stage, the total wall time.
    Mutations: a row dropped (e.g. the OASPL map rows, harmonic 5, the compute row), a stage's rows written
    under the other stage's tag or figure number, a row listed twice."""
    text = _report(tmp_path, monkeypatch, {"baseline_full": _baseline(), "control_torsion_only": _closed(),
                                           "control_full": _closed(steps=1), "control_full_paper_law": _closed()})
    expected = ["baseline: dominant window harmonics of Cn M^2 (Fig. 4b)",
                "baseline: Cn M^2 >= 7/rev peak-to-peak at 0.87 R (Fig. 3)", "baseline: controller-mic BVISPL",
                "baseline: controller-mic OASPL", "baseline: thrust (trim target 3300 N)"]
    for tag, win, tip, diff in TAGS.values():
        expected += [f"{tag}: tip torsion difference, peak-to-peak (Fig. {tip})",
                     f"{tag}: plane BVISPL max reduction (Fig. {diff})",
                     f"{tag}: plane BVISPL max increase (Fig. {diff})",
                     f"{tag}: plane OASPL max reduction (Fig. {diff})",
                     f"{tag}: plane OASPL max increase (Fig. {diff})",
                     f"{tag}: BVISPL change behind the rotor (x > R), mean / min",
                     f"{tag}: controller-mic BVISPL change", f"{tag}: controller-mic OASPL change",
                     f"{tag}: window harmonic 4 of Cn M^2, controlled / uncontrolled (Fig. {win}b)",
                     f"{tag}: window harmonic 5 of Cn M^2, controlled / uncontrolled (Fig. {win}b)",
                     f"{tag}: largest relative change of an N_b/rev hub load",
                     f"{tag}: controller compute per iteration (median)"]
    expected.append("total wall time of the stages (target)")
    assert list(_headline(text)) == expected
    assert "## Problems" not in text


def test_headline_rows_carry_the_measured_numbers(tmp_path, monkeypatch, no_figures):
    """The closed-loop rows show the measured numbers against the paper's (Sec. 4.2): mic BVISPL change
    controlled - uncontrolled, window ratio controlled / uncontrolled, the hub load's relative change, the
    median compute time, the map's min / max against the paper's -7 / +2.5 dB.
    Mutations: uncontrolled - controlled (sign), ratio inverted (4.0 instead of 0.25), mean instead of
    median compute time, relative change divided by the controlled value, min and max swapped."""
    rows = _headline(_report(tmp_path, monkeypatch, {"control_torsion_only": _closed(steps=3, twist=1.5)}))
    t = "4.2 only-torsion"
    assert rows[f"{t}: controller-mic BVISPL change"][2:4] == ["-4.00", "n/a"]
    assert rows[f"{t}: controller-mic BVISPL change"][6] == "80.00 -> 76.00 dB"
    assert rows[f"{t}: controller-mic OASPL change"][2] == "-1.50"
    assert rows[f"{t}: window harmonic 4 of Cn M^2, controlled / uncontrolled (Fig. 5b)"][2] == "+0.250"
    assert rows[f"{t}: largest relative change of an N_b/rev hub load"][2] == "+0.1000"
    compute = rows[f"{t}: controller compute per iteration (median)"]
    assert compute[1:3] == ["< 0.1000", "+0.0040"] and compute[5] == "ok (below)" and "max 0.0090 s" in compute[6]
    assert rows[f"{t}: plane BVISPL max reduction (Fig. 8)"][1:6] == ["-7.00", "-4.00", "+3.00", "dB", "ok"]
    assert rows[f"{t}: plane BVISPL max increase (Fig. 8)"][1:6] == ["+2.50", "+0.50", "-2.00", "dB", "**x2**"]
    assert rows[f"{t}: tip torsion difference, peak-to-peak (Fig. 6)"][1:6] == ["+0.600", "+1.500", "+0.900",
                                                                                "deg", "**x2**"]


@pytest.mark.parametrize("dom, cells", [((5, 4), ["4, 5", "5, 4", "same", "-", "ok"]),
                                        ((5, 10), ["4, 5", "5, 10", "differs", "-", "**differs**"])])
def test_dominant_harmonics_row(tmp_path, monkeypatch, no_figures, dom, cells):
    """The baseline's dominant window harmonics agree with the paper's {4, 5} in any order, differ otherwise.
    Mutations: order-sensitive comparison ([5, 4] flagged), only the first harmonic compared (5, 10 'same')."""
    rows = _headline(_report(tmp_path, monkeypatch, {"baseline_full": _baseline(dom)}))
    assert rows["baseline: dominant window harmonics of Cn M^2 (Fig. 4b)"][1:6] == cells


@pytest.mark.parametrize("walls, label, flag", [
    ((3000.0, 2000.0, 1000.0, 1199.0), "total wall time of the stages (target)", "ok (below)"),
    ((3000.0, 2000.0, 1000.0, 1200.0), "total wall time of the stages (target)", "**above**"),
])
def test_total_wall_time_against_the_target(tmp_path, monkeypatch, no_figures, walls, label, flag):
    """Total wall time = sum of the stages' wall_s against the 7200 s target, ok strictly below it.
    Mutations: one stage's time left out of the sum, the target compared in minutes, `<` -> `<=`."""
    stamps = {n: {"outcome": "finished", "wall_s": w, "commands": [], "database": "db"}
              for n, w in zip(["baseline_full"] + CLOSED, walls)}
    text = _report(tmp_path, monkeypatch, {"baseline_full": _baseline(), "control_torsion_only": _closed(),
                                           "control_full": _closed(), "control_full_paper_law": _closed()}, stamps)
    row = _headline(text)[label]
    assert row[1:3] == ["< 7200", f"+{sum(walls):.0f}"] and row[5] == flag
    assert f"**{sum(walls) / 60:.1f} min**" in text


def test_interrupted_and_missing_stages_are_named(tmp_path, monkeypatch, no_figures):
    """An interrupted stage is listed with its outcome ('|' kept out of the table), not analysed, named under
    Problems; a stage without a stamp is 'not run'; the total row says INCOMPLETE; the interrupted stage's
    wall time still counts. Mutations: unfinished stages analysed or silently dropped, the INCOMPLETE label
    tied to the wrong condition, the outcome's '|' breaking the stage table."""
    stamps = {"baseline_full": {"outcome": "finished", "wall_s": 600.0, "commands": []},
              "control_torsion_only": {"outcome": "closed loop exited with status 1: a | b", "wall_s": 60.0}}
    text = _report(tmp_path, monkeypatch, {"baseline_full": _baseline()}, stamps)
    assert "| control_torsion_only | closed loop exited with status 1: a / b | 1.0 min |" in text
    assert "| control_full | not run | | | | | |" in text
    assert "- stage control_torsion_only: closed loop exited with status 1: a | b (not analysed)" in text
    assert "- stage control_full: not run" in text
    rows = _headline(text)
    assert "total wall time of the stages (target): INCOMPLETE, not all stages finished" in rows
    assert rows["total wall time of the stages (target): INCOMPLETE, not all stages finished"][2] == "+660"
    assert not any(name.startswith("4.2") for name in rows) and "## Done-when check" not in text


def test_non_finite_headline_numbers_are_named_as_problems(tmp_path, monkeypatch, no_figures):
    """check_finite via the report: a NaN mic BVISPL and a missing noise map are named under Problems and
    the row shows n/a. Mutations: NaN passing the finiteness test, the map check dropped, the problem line
    not reaching the report."""
    a = _baseline()
    a["uncontrolled"]["mic_bvispl_db"] = float("nan")
    del a["map_uncontrolled_range"]
    text = _report(tmp_path, monkeypatch, {"baseline_full": a})
    assert "- stage baseline_full: missing or non-finite: mic_bvispl_db, noise map (uncontrolled)" in text
    assert _headline(text)["baseline: controller-mic BVISPL"][2] == "n/a"


def test_check_finite_closed_loop_only_items():
    """The closed-loop numbers (twist, u, controlled mic, difference map, compute time) are checked for
    closed-loop stages only. Mutations: the closed_loop switch inverted or ignored, a check dropped."""
    a = _closed()
    assert check_finite(a, True) == [] and check_finite(a, False) == []
    a["u_deg"]["phiII_5S"] = float("inf")
    a["tip_torsion_difference_p2p_deg"] = float("nan")
    a["step_compute_s"] = []
    del a["map_stats"], a["controlled"]["mic_bvispl_db"]
    assert check_finite(a, False) == []
    assert check_finite(a, True) == ["tip_torsion_difference_p2p_deg", "u phiII_5S", "controlled mic_bvispl_db",
                                     "noise-map difference (controlled - uncontrolled)",
                                     "controller step compute time"]


def test_table2_lines_ratio_and_norm(tmp_path, monkeypatch, no_figures):
    """Table 2: ours / paper per variable (sign kept) and the 2-norms. Mutations: paper / ours, the Table 3
    values used for Sec. 4.2, the norm of the paper's values in the 'ours' column."""
    a = _closed()
    a["u_deg"] = dict(zip(U_NAMES, [-0.458, -0.001, 0.024, 0.035, 0.144, -0.048, 0.042, 0.002]))
    text = _report(tmp_path, monkeypatch, {"control_torsion_only": a})
    assert "| phiI_4C | -0.229 | -0.4580 | +2.00 |" in text
    assert "| phiI_4S | +0.001 | -0.0010 | -1.00 |" in text
    assert "| phiII_5S | -0.002 | +0.0020 | -1.00 |" in text
    norm_p, norm_o = np.linalg.norm(PAPER["table2_deg"]), np.linalg.norm(list(a["u_deg"].values()))
    assert f"| 2-norm | {norm_p:.3f} | {norm_o:.4f} | {norm_o / norm_p:.2f} |" in text


# --------------------------------------------------------------------------------------------- Sec. 4.3 side by side


def _paper_law():
    """control_full_paper_law's analysis: 1 step, mic +1.25 dB, J 80 -> 55.5, plane BVISPL -2.25 / +3.5 dB,
    +0.3 dB behind the rotor, twist 0.05 deg, |u| = sqrt(8) x 1e-3 rad."""
    b = _closed(steps=1, d_mic=1.25, behind=0.3, twist=0.05)
    b["cost_history"] = [80.0, 60.0, 55.5]
    b["map_stats"]["bvispl_db"].update(min_db=-2.25, max_db=3.5)
    return b


def test_side_by_side_table_of_both_sec43_stages(tmp_path, monkeypatch, no_figures):
    """The side-by-side table: each row from its own stage's analysis (control_full: 2 steps, mic -4 dB, plane
    -4 / +0.5 dB, behind -4 dB, twist 0.2 deg, |u| sqrt(8) x 2e-3 rad = 0.3241 deg).
    Mutations: columns swapped, J final / first swapped, mic change as uncontrolled - controlled, plane min and
    max swapped, the whole plane's mean for 'behind', |u| in rad, one stage's numbers in both columns."""
    text = _report(tmp_path, monkeypatch, {"control_full": _closed(), "control_full_paper_law": _paper_law()})
    assert _side_table(text) == {
        "control steps": ("2", "1"),
        "J first -> final": ("100 -> 10", "80 -> 55.5"),
        "controller-mic BVISPL change (dB)": ("-4.00", "+1.25"),
        "plane BVISPL max reduction (dB)": ("-4.00", "-2.25"),
        "plane BVISPL max increase (dB)": ("+0.50", "+3.50"),
        "mean BVISPL change behind the rotor, x > R (dB)": ("-4.00", "+0.30"),
        "mean BVISPL change, advancing side y > 0 (dB)": ("-1.00", "-1.00"),
        "mean BVISPL change, retreating side y < 0 (dB)": ("-3.00", "-3.00"),
        "right-skid-mic BVISPL change (dB)": ("-2.00", "+0.62"),
        "tip twist p2p (deg)": ("0.200", "0.050"),
        "2-norm of u (deg)": ("0.3241", "0.1621")}
    assert ("Controller overrides per stage (control_full: the study controller config; control_full_paper_law: "
            "{'trust_region.step_control': 'paper', 'adaptive.gradient_update': 'fixed'})") in text


def test_both_sides_table_and_the_labelled_u_of_two_windows(tmp_path, monkeypatch, no_figures):
    """The full study's both-sides table: the paper's stage beside control_both_sides (16 inputs, labelled
    "<window>.<name>") and control_aft_mics (not run); Table 2 of the two-window stage compares only its
    retreating window with the paper and lists the advancing one without a paper value. Mutations: the table
    missing, the right-skid change taken from the controller microphone, the advancing inputs matched to the
    paper's numbers, the labelled u dropped."""
    from bvi_cli.study_config import FULL_CONFIG
    both = _closed(d_mic=-3.0)
    both["u_deg"] = {**{f"retreating.{n}": v for n, v in both["u_deg"].items()},
                     **{f"advancing.{n}": 2 * v for n, v in both["u_deg"].items()}}
    text = _report(tmp_path, monkeypatch, {"control_torsion_only": _closed(), "control_both_sides": both},
                   config=FULL_CONFIG)
    body = text.split("## Both sides and several microphones: the paper's window and microphone beside them")[1]
    lines = body.split("\n\n")[2].splitlines()
    assert lines[0] == "| quantity | control_torsion_only | control_both_sides | control_aft_mics |"
    rows = {l.split(" | ")[0].lstrip("| "): tuple(c.strip(" |") for c in l.split(" | ")[1:]) for l in lines[2:]}
    assert rows["right-skid-mic BVISPL change (dB)"] == ("-2.00", "-1.50", "not run")
    assert rows["controller-mic BVISPL change (dB)"] == ("-4.00", "-3.00", "not run")
    u = np.rad2deg(2e-3)
    assert f"| retreating.phiI_4C | {PAPER['table2_deg'][0]:+.3f} | {u:+.4f} | {u / PAPER['table2_deg'][0]:+.2f} |" in text
    assert f"| advancing.phiII_5S | - | {2 * u:+.4f} | - |" in text


def test_side_by_side_reads_not_run_for_a_missing_stage(tmp_path, monkeypatch, no_figures):
    """The paper-law stage not run: its column reads 'not run' in every row, control_full's keeps its numbers,
    the stage is 'not run' in the stage table and under Problems; an unfinished one reads 'not analysed'; a
    number the analysis lacks is 'n/a'. Mutations: the report raising on the missing stage (KeyError), the
    table dropped, an empty or a copied cell, a missing number breaking the table."""
    a = _closed()
    del a["map_stats"]
    text = _report(tmp_path, monkeypatch, {"control_full": a})
    table = _side_table(text)
    assert len(table) == 11 and all(cells[1] == "not run" for cells in table.values())
    assert table["controller-mic BVISPL change (dB)"] == ("-4.00", "not run")
    assert table["plane BVISPL max reduction (dB)"] == ("n/a", "not run")
    assert "| control_full_paper_law | not run | | | | | |" in text
    assert "- stage control_full_paper_law: not run" in text
    stamps = {"control_full": {"outcome": "finished", "wall_s": 1.0, "commands": [], "database": "db"},
              "control_full_paper_law": {"outcome": "timeout after 1800 s", "wall_s": 1800.0}}
    table = _side_table(_report(tmp_path, monkeypatch, {"control_full": _closed()}, stamps))
    assert table["control steps"] == ("2", "not analysed")


def test_paper_law_stage_gets_its_own_sections(tmp_path, monkeypatch, no_figures):
    """The paper-law stage is analysed like the other closed-loop stages, under its own title, tag and figure
    files (control_full's numbers 9-12: fig09_control_full_paper_law_...), against Table 3; its identification
    reads its own controller file (degree 3 there, 2 in the shared one). Mutations: closed-loop stages still
    taken from a fixed list (the new stage dropped), its rows under control_full's tag or its figures over
    control_full's files, Table 2 for it, the shared controller file read for every stage."""
    names, degrees = [], {"control_full_paper_law": 3}
    monkeypatch.setattr(study_figures, "fig_window", lambda out, a, no, name, title: names.append(name) or [])
    text = _report(tmp_path, monkeypatch, {"control_full": _closed(steps=2), "control_full_paper_law": _paper_law()},
                   degrees=degrees)
    assert degrees["read"] == [2, 3]
    assert names == ["fig09_control_full_window.png", "fig09_control_full_paper_law_window.png"]
    rows = _headline(text)
    assert rows["4.3 full, paper's law: controller-mic BVISPL change"][2] == "+1.25"
    assert rows["4.3 full: controller-mic BVISPL change"][2] == "-4.00"
    assert rows["4.3 full, paper's law: plane BVISPL max increase (Fig. 12)"][1:3] == ["+3.00", "+3.50"]
    assert "## complete rotor, paper's fixed-T law (Sec. 4.3)" in text
    assert _checks(text)["complete rotor, paper's fixed-T law (Sec. 4.3)"] == ["**no**", "**no**", "yes"]
    norm = np.linalg.norm(PAPER["table3_deg"])
    assert (f"- complete rotor, paper's fixed-T law (Sec. 4.3): 1 control steps, J 80 -> 55.5; controller-mic "
            f"BVISPL +1.25 dB, tip twist p2p 0.050 deg, |u| 0.1621 deg (paper {norm:.3f}).") in text


def test_a_closed_loop_stage_outside_figs_is_reported_under_its_name(tmp_path, monkeypatch, no_figures):
    """A closed-loop stage FIGS does not know (a user's config) is still analysed, under its model's Sec. 4.2
    entry and its own name. Mutation: stages outside FIGS skipped or raising KeyError."""
    cfg = load_study(QUICK_CONFIG)
    extra = copy.deepcopy(cfg.stage("control_torsion_only"))
    extra.name = "control_torsion_heavy"
    fig = study_report.fig_of(extra)
    assert (fig.win, fig.table, fig.tag) == ("5", "Table 2", "4.2 only-torsion (control_torsion_heavy)")
    fig = study_report.fig_of(cfg.stage("control_full_paper_law"))
    assert (fig.win, fig.title) == ("9", "complete rotor, paper's fixed-T law (Sec. 4.3)")


# --------------------------------------------------------------------------------------------- done-when


@pytest.mark.parametrize("kw, expect", [
    ({}, ["yes", "yes", "yes"]),
    ({"d_mic": 0.0}, ["**no**", "yes", "yes"]), ({"d_mic": -0.1}, ["**no**", "yes", "yes"]),
    ({"d_mic": -0.11}, ["yes", "yes", "yes"]),
    ({"behind": 0.0}, ["yes", "**no**", "yes"]), ({"behind": -0.1}, ["yes", "**no**", "yes"]),
    ({"behind": -0.11}, ["yes", "yes", "yes"]),
    ({"twist": 1.0}, ["yes", "yes", "**no**"]), ({"twist": 0.999}, ["yes", "yes", "yes"]),
    ({"d_mic": 0.5, "behind": 0.5, "twist": 2.0}, ["**no**", "**no**", "**no**"]),
])
def test_done_when_each_condition_both_sides(tmp_path, monkeypatch, no_figures, kw, expect):
    """Done-when: mic BVISPL lower by more than REDUCED_BY_DB (0.1 dB), mean change behind the rotor below
    -0.1 dB, tip twist p2p strictly below 1 deg; each fails on its own. Mutations: the margin dropped (a loop
    that undid every step counted as reducing), `<` -> `<=`,
    controlled / uncontrolled swapped, 1 deg -> 2 deg, columns in the wrong order, 'no' never written."""
    text = _report(tmp_path, monkeypatch, {"control_torsion_only": _closed(**kw)})
    assert _checks(text) == {"only-torsion rotor (Sec. 4.2)": expect}


def test_done_when_fails_without_the_measurements(tmp_path, monkeypatch, no_figures):
    """No controlled mic level and no difference map: both noise checks fail (never 'yes' by default).
    Mutations: a missing number counted as a reduction."""
    a = _closed()
    del a["controlled"]["mic_bvispl_db"], a["map_stats"]
    assert _checks(_report(tmp_path, monkeypatch, {"control_torsion_only": a})) == {
        "only-torsion rotor (Sec. 4.2)": ["**no**", "**no**", "yes"]}


# --------------------------------------------------------------------------------------------- findings


def test_findings_name_the_numbers():
    """Findings text: baseline dominant harmonics and >= 7/rev p2p; per stage the control steps, J first ->
    last, the mic change (controlled - uncontrolled), tip twist, |u| against the right table's norm, the
    identification numbers. Mutations: J reversed, mic change sign flipped, Table 3's norm for Sec. 4.2,
    twist from another stage, R^2 median instead of min."""
    a, b = _closed(steps=3, d_mic=-2.5, twist=0.321), _closed(steps=1, d_mic=1.25, twist=0.05)
    out = _findings({"baseline_full": _baseline((5, 10)), "control_torsion_only": a, "control_full": b},
                    {"control_torsion_only": {"identification": _q()}, "control_full": {}})
    assert out[0] == ("- Baseline window spectrum: dominant harmonics [5, 10] (paper 4, 5); Cn M^2 >= 7/rev "
                      "peak-to-peak 0.0123.")
    norm_a = np.linalg.norm(list(a["u_deg"].values()))
    assert out[1].startswith(f"- only-torsion rotor (Sec. 4.2): 3 control steps, J 100 -> 10; controller-mic "
                             f"BVISPL -2.50 dB, tip twist p2p 0.321 deg, |u| {norm_a:.4f} deg (paper "
                             f"{np.linalg.norm(PAPER['table2_deg']):.3f}).")
    assert " Identification: R^2 min 0.987, superposition rms 0.031 dB, ||T|| 61.75 dB/deg." in out[1]
    assert "controller-mic BVISPL +1.25 dB, tip twist p2p 0.050 deg" in out[2]
    assert f"(paper {np.linalg.norm(PAPER['table3_deg']):.3f})." in out[2] and "Identification" not in out[2]


@pytest.mark.parametrize("pr, me, tail", [
    (-0.2, 0.1, "did not deliver"), (-0.2, 0.0, "did not deliver"),   # measured 0: no reduction delivered
    (-0.2, -0.01, "."), (0.2, 0.3, "."), (0.05, 0.3, "."),            # |predicted| 0.05: not 'almost none'
    (0.049, 0.3, "almost no predicted benefit"), (-0.049, -0.1, "almost no predicted benefit"),
])
def test_prediction_verdict_branches(pr, me, tail):
    """Verdict on the identified model: predicted a reduction (< 0) the plant did not deliver (>= 0); else
    |predicted| < 0.05 dB -> almost no benefit; else none. The numbers are named.
    Mutations: `0 <= me` -> `0 < me`, 0.05 -> 0.5, abs() dropped, branches in the other order."""
    line = _findings({"control_torsion_only": _closed()}, {"control_torsion_only": {"identification": _q(pr, me)}})[0]
    assert f"Mean z change at the final u: predicted {pr:+.3f} dB, measured {me:+.3f} dB" in line
    if tail == ".":
        assert "did not deliver" not in line and "almost no" not in line
        assert f"measured {me:+.3f} dB." in line
    else:
        assert tail in line
    if tail == "did not deliver":
        assert "(model error 0.321 dB rms" in line


@pytest.mark.parametrize("ratio, d_mic, grew", [((1.01, 1.5), -1.0, True), ((1.0, 1.5), -1.0, False),
                                                ((1.5, 0.5), -1.0, False), ((0.5, 0.5), -1.0, False),
                                                ((2.0, 2.0), 0.0, False), ((2.0, 2.0), 0.5, False)])
def test_window_growth_finding_both_sides(ratio, d_mic, grew):
    """'The window harmonics ... grew where the paper's fell' only when both ratios exceed 1 while the mic
    BVISPL came down; it names both ratios. Mutations: `> 1` -> `>= 1`, any() instead of all(), the mic
    condition dropped or its sign flipped."""
    line = _findings({"control_full": _closed(d_mic=d_mic, window_ratio=ratio)}, {"control_full": {}})[0]
    assert ("grew where the paper's fell" in line) == grew
    if grew:
        assert f"4 (x{ratio[0]:.2f}), 5 (x{ratio[1]:.2f})" in line


# --------------------------------------------------------------------------------------------- analysis helpers


def test_region_behind_the_rotor_is_strictly_aft_of_R():
    """Behind the rotor = x > R (R = 2 m): a column at x = R is not behind. Mutations: `>` -> `>=`, x < R
    (ahead of the disc), the whole plane's mean reported as behind, fraction of increased points."""
    m = {"x_m": [-2.0, 2.0, 3.0, 4.0]}
    diff = np.array([[-9.0, -5.0, -1.0, 1.0], [-9.0, -5.0, -3.0, 1.0]])
    s = region_stats(m, diff, 2.0)
    assert s["behind_mean_db"] == pytest.approx(-0.5) and s["behind_min_db"] == -3.0
    assert s["behind_fraction_reduced"] == pytest.approx(0.5)
    assert (s["min_db"], s["max_db"], s["mean_db"]) == (-9.0, 1.0, pytest.approx(-3.75))
    assert np.isnan(region_stats({"x_m": [0.0, 2.0]}, np.zeros((2, 2)), 2.0)["behind_mean_db"])


def test_dominant_window_harmonics_largest_first_without_k0():
    """The two largest window harmonics k >= 1, largest first (k = 0, the mean, never counts).
    Mutations: ascending sort, k = 0 kept, indices returned instead of harmonic numbers."""
    assert dominant_window_harmonics([0, 1, 2, 3, 4, 5, 6], [9.0, 0.1, 0.2, 0.3, 0.8, 0.9, 0.05]) == [5, 4]
    assert dominant_window_harmonics([2, 4, 6], [0.1, 0.3, 0.2], n=3) == [4, 6, 2]


@pytest.mark.ros
def test_hand_built_analysis_has_the_bag_shape(tmp_path):
    """The hand-built analyses above have the keys analyse_bag gives for tests/study/synthetic_bag.py's bag
    and its mic levels (80 -> 76 dB after 2 steps). Catches: these tests drifting from the real shape."""
    import rclpy  # noqa: F401  the synthetic bag is written with rclpy's CDR serialisation
    from tests.study.synthetic_bag import write_stage_bag
    real = study_analysis.analyse_bag(write_stage_bag(tmp_path / "bag", n_steps=2, reduction=0.5))
    ours = _closed()
    assert set(ours) - {"res"} <= set(real)
    for tag in ("uncontrolled", "controlled"):
        assert set(ours[tag]) <= set(real[tag]) and set(ours[tag]["hub_nbrev"]) == set(real[tag]["hub_nbrev"])
    assert set(ours["map_stats"]["bvispl_db"]) == set(real["map_stats"]["bvispl_db"])
    assert (real["uncontrolled"]["mic_bvispl_db"], real["controlled"]["mic_bvispl_db"]) == (
        pytest.approx(ours["uncontrolled"]["mic_bvispl_db"]), pytest.approx(ours["controlled"]["mic_bvispl_db"]))


# --------------------------------------------------------------------------------------------- resume / stop


def _args(*argv):
    return study._parser().parse_args(list(argv))


def _stamp_for(stage, digest, outcome="finished", case="case.yaml"):
    return {"outcome": outcome, "hash": digest, "stage": stage.settings(), "case": case}


@pytest.mark.parametrize("argv, outcome, same_hash, stage_change, case, why", [
    ((), "finished", True, {}, "case.yaml", "inputs unchanged"),
    ((), "finished", False, {}, "case.yaml", None),
    ((), "timeout after 1800 s", True, {}, "case.yaml", None),
    ((), "interrupted after 12 s", True, {}, "case.yaml", None),
    (("--stage", "control_full"), "finished", True, {}, "case.yaml", None),
    (("--stage", "baseline_full"), "finished", True, {}, "case.yaml", "inputs unchanged"),
    (("--report-only",), "timeout after 1800 s", False, {}, "case.yaml", "report only"),
    (("--reuse-finished",), "finished", False, {}, "case.yaml", "--reuse-finished: code changed since"),
    (("--reuse-finished",), "finished", False, {"max_steps": 4}, "case.yaml", None),
    (("--reuse-finished",), "finished", False, {}, "other_case.yaml", None),
    (("--reuse-finished",), "interrupted after 5 s", False, {}, "case.yaml", None),
])
def test_kept_decides_which_stages_rerun(argv, outcome, same_hash, stage_change, case, why):
    """_kept: a finished stage with the same input hash is kept; a changed hash, an unfinished outcome or
    --stage NAME reruns it; --report-only keeps everything; --reuse-finished keeps a finished stage whose
    settings and case are the same. Mutations: outcome not checked (a timed-out stage kept), --stage ignored
    or applied to every stage, hash comparison inverted, --reuse-finished ignoring stage settings / case."""
    cfg = load_study(QUICK_CONFIG)
    stage = cfg.stage("control_full")
    stamp = _stamp_for(stage, "h1", outcome, case)
    stamp["stage"].update(stage_change)
    assert study._kept(_args(*argv), stage, stamp, "h1" if same_hash else "h2", "case.yaml") == why
    assert study._kept(_args(*argv), stage, None, "h1", "case.yaml") == ("report only" if "--report-only" in argv
                                                                          else None)


def test_reuse_finished_does_not_keep_a_stage_whose_controller_config_changed():
    """--reuse-finished is for changed code only (its help): a changed controller config must rerun.
    Mutation / bug: everything outside stage.__dict__ and the case path is ignored under --reuse-finished."""
    cfg = load_study(QUICK_CONFIG)
    stage = cfg.stage("control_full")
    old = stage_hash(cfg, stage, "weights: {wu_per_rad2: 1.0e8}", "code1", "case: 1")
    new = stage_hash(cfg, stage, "weights: {wu_per_rad2: 1.0e9}", "code1", "case: 1")
    old_inputs = stage_hash(cfg, stage, "weights: {wu_per_rad2: 1.0e8}", "", "case: 1")
    new_inputs = stage_hash(cfg, stage, "weights: {wu_per_rad2: 1.0e9}", "", "case: 1")
    stamp = dict(_stamp_for(stage, old), code_version="code1", inputs=old_inputs)
    assert study._kept(_args("--reuse-finished"), stage, stamp, new, "case.yaml", new_inputs) is None
    # the same inputs under another code version: kept, and said so
    changed_code = stage_hash(cfg, stage, "weights: {wu_per_rad2: 1.0e8}", "code2", "case: 1")
    assert (study._kept(_args("--reuse-finished"), stage, stamp, changed_code, "case.yaml", old_inputs)
            == "--reuse-finished: code changed since")


def test_read_stamp_missing_or_corrupt_is_none(tmp_path):
    """A bag without a readable stamp counts as not run. Mutations: a corrupt stamp raising (the study
    stops) or read as finished."""
    assert study.read_stamp(tmp_path / "nothing") is None
    (tmp_path / study.STAMP).write_text("{not json")
    assert study.read_stamp(tmp_path) is None
    (tmp_path / study.STAMP).write_text('{"outcome": "finished"}')
    assert study.read_stamp(tmp_path) == {"outcome": "finished"}


class _Watcher:
    """Stand-in of study_ros.Watcher (what _run_and_stamp uses of it)."""
    def __init__(self):
        self.reset()

    def reset(self):
        self.harmonics, self.maps, self.commands, self.database = [], [], [], None

    def close(self):
        pass


@pytest.fixture
def fake_study(tmp_path, monkeypatch):
    """study.main with the launches replaced: run_stage writes the stage's bag folder (a marker file holding
    the invocation number) and returns 'finished', or raises SystemExit (SIGTERM) for the stage in
    `state['stop']`. Returns (run(argv) -> exit code, state with 'ran' per invocation and the stamps the
    report got)."""
    state = {"ran": [], "reports": [], "stop": None, "invocation": 0, "controller_files": {}}

    def run_stage(cfg, stage, bag, controller_file, watcher, env):
        state["ran"][-1].append(stage.name)
        state["controller_files"][stage.name] = controller_file
        bag.mkdir(parents=True)
        (bag / "marker").write_text(str(state["invocation"]))
        if stage.name == state["stop"]:
            raise SystemExit("study: signal 15, stopping the running stage")
        return {"outcome": "finished", "launch_exit": [0], "database": None, "commands": [f"run {stage.name}"],
                "last_command_step": 0}

    def write_report(cfg, stamps, out, quick, run_wall_s):
        state["reports"].append(copy.deepcopy(stamps))
        return out / "REPORT.md"

    monkeypatch.setattr(study, "run_stage", run_stage)
    monkeypatch.setattr(study, "_watcher", lambda: (_Watcher(), {}))
    monkeypatch.setattr(study, "code_version", lambda: state.get("code", "code1"))
    monkeypatch.setattr(study_report, "write_report", write_report)
    monkeypatch.setitem(sys.modules, "rclpy", types.SimpleNamespace(ok=lambda: False, shutdown=lambda: None))
    monkeypatch.setattr(signal, "signal", lambda *args: None)  # main's SIGTERM handler stays out of pytest
    out = tmp_path / "out"

    def run(*argv, config=QUICK_CONFIG):
        state["invocation"] += 1
        state["ran"].append([])
        return study.main(["--config", str(config), "--out", str(out), *argv])
    state["bags"] = out / "bags"
    return run, state


def _config_with(tmp_path, **max_steps):
    """config/study_quick.yaml with other max_steps for the named stages (their inputs change)."""
    import yaml
    d = yaml.safe_load(QUICK_CONFIG.read_text())
    for s in d["stages"]:
        s["max_steps"] = max_steps.get(s["name"], s.get("max_steps", 0))
    p = tmp_path / "study_changed.yaml"
    p.write_text(yaml.safe_dump(d))
    return p


def test_resume_skips_finished_and_reruns_invalidated_stages(tmp_path, fake_study):
    """First invocation runs every stage; the second none (stamps, same inputs); a changed stage setting
    reruns that stage only; --stage NAME reruns it with unchanged inputs; a changed code version reruns all.
    Kept stages reach the report with their recorded stamps and bags untouched.
    Mutations: the hash not written into the stamp or not compared (everything reruns / nothing reruns),
    a stage's hash depending on another stage's settings, kept stamps left out of the report, a kept
    stage's bag deleted."""
    run, state = fake_study
    names = ["baseline_full"] + CLOSED
    assert run() == 0 and state["ran"][-1] == names
    stamp = json.loads((state["bags"] / "control_torsion_only" / study.STAMP).read_text())
    assert stamp["outcome"] == "finished" and stamp["code_version"] == "code1" and len(stamp["hash"]) == 16
    assert run() == 0 and state["ran"][-1] == []
    assert state["reports"][-1]["control_torsion_only"]["hash"] == stamp["hash"]
    assert list(state["reports"][-1]) == names
    assert run(config=_config_with(tmp_path, control_full=4)) == 0 and state["ran"][-1] == ["control_full"]
    assert (state["bags"] / "baseline_full" / "marker").read_text() == "1"
    assert (state["bags"] / "control_full" / "marker").read_text() == "3"
    assert run("--stage", "baseline_full", config=_config_with(tmp_path, control_full=4)) == 0
    assert state["ran"][-1] == ["baseline_full"]
    state["code"] = "code2"
    assert run(config=_config_with(tmp_path, control_full=4)) == 0 and state["ran"][-1] == names
    assert run("--reuse-finished", config=_config_with(tmp_path, control_full=4)) == 0 and state["ran"][-1] == []


def test_a_stage_with_its_own_overrides_runs_its_own_controller_file(tmp_path, fake_study):
    """The paper-law stage runs <bag_root>/controller_control_full_paper_law.yaml (the study-level overrides
    of study_quick.yaml and its own: step_control paper, gradient_update fixed); the others the shared
    controller.yaml (the package's trust_region / rls, study-level overrides). Its stamp records its
    overrides, the others' stamps have no such key. Changing only its overrides reruns only it.
    Mutations: one shared file for every stage, the stage's overrides replacing (not adding to) the study's,
    its overrides left out of the hash (not rerun) or put into every stage's hash (all rerun), the shared
    controller text hashed for it."""
    import yaml
    run, state = fake_study
    assert run() == 0
    files = state["controller_files"]
    shared, own = state["bags"] / "controller.yaml", state["bags"] / "controller_control_full_paper_law.yaml"
    assert files == {"baseline_full": shared, "control_torsion_only": shared, "control_full": shared,
                     "control_full_paper_law": own}
    d0, d1 = yaml.safe_load(shared.read_text()), yaml.safe_load(own.read_text())
    assert (d0["trust_region"]["step_control"], d0["adaptive"]["gradient_update"]) == ("trust_region", "rls")
    assert (d1["trust_region"]["step_control"], d1["adaptive"]["gradient_update"]) == ("paper", "fixed")
    assert d0["identification"]["n_combined"] == d1["identification"]["n_combined"] == 2
    assert d0["weights"]["wu_per_rad2"] == d1["weights"]["wu_per_rad2"] == "1.0e8"  # PyYAML reads 1.0e8 as text
    stamp = study.read_stamp(state["bags"] / "control_full_paper_law")
    assert stamp["stage"]["controller_overrides"] == {"trust_region.step_control": "paper",
                                                      "adaptive.gradient_update": "fixed"}
    cfg = load_study(QUICK_CONFIG)  # the hash covers the file the stage ran, not the shared one
    case = cfg.case.read_text()
    assert stamp["hash"] == stage_hash(cfg, cfg.stage("control_full_paper_law"), own.read_text(), "code1", case)
    assert stamp["inputs"] == stage_hash(cfg, cfg.stage("control_full_paper_law"), own.read_text(), "", case)
    assert "controller_overrides" not in study.read_stamp(state["bags"] / "control_full")["stage"]
    d = yaml.safe_load(QUICK_CONFIG.read_text())
    d["stages"][-1]["controller_overrides"]["adaptive.gradient_update"] = "rls"
    changed = tmp_path / "study_rls.yaml"
    changed.write_text(yaml.safe_dump(d))
    assert run(config=changed) == 0 and state["ran"][-1] == ["control_full_paper_law"]
    assert yaml.safe_load(own.read_text())["adaptive"]["gradient_update"] == "rls"
    assert run(config=changed) == 0 and state["ran"][-1] == []


def test_stop_in_the_middle_keeps_earlier_outputs(tmp_path, fake_study):
    """A SIGTERM in the second stage: the first stage's bag and stamp stay as they were, the stopped stage
    gets an 'interrupted' stamp, the third stage is not started, the report still gets written (with what
    there is) and the exit status is 1; the next invocation reruns the interrupted stage and the one after.
    Mutations: the loop continuing after the stop, earlier bags removed, an interrupted stage stamped
    'finished' (kept next time), no report after a stop, exit status 0."""
    run, state = fake_study
    assert run() == 0
    before = (state["bags"] / "baseline_full" / study.STAMP).read_text()
    changed = _config_with(tmp_path, control_torsion_only=5, control_full=5)
    state["stop"] = "control_torsion_only"
    assert run(config=changed) == 1
    assert state["ran"][-1] == ["control_torsion_only"]
    assert (state["bags"] / "baseline_full" / study.STAMP).read_text() == before
    assert (state["bags"] / "baseline_full" / "marker").read_text() == "1"
    stamps = state["reports"][-1]
    assert list(stamps) == ["baseline_full", "control_torsion_only"]
    assert stamps["control_torsion_only"]["outcome"].startswith("interrupted after")
    assert study.read_stamp(state["bags"] / "control_torsion_only")["outcome"].startswith("interrupted after")
    state["stop"] = None
    assert run(config=changed) == 0 and state["ran"][-1] == ["control_torsion_only", "control_full"]


def test_ctrl_c_stops_the_study_as_sigterm_does(fake_study, monkeypatch):
    """SIGINT gets main's SIGTERM handler (unwind: the stage stamped interrupted, the report written), not
    Python's KeyboardInterrupt. Mutations: SIGINT left to Python, another handler for it."""
    run, _ = fake_study
    handlers = {}
    monkeypatch.setattr(signal, "signal", lambda sig, handler: handlers.__setitem__(sig, handler))
    assert run() == 0
    assert handlers[signal.SIGINT] is handlers[signal.SIGTERM]
    with pytest.raises(SystemExit, match="signal 2"):
        handlers[signal.SIGINT](signal.SIGINT, None)


def test_report_states_the_airload_model_of_the_case(tmp_path, monkeypatch, no_figures):
    """The report's airload table holds the stages' case values and the paper's model beside them: the quick
    study's coarse case keeps the unrolled sheet (-1.0), the default case rolls up from 30 deg. Mutations: the
    default case's values in the quick report, a key missing, the paper's column empty."""
    from bvi_cli.study_report import AIRLOAD_KEYS, _airload_lines
    from bvi_rotor_sim.case import DEFAULT_CASE
    text = _report(tmp_path, monkeypatch, {"baseline_full": _baseline()})
    table = text.split("## BVI airload model of the stages")[1].split("\n## ")[0]
    rows = {r.split("|")[1].strip(" `"): [c.strip() for c in r.split("|")[2:4]] for r in table.splitlines()
            if r.startswith("| `")}
    assert list(rows) == list(AIRLOAD_KEYS)
    assert rows["aero.gust_model"] == ["indicial", "quasi_steady"]
    assert rows["bem.core_model"] == ["vatistas", "rankine"]
    assert rows["bem.rollup_age_deg"] == ["-1.0", "-1.0"]
    assert rows["hhc.amplitude_deg"] == ["0.0", ""]
    default = {r.split("|")[1].strip(" `"): r.split("|")[2].strip() for r in _airload_lines(DEFAULT_CASE)
               if r.startswith("| `")}
    assert default["bem.rollup_age_deg"] == "30.0" and default["bem.inflow_substeps"] == "8"


def test_map_peaks_by_region():
    """The loudest point of the plane, of the advancing side (y > 0) and of the retreating side downstream of
    the hub (y < 0, x > 0). Mutations: rows and columns swapped, the retreating region taken upstream (x < 0) or
    including y = 0, the minimum instead of the maximum."""
    from bvi_cli.study_analysis import map_peaks
    m = {"x_m": [-1.0, 0.0, 1.0], "y_m": [-1.0, 0.0, 2.0],
         "bvispl_db": np.array([[120.0, 99.0, 110.0],    # y = -1: upstream 120 (not retreating), downstream 110
                                [130.0, 100.0, 101.0],   # y = 0: the plane's maximum, on neither side
                                [103.0, 105.0, 104.0]])}  # y = 2: advancing side
    assert map_peaks(m) == {"plane": [130.0, -1.0, 0.0], "advancing": [105.0, 0.0, 2.0],
                            "retreating": [110.0, 1.0, -1.0]}
    assert "retreating" not in map_peaks({**m, "x_m": [-3.0, -2.0, -1.0]})


def test_findings_state_where_the_baseline_map_is_loudest(tmp_path, monkeypatch, no_figures):
    b = _baseline()
    b["map_plane_z_m"] = -2.3
    b["map_uncontrolled_peaks"] = {"plane": [125.4, -0.5, 1.35], "advancing": [125.4, -0.5, 1.35],
                                   "retreating": [120.7, 0.5, -0.45]}
    text = _report(tmp_path, monkeypatch, {"baseline_full": b})
    assert ("- Baseline BVISPL map (plane z -2.30 m): maximum 125.4 dB at (-0.50, 1.35) m; advancing side 125.4 dB "
            "at (-0.50, 1.35) m; retreating side 120.7 dB at (0.50, -0.45) m.") in text
