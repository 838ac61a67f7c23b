"""The rotor's actuation envelope (bvi_rotor_sim.envelope): peak torque and change per command, from the case."""
from pathlib import Path

import numpy as np
import pytest

from bvi_rotor_sim.case import CaseError, case_values, load_case
from bvi_rotor_sim.envelope import envelope_violation

COARSE_CASE_PATH = Path(__file__).resolve().parents[2] / "src/bvi_rotor_sim/config/hart2_coarse.yaml"


@pytest.fixture(scope="module")
def case():
    return load_case(COARSE_CASE_PATH).replace(envelope={"max_torque_nm": 300.0, "max_torque_change_nm": 100.0})


def test_inside_the_envelope(case):
    assert envelope_violation(case, None, np.full((2, 72), 99.0)) == ""
    assert envelope_violation(case, np.full((2, 72), 250.0), np.full((2, 72), 299.0)) == ""


def test_peak_and_change_refused_with_value_and_limit(case):
    t = np.zeros((2, 72))
    t[1, 5] = -300.5
    assert envelope_violation(case, t, t) == "peak torque 300.5 N m > envelope.max_torque_nm 300 N m"
    assert envelope_violation(case, None, np.full((2, 72), 100.5)).startswith(
        "torque change 100.5 N m from the command in force > envelope.max_torque_change_nm 100 N m")


def test_defaults_let_the_controllers_limits_through():
    """Defaults: 400 N m peak, above the controller's safety.max_torque_nm (300 N m), and a change limit of
    twice that (none beyond the peak)."""
    base = load_case(COARSE_CASE_PATH)
    assert (base.envelope.max_torque_nm, base.envelope.max_torque_change_nm) == (400.0, 800.0)
    assert envelope_violation(base, np.full((2, 72), 300.0), np.full((2, 72), -300.0)) == ""
    assert envelope_violation(base, None, np.full((2, 72), 400.1)) != ""


def test_bad_envelope_key_named(tmp_path):
    text = COARSE_CASE_PATH.read_text() + "envelope:\n  max_torque_nm: -5\n"
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    with pytest.raises(CaseError, match="envelope.max_torque_nm"):
        load_case(bad)
    assert "max_torque_nm" in case_values(load_case(COARSE_CASE_PATH))["envelope"]


def _solution(tip_deg, residual=1e-12, cn=0.1):
    from types import SimpleNamespace
    tip = np.deg2rad(np.asarray(tip_deg, dtype=float))
    return SimpleNamespace(cn_m2=np.full((72, 5), cn), torsion_rad=np.zeros((72, 5)), thrust_n=3300.0,
                           residual=residual, tip_torsion_rad=tip)


def test_solution_checks_twist_residual_and_divergence():
    from bvi_rotor_sim.envelope import solution_violation
    case = load_case(COARSE_CASE_PATH).replace(envelope={"max_twist_change_deg": 2.0, "max_solve_residual": 1e-4})
    base = _solution(np.full(72, -1.0))
    assert solution_violation(case, base, _solution(np.full(72, 0.95))) == ""  # +1.95 deg
    assert solution_violation(case, base, _solution(np.full(72, -3.05))) == (
        "tip twist change 2.05 deg from the uncontrolled revolution > envelope.max_twist_change_deg 2 deg")
    assert solution_violation(case, base, _solution(np.zeros(72), residual=2e-4)).startswith(
        "the solve did not settle: periodicity residual 0.0002 > envelope.max_solve_residual 0.0001")
    assert solution_violation(case, base, _solution(np.zeros(72), residual=float("nan"))).startswith(
        "the solve did not settle")
    assert solution_violation(case, base, _solution(np.zeros(72), cn=float("inf"))) == (
        "the solve diverged: non-finite cn_m2")


def test_envelope_defaults_and_ranges():
    case = load_case(COARSE_CASE_PATH)
    assert (case.envelope.max_twist_change_deg, case.envelope.max_solve_residual,
            case.envelope.max_solve_wall_s) == (3.0, 1e-3, 1800.0)
