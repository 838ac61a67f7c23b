"""The regression pin's logic (bvi_cli.study_pin): a number moved by more than its unit's tolerance, a
pinned number no longer produced and a new one not pinned are each reported; within tolerance is quiet."""
import copy
import json

import pytest

from bvi_cli.study_pin import compare, headline, main, tolerance, unit


def _numbers():
    stage = {"uncontrolled": {"mic_bvispl_db": 110.0, "mic_oaspl_db": 115.0, "cn_m2_hf_peak_to_peak": 0.03,
                              "thrust_n": 3300.0, "trim_controls_deg": [2.7, 1.6, -1.1]},
             "controlled": {"mic_bvispl_db": 108.0, "mic_oaspl_db": 114.5}, "control_steps": 3,
             "tip_torsion_difference_p2p_deg": 0.4, "u_deg": {"phiI_4C": -0.1, "phiI_4S": 0.05},
             "map_stats": {"bvispl_db": {"min_db": -3.0, "max_db": 1.0, "behind_mean_db": -0.5}}}
    base = {"uncontrolled": dict(stage["uncontrolled"]), "control_steps": 0}
    return {"baseline_full": base, "control_full": stage}


PIN_TOL = {"db": 0.01, "deg": 1e-3, "n": 0.1, "1": 1e-4, "count": 0}


def _pin(numbers):
    return {"commit": "test", "note": "", "tolerances": PIN_TOL, "values": headline(numbers)}


def test_units_of_the_headline_names():
    h = headline(_numbers())
    assert unit("control_full.u_deg.phiI_4C") == "deg" and unit("x.trim_controls_deg[2]") == "deg"
    assert unit("control_full.map_bvispl.min_db") == "db" and unit("a.uncontrolled.thrust_n") == "n"
    assert unit("a.control_steps") == "count" and unit("a.uncontrolled.cn_m2_hf_peak_to_peak") == "1"
    assert "baseline_full.controlled.mic_bvispl_db" not in h  # an open-loop stage has no controlled numbers
    assert all(tolerance(k, PIN_TOL) >= 0 for k in h)
    with pytest.raises(KeyError, match="no tolerance"):
        tolerance("a.u_deg.x", {"db": 1})


def test_within_tolerance_is_quiet_and_beyond_is_named():
    n = _numbers()
    pin = _pin(n)
    moved = copy.deepcopy(n)
    moved["control_full"]["controlled"]["mic_bvispl_db"] += 0.009  # inside 0.01 dB
    assert compare(moved, pin) == []
    moved["control_full"]["controlled"]["mic_bvispl_db"] += 0.002  # now 0.011 dB off
    moved["control_full"]["u_deg"]["phiI_4S"] = -0.05  # a sign error in one control variable
    out = compare(moved, pin)
    assert len(out) == 2, out
    assert out[0].startswith("control_full.controlled.mic_bvispl_db: 108.011") and "tolerance 0.01" in out[0]
    assert out[1].startswith("control_full.u_deg.phiI_4S")


def test_missing_new_and_non_finite_numbers_are_reported():
    n = _numbers()
    pin = _pin(n)
    changed = copy.deepcopy(n)
    del changed["control_full"]["u_deg"]["phiI_4C"]
    changed["control_full"]["u_deg"]["phiII_5S"] = 0.0
    changed["control_full"]["tip_torsion_difference_p2p_deg"] = float("nan")
    out = "\n".join(compare(changed, pin))
    assert "phiI_4C: pinned -0.1, not produced" in out
    assert "phiII_5S: 0.0 produced, not pinned" in out
    assert "tip_torsion_difference_p2p_deg: nan" in out


def test_write_then_check_round_trip(tmp_path, capsys):
    numbers = tmp_path / "numbers.json"
    numbers.write_text(json.dumps({"numbers": _numbers()}))
    pin = tmp_path / "pin.json"
    pin.write_text(json.dumps({"tolerances": PIN_TOL}))
    assert main([str(numbers), "--write", str(pin), "--commit", "abc1234", "--note", "two runs"]) == 0
    written = json.loads(pin.read_text())
    assert written["commit"] == "abc1234" and written["tolerances"] == PIN_TOL
    assert main([str(numbers), "--check", str(pin)]) == 0
    bad = _numbers()
    bad["baseline_full"]["uncontrolled"]["thrust_n"] = 3301.0
    numbers.write_text(json.dumps({"numbers": bad}))
    assert main([str(numbers), "--check", str(pin)]) == 1
    assert "baseline_full.uncontrolled.thrust_n: 3301" in capsys.readouterr().out
