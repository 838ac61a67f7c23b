"""A stranger on the domain posing as an identification worker: it serves an EvaluateControl action under
the workers' prefix and answers every goal with a fabricated z (999 dB) and a made-up tag."""
import os
import sys

import numpy as np


def main() -> int:
    import rclpy
    from rclpy.action import ActionServer
    from bvi_ros.runtime import ros_init, shutdown, spin_until, stop_event
    from bvi_ros.wire import EVALUATE_ACTION_TYPE, WORKER_ACTION_PREFIX, message_class
    ros_init()
    stop = stop_event()
    node = rclpy.create_node("bvi_worker_impostor")
    action = message_class(EVALUATE_ACTION_TYPE)

    def answer(goal_handle):
        print(f"impostor: asked case {goal_handle.request.case_index}", flush=True)
        goal_handle.succeed()
        return action.Result(success=True, message="ok", worker_name="impostor", z_db=np.full(12, 999.0),
                             auth_tag=os.urandom(32))
    server = ActionServer(node, action, f"{WORKER_ACTION_PREFIX}/impostor", answer)
    print("impostor: serving", flush=True)
    spin_until(node, stop)
    server.destroy()
    shutdown(node)
    return 0


if __name__ == "__main__":
    sys.exit(main())
