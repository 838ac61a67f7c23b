"""Trimmed periodic aeroelastic rotor solution, coupled with an inflow model (the paper's Section 2.1).

Loop: [trim Newton on the controls <- periodic response (harmonic balance + Newton)] with the
induced velocity fixed, then inflow.update(kinematics), until the inflow change is below
case.solver.inflow_tolerance (case.bem.coupling_tolerance for the free-wake inflow). model="full": Eq. (1); model="torsion_only": Eq. (2).
"""
import time
from dataclasses import dataclass, field
from typing import Any, Optional

import numpy as np

from .aeroelastic import AeroelasticBlade
from .hub_loads import harmonic_amplitude, sum_blades
from .inflow import UniformInflow
from .kinematics import BladeKinematics
from .periodic import solve_periodic
from .torsion_only import linearise, solve_linear
from .trim import trim_newton


@dataclass
class RotorSolution:
    """BladeState fields by name (one periodic revolution of blade 1) + kinematics, surface, state."""

    model: str
    azimuth_rad: np.ndarray  # (N_psi,)
    radius_m: np.ndarray  # (N_r,)
    cn_m2: np.ndarray  # (N_psi, N_r)
    torsion_rad: np.ndarray  # (N_psi, N_r) elastic torsion
    flap_m: np.ndarray  # (N_psi, N_r)
    lag_m: np.ndarray  # (N_psi, N_r)
    torsion_modal: np.ndarray  # (N_psi, N_tm)
    hub_loads: np.ndarray  # (N_psi, 6) Fx Fy Fz Mx My Mz, all blades, hub axes
    hub_loads_nbrev_amplitude: np.ndarray  # (6,)
    thrust_n: float
    trim_controls_rad: np.ndarray  # (3,) collective, lateral cyclic (cos), longitudinal cyclic (sin)
    residual: float  # relative periodicity (harmonic-balance) residual
    trim_residual_n: float  # thrust - target
    converged: bool
    solve_wall_s: float
    kinematics: BladeKinematics
    surface: Any = None
    revolution: int = 0
    control_step: int = 0
    n_azimuth: int = 0
    n_radial: int = 0
    n_torsion_modes: int = 0
    cn: Optional[np.ndarray] = None  # (N_psi, N_r)
    cm: Optional[np.ndarray] = None  # (N_psi, N_r) quarter-chord moment coefficient
    trim_residual: Optional[np.ndarray] = None  # (3,) [thrust - target (N), Mx (N m), My (N m)]
    tip_torsion_rad: Optional[np.ndarray] = None  # (N_psi,) elastic torsion at r = R
    message: str = ""  # what did not converge, with its residual history (empty when converged)
    trim_history: list = field(default_factory=list)
    inflow_history: list = field(default_factory=list)
    periodic_history: list = field(default_factory=list)
    state: dict = field(default_factory=dict)  # q (N_psi, n), induced_velocity_m_s, case name

    BLADE_STATE_FIELDS = ("revolution", "control_step", "model", "n_azimuth", "n_radial", "n_torsion_modes",
                          "azimuth_rad", "radius_m", "cn_m2", "torsion_rad", "flap_m", "lag_m", "torsion_modal",
                          "hub_loads", "hub_loads_nbrev_amplitude", "thrust_n", "trim_controls_rad", "residual",
                          "trim_residual_n", "converged", "solve_wall_s")

    def blade_state_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.BLADE_STATE_FIELDS}


class _Problem:
    """Periodic response at given controls with the inflow fixed; keeps the warm state."""

    def __init__(self, case, model, gen_moment, q0):
        self.case = case
        self.blade = AeroelasticBlade(case, model)
        self.gen = gen_moment
        self.q = np.zeros((self.blade.n_t, self.blade.n)) if q0 is None else np.array(q0, dtype=float)
        self.lu = None
        self.periodic_history = []
        self.residual = np.inf
        self.converged = False

    def solve(self, controls):
        b, c = self.blade, self.case.solver
        if b.model == "torsion_only":
            k, cc, m, f = linearise(b, controls)
            self.q, self.residual = solve_linear(k, cc, m, f, b.d1, b.d2, self.gen)
            self.converged = self.residual < c.periodic_tolerance
            self.periodic_history.append([self.residual])
            return
        res, self.lu = solve_periodic(
            lambda q, qd, qdd: b.evaluate(q, qd, qdd, controls, self.gen),
            lambda q, qd, qdd, r: b.blocks(q, qd, qdd, r, controls, self.gen),
            self.q, b.d1, b.d2, c.periodic_tolerance, c.max_newton_iterations, self.lu)
        if not np.all(np.isfinite(res.q)):
            raise FloatingPointError("periodic Newton diverged (non-finite state)")
        self.q, self.residual, self.converged = res.q, res.residual, res.converged
        self.periodic_history.append(res.history)

    def outputs(self, controls):
        b = self.blade
        q = self.q
        _, _, out = b.evaluate(q, b.d1 @ q, b.d2 @ q, controls, self.gen, full=True)
        st = b.st
        inr = out["inertial"]
        wq = st.wq[None, :, None]
        f_rot = (wq * inr["force"]).sum(1) + (b.dr_a[None, :, None] * out["force"]).sum(1)
        cb, sb = np.cos(st.beta_p), np.sin(st.beta_p)
        e_r = np.array([cb, 0.0, sb])
        m_rot = ((wq * np.cross(inr["pos"], inr["force"])).sum(1)
                 + (st.wq * inr["moment_span"]).sum(1)[:, None] * e_r
                 + (b.dr_a[None, :, None] * (np.cross(out["pos"], out["force"])
                                              + out["loads"].moment_ea_nm_m[..., None] * out["tan"])).sum(1))
        rot = b.rot
        blade1 = np.concatenate([np.einsum("ikl,il->ik", rot, f_rot), np.einsum("ikl,il->ik", rot, m_rot)], 1)
        hub = sum_blades(blade1, self.case.rotor.n_blades)
        return out, hub

    def trim_residual(self, controls):
        self.solve(controls)
        _, hub = self.outputs(controls)
        mean = hub.mean(0)
        return np.array([mean[2] - self.case.trim.thrust_n, mean[3], mean[4]])


