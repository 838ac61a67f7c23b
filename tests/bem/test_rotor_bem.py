"""Periodic rotor BEM on the coarse preset: mesh, FreeWakeInflow API, Bernoulli vs Kutta-Joukowski."""
import numpy as np
import pytest

from bvi_rotor_sim.bem.free_wake import FreeWakeInflow, sectional_loads
from bvi_rotor_sim.bem.geometry import BladeGeometry
from bvi_rotor_sim.bem.panels import PanelSet
from bvi_rotor_sim.bem.rigid import rigid_kinematics
from bvi_rotor_sim.bem.settings import BemRotor, BemSettings

HOVER = BemRotor(4, 2.0, 0.121, 0.44, 109.12, (0.0, 0.0, 0.0), 1.2055, 341.7)


def _kin(rotor, n, **kw):
    base = dict(collective_rad=np.radians(6.0), twist_rad=np.radians(-8.0), precone_rad=np.radians(2.5),
                thrust_n=3300.0)
    base.update(kw)
    return rigid_kinematics(rotor, n, **base)


def test_blade_mesh_closed_and_outward():
    st = BemSettings.coarse()
    g = BladeGeometry(_kin(HOVER, st.n_azimuth), HOVER, st)
    for s in (0, 17):
        pan = PanelSet(np.concatenate([g.body[s], g.caps[s]]))
        closure = np.abs((pan.normal * pan.area[:, None]).sum(0)).max()
        assert closure < 1e-9  # closed surface: sum of vector areas (m^2) vanishes
        volume = (pan.centroid * pan.normal * pan.area[:, None]).sum() / 3.0  # > 0 iff outward
        chord_area = HOVER.chord_m * (HOVER.radius_m - HOVER.root_cutout_m)
        assert volume == pytest.approx(0.0825 * HOVER.chord_m * chord_area, rel=0.1)  # 12 % thick section


def test_bad_settings_named():
    with pytest.raises(ValueError, match="n_azimuth"):
        BemSettings(n_azimuth=90).validate(4)


@pytest.fixture(scope="module")
def hover_prescribed():
    st = BemSettings.coarse(free_wake=False, max_iterations=12)
    fw = FreeWakeInflow(HOVER, st, psi_rad=2 * np.pi * np.arange(36) / 36,
                        r_m=np.linspace(0.5, 1.95, 12), thrust_n=3300.0)
    kin = _kin(HOVER, 36)  # a different azimuth grid than the BEM's 72 steps
    before = fw.induced_velocity_m_s()
    change = fw.update(kin)
    return fw, kin, before, change


def test_inflow_model_api(hover_prescribed):
    fw, kin, before, change = hover_prescribed
    assert before.shape == (36, 12, 3)
    field = fw.induced_velocity_m_s()
    assert field.shape == (kin.n_azimuth, kin.n_radial, 3)
    assert np.isfinite(change) and change > 0
    assert field[..., 2].mean() < 0  # downwash
    # history decreasing: the prescribed-wake periodic iteration converges
    d = [h["d_mu"] for h in fw.history]
    assert d[-1] < 0.1 * d[1]


def test_surface_pressure_and_kutta_joukowski(hover_prescribed):
    """Hover (steady): Bernoulli strip lift vs rho V Gamma with Gamma the trailing-edge jump.

    Measured on this mesh (6+6 chordwise): agreement within 6 % on the mid-span strips.
    """
    fw, kin, _, _ = hover_prescribed
    sp = fw.surface_pressure(kin)
    st = fw.settings
    assert sp.pressure_pa.shape == (st.n_azimuth, 2 * st.n_chordwise_per_side * st.n_spanwise)
    np.testing.assert_allclose(np.linalg.norm(sp.panel_normal, axis=-1), 1.0, atol=1e-12)
    r, fn, _ = sectional_loads(sp, fw.geometry, HOVER)
    gamma = np.abs(fw.wake.mu).mean(0)
    kj = HOVER.density_kg_m3 * HOVER.omega_rad_s * r * gamma
    mid = slice(2, 6)
    np.testing.assert_allclose(fn.mean(0)[mid], kj[mid], rtol=0.1)


def test_lu_factorisations_reused_for_small_blade_motion():
    """refactor_tolerance_chords (0.01 c): +0.2 deg collective moves the TE 0.0026 c -> LU kept;
    +3 deg moves it 0.04 c -> refactored."""
    st = BemSettings.coarse(n_azimuth=36, max_iterations=1, free_wake=False, bem_sweeps=1)
    fw = FreeWakeInflow(HOVER, st)
    counts = []
    for deg in (6.0, 6.2, 9.0):
        fw.update(_kin(HOVER, 36, collective_rad=np.radians(deg)))
        counts.append(fw.n_factorisations)
    per_update = 36 // HOVER.n_blades
    assert counts == [per_update, per_update, 2 * per_update]


