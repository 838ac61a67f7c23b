"""The rotor node's start (real process; coarse case, uniform inflow): with wait_for_surface_subscribers it
publishes no revolution until that many readers are matched to its /rotor/surface_pressure writer, besides
the /rotor/blade_state readers of wait_for_subscribers (a reader of one topic matched says nothing of the same
process's reader of another: a surface missed at revolution 0 left the acoustics without one for
surface_every revolutions), and until the wait_for_reader_nodes subscribe (a count made up by other
processes' readers says nothing of the recorder's)."""
import sys

import pytest

from tests.conftest import requires_ros
from tests.ros.helpers import start, stop
from tests.ros.test_command_auth import COARSE, _env
from tests.ros.test_watchdog import Observer

pytestmark = [requires_ros, pytest.mark.ros]


class Reader(Observer):
    """A /rotor/blade_state reader that can add a /rotor/surface_pressure one."""

    def read_surface(self):
        from bvi_ros.wire import message_class, topic_qos
        self.node.create_subscription(message_class("bvi_msgs/msg/SurfacePressure"), "/rotor/surface_pressure",
                                      lambda msg: None, topic_qos("/rotor/surface_pressure"))


def test_no_revolution_before_the_surface_reader_is_matched(tmp_path):
    log = tmp_path / "rotor.log"
    rotor = start([sys.executable, "-m", "bvi_rotor_sim.node", "--ros-args", "-p", f"case_file:={COARSE}",
                   "-p", "inflow:=uniform", "-p", "revolution_period_s:=0.05", "-p", "wait_for_subscribers:=1",
                   "-p", "wait_for_surface_subscribers:=1", "-p", "wait_for_subscribers_s:=120.0"], _env(), log)
    reader = None
    try:
        reader = Reader()
        # the blade-state reader alone: the rotor solves its baseline (seconds), then must go on waiting
        assert reader.spin_until(lambda: "solved control step 0" in log.read_text(), 240), log.read_text()[-2000:]
        reader.spin_until(lambda: False, 5.0)
        assert not reader.states, log.read_text()[-2000:]
        reader.read_surface()
        assert reader.spin_until(lambda: len(reader.states) >= 3, 60), log.read_text()[-2000:]
        assert reader.states[0].revolution == 0
    finally:
        if reader is not None:
            reader.close()
        stop(rotor)


def test_no_revolution_before_the_named_reader_subscribes(tmp_path):
    log = tmp_path / "rotor.log"
    rotor = start([sys.executable, "-m", "bvi_rotor_sim.node", "--ros-args", "-p", f"case_file:={COARSE}",
                   "-p", "inflow:=uniform", "-p", "revolution_period_s:=0.05", "-p", "wait_for_subscribers:=1",
                   "-p", "wait_for_surface_subscribers:=1", "-p", "wait_for_reader_nodes:=test_named_reader",
                   "-p", "wait_for_subscribers_s:=120.0"], _env(), log)
    other = named = None
    try:
        other = Reader()  # makes up both counts, but is not the named reader
        other.read_surface()
        assert other.spin_until(lambda: "solved control step 0" in log.read_text(), 240), log.read_text()[-2000:]
        other.spin_until(lambda: False, 5.0)
        assert not other.states, log.read_text()[-2000:]
        named = Reader("test_named_reader")
        named.read_surface()
        assert named.spin_until(lambda: len(named.states) >= 3, 60), log.read_text()[-2000:]
        assert named.states[0].revolution == 0
    finally:
        for r in (other, named):
            if r is not None:
                r.close()
        stop(rotor)
