"""Vortex-core models of the wake at blade points: the Vatistas n = 2 profile, per-segment cores grown with
wake age (Bhagwat & Leishman), and the tip-vortex roll-up of the trailed wake (wake.roll_up)."""
import numpy as np
import pytest

from bvi_rotor_sim.bem.biot_savart import SegmentSet, induced_velocity_textbook, lattice_segments
from bvi_rotor_sim.bem.lattice_tree import LatticeTree
from bvi_rotor_sim.bem.wake import roll_up

LONG = (np.array([[0.0, -1e4, 0.0]]), np.array([[0.0, 1e4, 0.0]]))


@pytest.mark.parametrize("h_over_a", [0.25, 0.5, 1.0, 2.0, 5.0])
def test_vatistas_profile_of_a_straight_vortex(h_over_a):
    """Swirl of a long straight vortex of unit circulation: Gamma / (2 pi) h / sqrt(h^4 + a^4) (n = 2),
    peak Gamma / (2 pi a sqrt 2) at h = a; the Rankine core gives Gamma / (2 pi) h / a^2 inside, 1 / h out."""
    a = 0.1
    h = h_over_a * a
    p = np.array([[h, 0.0, 0.0]])
    vat = np.linalg.norm(induced_velocity_textbook(p, *LONG, np.array([1.0]), a, True)) * 2 * np.pi
    ran = np.linalg.norm(induced_velocity_textbook(p, *LONG, np.array([1.0]), a, False)) * 2 * np.pi
    # 1e-7: the segment's finite length (+-1e4) and round-off in r0 . (r1/|r1| - r2/|r2|) (measured 1.3e-9)
    assert vat == pytest.approx(h / np.sqrt(h ** 4 + a ** 4), rel=1e-7)
    assert ran == pytest.approx(h / a ** 2 if h < a else 1 / h, rel=1e-7)


def test_fast_kernel_vatistas_equals_textbook():
    """The float32 kernel's Vatistas branch (negative core2l2) against the float64 textbook sum."""
    rng = np.random.default_rng(1)
    a = rng.normal(size=(300, 3))
    b = a + 0.3 * rng.normal(size=(300, 3))
    g = rng.normal(size=300)
    t = rng.normal(size=(80, 3))
    ref = induced_velocity_textbook(t, a, b, g, 0.2, True)
    got = SegmentSet(a, b, g, 0.2, vatistas=True).velocity(t)
    assert np.abs(got - ref).max() <= 1e-5 * np.abs(ref).max()
    rankine = induced_velocity_textbook(t, a, b, g, 0.2, False)
    assert np.abs(rankine - ref).max() > 1e-2 * np.abs(ref).max()  # the two cores differ where targets are close


def test_core_by_age_per_segment_equals_textbook_by_row():
    """LatticeTree with core_of_age: each lattice row's segments carry the core of their age (spanwise
    rows at their row, trailed legs at mid-ring, + age0), equal to the direct sum row by row."""
    j, s = np.meshgrid(np.arange(7), np.arange(4), indexing="ij")
    m = np.stack([0.3 * s, 0.4 * j, 0.02 * j * s], -1).astype(float)
    g = 1.0 + 0.2 * np.arange(24).reshape(6, 4)[:, :3]
    tgt = np.array([[0.45, 1.1, 0.05], [0.2, 0.3, -0.04], [0.7, 2.0, 0.1]])

    def core(age):
        return 0.05 + 0.01 * age

    got = LatticeTree([(m, g)], 0.05, far_ratio=0.0, core_of_age=core, age0=3, vatistas=True).velocity(tgt)
    a, b, gg = lattice_segments(m, g)
    nr = m.shape[0] * (m.shape[1] - 1)  # spanwise row segments first, then the trailed columns
    age = np.concatenate([np.repeat(np.arange(m.shape[0]), m.shape[1] - 1),
                          np.repeat(np.arange(m.shape[0] - 1) + 0.5, m.shape[1])]) + 3
    assert age.size == a.shape[0] and nr < a.shape[0]
    ref = sum(induced_velocity_textbook(tgt, a[k:k + 1], b[k:k + 1], gg[k:k + 1], core(age[k]), True)
              for k in range(a.shape[0]))
    assert np.abs(got - ref).max() <= 1e-5 * np.abs(ref).max()
    flat = LatticeTree([(m, g)], 0.05, far_ratio=0.0, vatistas=False).velocity(tgt)
    assert np.abs(flat - ref).max() > 1e-3 * np.abs(ref).max()