def test_copy_shares_the_factored_solvers_only():
    """deepcopy (every plant case, every re-solve) shares the read-only LU factors; a re-solve of the copy
    leaves the original's systems, wake and inflow as they were, and gives the same field as the original."""
    import copy
    st = BemSettings.coarse(n_azimuth=36, max_iterations=1, free_wake=False)
    fw = FreeWakeInflow(HOVER, st)
    fw.update(_kin(HOVER, 36))
    twin = copy.deepcopy(fw)
    assert all(a["solver"] is b["solver"] for a, b in zip(fw._systems, twin._systems))
    assert all(a is not b and a["centroid"] is not b["centroid"] for a, b in zip(fw._systems, twin._systems))
    centroids, mu, inflow = fw._systems[0]["centroid"].copy(), fw.wake.mu.copy(), fw.induced_velocity_m_s()
    moved = _kin(HOVER, 36, collective_rad=np.radians(6.2))  # within the refactor tolerance: systems reused
    twin.update(moved)
    np.testing.assert_array_equal(fw._systems[0]["centroid"], centroids)
    np.testing.assert_array_equal(fw.wake.mu, mu)
    np.testing.assert_array_equal(fw.induced_velocity_m_s(), inflow)
    assert not np.array_equal(twin.wake.mu, mu)
    fw.update(moved)
    np.testing.assert_array_equal(fw.induced_velocity_m_s(), twin.induced_velocity_m_s())


def test_far_wake_closure_repeats_the_last_spiral_shifted():
    """far_wake_closure_spirals = 2: two copies of the last free spiral, each moved by that spiral's
    displacement over one revolution of age averaged over the azimuth steps, with the periodic ring
    strengths; relaxed markers unchanged. A contracting hover wake: the copies keep the last spiral's radii."""
    from bvi_rotor_sim.bem.wake import PeriodicWake, momentum_inflow_m_s
    st = BemSettings.coarse(far_wake_closure_spirals=2)
    g = BladeGeometry(_kin(HOVER, st.n_azimuth), HOVER, st)
    w = PeriodicWake(g, HOVER, st).prescribe(g, momentum_inflow_m_s(3300.0, HOVER), HOVER.radius_m, HOVER.omega_rad_s)
    w.mu = np.random.default_rng(1).standard_normal(w.mu.shape)
    n, i = st.n_azimuth, 5
    m, gam = w.lattice(i)
    assert m.shape == (3 * n + 1, st.n_spanwise + 1, 3) and gam.shape == (3 * n, st.n_spanwise)
    assert np.array_equal(m[: n + 1], w.markers[i])
    contraction = np.linspace(1.0, 0.8, n + 1)[None, :, None, None]  # radius 0.8 of the TE's after one revolution
    w.markers[..., :2] *= contraction
    m, gam = w.lattice(i)
    r = np.hypot(m[..., 0], m[..., 1])
    assert np.allclose(r[2 * n + 1:], r[1:n + 1]) and np.allclose(r[n + 1:2 * n + 1], r[1:n + 1])
    shift = (w.markers[:, n] - w.markers[:, 0]).mean(0)
    assert shift[:, 2].max() < -0.1 and np.abs(shift[:, :2]).max() < 1e-9  # descent only
    assert np.allclose(m[n + 1:2 * n + 1], w.markers[i, 1:] + shift)
    assert np.allclose(m[2 * n + 1:], w.markers[i, 1:] + 2 * shift)
    assert np.array_equal(gam[n:2 * n], gam[:n]) and np.array_equal(gam[:n], w.ring_gamma(i))
    m1, g1 = w.lattice(i, first_ring=1)
    assert np.array_equal(m1, m[1:]) and np.array_equal(g1, gam[1:])
    assert w.markers.shape[1] == n + 1  # the closure is never relaxed


