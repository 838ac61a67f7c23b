"""bvi_ros.diagnostics: the timing statistics and levels a node reports on /diagnostics, with an injected
clock (no wall-clock thresholds), and the DiagnosticArray they become."""
import math
import os

import pytest

from bvi_ros.diagnostics import TimingStats
from tests.conftest import requires_ros


class Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def _run(stats, clock, periods):
    stats.tick()
    for p in periods:
        clock.t += p
        stats.tick()


def test_rate_jitter_and_misses_against_the_deadline():
    clock = Clock()
    s = TimingStats(deadline_s=0.0576, clock=clock)
    periods = [0.0576] * 98 + [0.0576 * 1.4, 0.0576 * 1.6]  # the second is late by more than half a period
    _run(s, clock, periods)
    v = s.values()
    assert v["ticks"] == 101 and v["deadline_misses"] == 1
    assert v["rate_hz"] == pytest.approx(100 / sum(periods))
    assert v["period_jitter_p50_ms"] == pytest.approx(0.0, abs=1e-9)
    assert 0.0 < v["period_jitter_p99_ms"] <= 0.6 * 57.6
    assert s.level(10.0) == 1  # WARN: a miss since the last report
    assert s.level(10.0) == 0  # reported once; 1 of 100 periods is not an ERROR


def test_idle_ticks_are_measured_against_the_period_they_were_due_after():
    """A loop that idles on purpose (the rotor after idle_after_revolutions) is neither late nor jittery."""
    clock = Clock()
    s = TimingStats(deadline_s=0.05, clock=clock)
    _run(s, clock, [0.05] * 10)
    for _ in range(10):
        clock.t += 5.0
        s.tick(expected_s=5.0)
    v = s.values()
    assert v["deadline_misses"] == 0
    assert v["period_jitter_p99_ms"] == pytest.approx(0.0, abs=1e-6)
    clock.t += 5.0
    s.tick()  # due after the deadline: 100 periods late
    assert s.values()["deadline_misses"] == 1 and s.values()["period_jitter_p99_ms"] > 100.0


def test_a_slow_loop_is_an_error_and_a_silent_one_stale():
    clock = Clock()
    s = TimingStats(deadline_s=0.05, clock=clock)
    _run(s, clock, [0.05] * 8 + [0.2] * 2)  # 2 of 10 periods late
    assert s.values()["deadline_misses"] == 2
    assert s.level(10.0) == 2
    clock.t += 11.0
    assert s.level(10.0) == 3


def test_compute_and_latency_percentiles_and_no_samples():
    clock = Clock()
    s = TimingStats(clock=clock)
    v = s.values()
    assert all(math.isnan(v[k]) for k in ("rate_hz", "compute_p50_ms", "latency_p99_ms"))
    assert s.level(10.0) == 3  # nothing happened yet
    for ms in range(1, 101):
        s.compute(ms * 1e-3)
        s.latency(2 * ms * 1e-3)
    v = s.values()
    assert v["compute_p50_ms"] == pytest.approx(50.5)
    assert v["compute_max_ms"] == pytest.approx(100.0)
    assert v["latency_p99_ms"] == pytest.approx(2 * 99.01, rel=1e-3)
    assert s.level(10.0) == 0


def test_run_latency_keeps_the_bursts_the_window_forgets():
    """A burst of 50 latencies of 0.9 s among 2000 of 5 ms, the burst first: the rolling window (the last 1000)
    reads 5 ms at p99; the run-wide p99 sees the burst (2.5 % of the samples > 1 %) within its 6 % bins, its
    max is the burst's, and a run without the burst keeps p99 at 5 ms. Mutations: the histogram reset with
    the window, a percentile read from the bin's lower edge (below the samples), the max not kept."""
    s = TimingStats(window=1000, clock=Clock())
    assert math.isnan(s.values()["latency_run_p99_ms"])
    for x in [0.9] * 50 + [0.005] * 1950:
        s.latency(x)
    v = s.values()
    assert v["latency_p99_ms"] == pytest.approx(5.0)
    assert 900.0 <= v["latency_run_p99_ms"] <= 900.0 * 1.06 and v["latency_run_max_ms"] == pytest.approx(900.0)
    assert v["latency_run_samples"] == 2000
    quiet = TimingStats(clock=Clock())
    for x in [0.005] * 2000:
        quiet.latency(x)
    assert 5.0 <= quiet.values()["latency_run_p99_ms"] <= 5.0 * 1.06


def test_no_deadline_measures_jitter_around_the_median():
    clock = Clock()
    s = TimingStats(clock=clock)
    _run(s, clock, [1.0, 1.0, 1.0, 3.0])
    v = s.values()
    assert v["deadline_misses"] == 0
    assert v["period_jitter_p50_ms"] == pytest.approx(0.0)
    assert v["period_jitter_p99_ms"] == pytest.approx(1940.0)  # |3 - 1| s at numpy's linear 99th percentile


@requires_ros
def test_diagnostic_array_of_a_node():
    """The DiagnosticArray a node publishes: one status named after the node, its level and every value."""
    import rclpy

    from bvi_ros.diagnostics import DiagnosticsPublisher
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=int(os.environ.get("ROS_DOMAIN_ID", "42")))
    try:
        node = rclpy.create_node("diag_probe", context=ctx)
        clock = Clock()
        s = TimingStats(deadline_s=0.05, clock=clock)
        _run(s, clock, [0.05] * 19 + [0.2])  # 1 late period of 20: WARN
        msg = DiagnosticsPublisher(node, s).message()
        (status,) = msg.status
        assert status.name == "diag_probe: timing" and status.level == b"\x01" and status.message == "WARN"
        values = {kv.key: float(kv.value) for kv in status.values}
        assert values["deadline_misses"] == 1.0 and values["ticks"] == 21.0
        assert set(values) == set(s.values())
        node.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)