def _kinematics(case, blade, out, thrust):
    rot = blade.rot[:, None]
    qc = out["pos"] + (case.section.elastic_axis_chord - 0.25) * case.rotor.chord_m * out["le"]

    def hub(v):
        return np.einsum("irkl,irl->irk", np.broadcast_to(rot, v.shape[:2] + (3, 3)), v)

    return BladeKinematics(psi_rad=blade.psi.copy(), r_m=blade.r_a.copy(), section_position_m=hub(qc),
                           chord_dir=hub(-out["le"]), normal_dir=hub(out["nrm"]),
                           section_velocity_m_s=hub(out["vel_rot"]), pitch_rad=out["pitch"],
                           circulation_m2_s=out["loads"].circulation_m2_s, thrust_n=float(thrust), case=case)


def solve_rotor(case, model="full", torque_nm=None, inflow=None, initial=None, progress=None) -> RotorSolution:
    """Trimmed periodic solution. torque_nm: (2, N_psi) ATR torques (N m, nose up) at
    case.actuators.radius_m vs the blade's own azimuth; inflow: an InflowModel (default
    UniformInflow); initial: a previous RotorSolution (warm start: state, controls, trim Jacobian);
    progress(dict) per trim iteration: iteration, inflow_iteration, controls_rad, residual
    ([thrust - target N, Mx N m, My N m]). Non-convergence: converged False + message, not an exception."""
    t0 = time.perf_counter()
    if model not in ("full", "torsion_only"):
        raise ValueError(f"model = {model!r}: allowed 'full' or 'torsion_only'")
    q0, controls, trim_jac = _warm_start(case, model, initial)
    prob = _Problem(case, model, None, q0)
    if q0 is not None and q0.shape[1] != prob.blade.n:
        prob.q = np.zeros((prob.blade.n_t, prob.blade.n))
    if torque_nm is not None:
        prob.gen = prob.blade.actuator_moments(torque_nm)
    if inflow is None:
        inflow = UniformInflow(case)
    prob.blade.set_inflow(inflow.induced_velocity_m_s(), inflow.gust_velocity_m_s())
    # The inflow model names the case key holding its coupling tolerance (free wake: bem.coupling_tolerance).
    section, key = getattr(inflow, "coupling_tolerance_key", ("solver", "inflow_tolerance"))
    inflow_tol = float(getattr(getattr(case, section), key))
    run = _coupled_passes(case, prob, inflow, np.array(controls, dtype=float), trim_jac, inflow_tol, progress)
    return _solution(case, model, prob, inflow, run, inflow_tol, t0)


def _warm_start(case, model, initial):
    """(periodic state or None, trim controls, trim Jacobian or None) to start from."""
    if initial is None:
        return None, case.initial_controls_rad, None
    q_init = initial.state.get("q")
    q0 = q_init if initial.model == model and q_init is not None and q_init.shape[0] == case.discretisation.n_azimuth \
        else None
    return q0, np.array(initial.trim_controls_rad, dtype=float), initial.state.get("trim_jacobian")


