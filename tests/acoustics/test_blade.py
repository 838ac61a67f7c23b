"""Paneled blades: rigid non-lifting blade in hover (thickness only, against Formulation 1 over the
panels), uniform translation without rotation (nothing radiated), 1/r far-field decay, compact
chordwise loading against the surface loading."""
import numpy as np
import pytest

from bvi_acoustics.f1a import compute_pressure, radiate
from bvi_acoustics.source import AcousticSource
from bvi_acoustics.spectra import bpf_spectrum
from bvi_acoustics.synthetic import synthetic_source

from tests.acoustics.f1_reference import formulation1, rotating_points

# coarse source/observer grids on purpose here: the BVISPL-resolution warning is expected
pytestmark = pytest.mark.filterwarnings("ignore:acoustics resolves BPF harmonics")


def _rigid_hover_blade():
    return synthetic_source(n_azimuth=72, n_chordwise=12, n_spanwise=6, lift=False, bvi=False, hover=True,
                            rigid=True, n_blades=2)


def test_rigid_nonlifting_blade_in_hover_thickness_only_matches_f1():
    src = _rigid_hover_blade()
    obs = np.array([[0.0, 3.0, -0.3], [1.5, -1.0, -2.0]])
    n = 720
    sig = compute_pressure(src, obs, n_samples=n, upsample=10)
    assert np.all(sig.loading_pa == 0.0)  # zero gauge pressure: no loading noise at all
    y0 = src.panel_centroid_m[0]
    n0 = src.panel_normal[0]
    om = src.omega_rad_s
    traj = rotating_points(np.hypot(y0[:, 0], y0[:, 1]), om, np.arctan2(y0[:, 1], y0[:, 0]), y0[:, 2])
    # v_n = (Omega z x y) . n is constant for a rigid rotating blade
    vn = om * (-y0[:, 1] * n0[:, 0] + y0[:, 0] * n0[:, 1])
    q = src.density_kg_m3 * vn * src.panel_area_m2
    t = np.arange(n) * src.period_s / n
    for m in range(obs.shape[0]):
        ref_1, _ = formulation1(t, obs[m], traj, lambda tau: np.broadcast_to(q, tau.shape),
                                lambda tau: np.zeros(tau.shape + (3,)), src.speed_of_sound_m_s, order=4)
        # both blades: the second is the first advanced by half a revolution
        ref = ref_1 + np.roll(ref_1, -n // 2)
        assert np.max(np.abs(sig.thickness_pa[m] - ref)) < 2e-3 * np.max(np.abs(ref))


def test_uniform_translation_without_rotation_radiates_nothing():
    """Frozen (non-rotating) loaded blade in a uniform stream, observers fixed to it: steady field,
    the fluctuating part is round-off relative to the term magnitudes."""
    ref = synthetic_source(n_azimuth=36, n_chordwise=12, n_spanwise=6, lift=True, bvi=False)
    n_psi = ref.n_azimuth
    frozen = AcousticSource.from_arrays(ref.azimuth_rad, ref.n_chordwise, ref.n_spanwise,
                                        np.repeat(ref.panel_centroid_m[:1], n_psi, 0),
                                        np.repeat(ref.panel_normal[:1], n_psi, 0), ref.panel_area_m2,
                                        np.repeat(ref.pressure_pa[:1], n_psi, 0), 4, ref.omega_rad_s,
                                        [60.0, 0.0, 6.0], ref.speed_of_sound_m_s, ref.density_kg_m3)
    obs = np.array([[0.8, -0.5, -1.2], [-3.0, 1.0, -2.3], [10.0, 0.0, 0.0]])
    sig = compute_pressure(frozen, obs, n_samples=144, upsample=4)
    kin = frozen.kinematics(144)
    kin.data[:, 9:] = np.abs(kin.data[:, 9:])  # magnitudes of the q and L terms (no cancellation)
    t = np.arange(144) * frozen.period_s / 144
    mag_t, mag_l = radiate(kin, obs, frozen.freestream_velocity_m_s, frozen.speed_of_sound_m_s, t,
                           periodic=True, period_s=frozen.period_s)
    for p, mag in ((sig.thickness_pa, mag_t), (sig.loading_pa, mag_l)):
        assert np.all(np.ptp(p, axis=1) < 1e-12 * np.max(np.abs(mag), axis=1))
        assert np.all(np.abs(p.mean(axis=1)) > 0)  # a steady near field exists, it just does not radiate


def test_far_field_decays_as_one_over_r():
    src = synthetic_source(n_azimuth=72, n_chordwise=10, n_spanwise=6)
    d = np.array([0.3, -0.5, -0.6])
    d /= np.linalg.norm(d)
    radii = np.array([1000.0, 2000.0, 4000.0])  # near-field terms fall off as c / (Omega r) ~ 0.3 %
    sig = compute_pressure(src, radii[:, None] * d, n_samples=288, upsample=4)
    for p in (sig.thickness_pa, sig.loading_pa, sig.total_pa):
        r_rms = radii * np.std(p, axis=1)
        assert np.all(np.abs(r_rms / r_rms[-1] - 1) < 0.01), r_rms


def test_compact_chordwise_loading_matches_surface_loading_at_low_harmonics():
    src = synthetic_source(n_azimuth=72, n_chordwise=16, n_spanwise=8)
    obs = np.array([[0.8, -0.5, -1.2], [0.0, 0.0, -2.3], [3.0, 2.0, -2.3]])
    panel = compute_pressure(src, obs, n_samples=288, upsample=4)
    compact = compute_pressure(src, obs, n_samples=288, upsample=4, loading="compact")
    assert np.array_equal(panel.thickness_pa, compact.thickness_pa)
    _, spl_p = bpf_spectrum(panel.loading_pa, src.n_blades)
    _, spl_c = bpf_spectrum(compact.loading_pa, src.n_blades)
    # chord non-compactness grows with frequency (k c ~ 0.9 at BPF 6): 0.2 dB up to BPF 6
    assert np.all(np.abs(spl_p[:, :6] - spl_c[:, :6]) < 0.2), spl_p[:, :6] - spl_c[:, :6]
    with pytest.raises(ValueError, match="loading"):
        compute_pressure(src, obs, loading="nonsense")
