"""The rotor's watchdog (bvi_rotor_sim.watchdog): a controller that vanishes without an end state gets its
torques ramped linearly to zero over the stated revolutions; a normal end, a short gap inside the grace
time, ramp 0 and a new command each leave or restore the command in force."""
import numpy as np
import pytest

from bvi_rotor_sim.watchdog import CommandWatchdog

TORQUE = np.array([[10.0, -20.0, 30.0], [5.0, 0.0, -5.0]])


def _run(wd, torque, t0, revolutions, dt=0.1):
    out = []
    for k in range(revolutions):
        act = wd.next(torque, t0 + k * dt)
        torque = act.torque_nm
        out.append(act)
    return out


def test_controller_killed_ramps_to_zero_over_the_stated_revolutions():
    wd = CommandWatchdog(ramp_revolutions=4, grace_s=1.0)
    wd.liveliness(1, 0.0)
    assert wd.next(TORQUE, 0.5).torque_nm is TORQUE  # alive: unchanged
    wd.liveliness(0, 10.0)  # killed: the lease ran out
    assert wd.next(TORQUE, 10.5).torque_nm is TORQUE  # inside the grace time
    acts = _run(wd, TORQUE, 11.0, 7)
    scales = [float(np.max(np.abs(a.torque_nm)) / np.max(np.abs(TORQUE))) for a in acts]
    assert scales == pytest.approx([0.75, 0.5, 0.25, 0.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(acts[1].torque_nm, 0.5 * TORQUE)  # the shape of the law is kept
    assert [a.note for a in acts[:4]] == ["ramp 1/4: controller lost", "ramp 2/4: controller lost",
                                          "ramp 3/4: controller lost", "zero: controller lost"]
    assert acts[-1].note == "zero: controller lost"


def test_normal_end_keeps_the_final_command():
    wd = CommandWatchdog(ramp_revolutions=3, grace_s=1.0)
    wd.liveliness(1, 0.0)
    wd.status("controlling")
    wd.liveliness(0, 5.0)  # the writer goes ...
    wd.status("finished")  # ... and the end state arrives after it, inside the grace time
    assert all(a.torque_nm is TORQUE and a.note == "command" for a in _run(wd, TORQUE, 5.5, 10, dt=1.0))


@pytest.mark.parametrize("state", ["fault", "controlling", "step_undone"])
def test_an_abnormal_last_state_is_no_end(state):
    wd = CommandWatchdog(ramp_revolutions=2, grace_s=0.0)
    wd.liveliness(1, 0.0)
    wd.status(state)
    wd.liveliness(0, 1.0)
    assert wd.controller_lost
    assert np.all(_run(wd, TORQUE, 1.0, 3)[-1].torque_nm == 0.0)


def test_ramp_zero_holds_and_no_command_means_nothing_to_ramp():
    wd = CommandWatchdog(ramp_revolutions=0)
    wd.liveliness(1, 0.0)
    wd.liveliness(0, 1.0)
    assert _run(wd, TORQUE, 5.0, 3)[-1].torque_nm is TORQUE
    wd = CommandWatchdog(ramp_revolutions=3, grace_s=0.0)
    wd.liveliness(1, 0.0)
    wd.liveliness(0, 1.0)
    assert _run(wd, None, 5.0, 3)[-1].torque_nm is None  # lost during identification: zero torque already
    with pytest.raises(ValueError):
        CommandWatchdog(ramp_revolutions=-1)


def test_no_writer_ever_is_not_a_loss_and_a_new_command_ends_the_ramp():
    wd = CommandWatchdog(ramp_revolutions=2, grace_s=0.0)
    wd.liveliness(0, 1.0)  # never had a writer (rotor started alone)
    assert not wd.controller_lost and _run(wd, TORQUE, 2.0, 3)[-1].torque_nm is TORQUE
    wd.liveliness(1, 3.0)
    wd.liveliness(0, 4.0)
    assert wd.next(TORQUE, 4.0).note == "ramp 1/2: controller lost"
    wd.liveliness(1, 4.5)  # a controller again, and its command
    wd.command_applied()
    new = 2 * TORQUE
    assert wd.next(new, 5.0).torque_nm is new


def test_a_new_controller_after_a_normal_end_is_watched_afresh():
    wd = CommandWatchdog(ramp_revolutions=1, grace_s=0.0)
    wd.liveliness(1, 0.0)
    wd.status("converged")
    wd.liveliness(0, 1.0)
    assert not wd.controller_lost
    wd.liveliness(1, 2.0)  # the next run's controller
    wd.liveliness(0, 3.0)  # killed without an end state
    assert wd.controller_lost and np.all(wd.next(TORQUE, 3.0).torque_nm == 0.0)