def _coupled_passes(case, prob, inflow, controls, trim_jac, inflow_tol, progress) -> dict:
    """Trim (or the periodic response at fixed controls) and inflow update, pass after pass, until the
    inflow change is below inflow_tol and the inflow model (a free wake) has converged itself."""
    inflow_history, trim_history = [], []
    trim_ok = True
    for outer in range(case.solver.max_inflow_iterations):
        if case.trim.enabled:
            def report(info, outer=outer):
                info = dict(info, inflow_iteration=outer)
                trim_history.append(info)
                if progress is not None:
                    progress(info)
            tr = trim_newton(prob.trim_residual, controls, case.trim.thrust_tolerance_n,
                             case.trim.moment_tolerance_nm, case.trim.max_iterations, report, jacobian=trim_jac)
            controls, trim_ok = tr.controls_rad, tr.converged
            trim_jac = tr.jacobian if tr.jacobian is not None else trim_jac
        else:
            prob.solve(controls)
        out, hub = prob.outputs(controls)
        thrust = float(hub[:, 2].mean())
        kin = _kinematics(case, prob.blade, out, thrust)
        change = float(inflow.update(kin))
        inflow_history.append(change)
        prob.blade.set_inflow(inflow.induced_velocity_m_s(), inflow.gust_velocity_m_s())
        if change < inflow_tol and getattr(inflow, "converged", True):  # free wake: its own tolerance too
            break
    return dict(controls=controls, trim_ok=trim_ok, trim_jac=trim_jac, out=out, hub=hub, thrust=thrust, kin=kin,
                last_pass=outer, inflow_history=inflow_history, trim_history=trim_history)


def _problems(case, prob, run, inflow_ok, wake_ok, inflow_tol) -> list:
    """One line per part that did not converge (the solution's message)."""
    problems = []
    if not prob.converged:
        problems.append(f"periodic response: relative residual {prob.residual:.3e} >= {case.solver.periodic_tolerance:.1e} "
                        f"after {len(prob.periodic_history[-1])} Newton steps, history {prob.periodic_history[-1]}")
    if case.trim.enabled and not run["trim_ok"]:
        hist = [np.round(h["residual"], 4).tolist() for h in run["trim_history"] if h["inflow_iteration"] == run["last_pass"]]
        problems.append(f"trim: residual [thrust N, Mx N m, My N m] history {hist} (tolerances "
                        f"{case.trim.thrust_tolerance_n} N, {case.trim.moment_tolerance_nm} N m)")
    if not inflow_ok:
        problems.append(f"inflow coupling: relative change history {run['inflow_history']} "
                        f"(tolerance {inflow_tol})" + ("" if wake_ok else "; free wake not converged"))
    return problems


def _solution(case, model, prob, inflow, run, inflow_tol, t0) -> RotorSolution:
    """The RotorSolution of the last coupled pass (solve_wall_s: from t0, the surface pressure included)."""
    controls, trim_ok, trim_jac, out, hub, kin = (run[k] for k in ("controls", "trim_ok", "trim_jac", "out", "hub", "kin"))
    inflow_history = run["inflow_history"]
    mean = hub.mean(0)
    trim_res = np.array([mean[2] - case.trim.thrust_n, mean[3], mean[4]])
    wake_ok = bool(getattr(inflow, "converged", True))
    inflow_ok = inflow_history[-1] < inflow_tol and wake_ok
    surface = inflow.surface_pressure(kin) if hasattr(inflow, "surface_pressure") else None
    loads = out["loads"]
    d = prob.blade.st.dofs
    converged = bool(prob.converged and inflow_ok and (trim_ok or not case.trim.enabled))
    problems = _problems(case, prob, run, inflow_ok, wake_ok, inflow_tol)
    tip_shape = prob.blade.st.torsion_shape_at_radius([case.rotor.radius_m])[:, 0]
    return RotorSolution(
        model=model, azimuth_rad=prob.blade.psi.copy(), radius_m=prob.blade.r_a.copy(), cn_m2=loads.cn_m2,
        torsion_rad=out["phi"], flap_m=out["w"], lag_m=out["v"], torsion_modal=prob.q[:, d.torsion].copy(),
        hub_loads=hub, hub_loads_nbrev_amplitude=harmonic_amplitude(hub, case.rotor.n_blades), thrust_n=run["thrust"],
        trim_controls_rad=np.array(controls), residual=float(prob.residual), trim_residual_n=float(trim_res[0]),
        converged=converged, solve_wall_s=time.perf_counter() - t0, kinematics=kin, surface=surface,
        n_azimuth=case.discretisation.n_azimuth, n_radial=case.discretisation.n_radial, n_torsion_modes=d.n_torsion, cn=loads.cn, cm=loads.cm,
        trim_residual=trim_res, tip_torsion_rad=prob.q[:, d.torsion] @ tip_shape, message="; ".join(problems),
        trim_history=run["trim_history"], inflow_history=inflow_history,
        periodic_history=prob.periodic_history,
        state={"q": prob.q.copy(), "induced_velocity_m_s": prob.blade.induced_hub.copy(),
               "gust_velocity_m_s": prob.blade.gust_hub, "case_name": case.name,
               "trim_converged": trim_ok, "inflow_converged": inflow_ok, "trim_jacobian": trim_jac})
