"""Canonical 2D parallel blade-vortex interaction: the project's gust path (lift-weighted chord average of
the vortex downwash -> Wagner lag -> section_loads) against an independent unsteady thin-airfoil reference.

Problem: a flat plate of chord c at zero incidence moves at U through still air; a vortex of strength
Gamma / (U c) = +0.4 (counter-clockwise positive with x downstream, y up: an upwash ahead of the vortex on
the chord line, as in advancing-side BVI; lift first up, then down) with a Rankine core of 0.1 c passes
0.25 c below the chord line, frozen (convected with the free stream at constant height, the linear
assumption). Time axis: the vortex position relative to the mid-chord in chords travelled.
Reference: tests/rotor/bvi2d_reference.py (Katz & Plotkin discrete-vortex method, checked against Sears
superposition). Measured on the default resolutions of this file.
"""
import functools

import numpy as np
import pytest

from bvi_rotor_sim.airfoil import Airfoil
from bvi_rotor_sim.bem.biot_savart import induced_velocity_textbook
from bvi_rotor_sim.case import load_case
from bvi_rotor_sim.sectional_aero import indicial_circulatory_downwash, lift_weighted_chord_points, \
    section_loads
from tests.rotor.bvi2d_reference import parallel_bvi_reference, pulse_metrics, sears_parallel_bvi_cl, \
    vortex_velocity_2d

GAMMA_NORM, MISS_CHORDS, CORE_CHORDS = 0.4, -0.25, 0.1
FLAT = Airfoil("flat plate", 2.0 * np.pi, 0.0, 0.0, 0.0)
CASE = load_case()
CHORD_M, SOUND_M_S, RHO = CASE.rotor.chord_m, CASE.air.speed_of_sound_m_s, CASE.air.density_kg_m3
SECTION_MACH = 0.87 * CASE.tip_mach  # HART II default: 0.87 * 0.6387 = 0.5557
LOW_MACH = 0.05
WINDOW = 3.0  # |travel| <= WINDOW chords: where the curves are compared


@functools.lru_cache(maxsize=None)
def reference(n_elements=40, gamma_norm=GAMMA_NORM):
    h = parallel_bvi_reference(gamma_norm=gamma_norm, miss_chords=MISS_CHORDS, core_chords=CORE_CHORDS,
                               n_elements=n_elements)
    return h.travel_chords, h.cl


def vortex_upwash_m_s(x_rel_vortex_m, gamma_m2_s):
    """Upwash (y) on the chord line at x_rel_vortex_m (x minus the vortex's x) of the project's Rankine
    vortex segment along the span (z) from -1000 c to +1000 c (a 2D vortex, counter-clockwise positive)."""
    x = np.asarray(x_rel_vortex_m, float)
    targets = np.zeros((x.size, 3))
    targets[:, 0] = x.ravel()
    y_v = MISS_CHORDS * CHORD_M
    seg_a = np.array([[0.0, y_v, -1000.0 * CHORD_M]])
    seg_b = np.array([[0.0, y_v, 1000.0 * CHORD_M]])
    vel = induced_velocity_textbook(targets, seg_a, seg_b, np.array([gamma_m2_s]), CORE_CHORDS * CHORD_M)
    return vel[:, 1].reshape(x.shape)


@functools.lru_cache(maxsize=None)
def project_cl(mach, n_points=4, model="indicial", gamma_norm=GAMMA_NORM, dt_chords=0.02, half_window=50.0):
    """(travel, Cl) of the project's sectional path at section Mach `mach` (U = mach * a), the vortex from
    -half_window to +half_window chords about the mid-chord (the indicial window is periodic; the vortex's
    1/x tails there are ~0.003 U). model 'indicial': lift-weighted chord mean of n_points -> Wagner ->
    section_loads with vn_dot = 0; 'point_qs' (the old model): the 1/4-chord downwash, C(k) = 1, apparent
    mass on its time derivative; 'point_qs_no_am': the same with vn_dot = 0. Measured: a window of +-100 c
    or dt halved change the pulse measures by <= 0.01 c and <= 1e-4 in Cl; Cl at the window ends 0.0006
    and 0.009."""
    speed = mach * SOUND_M_S
    travel = np.arange(-half_window, half_window, dt_chords)
    if model == "indicial":
        x_c, weight = lift_weighted_chord_points(n_points)
    else:
        x_c, weight = np.array([0.25]), np.array([1.0])
    x_rel = (x_c[None, :] - 0.5 - travel[:, None]) * CHORD_M
    w = (vortex_upwash_m_s(x_rel, gamma_norm * speed * CHORD_M) @ weight)[:, None]  # (N, 1) upwash
    u_t = np.full_like(w, speed)
    dt_s = dt_chords * CHORD_M / speed
    zero = np.zeros_like(w)
    if model == "indicial":
        v_n, vn_dot = indicial_circulatory_downwash(w, u_t, dt_s, CHORD_M, u_t / SOUND_M_S), zero
    else:
        v_n, vn_dot = w, (np.gradient(w[:, 0], dt_s)[:, None] if model == "point_qs" else zero)
    loads = section_loads(u_t, v_n, vn_dot, zero, zero, chord_m=CHORD_M, ea_chord=0.25, airfoil=FLAT,
                          density_kg_m3=RHO, speed_of_sound_m_s=SOUND_M_S)
    return travel, loads.lift_n_m[:, 0] / (0.5 * RHO * speed * speed * CHORD_M)


