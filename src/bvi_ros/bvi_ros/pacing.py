"""The wall-clock schedule of a loop that keeps a fixed period: the rotor's revolutions at `pace` x real time.

Pass k is due at t0 + k * period_s. A pass published more than late_fraction of a period after it was due
is late (counted). Choice: a pass more than one whole period late re-anchors the schedule at its own
publication, so that a stall is followed by no burst of catch-up passes (a subscriber sees one long gap,
as from a real rotor's telemetry, not a flood). The clock is injected (tests). No ROS here.
"""
import time


class Pacer:
    def __init__(self, period_s: float, late_fraction: float = 0.5, clock=time.monotonic):
        if not period_s > 0.0:
            raise ValueError(f"period_s {period_s}: must be > 0")
        self.period_s, self.late_fraction, self.clock = float(period_s), float(late_fraction), clock
        self.next_due_s = None
        self.passes = 0
        self.late = 0
        self.worst_lateness_s = 0.0

    @staticmethod
    def for_pace(revolution_period_s: float, pace: float, **kw):
        """A Pacer of one revolution at `pace` x real time; None for pace 0 (as fast as possible)."""
        if pace < 0.0:
            raise ValueError(f"pace {pace}: must be >= 0")
        return Pacer(revolution_period_s / pace, **kw) if pace > 0.0 else None

    def due(self) -> bool:
        """True when the next pass is due (the first pass is due at once)."""
        return self.next_due_s is None or self.clock() >= self.next_due_s

    def wait_s(self) -> float:
        """Seconds until the next pass is due (0 when it is due)."""
        return 0.0 if self.next_due_s is None else max(0.0, self.next_due_s - self.clock())

    def passed(self) -> float:
        """Record a pass published now; returns its lateness (s) against when it was due."""
        now = self.clock()
        if self.next_due_s is None:
            self.next_due_s = now
        lateness = now - self.next_due_s
        self.passes += 1
        if lateness > self.late_fraction * self.period_s:
            self.late += 1
        self.worst_lateness_s = max(self.worst_lateness_s, lateness)
        self.next_due_s += self.period_s
        if lateness > self.period_s:
            self.next_due_s = now + self.period_s
        return lateness

    def values(self) -> dict:
        """For /diagnostics: late passes, their share, the worst lateness."""
        return {"late_revolutions": float(self.late),
                "late_share": self.late / self.passes if self.passes else float("nan"),
                "worst_lateness_ms": self.worst_lateness_s * 1e3}
