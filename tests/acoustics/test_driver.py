"""Driver end to end on a small synthetic rotor written in the simulator's output format."""
import json

import numpy as np

from bvi_acoustics import driver
from bvi_acoustics.source import SOURCE_FIELDS
from bvi_acoustics.synthetic import synthetic_source
from bvi_rotor_sim.surface import SurfacePressureData


def _write_case(folder, bvi=True):
    folder.mkdir()
    src = synthetic_source(n_azimuth=180, n_chordwise=8, n_spanwise=6, bvi=bvi)
    # the rotor simulator's own writer (its field names are the message's)
    SurfacePressureData(**{f: getattr(src, f) for f in SOURCE_FIELDS}).save_npz(folder / "surface_pressure.npz")
    info = dict(case_name="synthetic", n_blades=src.n_blades, radius_m=2.0, omega_rad_s=src.omega_rad_s,
                freestream_velocity_m_s=list(src.freestream_velocity_m_s), speed_of_sound_m_s=src.speed_of_sound_m_s,
                density_kg_m3=src.density_kg_m3, n_azimuth=src.n_azimuth)
    (folder / "rotor_info.json").write_text(json.dumps(info))


def test_driver_writes_signals_spectra_maps_and_difference(tmp_path):
    _write_case(tmp_path / "ctrl", bvi=False)
    _write_case(tmp_path / "base", bvi=True)
    out = tmp_path / "out"
    rc = driver.main(["--input", str(tmp_path / "ctrl"), "--out", str(out), "--baseline", str(tmp_path / "base"),
                      "--plane", "hart2"])
    assert rc == 0
    for f in ("mic_signals.npz", "mic_signals.csv", "bpf_harmonics.npz", "bpf_harmonics.csv", "noise_map.npz",
              "noise_map_bvispl.csv", "noise_map_difference.npz", "map_bvispl.png", "map_oaspl.png",
              "diff_bvispl.png", "diff_oaspl.png", "signal_controller_mic.png", "summary.json"):
        assert (out / f).is_file(), f
    s = json.loads((out / "summary.json").read_text())
    assert s["max_resolved_harmonic"] >= 40 and len(s["z_db"]) == 12 and not s["warnings"]
    with np.load(out / "noise_map_difference.npz") as d:
        assert d["bvispl_db"].shape == (13, 17)
        # Removing the synthetic BVI impulses leaves a smooth loading with nothing in BPF 6-40 but leakage
        # (measured: BVISPL -47 to -211 dB everywhere, OASPL -0.16 to -68 dB): BVISPL falls everywhere by
        # far more than 20 dB, OASPL, which the low harmonics dominate, falls or stays (never rises).
        assert d["bvispl_db"].max() < -20.0, d["bvispl_db"].max()
        assert -120.0 < d["oaspl_db"].min() and d["oaspl_db"].max() <= 0.0, (d["oaspl_db"].min(), d["oaspl_db"].max())
    with np.load(out / "mic_signals.npz") as d:
        assert str(d["names"][0]) == "controller_mic" and d["thickness_pa"].shape == (2, 720)


def test_driver_reports_missing_input(tmp_path, capsys):
    assert driver.main(["--input", str(tmp_path), "--out", str(tmp_path / "o")]) == 2
    assert "surface_pressure.npz" in capsys.readouterr().err
