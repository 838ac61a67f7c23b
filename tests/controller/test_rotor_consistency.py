"""Inverse-forward consistency with the rotor simulator's only-torsion model:
torques from the inverse fed to solve_rotor(model="torsion_only", torque_nm=...) reproduce the commanded
window harmonics 4-5 within 1 % and leave the response outside the window within 2 % of the baseline."""
import numpy as np
import pytest

from bvi_rotor_sim import solver
from bvi_rotor_sim.case import COARSE_CASE, load_case
from bvi_rotor_sim.torsion_only import torsion_operator

from bvi_atr_controller.harmonics import WindowSpec, fit_window_harmonics, window_coordinate
from bvi_atr_controller.inverse import TorsionInverse

U = np.deg2rad([-0.229, 0.001, 0.024, 0.035, 0.144, -0.048, 0.042, -0.002])  # paper Table 2


@pytest.fixture(scope="module", params=[2, 3], ids=["2-torsion-modes", "3-torsion-modes"])
def coarse(request):
    case = load_case(COARSE_CASE).replace(structure={"n_torsion_modes": request.param})
    base = solver.solve_rotor(case, model="torsion_only")
    assert base.converged
    return case, base, torsion_operator(case, base)


@pytest.mark.parametrize("trim", [True, False], ids=["retrimmed", "fixed-controls"])
def test_inverse_torques_reproduce_commanded_torsion(coarse, trim):
    case, base, op = coarse
    inv = TorsionInverse(op, WindowSpec())
    torque = inv.torque_nm(U)
    run_case = case if trim else case.replace(trim={"enabled": False})
    sol = solver.solve_rotor(run_case, model="torsion_only", torque_nm=torque, initial=base)
    assert sol.converged
    dq = sol.torsion_modal - base.torsion_modal
    u_back = fit_window_harmonics(op.psi_rad, dq[:, :2], WindowSpec())
    assert np.abs(u_back - U).max() <= 0.01 * np.abs(U).max()
    _, inside = window_coordinate(op.psi_rad, WindowSpec())
    amp = np.abs(base.torsion_modal[:, :2]).max()
    assert np.abs(dq[~inside, :2]).max() <= 0.02 * amp
    if op.mass.shape[1] < 3:
        return
    # free third torsion mode: the inverse predicted its response (re-trim moves it by ~1e-4 of the increment)
    pred = inv.solve(U).modal_rad[:, 2:]
    assert np.abs(pred - sol.torsion_modal[:, 2:]).max() <= 1e-3 * np.abs(pred - base.torsion_modal[:, 2:]).max()
