"""Identification worker: serves the action bvi_msgs/action/EvaluateControl at
/bvi/evaluate_control/<worker_name>, one open-loop case per goal (rotor simulator + inverse + acoustics
through the controller's plant), with progress feedback, cancel and a signed result.

    python -m bvi_atr_controller.worker_node --ros-args -p worker_name:=w1 -p case_file:=... -p plant:=rotor
Workers may run on other hosts of the same ROS domain; the farm client discovers them by action name.
The case is computed in the worker's own case process (bvi_ros.background), so a cancelled goal stops at
once (that process is replaced) and the node answers cancel requests and publishes feedback meanwhile.
"""
import functools
import os
import socket
import sys
import threading
import time

import numpy as np

from bvi_ros.background import BackgroundProcess
from bvi_ros.wire import EVALUATE_ACTION_TYPE, WORKER_ACTION_PREFIX, message_class
from bvi_ros.runtime import ParameterError, declare, node_main, parse_overrides

PARAMETERS = [
    ("worker_name", "", "action name suffix; empty = <host>_<pid>", None),
    ("config_file", "", "controller YAML; empty = the package's config/controller.yaml", None),
    ("config_overrides", "", "YAML mapping of dotted controller-config keys, e.g. '{plant.model: full}'", None),
    ("case_file", "", "rotor case YAML; empty = the rotor package's default case", None),
    ("plant", "rotor", "what a case evaluates: the rotor + acoustics plant, or the controller's synthetic one",
     ("rotor", "synthetic")),
    # Choice: nice 10 by default, as the rotor's solver process: identification is background work, and
    # the paced loop (rotor, acoustics, controller at nice 0) takes the cores first.
    ("nice", 10, "scheduling-priority offset of this worker (higher = lower priority)", (0, 19)),
    ("cache_dir", "cache", "the run's cache folder (the controller's cache_dir): each case's fields go to "
     "<cache_dir>/identification/fields/<case key>.npz, what the rotor's reduced model is fitted to", None),
    ("save_fields", True, "save each rotor case's fields (BladeState arrays, surface pressure and panels)", None),
    ("feedback_period_s", 1.0, "period of the progress feedback of a goal being solved", (0.05, 3600.0)),
    ("command_key_file", "", "this run's key file (bvi_ros.command_auth; the launcher passes its own): only "
     "goals signed with it are accepted, and every result is signed; empty = serve anyone, results unsigned "
     "(a controller with a key refuses them)", None),
]


class CaseEvaluator:
    """The plant of one worker, in its case process: built there (the baseline loads at the first case)."""

    def __init__(self, plant: str, config_file, config_overrides: str, case_file):
        from .config import load_config
        from .driver import build_plant
        cfg = load_config(config_file, parse_overrides(config_overrides))
        plant = build_plant(plant, cfg, case_file, need_inverse=False)[0]
        # the rotor plant's evaluate gives its PlantOutput (z, levels, the solution); the synthetic plant is z only
        self.evaluate = getattr(plant, "evaluate", plant)

    def case(self, u_rad, fields_path=None):
        """(z_db, bvispl_db, oaspl_db) of one input; with fields_path, the solution's fields saved there
        (reduced.save_case_fields; a plant without a rotor solution saves none)."""
        result = self.evaluate(np.asarray(u_rad, dtype=float))
        if fields_path and getattr(result, "solution", None) is not None:
            from .reduced import save_case_fields
            save_case_fields(fields_path, u_rad, result.solution)
        z = np.asarray(getattr(result, "z_db", result), dtype=float).reshape(-1)
        return z, float(getattr(result, "bvispl_db", np.nan)), float(getattr(result, "oaspl_db", np.nan))


