"""The acoustics node at shutdown (AcousticsNode._flush_map, with stand-ins for its mapper process and its
noise-map writer): the map in flight is waited for, published for its revolution and for those that fell
due on the same surface meanwhile, and acknowledged; one that does not finish within map_flush_s is
reported and not published."""
import pytest

from tests.conftest import requires_ros

pytestmark = [requires_ros, pytest.mark.ros]


class _Mapper:
    def __init__(self, polls_until_done: int):
        self.polls, self.until = 0, polls_until_done

    def poll(self):
        from bvi_ros.background import Outcome
        self.polls += 1
        if self.polls < self.until:
            return None
        return Outcome(5, True, {"bvispl_db": [101.0], "oaspl_db": [110.0]}, wall_s=0.1)


class _Writer:
    def __init__(self):
        self.published, self.acked = [], False

    def publish(self, msg):
        self.published.append(msg)

    def wait_for_all_acked(self, timeout):
        self.acked = True
        return True


class _Log:
    def __init__(self):
        self.lines = []

    def info(self, text):
        self.lines.append(text)

    warning = error = info


def _node(monkeypatch, polls_until_done, flush_s):
    import rclpy
    from types import SimpleNamespace

    from bvi_acoustics.node import AcousticsNode
    monkeypatch.setattr(rclpy, "ok", lambda *a, **k: True)
    n = AcousticsNode.__new__(AcousticsNode)  # no ROS node: only what _flush_map and _map use
    log = _Log()
    n.node = SimpleNamespace(get_logger=lambda: log)
    n.p = {"map_flush_s": flush_s}
    n.mapper, n.pub_map = _Mapper(polls_until_done), _Writer()
    n._map_job = (5, 1, 0.29, object())  # (revolution, control step, t_sim, source) in the mapper
    n._map_wanted, n._last_map = None, None
    n._map_waiters = [(6, 1, 0.35)]  # fell due on the same surface while it computed
    return n, log


def test_the_map_in_flight_is_published_at_shutdown(monkeypatch):
    n, log = _node(monkeypatch, polls_until_done=20, flush_s=10.0)
    n._flush_map()
    assert [(m.revolution, m.control_step) for m in n.pub_map.published] == [(5, 1), (6, 1)]
    assert list(n.pub_map.published[0].bvispl_db) == [101.0]
    assert n.pub_map.acked and n._map_job is None
    assert any("noise map of revolution 5" in line for line in log.lines)


def test_a_map_that_does_not_finish_in_time_is_reported(monkeypatch):
    n, log = _node(monkeypatch, polls_until_done=10 ** 9, flush_s=0.2)
    n._flush_map()
    assert n.pub_map.published == []
    assert any("not finished within map_flush_s 0.2 s" in line for line in log.lines)
