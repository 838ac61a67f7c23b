"""Rotating point monopole and rotating point force: Formulation 1A (compute_pressure, via the
AcousticSource path with spectral source derivatives) against Formulation 1 differentiated
numerically on the observer grid; observer and air at rest; error falls at the order of the
central difference used in F1 (2nd order: log-log slope -2)."""
import numpy as np
import pytest

from bvi_acoustics.f1a import compute_pressure
from bvi_acoustics.source import AcousticSource

from tests.acoustics.f1_reference import formulation1, formulation1_moving_air, rotating_points

# coarse source/observer grids on purpose here: the BVISPL-resolution warning is expected
pytestmark = pytest.mark.filterwarnings("ignore:acoustics resolves BPF harmonics")

OMEGA, RADIUS, C0, RHO0, AREA = 100.0, 1.5, 340.0, 1.2, 1e-3  # tip Mach 0.44
N_PSI = 36
OBSERVER = np.array([2.5, 1.0, -1.0])
# a tilted normal: thrust-like + drag-like components, rotating with the point
NORMAL_LOCAL = np.array([0.0, 0.6, 0.8])  # (radial, tangential, z)
PRESSURE_PA = 2.0e4


def _normal(ang):
    er = np.stack([np.cos(ang), np.sin(ang), np.zeros_like(ang)], -1)
    et = np.stack([-np.sin(ang), np.cos(ang), np.zeros_like(ang)], -1)
    ez = np.broadcast_to([0.0, 0.0, 1.0], er.shape)
    return NORMAL_LOCAL[0] * er + NORMAL_LOCAL[1] * et + NORMAL_LOCAL[2] * ez


def _source():
    psi = 2 * np.pi * np.arange(N_PSI) / N_PSI
    y, _ = rotating_points(RADIUS, OMEGA)(psi / OMEGA)
    return AcousticSource.from_arrays(psi, 1, 1, y, _normal(psi)[:, None, :], [AREA],
                                      np.full((N_PSI, 1), PRESSURE_PA), 1, OMEGA, [0, 0, 0], C0, RHO0)


def _f1(n):
    t = np.arange(n) * (2 * np.pi / OMEGA) / n
    traj = rotating_points(RADIUS, OMEGA)

    def q_fn(tau):  # rho0 v_n dS with v_n = v . n = Omega R n_t
        return np.full(tau.shape, RHO0 * OMEGA * RADIUS * NORMAL_LOCAL[1] * AREA)

    def load_fn(tau):
        return PRESSURE_PA * AREA * _normal(OMEGA * tau)

    return formulation1(t, OBSERVER, traj, q_fn, load_fn, C0, order=2)


