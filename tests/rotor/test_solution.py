"""Trimmed periodic rotor solutions (coarse case): residuals, outputs, actuation, verification."""
import numpy as np
import pytest
from scipy.optimize import brentq

from bvi_rotor_sim.aeroelastic import AeroelasticBlade
from bvi_rotor_sim.case import COARSE_CASE, load_case
from bvi_rotor_sim.inflow import InflowModel
from bvi_rotor_sim.solver import RotorSolution, solve_rotor
from bvi_rotor_sim.structure import torsion_shapes
from bvi_rotor_sim.torsion_only import torsion_operator

BLADE_STATE = "src/bvi_msgs/msg/BladeState.msg"


@pytest.fixture(scope="module")
def case():
    return load_case(COARSE_CASE)


@pytest.fixture(scope="module")
def solutions(case):
    return {m: solve_rotor(case, m) for m in ("full", "torsion_only")}


class FrozenInflow(InflowModel):
    """A fixed induced field (isolates the blade equations from the inflow update)."""

    def __init__(self, field):
        self.field = np.array(field)

    def update(self, kinematics):
        return 0.0

    def induced_velocity_m_s(self):
        return self.field


@pytest.mark.parametrize("model", ["full", "torsion_only"])
def test_trimmed_periodic_solution_residuals(solutions, case, model):
    s = solutions[model]
    assert s.converged and s.model == model
    assert s.residual < 1e-6  # relative harmonic-balance residual of the periodic response
    assert abs(s.trim_residual_n) < 0.005 * case.trim.thrust_n
    assert np.all(np.abs(s.trim_residual[1:]) < 1.0)
    assert s.hub_loads[:, 2].mean() == pytest.approx(case.trim.thrust_n, rel=0.005)
    assert s.inflow_history[-1] < case.solver.inflow_tolerance


def test_solution_has_every_blade_state_field(solutions, case):
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    names = [ln.split()[1] for ln in (root / BLADE_STATE).read_text().splitlines()
             if ln.strip() and not ln.startswith("#") and not ln.startswith("std_msgs")]
    s = solutions["full"]
    # the rotor node's state: commands dropped, actuation in force and why, its surface message, the response
    # model of the fields and its error
    node_fields = {"rejected_commands", "torque_nm", "actuation", "surface_revolution", "response_model",
                   "reduced_model_error"}
    assert node_fields <= set(names)
    for name in set(names) - node_fields:
        assert hasattr(s, name), name
    n, nr = case.discretisation.n_azimuth, case.discretisation.n_radial
    for name in ("cn_m2", "torsion_rad", "flap_m", "lag_m"):
        assert getattr(s, name).shape == (n, nr)
    assert s.torsion_modal.shape == (n, case.structure.n_torsion_modes)
    assert s.hub_loads.shape == (n, 6) and s.hub_loads_nbrev_amplitude.shape == (6,)
    assert np.all(solutions["torsion_only"].flap_m == 0) and np.all(solutions["torsion_only"].lag_m == 0)


def test_kinematics_complete_and_consistent(solutions, case):
    k = solutions["full"].kinematics
    n, nr = case.discretisation.n_azimuth, case.discretisation.n_radial
    for name in ("section_position_m", "chord_dir", "normal_dir", "section_velocity_m_s"):
        assert getattr(k, name).shape == (n, nr, 3)
    assert np.allclose(np.linalg.norm(k.chord_dir, axis=-1), 1) and np.allclose(np.linalg.norm(k.normal_dir, axis=-1), 1)
    assert np.allclose((k.chord_dir * k.normal_dir).sum(-1), 0, atol=1e-12)
    # blade 1 at psi = 0 points aft (+x); at 90 deg starboard (+y), moving forward (-x): counter-clockwise
    assert k.section_position_m[0, -1, 0] > 1.9 and abs(k.section_position_m[0, -1, 1]) < 0.05
    j = n // 4
    assert k.section_position_m[j, -1, 1] > 1.9 and k.section_velocity_m_s[j, -1, 0] < -0.9 * case.tip_speed_m_s
    assert np.all(k.circulation_m2_s.mean(0) > 0) and k.thrust_n == pytest.approx(solutions["full"].thrust_n)
    assert np.all(k.normal_dir[..., 2] > 0.9)