def rms_difference_to_reference(travel, cl):
    x_ref, cl_ref = reference()
    inside = np.abs(travel) <= WINDOW
    return float(np.sqrt(np.mean((cl[inside] - np.interp(travel[inside], x_ref, cl_ref)) ** 2)))


def test_reference_converges():
    """The reference with 20 and 40 chordwise elements (time step U dt = one element, halved): peak Cl
    0.4225 and 0.4225 (difference 0.01 %), peak-to-peak 0.5859 and 0.5800 (1.0 %), both within 2 %."""
    m20, m40 = pulse_metrics(*reference(20)), pulse_metrics(*reference(40))
    assert m40["max"] == pytest.approx(m20["max"], rel=0.02)
    assert m40["pp"] == pytest.approx(m20["pp"], rel=0.02)


def test_reference_matches_sears_superposition():
    """The discrete-vortex reference (40 elements) against Sears superposition of the same linear
    problem: within 0.02 in Cl over |travel| <= 3 chords (3.5 % of the peak-to-peak; measured max
    difference 0.006, at the trailing-edge passage), peak-to-peak 0.5800 vs 0.5742 (1.0 %, bound 3 %),
    maximum 0.4225 vs 0.4221 at the same travel -0.65 c."""
    x_ref, cl_ref = reference()
    x = np.linspace(-WINDOW, WINDOW, 241)
    sears = sears_parallel_bvi_cl(x, gamma_norm=GAMMA_NORM, miss_chords=MISS_CHORDS)
    assert np.max(np.abs(np.interp(x, x_ref, cl_ref) - sears)) < 0.02
    m_ref, m_sears = pulse_metrics(x_ref, cl_ref), pulse_metrics(x, sears)
    assert m_ref["pp"] == pytest.approx(m_sears["pp"], rel=0.03)
    assert m_ref["x_max"] == pytest.approx(m_sears["x_max"], abs=0.05)


def test_project_vortex_is_the_2d_vortex():
    """The project's Rankine segment of +-1000 c equals the 2D vortex formula of the reference on the chord
    line within 2e-6 relative (finite-length error (r / 1000 c)^2 / 2 ~ 5e-7; measured 7.6e-7), sign
    included: counter-clockwise positive gives an upwash downstream of the vortex."""
    x = np.linspace(-3.0, 3.0, 61) * CHORD_M
    gamma = 0.4 * 17.0 * CHORD_M
    got = vortex_upwash_m_s(x, gamma)
    _, want = vortex_velocity_2d(x, 0.0, 0.0, MISS_CHORDS * CHORD_M, gamma, CORE_CHORDS * CHORD_M)
    assert np.max(np.abs(got - want)) < 2e-6 * np.max(np.abs(want))
    assert np.all(got[x > 0] > 0.0)


def test_vortex_sign_mirrors_the_pulse():
    """Gamma / (U c) = +0.4 gives the lift maximum before the minimum (reference: at -0.65 and +0.58 c);
    -0.4 gives the mirror pulse -Cl, to 1e-12 relative to the peak-to-peak, in the reference and in the
    project's path (n = 4, M = 0.05; linear in Gamma)."""
    for cl_of in (lambda g: reference(40, g), lambda g: project_cl(LOW_MACH, 4, gamma_norm=g)):
        x, up = cl_of(GAMMA_NORM)
        _, down = cl_of(-GAMMA_NORM)
        m = pulse_metrics(x, up)
        assert m["x_max"] < m["x_min"]
        assert np.max(np.abs(up + down)) < 1e-12 * m["pp"]