def test_rotating_point_monopole_and_force_f1a_matches_f1_with_second_order_convergence():
    src = _source()
    ns = [72, 144, 288, 576]
    err_t, err_l = [], []
    for n in ns:
        sig = compute_pressure(src, OBSERVER[None], n_samples=n, upsample=n // N_PSI)
        ref_t, ref_l = _f1(n)
        err_t.append(np.max(np.abs(sig.thickness_pa[0] - ref_t)) / np.max(np.abs(ref_t)))
        err_l.append(np.max(np.abs(sig.loading_pa[0] - ref_l)) / np.max(np.abs(ref_l)))
    slope_t = np.polyfit(np.log(ns), np.log(err_t), 1)[0]
    slope_l = np.polyfit(np.log(ns), np.log(err_l), 1)[0]
    assert -2.4 < slope_t < -1.6, (err_t, slope_t)
    assert -2.4 < slope_l < -1.6, (err_l, slope_l)
    assert err_t[-1] < 5e-3 and err_l[-1] < 5e-3, (err_t, err_l)


def test_f1a_matches_fourth_order_f1_closely():
    """With a 4th-order F1 derivative at 720 samples both agree to 1e-4 (peak-normalised)."""
    src = _source()
    n = 720
    sig = compute_pressure(src, OBSERVER[None], n_samples=n, upsample=n // N_PSI)
    t = np.arange(n) * (2 * np.pi / OMEGA) / n
    ref_t, ref_l = formulation1(t, OBSERVER, rotating_points(RADIUS, OMEGA),
                                lambda tau: np.full(tau.shape, RHO0 * OMEGA * RADIUS * NORMAL_LOCAL[1] * AREA),
                                lambda tau: PRESSURE_PA * AREA * _normal(OMEGA * tau), C0, order=4)
    assert np.max(np.abs(sig.thickness_pa[0] - ref_t)) < 1e-4 * np.max(np.abs(ref_t))
    assert np.max(np.abs(sig.loading_pa[0] - ref_l)) < 1e-4 * np.max(np.abs(ref_l))


@pytest.mark.parametrize("n_blades", [2, 4])
def test_all_blades_from_blade_one_equal_explicit_blades(n_blades):
    """Blade k at step i has blade 1's data at step i + k N_psi/N_b: the time-shift sum equals
    radiating N_b explicit blades (each its own panel set) to round-off."""
    src = _source()
    shift = N_PSI // n_blades
    multi = AcousticSource.from_arrays(
        src.azimuth_rad, 1, n_blades,
        np.concatenate([np.roll(src.panel_centroid_m, -k * shift, 0) for k in range(n_blades)], 1),
        np.concatenate([np.roll(src.panel_normal, -k * shift, 0) for k in range(n_blades)], 1),
        np.tile(src.panel_area_m2, n_blades),
        np.concatenate([np.roll(src.pressure_pa, -k * shift, 0) for k in range(n_blades)], 1),
        1, OMEGA, [5.0, 0.0, 1.0], C0, RHO0)
    src_nb = AcousticSource.from_arrays(src.azimuth_rad, 1, 1, src.panel_centroid_m, src.panel_normal,
                                        src.panel_area_m2, src.pressure_pa, n_blades, OMEGA, [5.0, 0.0, 1.0],
                                        C0, RHO0)
    obs = np.array([OBSERVER, [0.3, -2.0, -1.5]])
    a = compute_pressure(src_nb, obs, n_samples=360, upsample=10)
    b = compute_pressure(multi, obs, n_samples=360, upsample=10)
    for x, y in ((a.thickness_pa, b.thickness_pa), (a.loading_pa, b.loading_pa)):
        assert np.max(np.abs(x - y)) < 1e-10 * np.max(np.abs(y))


def test_rotating_sources_in_a_uniform_stream_match_f1_at_fixed_air_points():
    """Forward flight / wind tunnel: hub-fixed observer, air moving at U (with a component through
    the disc); F1A (closed-form retarded time, M relative to the air) against F1 differentiated at
    fixed points of the air."""
    u = np.array([40.0, 5.0, 8.0])
    src = _source()
    src = AcousticSource.from_arrays(src.azimuth_rad, 1, 1, src.panel_centroid_m, src.panel_normal, src.panel_area_m2,
                                     src.pressure_pa, 1, OMEGA, u, C0, RHO0)
    n = 576
    t = np.arange(n) * (2 * np.pi / OMEGA) / n
    sig = compute_pressure(src, OBSERVER[None], n_samples=n, upsample=n // N_PSI)
    traj = rotating_points(RADIUS, OMEGA)

    def q_fn(tau):  # rho0 (v - U) . n dS
        ang = OMEGA * tau
        vt = OMEGA * RADIUS * NORMAL_LOCAL[1]
        return RHO0 * AREA * (vt - np.einsum("k,...k->...", u, _normal(ang)))

    ref_t, ref_l = formulation1_moving_air(t, OBSERVER, traj, u, q_fn, lambda tau: PRESSURE_PA * AREA * _normal(OMEGA * tau),
                                           C0, h_s=(2 * np.pi / OMEGA) / 4000)
    assert np.max(np.abs(sig.thickness_pa[0] - ref_t)) < 1e-4 * np.max(np.abs(ref_t))
    assert np.max(np.abs(sig.loading_pa[0] - ref_l)) < 1e-4 * np.max(np.abs(ref_l))
