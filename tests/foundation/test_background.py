"""bvi_ros.background.BackgroundProcess: requests answered in a child process while the caller polls, a
budget that stops a request, errors as one line, a lower priority, the child gone with close()."""
import functools
import os
import time

import pytest

from bvi_ros.background import BackgroundProcess


class Target:
    def __init__(self, offset):
        self.offset = offset

    def add(self, x):
        return x + self.offset

    def sleep(self, s):
        time.sleep(s)
        return s

    def fail(self):
        raise ValueError("bad input 7")

    def nice(self):
        return os.nice(0)

    def pid(self):
        return os.getpid()


def _wait(bp, timeout_s=60.0):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        out = bp.poll()
        if out is not None:
            return out
        time.sleep(0.01)
    raise AssertionError("no answer")


@pytest.fixture
def bp():
    b = BackgroundProcess(functools.partial(Target, 10), nice=5)
    yield b
    b.close()


def test_answers_in_order_and_poll_does_not_wait(bp):
    bp.submit("a", "sleep", 0.5)
    t0 = time.perf_counter()
    assert bp.poll() is None and not bp.idle
    assert time.perf_counter() - t0 < 0.1  # polling a running request returns at once
    out = _wait(bp)
    assert out.ok and out.tag == "a" and out.value == 0.5 and out.wall_s >= 0.5
    bp.submit("b", "add", 5)
    out = _wait(bp)
    assert out.ok and out.value == 15 and bp.idle
    with pytest.raises(RuntimeError):
        bp.submit("c", "sleep", 0.2)
        bp.submit("d", "sleep", 0.2)


def test_errors_come_back_as_one_line(bp):
    bp.submit("f", "fail")
    out = _wait(bp)
    assert not out.ok and "ValueError: bad input 7" in out.error and "\n" not in out.error


def test_lower_priority_and_another_process(bp):
    bp.submit("n", "nice")
    assert _wait(bp).value == os.nice(0) + 5
    bp.submit("p", "pid")
    assert _wait(bp).value != os.getpid()


def test_budget_stops_the_request_and_a_fresh_child_serves_the_next(bp):
    bp.submit("p", "pid")
    first = _wait(bp).value
    bp.submit("slow", "sleep", 30.0, budget_s=0.5)
    t0 = time.monotonic()
    out = _wait(bp)
    assert not out.ok and out.over_budget and time.monotonic() - t0 < 10.0
    assert bp.restarts == 1
    bp.submit("p", "pid")
    assert _wait(bp).value != first


def test_a_factory_that_fails_is_reported_at_the_first_request():
    b = BackgroundProcess(functools.partial(Target.__init__, None, 1, 2))  # wrong arity: TypeError in the child
    try:
        b.submit("x", "add", 1)
        out = _wait(b)
        assert not out.ok and "could not start" in out.error and "TypeError" in out.error
    finally:
        b.close()