@pytest.mark.parametrize("model", ["full", "torsion_only"])
def test_zero_torque_is_bit_for_bit_no_actuation(solutions, case, model):
    s0 = solutions[model]
    s1 = solve_rotor(case, model, torque_nm=np.zeros((2, case.discretisation.n_azimuth)))
    for name in ("cn_m2", "torsion_rad", "flap_m", "lag_m", "torsion_modal", "hub_loads", "trim_controls_rad"):
        assert np.array_equal(getattr(s0, name), getattr(s1, name)), name
    assert s0.thrust_n == s1.thrust_n and s0.residual == s1.residual


def _hill_response(op, moment, n_harm):
    """Independent harmonic balance of Eq. (2) in Fourier coefficients (Hill's method)."""
    n_t, n = op.forcing.shape
    om = op.omega_rad_s

    def coef(a):
        return np.fft.fft(a, axis=0) / n_t  # coefficient of exp(i k psi)

    cm, cc, ck, cf = coef(op.mass), coef(op.damping), coef(op.stiffness), coef(moment)
    ks = np.arange(-n_harm, n_harm + 1)
    big = np.zeros((ks.size * n, ks.size * n), complex)
    for a, k in enumerate(ks):
        for b, l in enumerate(ks):
            d = (k - l) % n_t
            big[a * n:(a + 1) * n, b * n:(b + 1) * n] = ck[d] + 1j * l * om * cc[d] - (l * om) ** 2 * cm[d]
    rhs = np.concatenate([cf[k % n_t] for k in ks])
    x = np.linalg.solve(big, rhs).reshape(ks.size, n)
    psi = op.psi_rad
    return (np.exp(1j * np.outer(psi, ks)) @ x).real


