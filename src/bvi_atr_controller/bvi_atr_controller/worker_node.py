"""Identification worker: serves bvi_msgs/srv/EvaluateControl at /bvi/evaluate_control/<worker_name>,
one open-loop case per call (rotor simulator + inverse + acoustics through the controller's plant).

    python -m bvi_atr_controller.worker_node --ros-args -p worker_name:=w1 -p case_file:=... -p plant:=rotor
Workers may run on other hosts of the same ROS domain; the farm client discovers them by service name.
"""
import os
import socket
import sys
import time

import numpy as np

from bvi_ros.wire import EVALUATE_SERVICE_TYPE, WORKER_SERVICE_PREFIX, message_class
from bvi_ros.runtime import ParameterError, declare, interruptible, node_main, parse_overrides

PARAMETERS = [
    ("worker_name", "", "service suffix; empty = <host>_<pid>", None),
    ("config_file", "", "controller YAML; empty = the package's config/controller.yaml", None),
    ("config_overrides", "", "YAML mapping of dotted controller-config keys, e.g. '{plant.model: full}'", None),
    ("case_file", "", "rotor case YAML; empty = the rotor package's default case", None),
    ("plant", "rotor", "what a case evaluates: the rotor + acoustics plant, or the controller's synthetic one",
     ("rotor", "synthetic")),
    # Choice: nice 10 by default, as the rotor's solver process: identification is background work, and
    # the paced loop (rotor, acoustics, controller at nice 0) takes the cores first.
    ("nice", 10, "scheduling-priority offset of this worker (higher = lower priority)", (0, 19)),
    ("command_key_file", "", "this run's key file (bvi_ros.command_auth; the launcher passes its own): only "
     "requests signed with it are served, and every answer is signed; empty = serve anyone, answers unsigned "
     "(a controller with a key refuses them)", None),
]


class WorkerNode:
    def __init__(self, args):
        import rclpy
        from rclpy.callback_groups import MutuallyExclusiveCallbackGroup

        from .config import ConfigError, load_config
        from .driver import build_plant
        # node name "bvi_worker" (the launcher remaps it to bvi_worker_<name> with -r __node:=...)
        self.node = rclpy.create_node("bvi_worker")
        self.p = declare(self.node, PARAMETERS)
        name = self.p["worker_name"] or f"{socket.gethostname()}_{os.getpid()}".replace("-", "_").replace(".", "_")
        if not name.replace("_", "").isalnum():
            raise ParameterError(f"parameter 'worker_name' = {name!r}: letters, digits and '_' only")
        self.name = name
        if self.p["nice"]:
            os.nice(self.p["nice"])
        try:
            cfg = load_config(self.p["config_file"] or None, parse_overrides(self.p["config_overrides"]))
        except ConfigError as exc:
            raise ParameterError(f"parameter 'config_file': {exc}") from None
        try:
            from .database import wire_key
            self.evaluate, key, _ = build_plant(self.p["plant"], cfg, self.p["case_file"] or None, need_inverse=False)
            self.key = wire_key(key)
        except ValueError as exc:  # CaseError and friends are ValueErrors naming file/key/value
            raise ParameterError(f"parameter 'case_file': {exc}") from None
        self.model = cfg.model
        self.auth = None
        if self.p["command_key_file"]:
            from bvi_ros.command_auth import CommandAuthError, ServiceAuth, load_key_file
            try:
                self.auth = ServiceAuth(load_key_file(self.p["command_key_file"]))
            except CommandAuthError as exc:
                raise ParameterError(f"parameter 'command_key_file': {exc}") from None
        self.refused = 0  # requests not signed with the run's key
        self.service_name = f"{WORKER_SERVICE_PREFIX}/{name}"
        self.node.create_service(message_class(EVALUATE_SERVICE_TYPE), self.service_name, self._evaluate,
                                 callback_group=MutuallyExclusiveCallbackGroup())
        self.n_served = 0
        print(f"worker {name}: serving {self.service_name} (plant key {self.key}, model {self.model}; requests "
              + ("authenticated)" if self.auth else "NOT authenticated: no command_key_file)"), flush=True)

    def _evaluate(self, request, response):
        """One case; with a key, an unsigned or foreign request is refused before any work, and the answer
        is signed last (its tag covers the request and every answer field)."""
        response = self._answer(request, response)
        if self.auth is not None:
            self.auth.sign_response(request, response)
        return response

    def _answer(self, request, response):
        t0 = time.perf_counter()
        response.worker_name = self.name
        why = self.auth.check_request(request) if self.auth is not None else ""
        if why:
            self.refused += 1
            response.success, response.message = False, f"worker {self.name} refused the request: {why}"
            print(f"worker {self.name}: refused case {request.case_index} ({why}); {self.refused} refused in all",
                  flush=True)
            return response
        if request.case_key != self.key or request.model != self.model:
            response.success = False
            response.message = (f"worker {self.name} evaluates plant {self.key!r} model {self.model!r}; request "
                                f"was for {request.case_key!r} model {request.model!r}")
            return response
        try:
            with interruptible():
                result = self.evaluate(np.asarray(request.u_rad, dtype=float))
        except Exception as exc:  # reported to the client, which stops the database with this message
            response.success = False
            response.message = f"case {request.case_index}: {type(exc).__name__}: {exc}"
            return response
        z = np.asarray(getattr(result, "z_db", result), dtype=float).reshape(-1)
        response.z_db = z
        response.bvispl_db = float(getattr(result, "bvispl_db", np.nan))
        response.oaspl_db = float(getattr(result, "oaspl_db", np.nan))
        response.success = bool(np.all(np.isfinite(z)))
        response.message = "ok" if response.success else "non-finite z"
        response.compute_s = time.perf_counter() - t0
        self.n_served += 1
        print(f"worker {self.name}: case {request.case_index} in {response.compute_s:.2f} s", flush=True)
        return response

    def run(self, stop):
        from bvi_ros.runtime import spin_until
        spin_until(self.node, stop)


def main(argv=None) -> int:
    return node_main(WorkerNode, "bvi_worker", argv)


if __name__ == "__main__":
    sys.exit(main())
