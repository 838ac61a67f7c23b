"""Another ROS tool on the domain (docs/INTEROP.md): subscribes to /atr/torque_command (reliable,
transient_local, depth 1) and /acoustics/bpf_harmonics, /rotor/blade_state (reliable, keep_last 10);
prints one line per message: TOPIC control_step revolution."""
import sys

import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from bvi_msgs.msg import AtrCommand, BladeState, BpfHarmonics

rclpy.init()
node = rclpy.create_node("external_subscriber")
latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
stream = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
out = lambda topic, m, rev: print(f"{topic} {m.control_step} {rev}", flush=True)
node.create_subscription(AtrCommand, "/atr/torque_command", lambda m: out("command", m, -1), latched)
node.create_subscription(BpfHarmonics, "/acoustics/bpf_harmonics", lambda m: out("harmonics", m, m.revolution), stream)
node.create_subscription(BladeState, "/rotor/blade_state", lambda m: out("blade_state", m, m.revolution), stream)
try:
    rclpy.spin(node)
except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
    pass
sys.exit(0)