def test_core_growth_bhagwat_leishman():
    """r_c = sqrt(r0^2 + 4 alpha delta nu zeta / Omega), alpha = 1.25643, delta = 1 + 6.5e-5 Gamma_v / nu:
    at zeta = 0 the initial core, growing as sqrt(age); HART II numbers (Gamma_v 5 m^2/s, Omega 109 rad/s)."""
    from types import SimpleNamespace

    from bvi_rotor_sim.bem.free_wake import FreeWakeInflow
    from bvi_rotor_sim.bem.settings import BemRotor, BemSettings

    rotor = BemRotor(4, 2.0, 0.121, 0.44, 109.0, (30.0, 0.0, 0.0), 1.2)
    fw = FreeWakeInflow(rotor, BemSettings.coarse(core_growth=True, core_model="vatistas"))
    fw.wake = SimpleNamespace(mu=np.full((72, 8), 5.0))
    ages = np.array([0.0, 18.0, 72.0])  # steps of 5 deg: 0, 90, 360 deg
    got = fw.core_at_age_m(ages)
    nu = 1.5e-5
    delta = 1 + 6.5e-5 * 5.0 / nu
    zeta = np.deg2rad([0.0, 90.0, 360.0])
    assert got == pytest.approx(np.sqrt(fw.core_m ** 2 + 4 * 1.25643 * delta * nu * zeta / 109.0), rel=1e-12)
    assert got[0] == pytest.approx(0.1 * 0.121)
    assert 0.0125 < got[2] < 0.02  # about 0.13 c after one revolution: the order HART II PIV shows


def test_roll_up_keeps_circulation_and_moves_outboard_legs_to_their_centroid():
    """Rows from from_row: nodes outboard of the peak strip at the trailed-circulation centroid; the summed
    trailed circulation there equals the peak strip's; inboard nodes and earlier rows unchanged."""
    ns = 6
    r = np.linspace(0.5, 2.0, ns + 1)
    m = np.zeros((5, ns + 1, 3))
    m[..., 1] = r
    m[..., 0] = np.arange(5)[:, None] * 0.1
    g = np.tile(np.array([0.2, 0.5, 0.9, 1.0, 0.7, 0.3]), (4, 1))
    out = roll_up(m, g, 2)
    np.testing.assert_array_equal(out[:2], m[:2])
    legs = np.array([0.7 - 1.0, 0.3 - 0.7, 0.0 - 0.3]) * -1  # nodes 4, 5, 6 (outboard of strip 3)
    cen = (legs * r[4:]).sum() / legs.sum()
    assert legs.sum() == pytest.approx(1.0)
    np.testing.assert_allclose(out[2:, 4:, 1], cen)
    np.testing.assert_array_equal(out[2:, :4], m[2:, :4])
    assert r[4] < cen < r[6]
    # the rolled-up lattice keeps the far field: the same dipole, so a far target sees the same velocity
    far = np.array([[30.0, 40.0, 50.0]])
    v0 = induced_velocity_textbook(far, *lattice_segments(m, g), 1e-3)
    v1 = induced_velocity_textbook(far, *lattice_segments(out, g), 1e-3)
    assert np.linalg.norm(v1 - v0) < 0.2 * np.linalg.norm(v0)
    assert np.linalg.norm(v1 - v0) > 1e-6 * np.linalg.norm(v0)


