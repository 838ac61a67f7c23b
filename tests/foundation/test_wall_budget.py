"""bvi_ros.runtime.wall_budget: the rotor node's stop for a solve that runs past envelope.max_solve_wall_s."""
import pytest


def test_wall_budget_stops_a_computation_and_leaves_no_timer():
    import signal
    import time

    from bvi_ros.runtime import BudgetExceeded, wall_budget
    t0 = time.monotonic()
    with pytest.raises(BudgetExceeded, match="0.2 s exceeded"):
        with wall_budget(0.2):
            while time.monotonic() - t0 < 5.0:
                sum(range(1000))
    assert time.monotonic() - t0 >= 0.19  # not before the budget (the raise above shows it came before the 5 s)
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
    with wall_budget(5.0):  # inside the budget: nothing happens, the timer is cleared after
        pass
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
