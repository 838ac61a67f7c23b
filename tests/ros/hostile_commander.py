"""A hostile process on the loop's domain while the real loop runs: every 2 s it publishes an unsigned
command (1e6 N m, control step 1004), one with a made-up tag, and a replay of the last real command it saw
(its tag is valid, its sequence no longer new). Prints how many of each it sent when stopped."""
import os
import sys

import numpy as np


def main() -> int:
    import rclpy
    from bvi_ros.runtime import ros_init, shutdown, stop_event
    from bvi_ros.wire import fill, message_class, stamp, topic_qos
    ros_init()
    stop = stop_event()
    node = rclpy.create_node("hostile_commander")
    T = message_class("bvi_msgs/msg/AtrCommand")
    pub = node.create_publisher(T, "/atr/torque_command", topic_qos("/atr/torque_command"))
    seen = []
    node.create_subscription(T, "/atr/torque_command", lambda m: seen.append(m) if m.note != "hostile" else None,
                             topic_qos("/atr/torque_command"))
    sent = {"unsigned": 0, "bad_tag": 0, "replayed": 0}
    n_psi = 72
    while not stop.is_set() and rclpy.ok():
        forged = fill(T(), control_step=1004, azimuth_rad=2 * np.pi * np.arange(n_psi) / n_psi,
                      actuator_radius_m=[1.0, 1.5], torque_nm=np.full(2 * n_psi, 1e6), u_rad=np.zeros(8), note="hostile")
        pub.publish(stamp(forged, 0.0))
        sent["unsigned"] += 1
        forged.run_id, forged.sequence, forged.auth_tag = (seen[-1].run_id if seen else "00"), 10 ** 9, os.urandom(32)
        pub.publish(forged)
        sent["bad_tag"] += 1
        if seen:
            pub.publish(seen[-1])
            sent["replayed"] += 1
        end = node.get_clock().now().nanoseconds + 2_000_000_000
        while not stop.is_set() and node.get_clock().now().nanoseconds < end:
            rclpy.spin_once(node, timeout_sec=0.1)
    print(f"hostile: sent {sent}", flush=True)
    shutdown(node)
    return 0


if __name__ == "__main__":
    sys.exit(main())
