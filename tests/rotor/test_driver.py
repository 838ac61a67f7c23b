"""Standalone driver outputs, fan plot data, post-processing helpers."""
import json

import numpy as np
import pytest

from bvi_rotor_sim.case import COARSE_CASE, load_case
from bvi_rotor_sim.driver import main
from bvi_rotor_sim.fanplot import fan_plot_data
from bvi_rotor_sim.postprocess import at_radius, high_pass_per_rev


def test_driver_writes_outputs(tmp_path, capsys):
    out = tmp_path / "sim"
    assert main(["--case", str(COARSE_CASE), "--model", "torsion_only", "--out", str(out), "--inflow", "drees"]) == 0
    printed = capsys.readouterr().out
    assert "trim  0" in printed and "thrust" in printed
    for name in ("blade_state.npz", "rotor_info.json", "summary.json", "cn_m2_087R.png", "tip_torsion.png",
                 "hub_loads.png", "fan_plot.png", "fan_plot.npz"):
        assert (out / name).is_file(), name
    info = json.loads((out / "rotor_info.json").read_text())
    assert info["n_blades"] == 4 and info["mode_name"][:2] == ["lag 1", "flap 1"]
    assert len(info["freestream_velocity_m_s"]) == 3
    with np.load(out / "blade_state.npz") as bs:
        assert bs["cn_m2"].shape == (72, 20) and str(bs["model"]) == "torsion_only"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["converged"] and abs(summary["trim_residual"]["thrust_n"]) < 16.5


def test_driver_reports_bad_case(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text(COARSE_CASE.read_text().replace("omega_rad_s: 109.12", "omega_rad_s: 190.12"))
    assert main(["--case", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "rotor.omega_rad_s" in capsys.readouterr().err


def test_fan_plot_data_passes_table1_at_nominal_speed():
    case = load_case()
    data = fan_plot_data(case, omega_fraction=[0.0, 1.0])
    f = dict(zip(data["mode_name"], data["frequency_hz"][1]))
    assert f["lag 1"] == pytest.approx(13.54, rel=0.02) and f["torsion 1"] == pytest.approx(89.15, rel=0.02)
    assert np.all(data["frequency_hz"][1] >= data["frequency_hz"][0] - 1e-9)  # centrifugal stiffening


def test_high_pass_and_station_interpolation():
    psi = 2 * np.pi * np.arange(72) / 72
    sig = 1 + np.cos(psi) + 0.1 * np.sin(7 * psi) + 0.2 * np.cos(12 * psi)
    assert np.allclose(high_pass_per_rev(sig, 7), 0.1 * np.sin(7 * psi) + 0.2 * np.cos(12 * psi), atol=1e-12)
    field = np.outer(np.ones(3), [1.0, 2.0, 4.0])
    assert np.allclose(at_radius(field, [1.0, 2.0, 3.0], 2.5), 3.0)
    with pytest.raises(ValueError, match="outside"):
        at_radius(field, [1.0, 2.0, 3.0], 3.5)
