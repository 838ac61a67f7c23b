"""The closed loop's schedule (bvi_atr_controller.loop.ClosedLoop) on a linear synthetic plant, without ROS:
settling, one step per settled measurement, the final measurement, the step limit, rejections -> fault."""
import numpy as np
import pytest

from bvi_atr_controller.loop import ClosedLoop, Revolution
from bvi_atr_controller.multicyclic import Controller
from bvi_atr_controller.safety import SafetyLimits
from bvi_atr_controller.states import ControlState

HARMONICS = np.arange(1, 41)
Z_HARMONICS = (6, 17)


def _plant(seed=0):
    rng = np.random.default_rng(seed)
    return 90.0 + 10.0 * rng.random(12), 800.0 * rng.standard_normal((12, 8))


def _revolution(step, rev, z):
    """A spectrum whose BPF 6-17 are z (other harmonics at 50 dB)."""
    spl = np.full(HARMONICS.size, 50.0)
    spl[5:17] = z
    return Revolution(step, rev, HARMONICS, spl, float(np.max(z)))


def _run(loop, plant_z, n_revolutions=60):
    """Feed revolutions as a rotor would, each under the command in force (u of the controller, which
    a step changes only with the command it sends); returns every event."""
    events = []
    for rev in range(n_revolutions):
        if loop.finished:
            break
        z, r = loop.settled([_revolution(loop.in_force, rev, plant_z(loop.controller.u))])
        if z is not None:
            events += loop.on_measurement(z, r)
    return events


def test_settles_steps_and_finishes_with_a_final_measurement():
    z0, t = _plant()
    ctrl = Controller(t, np.eye(12), 1e4 * np.eye(8), limits=SafetyLimits(max_twist_rad=np.inf),
                      du_tol_rad=1e-9, dj_tol_rel=1e-9)
    loop = ClosedLoop(ctrl, Z_HARMONICS, settling_revolutions=2, max_steps=30)
    seen = []
    orig = loop.settled

    def settled(revs):
        z, r = orig(revs)
        if z is not None:
            seen.append(r.revolution)
        return z, r
    loop.settled = settled
    events = _run(loop, lambda u: z0 + t @ u)
    states = [e.state for e in events]
    # exact T: the first update is the minimiser; converged at the 3rd step (test_multicyclic), then one final
    assert states == [ControlState.CONTROLLING, ControlState.CONTROLLING, ControlState.CONVERGED,
                      ControlState.FINISHED]
    assert seen == [2, 5, 8, 11]  # the 3rd revolution under each command (2 settling revolutions before it)
    assert [e.command for e in events] == [True, True, True, False]
    u_star = -np.linalg.solve(t.T @ t + 1e4 * np.eye(8), t.T @ z0)
    np.testing.assert_allclose(events[-1].z_db, z0 + t @ u_star, rtol=1e-12)
    z_star = z0 + t @ u_star
    assert events[-1].cost == pytest.approx(z_star @ z_star + 1e4 * u_star @ u_star, rel=1e-12)
    assert loop.finished and not loop.faulted


def test_step_limit_is_named_and_measured_once_more():
    z0, t = _plant(1)
    ctrl = Controller(t, np.eye(12), 1e4 * np.eye(8), limits=SafetyLimits(max_twist_rad=np.inf),
                      du_tol_rad=1e-30, dj_tol_rel=1e-30)  # never converges
    events = _run(ClosedLoop(ctrl, Z_HARMONICS, settling_revolutions=0, max_steps=2), lambda u: z0 + t @ u)
    assert [e.state for e in events] == [ControlState.CONTROLLING, ControlState.STEP_LIMIT, ControlState.FINISHED]


def test_rejections_in_a_row_fault_and_keep_the_command():
    z0, t = _plant(2)
    ctrl = Controller(t, np.eye(12), 1e4 * np.eye(8), limits=SafetyLimits(max_twist_rad=np.inf))
    loop = ClosedLoop(ctrl, Z_HARMONICS, settling_revolutions=0, max_steps=30, max_rejections=3)
    events = _run(loop, lambda u: np.full(12, np.nan))
    assert [e.state for e in events] == [ControlState.REJECTED] * 3 + [ControlState.FAULT]
    assert not any(e.command for e in events) and loop.in_force == 0
    assert loop.faulted and "3 measurements in a row rejected" in events[-1].message


def test_a_revolution_of_another_command_is_not_a_measurement():
    z0, t = _plant()
    ctrl = Controller(t, np.eye(12), 1e4 * np.eye(8))
    loop = ClosedLoop(ctrl, Z_HARMONICS, settling_revolutions=1, max_steps=30)
    assert loop.settled([_revolution(3, 10, z0), _revolution(3, 11, z0)]) == (None, None)
    z, r = loop.settled([_revolution(0, 12, z0), _revolution(0, 13, z0 + 1.0), _revolution(0, 14, z0 + 2.0)])
    assert r.revolution == 13 and np.allclose(z, z0 + 1.0)


def test_measurement_is_the_energy_average_of_the_settled_revolutions():
    """average_revolutions 3 after 2 settling revolutions: the revolutions 2, 3, 4 under the command in force
    make z, as 10 log10 of the mean of 10^(L/10) (the mean square pressure), not the mean of the dB."""
    z0, t = _plant(2)
    ctrl = Controller(t, np.eye(12), 1e4 * np.eye(8), limits=SafetyLimits(max_twist_rad=np.inf))
    loop = ClosedLoop(ctrl, Z_HARMONICS, settling_revolutions=2, max_steps=30, average_revolutions=3)
    levels = {0: z0 + 7.0, 1: z0 - 7.0, 2: z0, 3: z0 + 3.0, 4: z0 - 6.0, 5: z0 + 20.0}
    got = None
    for rev in range(6):
        z, r = loop.settled([_revolution(0, rev, levels[rev])])
        if z is not None:
            got = (z, r.revolution)
            break
    assert got is not None and got[1] == 4
    want = 10 * np.log10((10 ** (z0 / 10) + 10 ** ((z0 + 3) / 10) + 10 ** ((z0 - 6) / 10)) / 3)
    np.testing.assert_allclose(got[0], want, rtol=1e-12)
    assert np.all(np.abs(got[0] - (z0 - 1.0)) > 0.1)  # the arithmetic mean of the dB is not what it takes
    # a revolution delivered twice counts once, and a new command starts a new average
    loop2 = ClosedLoop(ctrl, Z_HARMONICS, settling_revolutions=0, max_steps=30, average_revolutions=2)
    assert loop2.settled([_revolution(0, 7, z0), _revolution(0, 7, z0 + 10.0)]) == (None, None)
    z, r = loop2.settled([_revolution(0, 8, z0)])
    np.testing.assert_allclose(z, z0, rtol=1e-12)
    with pytest.raises(ValueError):
        ClosedLoop(ctrl, Z_HARMONICS, settling_revolutions=0, max_steps=3, average_revolutions=0)
