"""Timing diagnostics of a node on /diagnostics (diagnostic_msgs/DiagnosticArray, the ROS convention),
about once a second: rate and period jitter of its loop, compute per step, wall-clock latency, deadline
misses, with a level OK / WARN / ERROR / STALE.

TimingStats is free of ROS (its clock is injected, for tests); DiagnosticsPublisher wires it to a node.
Latency is wall time: header stamps are simulated time, so a node measures from the DDS source timestamp of
the message it answers (the publisher's wall clock, the same host's) to its own publication.
"""
import collections
import time

import numpy as np

DIAGNOSTICS_TOPIC = "/diagnostics"
LEVELS = ("OK", "WARN", "ERROR", "STALE")  # diagnostic_msgs/DiagnosticStatus levels 0, 1, 2, 3


# Run-wide latency histogram: log-spaced bins from 0.1 ms to 1000 s, 40 per decade (a percentile read from it
# is its bin's upper edge: at most 6 % above the sample, never below it)
_LAT_EDGES_S = np.logspace(-4, 3, 7 * 40 + 1)


class TimingStats:
    """Rolling samples (the last `window` of each kind) of a node's loop period, compute time and latency,
    and its deadline misses; latency also over the whole run (a histogram: the rolling window of a long run
    forgets its bursts). deadline_s: the period the loop must keep (a period longer than deadline_s * (1
    + late_fraction) is a miss); None: no deadline (rate and jitter are still reported)."""

    def __init__(self, deadline_s=None, late_fraction: float = 0.5, window: int = 1000, clock=time.monotonic):
        self.deadline_s = None if deadline_s is None else float(deadline_s)
        self.late_fraction = float(late_fraction)
        self.clock = clock
        self.periods_s = collections.deque(maxlen=window)
        self.jitter_s = collections.deque(maxlen=window)  # |period - the period it was due after|
        self.compute_s = collections.deque(maxlen=window)
        self.latency_s = collections.deque(maxlen=window)
        self._latency_counts = np.zeros(_LAT_EDGES_S.size + 1, dtype=np.int64)  # below, bins, above
        self._latency_max_s = 0.0
        self.ticks = 0
        self.misses = 0
        self._last_tick = None
        self.last_activity = None
        self._misses_reported = 0

    def tick(self, expected_s=None):
        """One pass of the node's loop (a revolution published, a control step taken); expected_s: the period
        this pass was due after, when not deadline_s (an idle loop ticking slower on purpose)."""
        now = self.clock()
        due = self.deadline_s if expected_s is None else float(expected_s)
        if self._last_tick is not None:
            period = now - self._last_tick
            self.periods_s.append(period)
            if due is not None:
                self.jitter_s.append(abs(period - due))
                if period > due * (1.0 + self.late_fraction):
                    self.misses += 1
        self._last_tick = self.last_activity = now
        self.ticks += 1

    def compute(self, seconds: float):
        self.compute_s.append(float(seconds))
        self.last_activity = self.clock()

    def latency(self, seconds: float):
        self.latency_s.append(float(seconds))
        self._latency_counts[np.searchsorted(_LAT_EDGES_S, float(seconds))] += 1
        self._latency_max_s = max(self._latency_max_s, float(seconds))
        self.last_activity = self.clock()

    def run_latency_ms(self, q: float) -> float:
        """The q-th percentile of every latency of the run (ms), as its histogram bin's upper edge."""
        n = int(self._latency_counts.sum())
        if n == 0:
            return float("nan")
        i = int(np.searchsorted(np.cumsum(self._latency_counts), q / 100.0 * n))
        edges = np.r_[_LAT_EDGES_S, np.inf]
        return float(min(edges[min(i, edges.size - 1)], self._latency_max_s)) * 1e3

    def values(self) -> dict:
        """Name -> value (floats in the unit the name says; NaN where there is no sample yet)."""
        def pct(xs, q):
            return float(np.percentile(np.asarray(xs), q)) * 1e3 if xs else float("nan")
        periods = np.asarray(self.periods_s)
        rate = 1.0 / float(periods.mean()) if periods.size else float("nan")
        # against the period each tick was due after; without a deadline, against the median period
        jitter = list(self.jitter_s) if self.jitter_s else list(np.abs(periods - np.median(periods))) if periods.size else []
        return {"rate_hz": rate, "period_jitter_p50_ms": pct(jitter, 50), "period_jitter_p99_ms": pct(jitter, 99),
                "deadline_misses": float(self.misses), "ticks": float(self.ticks),
                "compute_p50_ms": pct(self.compute_s, 50), "compute_max_ms": max(self.compute_s, default=float("nan")) * 1e3,
                "latency_p50_ms": pct(self.latency_s, 50), "latency_p99_ms": pct(self.latency_s, 99),
                "latency_run_p99_ms": self.run_latency_ms(99), "latency_run_max_ms": self._latency_max_s * 1e3 if self._latency_counts.any() else float("nan"),
                "latency_run_samples": float(self._latency_counts.sum())}

    def level(self, stale_after_s: float) -> int:
        """STALE when nothing happened for stale_after_s; ERROR when more than 10 % of the periods missed
        their deadline; WARN when a deadline was missed since the last report; OK otherwise."""
        now = self.clock()
        if self.last_activity is None or now - self.last_activity > stale_after_s:
            return 3
        new_misses = self.misses - self._misses_reported
        self._misses_reported = self.misses
        if self.periods_s and self.misses > 0.1 * len(self.periods_s):
            return 2
        return 1 if new_misses > 0 else 0


class DiagnosticsPublisher:
    """Publishes a node's TimingStats on /diagnostics every period_s (a timer of the node: it runs whenever
    the node's executor spins). Choice: stale after 10 s without activity, the rotor's idle tick (5 s) twice."""

    def __init__(self, node, stats: TimingStats, period_s: float = 1.0, stale_after_s: float = 10.0,
                 hardware_id: str = "", extra=None):
        """extra: () -> {name: float}, more values of the node's own (e.g. its Pacer's late revolutions)."""
        from diagnostic_msgs.msg import DiagnosticArray
        self.node, self.stats, self.stale_after_s = node, stats, float(stale_after_s)
        self.extra = extra
        self.hardware_id = hardware_id or node.get_name()
        self.pub = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        self.timer = node.create_timer(period_s, self.publish)

    def message(self):
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
        level = self.stats.level(self.stale_after_s)
        status = DiagnosticStatus(level=bytes([level]), name=f"{self.node.get_name()}: timing",
                                  message=LEVELS[level], hardware_id=self.hardware_id)
        values = {**self.stats.values(), **(self.extra() if self.extra else {})}
        status.values = [KeyValue(key=k, value=f"{v:.6g}") for k, v in values.items()]
        arr = DiagnosticArray()
        arr.header.stamp = self.node.get_clock().now().to_msg()
        arr.status = [status]
        return arr

    def publish(self):
        self.pub.publish(self.message())


def source_age_s(source_timestamp_ns) -> float:
    """Wall seconds since a DDS source timestamp (rclpy's MessageInfo "source_timestamp", ns since the epoch
    by the publisher's clock: the same host's, or synchronised)."""
    return time.time() - 1e-9 * float(source_timestamp_ns)
