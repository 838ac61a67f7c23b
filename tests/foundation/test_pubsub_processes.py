"""A publisher and a subscriber in two separate processes exchange a bvi_msgs message."""
import subprocess
import textwrap

import pytest

from tests.conftest import requires_ros

pytestmark = [requires_ros, pytest.mark.ros]

PUBLISHER = textwrap.dedent("""
    import time, rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy, DurabilityPolicy
    from bvi_msgs.msg import AtrCommand
    rclpy.init()
    node = rclpy.create_node("test_publisher")
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    pub = node.create_publisher(AtrCommand, "/atr/torque_command", qos)
    msg = AtrCommand(control_step=7, u_rad=[0.001 * k for k in range(8)],
                     torque_nm=[0.5] * 360, actuator_radius_m=[1.5, 1.8])
    msg.header.frame_id = "rotor_hub"
    end = time.time() + 20
    while time.time() < end:
        pub.publish(msg)
        rclpy.spin_once(node, timeout_sec=0.2)
""")

SUBSCRIBER = textwrap.dedent("""
    import sys, time, rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy, DurabilityPolicy
    from bvi_msgs.msg import AtrCommand
    rclpy.init()
    node = rclpy.create_node("test_subscriber")
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    got = []
    node.create_subscription(AtrCommand, "/atr/torque_command", got.append, qos)
    end = time.time() + 18
    while not got and time.time() < end:
        rclpy.spin_once(node, timeout_sec=0.2)
    if not got:
        sys.exit(1)
    m = got[0]
    print("RECEIVED", m.control_step, len(m.torque_nm), m.u_rad[7], m.header.frame_id)
""")


def test_custom_message_between_processes(ros_env, python_exe):
    publisher = subprocess.Popen([python_exe, "-c", PUBLISHER], env=ros_env,
                                 stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        result = subprocess.run([python_exe, "-c", SUBSCRIBER], env=ros_env, capture_output=True,
                                text=True, timeout=40)
    finally:
        publisher.terminate()
        publisher.wait(timeout=10)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "RECEIVED 7 360 0.007 rotor_hub" in result.stdout