def test_blade_core_applies_from_its_age_on(hover_prescribed):
    """blade_core_min_age_deg = 45: the blade's own young trailed legs keep the physical core. The
    prescribed hover wake is > 0.1 m below the disc from 45 deg of age on, farther than the 0.5 c core:
    the split field equals the physical-core field, while a 0.5 c core on every age weakens the tip
    strips' downwash (their control points lie ~1 cm from the tip leg)."""
    import copy
    fw = hover_prescribed[0]

    def strip_inflow(**kw):
        twin = copy.deepcopy(fw)
        twin.settings = twin.settings.with_(**kw)
        return twin.lifting_line_loads()["inflow_m_s"][..., 2].mean(0)

    physical = strip_inflow()
    split = strip_inflow(blade_core_chords=0.5, blade_core_min_age_deg=45.0)
    wide = strip_inflow(blade_core_chords=0.5)
    assert np.allclose(split, physical, rtol=0.01, atol=0.01 * np.abs(physical).max())
    assert abs(wide[-1]) < 0.8 * abs(physical[-1])


def test_wake_tolerance_region_counts_only_the_markers_over_the_disc():
    """relax's third RMS is over the first revolution's markers within the given horizontal radius: with the
    velocities zero and no free stream F(X) puts every marker back on the trailing edge, so markers displaced
    outside that radius change the whole first revolution's RMS and leave the region's at 0; displaced inside it,
    the region's RMS is theirs over the region's markers (exact values)."""
    from types import SimpleNamespace
    from bvi_rotor_sim.bem.wake import PeriodicWake
    st = BemSettings.coarse(n_spirals=2)
    rotor = BemRotor(4, 2.0, 0.121, 0.44, 109.12, (0.0, 0.0, 0.0), 1.2055, 341.7)
    g = BladeGeometry(_kin(rotor, st.n_azimuth), rotor, st)
    w = PeriodicWake(g, rotor, st)
    te = np.zeros_like(g.te_m)
    te[..., 0] = 1.0  # every trailing-edge node 1 m from the shaft
    flat = SimpleNamespace(te_m=te)
    young = st.n_azimuth + 1
    zero = np.zeros_like(w.markers)
    for x_moved, outside in ((3.0, True), (1.5, False)):
        w.markers = np.broadcast_to(te[:, None], w.markers.shape).copy()
        w.markers[:, 10:20, :, 0] = x_moved  # 10 of the first revolution's ages moved along x
        d_young, d_old, d_region = w.relax(flat, zero, 1.0, region_radius_m=2.0)
        share = 10 / young
        assert d_young == pytest.approx(abs(x_moved - 1.0) * np.sqrt(share), rel=1e-12)
        assert d_old == 0.0
        if outside:
            assert d_region == 0.0
        else:
            assert d_region == pytest.approx(d_young, rel=1e-12)  # every marker of the first revolution inside
        assert np.allclose(w.markers, np.broadcast_to(te[:, None], w.markers.shape))  # omega 1: F(X) taken
    w.markers = np.broadcast_to(te[:, None], w.markers.shape).copy()
    w.markers[:, 10:20, :, 0] = 3.0
    d_young, _, d_region = w.relax(flat, zero, 0.5)  # region None: the whole first revolution
    assert d_region == d_young > 0


def test_wake_tolerance_region_setting():
    """'disc': the tip circle and one chord beyond it; 'first_revolution': everywhere (None); others named."""
    st = BemSettings.coarse()
    fw = FreeWakeInflow(HOVER, st)
    assert fw._core_region_m() == pytest.approx(HOVER.radius_m + HOVER.chord_m)
    assert FreeWakeInflow(HOVER, st.with_(wake_tolerance_core_region="first_revolution"))._core_region_m() is None
    with pytest.raises(ValueError, match="wake_tolerance_core_region"):
        st.with_(wake_tolerance_core_region="everywhere").validate(4)


def test_factor_precision_float32_against_float64():
    """factor_precision float32 (the default) stores the blade systems at half the memory; the hover potentials,
    TE jumps and inflow agree with float64 to ~cond(A) * 6e-8, not bit for bit (the float32 factors are used)."""
    kin = _kin(HOVER, 36)
    out = {}
    for prec in ("float64", "float32"):
        fw = FreeWakeInflow(HOVER, BemSettings.coarse(n_azimuth=36, max_iterations=1, free_wake=False,
                                                      factor_precision=prec))
        fw.update(kin)
        lu, piv = fw._systems[0]["solver"].lu
        assert lu.dtype == fw._systems[0]["solver"].b.dtype == np.dtype(prec)
        out[prec] = fw.phi.copy(), fw.wake.mu.copy(), fw.induced_velocity_m_s()
    assert BemSettings().factor_precision == "float32"
    for a, b in zip(out["float32"], out["float64"]):
        err = np.linalg.norm(a - b) / np.linalg.norm(b)
        assert 1e-9 < err < 1e-4, err
    with pytest.raises(ValueError, match="factor_precision"):
        BemSettings(factor_precision="float16").validate(4)
