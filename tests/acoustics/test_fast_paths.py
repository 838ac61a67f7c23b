"""The fast paths (batched spectral kinematics, blocked F1A kernel, numba bounds, one kinematics per
evaluate) equal the straightforward paths to round-off."""
import numpy as np
import pytest

from bvi_acoustics import f1a
from bvi_acoustics.evaluate import evaluate
from bvi_acoustics.observers import load_microphones, load_plane
from bvi_acoustics.source import AcousticSource, SourceKinematics, periodic_resample
from bvi_acoustics.synthetic import synthetic_source

ROUND_OFF = 1e-12  # relative to the largest value of each channel / signal


def _reference_kinematics(src, n_tau):
    """Per-field periodic_resample (spectral d/dpsi, x Omega for d/dtau), products on the fine grid."""
    om, c0, rho0 = src.omega_rad_s, src.speed_of_sound_m_s, src.density_kg_m3
    sw = lambda a: np.swapaxes(a, 0, 1)  # (J, N_p, ...) -> (N_p, J, ...)
    y = sw(periodic_resample(src.panel_centroid_m, n_tau))
    v = sw(om * periodic_resample(src.panel_centroid_m, n_tau, 1)) - src.freestream_velocity_m_s
    a = sw(om ** 2 * periodic_resample(src.panel_centroid_m, n_tau, 2))
    n = sw(periodic_resample(src.panel_normal, n_tau))
    nd = sw(om * periodic_resample(src.panel_normal, n_tau, 1))
    p = sw(periodic_resample(src.pressure_pa, n_tau))
    pd = sw(om * periodic_resample(src.pressure_pa, n_tau, 1))
    ds = src.panel_area_m2[:, None]
    dot = lambda u, w: np.sum(u * w, axis=-1)
    q = rho0 * dot(v, n) * ds
    q_dot = rho0 * (dot(a, n) + dot(v, nd)) * ds
    load = p[..., None] * n * ds[..., None]
    load_dot = (pd[..., None] * n + p[..., None] * nd) * ds[..., None]
    return SourceKinematics.from_fields(y, v / c0, a / c0, q, q_dot, load, load_dot, src.period_s / n_tau)


@pytest.mark.parametrize("n_azimuth,upsample", [(36, 1), (36, 4), (72, 3)])
def test_kinematics_equals_per_field_fourier_resampling(n_azimuth, upsample):
    src = synthetic_source(n_azimuth=n_azimuth, n_chordwise=6, n_spanwise=4)
    n_tau = upsample * n_azimuth
    fast = src.kinematics(n_tau).data
    ref = _reference_kinematics(src, n_tau).data
    scale = np.max(np.abs(ref), axis=(0, 2), keepdims=True)
    assert np.max(np.abs(fast - ref) / scale) < ROUND_OFF


def test_pressure_from_fast_kinematics_equals_reference_path():
    src = synthetic_source(n_azimuth=72, n_chordwise=6, n_spanwise=4)
    mic = load_microphones().position_m
    with pytest.warns(RuntimeWarning, match="resolves BPF harmonics"):
        fast = f1a.compute_pressure(src, mic, upsample=4)
        ref = f1a.compute_pressure(src, mic, upsample=4, kinematics=_reference_kinematics(src, 288))
    for a, b in ((fast.thickness_pa, ref.thickness_pa), (fast.loading_pa, ref.loading_pa)):
        assert np.max(np.abs(a - b)) < ROUND_OFF * np.max(np.abs(b))


def test_blocked_kernel_equals_one_observer_at_a_time():
    src = synthetic_source(n_azimuth=36, n_chordwise=4, n_spanwise=2)
    kin = src.kinematics(144)
    plane = load_plane("hart2", freestream_velocity_m_s=src.freestream_velocity_m_s)
    obs = plane.points_m()[:2 * f1a.OBSERVER_BLOCK + 3]  # two full blocks and a partial one
    t = np.arange(144) * src.period_s / 144
    args = (src.freestream_velocity_m_s, src.speed_of_sound_m_s, t)
    th, lo = f1a.radiate(kin, obs, *args, periodic=True, period_s=src.period_s)
    for m in range(obs.shape[0]):
        th1, lo1 = f1a.radiate(kin, obs[m:m + 1], *args, periodic=True, period_s=src.period_s)
        assert np.max(np.abs(th[m] - th1[0])) < ROUND_OFF * np.max(np.abs(th1))
        assert np.max(np.abs(lo[m] - lo1[0])) < ROUND_OFF * np.max(np.abs(lo1))


def test_numba_reductions_equal_numpy():
    src = synthetic_source(n_azimuth=36, n_chordwise=4, n_spanwise=2)
    pos = src.panel_centroid_m
    lo, hi, r_xy = f1a._bounds(pos.reshape(-1, 3))
    assert np.array_equal(lo, pos.min(axis=(0, 1))) and np.array_equal(hi, pos.max(axis=(0, 1)))
    assert r_xy == pytest.approx(np.max(np.linalg.norm(pos[..., :2], axis=-1)), rel=1e-15)
    d = src.kinematics(144).data
    assert f1a._max_mach_sq(d) == pytest.approx(np.max(np.einsum("pkj,pkj->pj", d[:, 3:6], d[:, 3:6])), rel=1e-15)


def test_evaluate_computes_kinematics_once_for_mics_and_plane(monkeypatch):
    src = synthetic_source(n_azimuth=36, n_chordwise=4, n_spanwise=2)
    plane = load_plane("hart2", freestream_velocity_m_s=src.freestream_velocity_m_s)
    calls = []
    original = AcousticSource.kinematics
    monkeypatch.setattr(AcousticSource, "kinematics", lambda self, n: calls.append(n) or original(self, n))
    with pytest.warns(RuntimeWarning):
        res = evaluate(src, plane=plane, upsample=4, keep_plane_signals=True)
        assert calls == [144]
        again = evaluate(src, plane=plane, upsample=4, kinematics=f1a.source_kinematics(src, 4))
        assert calls == [144, 144]  # only source_kinematics above
        mic_only = f1a.compute_pressure(src, load_microphones().position_m, upsample=4)
    assert np.array_equal(again.map.bvispl_db, res.map.bvispl_db)
    scale = np.max(np.abs(mic_only.total_pa))
    assert np.max(np.abs(res.signals.total_pa - mic_only.total_pa)) < ROUND_OFF * scale