def test_torsion_only_harmonic_torque_matches_harmonic_balance_of_eq2(solutions, case):
    base = solutions["torsion_only"]
    fixed = case.replace(trim={"enabled": False, "initial_controls_deg": tuple(np.rad2deg(base.trim_controls_rad))})
    frozen = base.state["induced_velocity_m_s"]
    psi = base.azimuth_rad
    torque = np.stack([8.0 * np.cos(5 * psi) + 3.0 * np.sin(4 * psi), -6.0 * np.sin(5 * psi + 0.4)])
    s0 = solve_rotor(fixed, "torsion_only", inflow=FrozenInflow(frozen))
    s1 = solve_rotor(fixed, "torsion_only", torque_nm=torque, inflow=FrozenInflow(frozen))
    op = torsion_operator(fixed, s0)
    moment = torque.T @ op.mode_shape_at_actuators.T
    expect = _hill_response(op, moment, n_harm=case.discretisation.n_azimuth // 2 - 1)
    got = s1.torsion_modal - s0.torsion_modal
    assert np.abs(got - expect).max() < 0.005 * np.abs(expect).max()
    assert np.abs(expect).max() > 1e-4  # a real response (rad)


def test_torsion_operator_layout(solutions, case):
    s = solutions["torsion_only"]
    op = torsion_operator(case, s)
    n, nt = case.discretisation.n_azimuth, case.structure.n_torsion_modes
    assert op.mass.shape == op.damping.shape == op.stiffness.shape == (n, nt, nt)
    assert op.forcing.shape == op.baseline_modal.shape == (n, nt) and op.psi_rad.shape == (n,)
    length = case.rotor.radius_m - case.rotor.clamp_radius_m
    shapes = torsion_shapes(np.array(case.actuators.radius_m) - case.rotor.clamp_radius_m, length, nt)[0]
    assert np.allclose(op.mode_shape_at_actuators, shapes)
    # the baseline is the periodic solution of the operator's own Eq. (2)
    d1 = case.rotor.omega_rad_s * AeroelasticBlade(case, "torsion_only").d_psi
    q = op.baseline_modal
    r = (np.einsum("iab,ib->ia", op.stiffness, q) + np.einsum("iab,ib->ia", op.damping, d1 @ q)
         + np.einsum("iab,ib->ia", op.mass, d1 @ d1 @ q) - op.forcing)
    assert np.linalg.norm(r) < 1e-6 * np.linalg.norm(op.forcing)
    assert np.all(np.linalg.eigvalsh(0.5 * (op.mass + np.swapaxes(op.mass, 1, 2))) > 0)


def test_hover_thrust_matches_blade_element_momentum(case):
    hover = case.replace(flight={"advance_ratio": 0.0, "shaft_tilt_deg": 0.0}, trim={"enabled": False, "initial_controls_deg": (6.0, 0.0, 0.0)})
    s = solve_rotor(hover, "full")
    assert s.converged
    pitch = s.kinematics.pitch_rad[0]  # incl. the elastic torsion of the solution
    edges = np.linspace(hover.rotor.root_cutout_m, hover.rotor.radius_m, hover.discretisation.n_radial + 1)
    rho, om, a0 = hover.air.density_kg_m3, hover.rotor.omega_rad_s, np.deg2rad(hover.airfoil.zero_lift_angle_deg)
    thrust = 0.0
    for r, dr, th in zip(s.radius_m, np.diff(edges), pitch):
        ut = om * r

        def balance(v):  # annulus momentum = blade element (Prandtl-Glauert lift, profile drag)
            ph = np.arctan2(v, ut)
            cl = hover.airfoil.lift_slope_per_rad * (th - ph - a0) / np.sqrt(1 - (ut * ut + v * v) / hover.air.speed_of_sound_m_s ** 2)
            return 4 * np.pi * rho * r * v * v - hover.rotor.n_blades * 0.5 * rho * (ut * ut + v * v) * hover.rotor.chord_m * (
                cl * np.cos(ph) - hover.airfoil.cd0 * np.sin(ph))

        v = brentq(balance, 1e-9, 60.0)
        thrust += 4 * np.pi * rho * r * v * v * dr
    assert s.thrust_n == pytest.approx(thrust, rel=0.02)


def test_warm_start_reproduces_solution(solutions, case):
    s = solutions["full"]
    w = solve_rotor(case, "full", initial=s)
    assert w.converged
    assert np.allclose(w.torsion_modal, s.torsion_modal, atol=1e-6)
    assert sum(len(h) for h in w.periodic_history) < sum(len(h) for h in s.periodic_history)


def test_surface_pressure_is_taken_from_an_inflow_that_provides_it(solutions, case):
    class WithSurface(FrozenInflow):
        def surface_pressure(self, kinematics):
            self.seen = kinematics
            return "surface"

    inflow = WithSurface(solutions["full"].state["induced_velocity_m_s"])
    s = solve_rotor(case, "torsion_only", inflow=inflow)
    assert s.surface == "surface" and inflow.seen is s.kinematics
    assert solutions["full"].surface is None


def test_bad_torque_shape_is_refused(case):
    with pytest.raises(ValueError, match=r"\(2, 72\)"):
        solve_rotor(case, "torsion_only", torque_nm=np.zeros((2, 10)))


def test_unknown_model_is_refused(case):
    with pytest.raises(ValueError, match="allowed"):
        solve_rotor(case, "rigid")


def test_rotor_solution_is_the_public_type(solutions):
    assert isinstance(solutions["full"], RotorSolution)
    assert set(RotorSolution.BLADE_STATE_FIELDS) <= set(solutions["full"].blade_state_dict())


def test_time_marching_one_revolution_returns_to_the_harmonic_balance_state(case):
    """Independent periodicity check: integrate Eq. (1) in time (DOP853) over one revolution from the
    harmonic-balance state; the state change over the revolution is below 1e-6 relative."""
    from scipy.integrate import solve_ivp

    from bvi_rotor_sim.periodic import solve_periodic

    small = case.replace(structure={"n_flap_modes": 2, "n_lag_modes": 1, "n_torsion_modes": 2})
    s = solve_rotor(small, "full")
    b = AeroelasticBlade(small, "full")
    b.set_inflow(s.state["induced_velocity_m_s"])
    ctl = s.trim_controls_rad
    res, _ = solve_periodic(lambda q, qd, qdd: b.evaluate(q, qd, qdd, ctl),
                            lambda q, qd, qdd, r: b.blocks(q, qd, qdd, r, ctl), s.state["q"], b.d1, b.d2, 1e-12, 20)
    assert res.converged
    n = b.n

    def rhs(t, y):  # R is linear in qdd: M(q, t) from unit accelerations
        x, xd = y[:n], y[n:]
        acc = np.zeros((n + 1, n))
        acc[1:] = np.eye(n)
        r, _ = b.evaluate(np.tile(x, (n + 1, 1)), np.tile(xd, (n + 1, 1)), acc, ctl,
                          psi_rad=np.full(n + 1, small.rotor.omega_rad_s * t))
        return np.concatenate([xd, np.linalg.solve((r[1:] - r[0]).T, -r[0])])

    y0 = np.concatenate([res.q[0], (b.d1 @ res.q)[0]])
    out = solve_ivp(rhs, (0.0, 2 * np.pi / small.rotor.omega_rad_s), y0, method="DOP853", rtol=1e-8, atol=1e-10)
    assert out.success
    assert np.abs(out.y[:, -1] - y0).max() < 1e-6 * np.abs(y0).max()


def test_trim_failure_is_reported_with_history(case):
    s = solve_rotor(case.replace(trim={"max_iterations": 1}, solver={"max_inflow_iterations": 1}), "torsion_only")
    assert not s.converged
    assert "trim: residual" in s.message and len(s.trim_history) == 2
    assert abs(s.trim_history[0]["residual"][0]) > 100.0  # the history starts at the initial controls


def test_nose_up_torque_twists_the_blade_nose_up(solutions, case):
    base = solutions["full"]
    fixed = case.replace(trim={"enabled": False, "initial_controls_deg": tuple(np.rad2deg(base.trim_controls_rad))})
    frozen = base.state["induced_velocity_m_s"]
    s0 = solve_rotor(fixed, "full", inflow=FrozenInflow(frozen), initial=base)
    s1 = solve_rotor(fixed, "full", torque_nm=np.full((2, case.discretisation.n_azimuth), 10.0), inflow=FrozenInflow(frozen),
                     initial=base)
    dtip = s1.tip_torsion_rad - s0.tip_torsion_rad
    assert np.all(dtip > 0)
    # Two 10 N m torques at 1.5 and 1.8 m on a cantilever of stiffness GJ from the clamp: static tip twist
    # sum T (r_k - r_clamp) / GJ. Rotation stiffens torsion (the propeller moment, Omega^2 (I_flap - I_lag)
    # per unit twist; Johnson, Rotorcraft Aeromechanics, 2013, Ch. 16): quasi-static, the twist falls
    # by (f_T non-rotating / f_T rotating)^2 of the first torsion mode (0.962 here; measured 0.977: the rest
    # is the aerodynamic pitch stiffness and the 1/rev dynamics). Within 5 % of that, and below static.
    from bvi_rotor_sim.structure import natural_modes
    static = 10.0 * (1.5 - case.rotor.clamp_radius_m + 1.8 - case.rotor.clamp_radius_m) / case.section.torsion_stiffness_n_m2
    f_t = [next(m.frequency_hz for m in natural_modes(case, omega_rad_s=om) if m.name.startswith("torsion"))
           for om in (1e-6, case.rotor.omega_rad_s)]
    assert dtip.mean() / static == pytest.approx((f_t[0] / f_t[1]) ** 2, rel=0.05)
    assert dtip.max() < static
    assert np.allclose(s1.tip_torsion_rad, s1.torsion_rad[:, -1], atol=0.1 * np.abs(s1.tip_torsion_rad).max())


def test_section_velocity_is_the_time_derivative_of_the_section_position(solutions, case):
    k = solutions["full"].kinematics
    b = AeroelasticBlade(case, "full")
    assert case.section.elastic_axis_chord == 0.25  # quarter chord = reference point of the velocity
    dpos = np.einsum("ij,jrk->irk", b.d1, k.section_position_m)
    assert np.abs(dpos - k.section_velocity_m_s).max() < 1e-9 * case.tip_speed_m_s
