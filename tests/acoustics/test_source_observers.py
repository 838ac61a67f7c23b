"""Input validation, Fourier resampling, observer configuration, evaluate() and the resolution claim."""
import warnings

import numpy as np
import pytest

from bvi_acoustics.evaluate import evaluate
from bvi_acoustics.observers import ObserverError, load_microphones, load_plane, plane_names, wind_axes
from bvi_acoustics.source import AcousticSource, SourceError, periodic_resample
from bvi_acoustics.synthetic import HART2_FREESTREAM_M_S, synthetic_source


def _fields(n_psi=8, n_p=2):
    psi = 2 * np.pi * np.arange(n_psi) / n_psi
    return dict(azimuth_rad=psi, n_chordwise=2, n_spanwise=n_p // 2,
                panel_centroid_m=np.ones((n_psi, n_p, 3)), panel_normal=np.tile([0.0, 0.0, 1.0], (n_psi, n_p, 1)),
                panel_area_m2=np.full(n_p, 0.01), pressure_pa=np.zeros((n_psi, n_p)), n_blades=4,
                omega_rad_s=100.0, freestream_velocity_m_s=[10.0, 0.0, 1.0], speed_of_sound_m_s=340.0,
                density_kg_m3=1.2)


@pytest.mark.parametrize("key,value,match", [
    ("n_blades", 3, "n_blades"), ("omega_rad_s", -1.0, "omega_rad_s"), ("panel_area_m2", [0.01, 0.0], "panel_area"),
    ("freestream_velocity_m_s", [400.0, 0.0, 0.0], "freestream"), ("pressure_pa", np.zeros(5), "pressure_pa"),
    ("azimuth_rad", np.linspace(0, 1, 8), "azimuth_rad"), ("panel_normal", np.ones((8, 2, 3)), "unit"),
])
def test_bad_input_names_the_field(key, value, match):
    f = _fields()
    f[key] = value
    with pytest.raises(SourceError, match=match):
        AcousticSource.from_arrays(**f)


def test_flat_message_arrays_are_accepted():
    f = _fields()
    for k in ("panel_centroid_m", "panel_normal", "pressure_pa"):
        f[k] = np.asarray(f[k]).ravel()
    src = AcousticSource.from_arrays(**f)
    assert src.panel_centroid_m.shape == (8, 2, 3) and src.bpf_hz == pytest.approx(400 / (2 * np.pi))


def test_periodic_resample_is_exact_for_band_limited_data_and_derivatives():
    n = 12
    ph = 2 * np.pi * np.arange(n) / n
    x = np.cos(3 * ph) + 0.3 * np.sin(ph) + 0.2 * np.cos(6 * ph)  # includes the Nyquist term
    p2 = 2 * np.pi * np.arange(60) / 60
    assert np.allclose(periodic_resample(x, 60), np.cos(3 * p2) + 0.3 * np.sin(p2) + 0.2 * np.cos(6 * p2))
    assert np.allclose(periodic_resample(x, 60, 1), -3 * np.sin(3 * p2) + 0.3 * np.cos(p2))
    assert np.allclose(periodic_resample(x, n), x)


def test_default_observers_and_planes():
    mics = load_microphones()
    assert mics.names[0] == "controller_mic"
    assert mics.position_m[0][1] < 0 and mics.position_m[0][2] < 0  # port (retreating) side, below
    moved = load_microphones(overrides={"controller_mic": [1.0, -0.6, -1.2]})
    assert np.allclose(moved.position_m[0], [1.0, -0.6, -1.2])
    assert {"paper", "hart2"} <= set(plane_names())
    hart = load_plane("hart2", freestream_velocity_m_s=HART2_FREESTREAM_M_S)
    assert hart.shape == (13, 17) and hart.plane_z_m == -2.215
    assert np.isclose(hart.x_m[1] - hart.x_m[0], 0.5)
    ax = wind_axes(HART2_FREESTREAM_M_S)
    assert np.allclose(ax @ ax.T, np.eye(3)) and ax[2, 2] > 0.99
    pts = hart.points_m()
    assert np.allclose(pts @ ax[2], -2.215)  # all on the wind-horizontal plane 2.215 m below the hub
    assert load_plane("paper").plane_z_m == -2.3
    with pytest.raises(ObserverError, match="nope"):
        load_plane("nope")


@pytest.mark.filterwarnings("ignore:band 6-40")
def test_evaluate_and_resolution_claim_for_bvispl():
    """Default upsampling (4 x 180 steps) resolves BPF 40: BVISPL and z agree with an 8x run."""
    src = synthetic_source(n_azimuth=180, n_chordwise=10, n_spanwise=8)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = evaluate(src)
    assert res.max_resolved_harmonic >= 40
    fine = evaluate(src, upsample=8)
    assert res.z_db.shape == (12,) and res.names[0] == "controller_mic"
    assert np.max(np.abs(res.bvispl_db - fine.bvispl_db)) < 0.01
    assert np.max(np.abs(res.z_db - fine.z_db)) < 0.05
    assert np.max(np.abs(res.oaspl_db - fine.oaspl_db)) < 0.01
    with pytest.warns(RuntimeWarning, match="resolves BPF harmonics up to 11"):
        evaluate(src, upsample=1, n_samples=180)


def test_non_smooth_geometry_is_flagged():
    """Positions linearly interpolated between coarse azimuth steps (the chord cuts the circle)
    carry high harmonics whose spectral derivatives would make spurious thickness noise."""
    src = synthetic_source(n_azimuth=72, n_chordwise=8, n_spanwise=4)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        src.kinematics(288)  # smooth: silent
    c = src.panel_centroid_m.copy()
    c[1::2] = 0.5 * (c[0::2] + np.roll(c[0::2], -1, axis=0))  # odd steps: linear between even steps
    rough = AcousticSource.from_arrays(src.azimuth_rad, 8, 4, c, src.panel_normal, src.panel_area_m2, src.pressure_pa,
                                       4, src.omega_rad_s, src.freestream_velocity_m_s, src.speed_of_sound_m_s,
                                       src.density_kg_m3)
    with pytest.warns(RuntimeWarning, match="non-smooth kinematics"):
        rough.kinematics(288)


def test_kinematics_workspace_reuse_leaves_no_stale_data():
    a = synthetic_source(n_azimuth=72, n_chordwise=8, n_spanwise=4)
    b = synthetic_source(n_azimuth=36, n_chordwise=8, n_spanwise=4, bvi=False)
    first = a.kinematics(288).data.copy()
    b.kinematics(288)  # same workspace shape, fewer bins written
    assert np.array_equal(a.kinematics(288).data, first)


def test_observer_on_the_source_is_rejected():
    from bvi_acoustics.f1a import compute_pressure
    src = synthetic_source(n_azimuth=36, n_chordwise=4, n_spanwise=2, hover=True)
    with pytest.raises(SourceError, match="row 1 "):
        compute_pressure(src, np.array([[0.0, 0.0, -2.0], src.panel_centroid_m[0, 0]]), upsample=4)
