"""The acoustics node's start (AcousticsNode._readers_ready): it answers no revolution until
wait_for_subscribers readers are matched to its harmonics writer, or wait_for_subscribers_s after the first
revolution came; once it answers it does not wait again (a reader that leaves later does not stop it)."""
import time
from types import SimpleNamespace

import pytest

from tests.conftest import requires_ros

pytestmark = [requires_ros, pytest.mark.ros]


def _node(wait, wait_s, matched, names="", readers=()):
    from bvi_acoustics.node import AcousticsNode
    n = AcousticsNode.__new__(AcousticsNode)  # no ROS node: only what _readers_ready uses
    n.p = {"wait_for_subscribers": wait, "wait_for_subscribers_s": wait_s, "wait_for_reader_nodes": names}
    n.pub_harm = n.pub_signals = n.pub_map = SimpleNamespace(get_subscription_count=lambda: matched[0])
    n.node = SimpleNamespace(get_subscriptions_info_by_topic=lambda topic: [SimpleNamespace(node_name=r)
                                                                             for r in readers])
    n._readers_ok, n._readers_since = False, None
    return n


def test_waits_for_the_matched_readers_then_for_good():
    matched = [1]
    n = _node(2, 60.0, matched)
    assert not n._readers_ready() and not n._readers_ready()
    matched[0] = 2
    assert n._readers_ready()
    matched[0] = 0
    assert n._readers_ready()


def test_waits_at_most_wait_for_subscribers_s():
    n = _node(3, 0.2, [0])
    assert not n._readers_ready()
    time.sleep(0.3)
    assert n._readers_ready()


def test_no_wait_by_default():
    assert _node(0, 30.0, [0])._readers_ready()


def test_waits_for_the_named_readers_too():
    """The count made up by other readers (a second launch's controller and monitor) before the recorder's
    match: not ready until the named recorder subscribes."""
    readers, matched = ["bvi_launch_monitor", "bvi_atr_controller"], [2]
    n = _node(2, 60.0, matched, names="bvi_recorder", readers=readers)
    assert not n._readers_ready()
    readers.append("bvi_recorder")
    assert not n._readers_ready()  # on the graph, not yet matched to the writers
    matched[0] = 3
    assert n._readers_ready()
