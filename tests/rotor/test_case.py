"""Case file loading and validation."""
import numpy as np
import pytest
import yaml

from bvi_rotor_sim.case import COARSE_CASE, DEFAULT_CASE, CaseError, load_case


def _write(tmp_path, mutate):
    data = yaml.safe_load(DEFAULT_CASE.read_text())
    mutate(data)
    path = tmp_path / "case.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_default_case_matches_design_table():
    c = load_case()
    assert (c.rotor.radius_m, c.rotor.n_blades, c.rotor.chord_m, c.rotor.twist_deg) == (2.0, 4, 0.121, -8.0)
    assert c.rotor.omega_rad_s == 109.12 and c.rotor.precone_deg == 2.5 and c.rotor.root_cutout_m == pytest.approx(0.22 * 2.0)
    assert c.flight.advance_ratio == 0.15 and c.flight.shaft_tilt_deg == 5.4 and c.flight.descent_angle_deg == 6.0
    assert (c.air.density_kg_m3, c.air.speed_of_sound_m_s, c.trim.thrust_n) == (1.2055, 341.7, 3300.0)
    assert (c.bem.n_chordwise_per_surface, c.bem.n_spanwise, c.discretisation.n_azimuth, c.bem.n_wake_spirals) == (15, 18, 180, 2)
    assert c.actuators.radius_m == pytest.approx((0.75 * 2.0, 0.90 * 2.0))
    assert c.solver.inflow_tolerance == 1e-4 and c.bem.coupling_tolerance == 2e-2  # free wake: its own tolerance
    assert c.tip_mach == pytest.approx(0.6387, abs=1e-3)
    assert c.flight_speed_m_s == pytest.approx(32.9, abs=0.05)
    assert "190.12" in DEFAULT_CASE.read_text() and "typo" in DEFAULT_CASE.read_text()


def test_coarse_case_is_coarse():
    c = load_case(COARSE_CASE)
    assert c.discretisation.n_azimuth == 72 and c.bem.n_chordwise_per_surface < 15 and c.bem.n_spanwise < 18


@pytest.mark.parametrize("mutate, key", [
    (lambda d: d["rotor"].pop("chord_m"), "rotor.chord_m"),
    (lambda d: d["rotor"].__setitem__("radius_m", -2.0), "rotor.radius_m"),
    (lambda d: d["section"].__setitem__("mass_kg_m", 0.0), "section.mass_kg_m"),
    (lambda d: d["flight"].__setitem__("advance_ratio", 0.9), "flight.advance_ratio"),
    (lambda d: d["rotor"].__setitem__("n_blades", 2.5), "rotor.n_blades"),
    (lambda d: d["rotor"].__setitem__("omega_rad_s", 190.12), "rotor.omega_rad_s"),
    (lambda d: d["discretisation"].__setitem__("n_azimuth", 182), "discretisation.n_azimuth"),
    (lambda d: d["rotor"].__setitem__("chrod_m", 0.1), "rotor.chrod_m"),
    (lambda d: d["actuators"].__setitem__("radius_m", [1.5, 2.5]), "actuators.radius_m[1]"),
    (lambda d: d["bem"].__setitem__("coupling_tolerance", 0.5), "bem.coupling_tolerance"),
    (lambda d: d["bem"].pop("coupling_tolerance"), "bem.coupling_tolerance"),
])
def test_bad_values_name_file_and_key(tmp_path, mutate, key):
    path = _write(tmp_path, mutate)
    with pytest.raises(CaseError) as err:
        load_case(path)
    assert str(path) in str(err.value) and f"'{key}'" in str(err.value)


def test_tip_mach_above_limit_is_refused(tmp_path):
    path = _write(tmp_path, lambda d: d["rotor"].__setitem__("omega_rad_s", 190.12))
    with pytest.raises(CaseError, match="tip Mach 1.2"):
        load_case(path)


def test_out_of_range_message_gives_range(tmp_path):
    path = _write(tmp_path, lambda d: d["flight"].__setitem__("advance_ratio", 0.9))
    with pytest.raises(CaseError, match=r"\[0.0, 0.5\]"):
        load_case(path)


def test_freestream_enters_disk_from_below():
    v = load_case().freestream_velocity_m_s
    assert v[0] > 0 and v[2] > 0 and v[1] == 0.0
    assert np.hypot(v[0], v[1]) == pytest.approx(0.15 * 109.12 * 2.0)