class WorkerNode:
    def __init__(self, args):
        import rclpy
        from rclpy.action import ActionServer, CancelResponse, GoalResponse
        from rclpy.callback_groups import ReentrantCallbackGroup

        from .config import ConfigError, load_config
        from .driver import plant_key_of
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
            self.key = wire_key(plant_key_of(self.p["plant"], cfg, self.p["case_file"] or None))
        except ValueError as exc:  # CaseError and friends are ValueErrors naming file/key/value
            raise ParameterError(f"parameter 'case_file': {exc}") from None
        self.model = cfg.model
        self.u_labels, self.z_labels = list(cfg.window.names()), cfg.z_labels()
        self.auth = None
        if self.p["command_key_file"]:
            from bvi_ros.command_auth import CommandAuthError, ServiceAuth, load_key_file
            try:
                self.auth = ServiceAuth(load_key_file(self.p["command_key_file"]))
            except CommandAuthError as exc:
                raise ParameterError(f"parameter 'command_key_file': {exc}") from None
        self.refused = 0  # goals not signed with the run's key
        self.n_served = self.n_canceled = 0
        self.stop = threading.Event()  # run()'s stop event once running
        self.cases = BackgroundProcess(self._factory(), nice=0)  # inherits this process's nice
        self.action = message_class(EVALUATE_ACTION_TYPE)
        self.action_name = f"{WORKER_ACTION_PREFIX}/{name}"
        self._accept, self._cancel = GoalResponse.ACCEPT, CancelResponse.ACCEPT
        self._reject = GoalResponse.REJECT
        # one case at a time (a lock: a second goal waits for the first); goal and cancel requests are
        # answered meanwhile (reentrant group, multi-threaded executor in run())
        self.server = ActionServer(self.node, self.action, self.action_name, self._execute,
                                   goal_callback=self._on_goal, cancel_callback=self._on_cancel,
                                   callback_group=ReentrantCallbackGroup())
        self._lock = threading.Lock()
        print(f"worker {name}: serving {self.action_name} (plant key {self.key}, model {self.model}; goals "
              + ("authenticated)" if self.auth else "NOT authenticated: no command_key_file)"), flush=True)

    def _factory(self):
        return functools.partial(CaseEvaluator, self.p["plant"], self.p["config_file"] or None,
                                 self.p["config_overrides"], self.p["case_file"] or None)

    def _on_goal(self, goal):
        """Refuse, before any work, a goal not signed with the run's key (when the worker has one)."""
        why = self.auth.check_request(goal) if self.auth is not None else ""
        if why:
            self.refused += 1
            print(f"worker {self.name}: refused case {goal.case_index} ({why}); {self.refused} refused in all",
                  flush=True)
            return self._reject
        return self._accept

    def _on_cancel(self, goal_handle):
        return self._cancel

    def _execute(self, goal_handle):
        """One case; the result is signed last (its tag covers the goal and every result field)."""
        with self._lock:  # one case process: goals are solved one after another
            result = self._solve(goal_handle)
        if self.auth is not None:
            self.auth.sign_response(goal_handle.request, result)
        return result

    def _solve(self, goal_handle):
        goal = goal_handle.request
        result = self.action.Result(worker_name=self.name)
        t0 = time.perf_counter()
        if list(goal.u_labels) and list(goal.u_labels) != self.u_labels:  # before the key (which differs too): says how
            result.success = False
            result.message = (f"worker {self.name} takes u = [{', '.join(self.u_labels)}]; goal has "
                              f"[{', '.join(goal.u_labels)}]")
            goal_handle.abort()
            return result
        if goal.case_key != self.key or goal.model != self.model:
            result.success = False
            result.message = (f"worker {self.name} evaluates plant {self.key!r} model {self.model!r}; goal "
                              f"was for {goal.case_key!r} model {goal.model!r}")
            goal_handle.abort()
            return result
        fields_path = None
        if self.p["save_fields"]:
            from .reduced import case_fields_folder

            from .database import case_key
            fields_path = str(case_fields_folder(self.p["cache_dir"]) / f"{case_key(goal.case_key, goal.model, goal.u_rad)}.npz")
        self.cases.submit(goal.case_index, "case", np.asarray(goal.u_rad, dtype=float), fields_path)
        next_feedback = 0.0
        while True:
            out = self.cases.poll()
            if out is not None:
                break
            if goal_handle.is_cancel_requested or self.stop.is_set():
                self.cases.cancel()
                self.n_canceled += 1
                result.success, result.message = False, f"case {goal.case_index}: canceled"
                print(f"worker {self.name}: canceled case {goal.case_index} after {time.perf_counter() - t0:.2f} s",
                      flush=True)
                goal_handle.canceled() if goal_handle.is_cancel_requested else goal_handle.abort()
                return result
            now = time.perf_counter() - t0
            if now >= next_feedback:
                goal_handle.publish_feedback(self.action.Feedback(
                    stage="solving" if self.cases.ready else "starting", elapsed_s=now))
                next_feedback = now + self.p["feedback_period_s"]
            time.sleep(0.02)
        result.compute_s = time.perf_counter() - t0
        if not out.ok:  # reported to the client, which stops the database with this message
            result.success, result.message = False, f"case {goal.case_index}: {out.error}"
            goal_handle.abort()
            return result
        z, result.bvispl_db, result.oaspl_db = out.value
        result.z_db, result.z_labels = z, self.z_labels
        result.success = bool(np.all(np.isfinite(z)))
        result.message = "ok" if result.success else "non-finite z"
        goal_handle.succeed() if result.success else goal_handle.abort()
        self.n_served += 1
        print(f"worker {self.name}: case {goal.case_index} in {result.compute_s:.2f} s", flush=True)
        return result

    def run(self, stop):
        from rclpy.executors import MultiThreadedExecutor

        from bvi_ros.runtime import spin_until
        self.stop = stop
        try:
            spin_until(self.node, stop, executor=MultiThreadedExecutor(num_threads=4))
        finally:
            self.cases.close()


def main(argv=None) -> int:
    return node_main(WorkerNode, "bvi_worker", argv)


if __name__ == "__main__":
    sys.exit(main())
