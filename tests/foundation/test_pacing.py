"""bvi_ros.pacing.Pacer: the revolution schedule and its late-revolution counter, with an injected clock."""
import pytest

from bvi_ros.pacing import Pacer

PERIOD_S = 2 * 3.141592653589793 / 109.12  # the default rotor's revolution, 57.6 ms


class Clock:
    def __init__(self):
        self.t = 50.0

    def __call__(self):
        return self.t


def _publish_when_due(pacer, clock, n, step_s=1e-4, work_s=None):
    """Advance the clock in small steps and pass whenever due; work_s(k): extra time spent at pass k."""
    for k in range(n):
        while not pacer.due():
            clock.t += step_s
        pacer.passed()
        if work_s:
            clock.t += work_s(k)


def test_on_schedule_nothing_is_late_and_the_rate_is_the_period():
    clock = Clock()
    p = Pacer(PERIOD_S, clock=clock)
    t0 = clock.t
    _publish_when_due(p, clock, 101)
    assert p.passes == 101 and p.late == 0
    assert (clock.t - t0) / 100 == pytest.approx(PERIOD_S, rel=2e-3)  # 100 periods between 101 passes


def test_a_slow_pass_is_counted_late_and_the_schedule_does_not_burst():
    clock = Clock()
    p = Pacer(PERIOD_S, clock=clock)
    # pass 10 takes 3.2 periods of work (a deliberately slow callback): the next pass is late, by > 1 period
    _publish_when_due(p, clock, 30, work_s=lambda k: 3.2 * PERIOD_S if k == 10 else 0.0)
    assert p.late == 1
    assert p.worst_lateness_s == pytest.approx(2.2 * PERIOD_S, rel=0.01)
    # re-anchored: the pass after the late one is due a full period after it (no catch-up burst)
    q = Pacer(PERIOD_S, clock=clock)
    q.passed()
    clock.t += 2.5 * PERIOD_S
    q.passed()
    assert not q.due() and q.wait_s() == pytest.approx(PERIOD_S)


def test_lateness_under_half_a_period_is_jitter_not_late():
    clock = Clock()
    p = Pacer(PERIOD_S, clock=clock)
    _publish_when_due(p, clock, 20, work_s=lambda k: 0.4 * PERIOD_S if k == 5 else 0.0)
    assert p.late == 0
    _publish_when_due(p, clock, 5, work_s=lambda k: 1.6 * PERIOD_S if k == 1 else 0.0)
    assert p.late == 1  # 0.6 of a period late
    v = p.values()
    assert v["late_revolutions"] == 1 and v["late_share"] == pytest.approx(1 / 25)


def test_pace_sets_the_period_and_zero_means_no_schedule():
    assert Pacer.for_pace(PERIOD_S, 0.0) is None
    assert Pacer.for_pace(PERIOD_S, 2.0).period_s == pytest.approx(PERIOD_S / 2)
    with pytest.raises(ValueError):
        Pacer.for_pace(PERIOD_S, -1.0)
    with pytest.raises(ValueError):
        Pacer(0.0)
