"""The CI's shared-memory cleanup beside running DDS processes (real Fast DDS): a publisher in a child process
and a subscriber here keep talking through bvi_cli.processes.remove_stale_shm, which removes a stale file;
`rm /dev/shm/fastrtps_*`, what the CI did before, cut them off (measured; not repeated here: it would cut off
every other test's processes on the host too)."""
import sys
from pathlib import Path

import pytest

from tests.conftest import requires_ros
from tests.ros.helpers import InProcessNode, start, stop
from tests.ros.test_command_auth import _env

pytestmark = [requires_ros, pytest.mark.ros]

PUBLISHER = """
import rclpy
from std_msgs.msg import Float64MultiArray
rclpy.init(); n = rclpy.create_node("shm_probe_pub")
p = n.create_publisher(Float64MultiArray, "/shm_probe", 10)
m = Float64MultiArray(); m.data = [1.0] * 1000
while rclpy.ok():
    p.publish(m); rclpy.spin_once(n, timeout_sec=0.05)
"""


def test_messages_go_on_through_the_cleanup(tmp_path):
    from std_msgs.msg import Float64MultiArray

    from bvi_cli.processes import remove_stale_shm
    pub = start([sys.executable, "-c", PUBLISHER], _env(), tmp_path / "pub.log")
    sub = None
    stale = Path("/dev/shm/fastrtps_bvi_test_stale_segment")
    try:
        sub = InProcessNode("shm_probe_sub")
        got = []
        sub.node.create_subscription(Float64MultiArray, "/shm_probe", got.append, 10)
        assert sub.spin_until(lambda: len(got) >= 20, 60), (tmp_path / "pub.log").read_text()
        stale.write_bytes(b"")
        removed = remove_stale_shm()
        assert str(stale) in removed and not stale.exists()
        before = len(got)
        assert sub.spin_until(lambda: len(got) >= before + 20, 30)
    finally:
        stale.unlink(missing_ok=True)
        if sub is not None:
            sub.close()
        stop(pub)