def test_roll_up_takes_one_boundary_for_every_row():
    """The peak strip is the one of largest mean |gamma| over the rows, for every row: a row whose own peak
    lies inboard of it still rolls up outboard of the common boundary only."""
    ns = 6
    r = np.linspace(0.5, 2.0, ns + 1)
    m = np.zeros((4, ns + 1, 3))
    m[..., 1] = r
    g = np.array([[0.2, 0.5, 1.0, 0.95, 0.7, 0.3],   # own peak at strip 2
                  [0.2, 0.5, 0.9, 1.0, 0.7, 0.3],    # own peak at strip 3
                  [0.2, 0.5, 0.9, 1.1, 0.7, 0.3]])   # mean peak: strip 3
    out = roll_up(m, g, 1)
    np.testing.assert_array_equal(out[1:, :4], m[1:, :4])  # nodes 0-3 (inboard of and at the boundary) stay
    for row in (1, 2, 3):
        legs = -np.diff(np.append(g[min(row, 2), 3:], 0.0))  # trailed at nodes 4, 5, 6
        np.testing.assert_allclose(out[row, 4:, 1], (legs * r[4:]).sum() / legs.sum())


def test_roll_up_boundary_is_kept_until_another_strip_exceeds_it_by_the_hysteresis():
    """FreeWakeInflow.rollup_strip: one boundary for every step and iteration; where the loading is flat it
    stays put (the per-call argmax moved between strips and the default case did not converge), and it moves
    once another strip's mean bound circulation exceeds it by ROLLUP_HYSTERESIS."""
    from types import SimpleNamespace
    from bvi_rotor_sim.bem.free_wake import ROLLUP_HYSTERESIS, FreeWakeInflow
    fw = FreeWakeInflow.__new__(FreeWakeInflow)
    fw._rollup_strip = None
    mu = np.tile([0.3, 0.9, 1.0, 0.99, 0.5], (8, 1))
    fw.wake = SimpleNamespace(mu=mu)
    assert fw.rollup_strip() == 2
    mu[:, 3] = 0.99 * ROLLUP_HYSTERESIS  # strip 3 now the largest, by less than the hysteresis
    assert fw.rollup_strip() == 2
    mu[:, 3] = 1.01 * ROLLUP_HYSTERESIS
    assert fw.rollup_strip() == 3
    ns = 5
    m = np.zeros((3, ns + 1, 3))
    m[..., 1] = np.linspace(0.5, 2.0, ns + 1)
    out = roll_up(m, np.abs(mu[:2]), 1, peak=1)  # a given boundary, not the argmax (3)
    np.testing.assert_array_equal(out[1:, :2], m[1:, :2])
    assert np.ptp(out[1:, 2:, 1]) == 0.0  # nodes 2-5 at one centroid


@pytest.mark.parametrize("rollup_age_deg", [30.0, -1.0])
def test_rolled_up_markers_convect_with_their_centroid(rollup_age_deg):
    """From the roll-up age on, the markers outboard of the peak strip all get the velocity at their
    circulation centroid (the vortex the blades meet is where the wake's own convection puts it); without
    roll-up each marker has its own velocity."""
    from bvi_rotor_sim.bem.free_wake import FreeWakeInflow
    from bvi_rotor_sim.bem.rigid import rigid_kinematics
    from bvi_rotor_sim.bem.settings import BemRotor, BemSettings

    rotor = BemRotor(4, 2.0, 0.121, 0.44, 109.0, (30.0, 0.0, -2.0), 1.2)
    st = BemSettings.coarse(n_azimuth=24, max_iterations=1, rollup_age_deg=rollup_age_deg)
    fw = FreeWakeInflow(rotor, st)
    fw.update(rigid_kinematics(rotor, 24, n_radial=20, collective_rad=np.radians(8.0), twist_rad=np.radians(-8.0),
                               thrust_n=3300.0))
    u = fw._wake_velocities()
    ring = 2  # 30 deg at 15 deg steps
    peak = fw.rollup_strip()  # the boundary in force (the largest mean bound circulation, kept: below)
    outboard = u[:, ring:, peak + 1:]
    spread = np.abs(outboard - outboard[:, :, :1]).max()
    scale = np.abs(u).max()
    if rollup_age_deg >= 0:
        assert peak + 1 < u.shape[2] - 1  # at least two nodes roll up
        assert spread <= 5e-3 * scale  # the tree code's error (0.5 % RMS, bench_bem): the targets coincide
        assert np.abs(u[:, ring:, :peak + 1] - u[:, ring:, peak + 1:peak + 2]).max() > 1e-3 * scale
    else:
        assert spread > 5e-2 * scale
