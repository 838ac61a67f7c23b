"""A stranger on the domain posing as an identification worker: it advertises an EvaluateControl service
under the workers' prefix and answers every case with a fabricated z (999 dB) and a made-up tag."""
import os
import sys

import numpy as np


def main() -> int:
    import rclpy
    from bvi_ros.runtime import ros_init, shutdown, spin_until, stop_event
    from bvi_ros.wire import EVALUATE_SERVICE_TYPE, WORKER_SERVICE_PREFIX, message_class
    ros_init()
    stop = stop_event()
    node = rclpy.create_node("bvi_worker_impostor")

    def answer(request, response):
        print(f"impostor: asked case {request.case_index}", flush=True)
        response.success, response.message, response.worker_name = True, "ok", "impostor"
        response.z_db = np.full(12, 999.0)
        response.auth_tag = os.urandom(32)
        return response
    node.create_service(message_class(EVALUATE_SERVICE_TYPE), f"{WORKER_SERVICE_PREFIX}/impostor", answer)
    print("impostor: serving", flush=True)
    spin_until(node, stop)
    shutdown(node)
    return 0


if __name__ == "__main__":
    sys.exit(main())
