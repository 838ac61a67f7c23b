"""A stand-in for the loop's controller: publishes one command signed with the run's key, then either waits
to be killed (`kill`) or, once the file `finish_flag` exists, reports a normal end on /atr/status and
exits cleanly (`finish`).

    python fake_controller.py KEY_FILE STEP TORQUE_NM N_PSI kill|finish [FINISH_FLAG]
"""
import os
import sys
import time

import numpy as np


def main(key_file, step, torque_nm, n_psi, mode, flag=None) -> int:
    import rclpy
    from bvi_ros.command_auth import CommandSigner, load_key_file
    from bvi_ros.wire import fill, message_class, stamp, topic_qos
    rclpy.init()
    node = rclpy.create_node("fake_controller")
    T = lambda n: message_class(f"bvi_msgs/msg/{n}")
    pub = node.create_publisher(T("AtrCommand"), "/atr/torque_command", topic_qos("/atr/torque_command"))
    status = node.create_publisher(T("ControlStatus"), "/atr/status", topic_qos("/atr/status"))
    msg = fill(T("AtrCommand")(), control_step=step, azimuth_rad=2 * np.pi * np.arange(n_psi) / n_psi,
               actuator_radius_m=[1.0, 1.5], torque_nm=np.full(2 * n_psi, torque_nm), u_rad=np.zeros(8), note="fake")
    signer = CommandSigner(load_key_file(key_file))
    signer.sequence = step - 1  # one run key, several stand-ins: each continues the sequence (sequence = step)
    pub.publish(signer.sign(stamp(msg, 0.0)))
    print("commanded", flush=True)
    while mode == "kill" or not os.path.exists(flag):
        rclpy.spin_once(node, timeout_sec=0.1)
    end = fill(T("ControlStatus")(), control_step=step, u_rad=np.zeros(8), z_db=np.zeros(12), cost=1.0)
    end.state, end.message = "finished", "fake controller done"
    status.publish(stamp(end, 0.0))
    time.sleep(0.5)
    node.destroy_node()
    rclpy.shutdown()
    print("finished", flush=True)
    return 0


if __name__ == "__main__":
    a = sys.argv[1:]
    sys.exit(main(a[0], int(a[1]), float(a[2]), int(a[3]), a[4], a[5] if len(a) > 5 else None))
