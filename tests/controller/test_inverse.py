"""Torsion inverse (harmonic balance of Eq. 2) against an independent Floquet forward solve."""
import numpy as np
import pytest

from bvi_atr_controller.harmonics import WindowSpec, fit_window_harmonics, window_coordinate
from bvi_atr_controller.inverse import InverseError, TorsionInverse, forward_response, torque_harmonics

from tests.controller.torsion_synthetic import PHI, Coefficients, floquet_response

U = np.deg2rad([-0.229, 0.001, 0.024, 0.035, 0.144, -0.048, 0.042, -0.002])  # paper Table 2
SPEC = WindowSpec()


@pytest.fixture(scope="module")
def case3():
    coef = Coefficients(3)
    return coef, coef.operator()


def test_inverse_forward_consistency_floquet(case3):
    """Torques from the inverse, fed to a time-marching periodic solve, reproduce u within 1 % (window
    harmonics 4-5) and leave the response outside the window within 2 % of the baseline amplitude."""
    coef, op = case3
    inv = TorsionInverse(op, SPEC)
    torque = inv.torque_nm(U)
    q = floquet_response(coef, op, torque)
    dq = q - op.baseline_modal
    u_back = fit_window_harmonics(op.psi_rad, dq[:, :2], SPEC)
    assert np.abs(u_back - U).max() <= 0.01 * np.abs(U).max()
    assert np.abs(u_back - U).max() <= 1e-4 * np.abs(U).max()  # what this discretisation actually gives
    _, inside = window_coordinate(op.psi_rad, SPEC)
    base_amp = np.abs(op.baseline_modal[:, :2]).max()
    assert np.abs(dq[~inside, :2]).max() <= 0.02 * base_amp
    assert np.abs(dq[~inside, :2]).max() <= 1e-4 * base_amp
    # the free third mode follows what the inverse predicted for it
    res = inv.solve(U)
    assert np.allclose(q[:, 2], res.modal_rad[:, 2], atol=1e-4 * np.abs(res.modal_rad[:, 2] - op.baseline_modal[:, 2]).max())


def test_affine_map_equals_full_solve_and_roundtrip(case3):
    _, op = case3
    inv = TorsionInverse(op, SPEC)
    res = inv.solve(U)
    assert np.allclose(inv.torque_nm(U), res.torque_nm, rtol=1e-10, atol=1e-12 * np.abs(res.torque_nm).max())
    # generalized torques are Phi Q
    assert np.allclose(res.generalized_torque_nm, res.torque_nm.T @ PHI.T)
    # the same harmonic balance forward: commanded coordinates exactly on the grid
    q = forward_response(op, res.torque_nm)
    assert np.allclose(q, res.modal_rad, atol=1e-10 * np.abs(q).max())
    # baseline residual: the operator's baseline came from the Floquet solve, HB sees a tiny torque
    assert np.abs(res.baseline_torque_nm).max() < 1e-4 * np.abs(res.torque_nm - res.baseline_torque_nm).max()
    drop = TorsionInverse(op, SPEC, include_baseline_residual=False)
    assert np.allclose(drop.torque_nm(U), res.torque_nm - res.baseline_torque_nm)
    assert np.all(drop.torque_nm(np.zeros(8)) == 0)


def test_two_mode_operator_is_a_pointwise_2x2_solve():
    coef = Coefficients(2)
    op = coef.operator(n_psi=120)
    inv = TorsionInverse(op, SPEC, include_baseline_residual=False)
    res = inv.solve(U)
    dq = res.modal_rad - op.baseline_modal
    k = np.fft.fftfreq(120, 1 / 120) * op.omega_rad_s  # independent FFT derivatives in time
    k[60] = 0.0

    def der(x, p):
        return np.real(np.fft.ifft(((1j * k) ** p)[:, None] * np.fft.fft(x, axis=0), axis=0))
    gen = (np.einsum("tij,tj->ti", op.mass, der(dq, 2)) + np.einsum("tij,tj->ti", op.damping, der(dq, 1))
           + np.einsum("tij,tj->ti", op.stiffness, dq))
    assert np.allclose(res.torque_nm, np.linalg.solve(PHI[:2], gen.T), atol=1e-9 * np.abs(gen).max())
    q = floquet_response(coef, op, res.torque_nm + res.baseline_torque_nm)
    u_back = fit_window_harmonics(op.psi_rad, (q - op.baseline_modal), SPEC)
    assert np.abs(u_back - U).max() <= 0.01 * np.abs(U).max()


def test_torque_harmonics_reconstruct():
    psi = 2 * np.pi * np.arange(180) / 180
    t = np.vstack([1.0 + 2 * np.cos(3 * psi) - 0.5 * np.sin(24 * psi), 0.3 * np.sin(psi)])
    k, c, s = torque_harmonics(t, 30)
    assert c[0, 0] == pytest.approx(1.0) and c[0, 3] == pytest.approx(2.0) and s[0, 24] == pytest.approx(-0.5)
    assert s[1, 1] == pytest.approx(0.3) and np.abs(c[1]).max() < 1e-12


def test_bad_operators_named():
    coef = Coefficients(3)
    op = coef.operator(n_psi=60, baseline=np.zeros((60, 3)))
    op.mass = op.mass[:, :2, :2]
    with pytest.raises(InverseError, match=r"operator.damping: shape \(60, 3, 3\), expected \(60, 2, 2\)"):
        TorsionInverse(op)
    op = coef.operator(n_psi=60, baseline=np.zeros((60, 3)))
    op.forcing[5, 1] = np.nan
    with pytest.raises(InverseError, match="operator.forcing: contains NaN"):
        TorsionInverse(op)
    op = coef.operator(n_psi=60, baseline=np.zeros((60, 3)))
    op.psi_rad = op.psi_rad ** 1.01
    with pytest.raises(InverseError, match="uniform grid"):
        TorsionInverse(op)
    node = PHI.copy()
    node[:2] = [[1.0, 1.0], [0.5, 0.5 + 1e-12]]  # both actuators see the same mode ratio
    op = coef.operator(n_psi=60, phi=node, baseline=np.zeros((60, 3)))
    with pytest.raises(InverseError, match="condition number"):
        TorsionInverse(op)
    with pytest.raises(ValueError, match="8"):
        TorsionInverse(coef.operator(n_psi=60, baseline=np.zeros((60, 3)))).torque_nm(np.zeros(7))