@pytest.mark.parametrize("n_points", [4, 16])
def test_project_pulse_matches_reference_incompressible(n_points):
    """At M = 0.05 the project's pulse against the reference (40 elements: max 0.4225 at -0.65 c, min
    -0.1575 at +0.575 c, peak-to-peak 0.5800, max -> min 1.225 c, main-lobe FWHM 1.115 c):
    peak-to-peak within 20 % (measured n = 4: 0.6424, ratio 1.108; n = 16: 0.6403, 1.104); the travel from
    maximum to minimum within 25 % (n = 4: 1.02 c, ratio 0.83; n = 16: 0.96 c, 0.78); the main lobe's full
    width at half maximum in 0.55-2.2 c and within a factor 2 of the reference's (n = 4: 1.616 c, n = 16:
    1.641 c; ratio 1.45 / 1.47).
    Width range: the reference's width halved / doubled; the width is set by the miss distance (a point
    sample gives 2 sqrt(3) h = 0.87 c) widened by the chord average and the lag, and a factor 2 separates a
    one-chord pulse from a point-like or a doubly smeared one. The FWHM of the main lobe (half its height
    above the undisturbed level) is used, not the width at half the peak-to-peak: the pulse is not
    antisymmetric (reference max / |min| = 2.7), the midway level sits on the 1/x tail of the project's
    more antisymmetric pulse, and that width is 2.10 c (reference) vs 7.5 c (project), a tail measure.
    Conditioning: the reference minimum is flat (Sears: Cl within 1 % of its minimum from +0.49 to +0.86 c),
    so max -> min moves with the resolution (20 / 40 / 80 elements: 1.20 / 1.225 / 1.25 c; Sears limit
    1.31 c, against which n = 4 / 16 give 0.78 / 0.73). The maximum is well defined: the project's is
    0.35 c (n = 4) / 0.41 c (n = 16) later than the reference's; the gust path has no non-circulatory lift
    (Sears' i J1 term), so its pulse is more antisymmetric (max 0.368, min -0.274)."""
    m_ref = pulse_metrics(*reference())
    m = pulse_metrics(*project_cl(LOW_MACH, n_points))
    assert m["pp"] == pytest.approx(m_ref["pp"], rel=0.20)
    assert m["max_to_min"] == pytest.approx(m_ref["max_to_min"], rel=0.25)
    assert 0.5 * m_ref["fwhm"] <= m["fwhm"] <= 2.0 * m_ref["fwhm"]
    assert 0.55 <= m["fwhm"] <= 2.2


@pytest.mark.parametrize("n_points", [4, 16])
def test_old_point_model_is_further_from_reference(n_points):
    """The quasi-steady 1/4-chord point sample without lag (the old model: C(k) = 1, apparent mass on the
    downwash rate as the 'quasi_steady' gust model has it) differs from the reference by more than the
    new path, in the rms Cl difference over |travel| <= 3 c and in the peak-to-peak error. Measured at
    M = 0.05: rms 0.369 (old), 0.238 (old without apparent mass) vs 0.144 (n = 4) / 0.144 (n = 16);
    peak-to-peak 2.654 (old, ratio 4.58), 1.602 (old without apparent mass, 2.76) vs 0.642 / 0.640
    (1.11 / 1.10); the old model's maximum to minimum is 0.40 c (reference 1.225 c)."""
    pp_ref = pulse_metrics(*reference())["pp"]
    new = project_cl(LOW_MACH, n_points)
    rms_new, pp_new = rms_difference_to_reference(*new), pulse_metrics(*new)["pp"]
    for model in ("point_qs", "point_qs_no_am"):
        old = project_cl(LOW_MACH, 1, model=model)
        assert rms_difference_to_reference(*old) > rms_new
        assert abs(pulse_metrics(*old)["pp"] / pp_ref - 1.0) > abs(pp_new / pp_ref - 1.0)


@pytest.mark.parametrize("n_points", [4, 16])
def test_project_pulse_at_default_mach_vs_prandtl_glauert(n_points):
    """At the default section Mach number M = 0.87 * tip Mach = 0.5557 (HART II, beta = 0.8314) the
    project's peak-to-peak against the incompressible reference times 1/beta (0.5800 / 0.8314 = 0.6976)
    within 25 % (measured n = 4: 0.7506, ratio 1.076; n = 16: 0.7472, 1.071).
    The comparator is an approximation: 1/beta is linear compressible theory's scaling at low reduced
    frequency, while this pulse has k ~ c / (2 h) ~ 2, where the compressible indicial response (reduced
    time stretched by beta^2, non-circulatory transients lasting a few chord transit times of sound) and
    the finite speed of sound across the chord change the response by an amount of the order of the 1/beta
    correction itself (20 %); hence the 25 % band. That band alone would accept a missing 1/beta (ratio
    1.076 * 0.831 = 0.89), so the project's own compressible / incompressible peak-to-peak is also checked
    against beta(0.05) / beta(0.5557) = 1.2013 within 10 % (measured 1.168 / 1.167, ratio 0.972 / 0.971:
    the beta^2 time stretch lags the pulse a little more; with 1/beta missing that ratio would be 0.81,
    with 1/beta applied twice 1.17)."""
    pp_ref = pulse_metrics(*reference())["pp"]
    beta = np.sqrt(1.0 - SECTION_MACH ** 2)
    pp = pulse_metrics(*project_cl(SECTION_MACH, n_points))["pp"]
    assert SECTION_MACH == pytest.approx(0.5557, abs=1e-3)
    assert pp == pytest.approx(pp_ref / beta, rel=0.25)
    pp_low = pulse_metrics(*project_cl(LOW_MACH, n_points))["pp"]
    assert pp / pp_low == pytest.approx(np.sqrt(1.0 - LOW_MACH ** 2) / beta, rel=0.10)
