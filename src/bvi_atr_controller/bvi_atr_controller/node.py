"""bvi_atr_controller node: identification database (cached, or farmed out to the EvaluateControl
workers), then once per settled command one multicyclic step (Eq. 6) on the controller microphone's
BPF harmonics 6-17 -> /atr/torque_command (latched) and /atr/status.

    python -m bvi_atr_controller.node --ros-args --params-file src/bvi_atr_controller/config/bvi_atr_controller.params.yaml
A thin adapter over bvi_atr_controller.{config, driver.build_plant, database, farm_client, identification}.
"""
import hashlib
import json
import sys
import time
from pathlib import Path

import numpy as np

from bvi_ros.wire import fill, message_class, stamp, stamp_s, topic_qos
from bvi_atr_controller.states import ControlState
from bvi_ros.runtime import ParameterError, declare, interruptible, node_main, parse_overrides

PARAMETERS = [
    ("config_file", "", "controller YAML; empty = the package's config/controller.yaml", None),
    ("config_overrides", "", "YAML mapping of dotted controller-config keys, e.g. '{plant.model: full}'", None),
    ("case_file", "", "rotor case YAML (must be the simulator's); empty = the default case", None),
    ("plant", "rotor", "plant of the identification database and the inverse", ("rotor", "synthetic")),
    ("settling_revolutions", 1, "revolutions to wait under a new command before measuring z", (0, 1000)),
    ("max_steps", 0, "control step limit (0 = the controller config's max_steps)", (0, 10000)),
    ("database", "", "database path stem; empty = <cache_dir>/identification/<key of every input>", None),
    # Choice: relative to the working directory, as ROS resolves relative paths; the launcher runs every
    # node in the repository root, so its databases sit beside the baselines in cache/.
    ("cache_dir", "cache", "folder of the identification databases (relative: to the working directory)", None),
    ("use_cached_database", True, "reuse a database whose plant key, model and design match", None),
    ("min_workers", 1, "EvaluateControl workers to wait for before farming the database", (1, 1000)),
    ("wait_workers_s", 300.0, "how long to wait for them (s)", (0.0, 86400.0)),
    ("case_timeout_s", 1800.0, "a case not answered within this time is retried on another worker (s)",
     (1.0, 86400.0)),
]


def database_stem(cache_dir, plant_key: str, model: str, design: dict) -> Path:
    """Cache path keyed by every input of the database: the plant key (whole case, model, window,
    microphone, inverse and FW-H options, and the cores' code: see database.wire_key), the design."""
    blob = json.dumps({"plant": plant_key, "model": model, "design": design}, sort_keys=True)
    return Path(cache_dir) / "identification" / hashlib.sha256(blob.encode()).hexdigest()[:20]


class ControllerNode:
    def __init__(self, args):
        import rclpy
        from .config import ConfigError, load_config
        self.node = rclpy.create_node("bvi_atr_controller")
        self.p = declare(self.node, PARAMETERS)
        try:
            self.cfg = load_config(self.p["config_file"] or None, parse_overrides(self.p["config_overrides"]))
        except ConfigError as exc:
            raise ParameterError(f"parameter 'config_file': {exc}") from None
        if self.p["case_file"] and not Path(self.p["case_file"]).is_file():
            raise ParameterError(f"parameter 'case_file' = {self.p['case_file']!r}: no such file")
        self.max_steps = self.p["max_steps"] or self.cfg.max_steps
        T = lambda n: message_class(f"bvi_msgs/msg/{n}")
        self.pub_cmd = self.node.create_publisher(T("AtrCommand"), "/atr/torque_command",
                                                  topic_qos("/atr/torque_command"))
        self.pub_status = self.node.create_publisher(T("ControlStatus"), "/atr/status", topic_qos("/atr/status"))
        self.node.create_subscription(T("BpfHarmonics"), "/acoustics/bpf_harmonics", self._on_harmonics,
                                      topic_qos("/acoustics/bpf_harmonics"))
        self.node.create_subscription(T("RotorInfo"), "/rotor/info", self._on_info, topic_qos("/rotor/info"))
        self.info = None
        self.measurements = []
        self.in_force = 0  # control step of the command in force (0: no command, the baseline)
        self.first_revolution = None
        self.controller = None
        self.finished = False
        self.final_pending = False
        self.sim_time_s = 0.0
        self.exit_code = 0
        self.rejections = 0  # consecutive rejected measurements

    def _on_info(self, msg):
        self.info = msg

    def _on_harmonics(self, msg):
        self.measurements.append(msg)

    def _status(self, state, message="", result=None, z=None, cost=np.nan):
        msg = message_class("bvi_msgs/msg/ControlStatus")()
        if result is not None:
            fill(msg, result)
        else:
            fill(msg, control_step=self.in_force, u_rad=np.zeros(8) if self.controller is None else self.controller.u,
                 z_db=np.full(12, np.nan) if z is None else z, cost=cost)
        msg.state, msg.message = state, message or msg.message
        self.pub_status.publish(stamp(msg, self.sim_time_s))

    def _log(self, text):
        self.node.get_logger().info(text)

    # --- identification ---
    def _identify(self, spin, stop):
        from .database import Database, DatabaseError
        from .driver import build_plant
        from .farm_client import Farm
        from .identification import identify
        self._status(ControlState.IDENTIFYING, "building the plant (baseline rotor solution, torsion inverse)")
        t0 = time.perf_counter()
        from .database import wire_key
        with interruptible():
            plant, key, inverse = build_plant(self.p["plant"], self.cfg, self.p["case_file"] or None)  # solves the baseline
        del plant  # the workers evaluate the cases: its baseline wake (~4 GB at the paper's resolution) is not needed here
        key = wire_key(key)
        self._log(f"plant {key}: ready in {time.perf_counter() - t0:.1f} s")
        cases = self.cfg.design.cases()
        stem = Path(self.p["database"]) if self.p["database"] else database_stem(
            self.p["cache_dir"], key, self.cfg.model, self.cfg.design.to_dict())
        db, existing = None, None
        if self.p["use_cached_database"] and stem.with_suffix(".json").exists():
            try:
                existing = Database.load(stem)
                existing.require(cases)
                if (existing.plant_key, existing.model) == (key, self.cfg.model):
                    db = existing
                    self._log(f"identification database: cached {stem} ({len(db)} cases)")
                    self._status(ControlState.IDENTIFYING, f"database cached: {stem.name} ({len(db)} cases)")
            except DatabaseError as exc:
                self._log(f"cached database not usable ({exc}); farming the missing cases")
        if db is None:
            farm = Farm(self.node, spin, key, self.cfg.model, self.p["min_workers"], self.p["wait_workers_s"],
                        self.p["case_timeout_s"], stop=stop, log=self._log)

            def progress(p):
                line = "identification " + p.line()
                self._log(line)
                self._status(ControlState.IDENTIFYING, line)
            self._status(ControlState.IDENTIFYING, f"farming {len(cases)} cases to the workers")
            db = farm.run(cases, progress, existing=existing, meta={"design": self.cfg.design.to_dict()})
            db.save(stem)
            self._log(f"identification database saved to {stem} ({len(db)} cases, "
                      f"{time.perf_counter() - t0:.1f} s, per worker {farm.results_by_worker})")
        gradient = identify(db, self.cfg.degree)
        self._log(f"gradient identified: degree {self.cfg.degree}, min R^2 {np.nanmin(gradient.r2):.4f}")
        from .config import make_controller
        return make_controller(self.cfg, gradient, inverse)

    # --- control ---
    def _command(self, result):
        msg = message_class("bvi_msgs/msg/AtrCommand")()
        torque = result.torque_nm
        fill(msg, control_step=result.control_step, azimuth_rad=result.azimuth_rad, torque_nm=torque,
             actuator_radius_m=np.asarray(self.info.actuator_radius_m) if self.info else np.zeros(2),
             u_rad=result.u_rad, limited=result.limited, note=result.message[:500])
        self.pub_cmd.publish(stamp(msg, self.sim_time_s))
        self.in_force, self.first_revolution = result.control_step, None

    def _measure(self):
        """z from the first settled revolution under the command in force, else None."""
        from bvi_acoustics.spectra import controller_outputs
        msgs, self.measurements = self.measurements, []
        for msg in msgs:
            self.sim_time_s = max(self.sim_time_s, stamp_s(msg))
            if msg.control_step != self.in_force:
                continue
            if self.first_revolution is None:
                self.first_revolution = msg.revolution
            if msg.revolution >= self.first_revolution + self.p["settling_revolutions"]:
                spl = np.asarray(msg.spl_db).reshape(len(msg.names), len(msg.harmonics))
                return controller_outputs(spl[0], np.asarray(msg.harmonics), self.cfg.z_harmonics), msg
        return None, None

    def _control_step(self):
        z, msg = self._measure()
        if z is None:
            return
        from .multicyclic import cost
        if self.final_pending:
            j = cost(z, self.controller.u, self.controller.wz, self.controller.wu)
            self._status(ControlState.FINISHED, f"final measurement at revolution {msg.revolution}: J {j:.6g}, BVISPL "
                                     f"{msg.bvispl_db[0]:.2f} dB", z=z, cost=j)
            self._log(f"finished: J {j:.6g}, BVISPL {msg.bvispl_db[0]:.2f} dB at revolution {msg.revolution}")
            self.finished = True
            return
        result = self.controller.step(z)
        self._log(f"control step {result.control_step} at revolution {msg.revolution}: J {result.cost:.6g}, "
                  f"BVISPL {msg.bvispl_db[0]:.2f} dB, |du| {result.du_norm_rad:.3g} rad, {result.state}: "
                  f"{result.message}")
        done = result.converged or result.control_step >= self.max_steps
        self._status(result.state if not done or result.converged else ControlState.STEP_LIMIT, result.message, result)
        if result.rejected:
            self.rejections += 1
            if self.rejections >= MAX_REJECTIONS:  # a persistent mismatch, not a glitch: stop, name it
                self._status(ControlState.FAULT, f"{self.rejections} measurements in a row rejected: {result.message}")
                print(f"bvi_atr_controller: {self.rejections} measurements in a row rejected: {result.message}",
                      file=sys.stderr, flush=True)
                self.exit_code, self.finished = 1, True
            return
        self.rejections = 0
        self._command(result)
        self.final_pending = done

    def run(self, stop):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        executor = SingleThreadedExecutor()
        executor.add_node(self.node)
        spin = lambda s: executor.spin_once(timeout_sec=s)
        try:
            self.controller = self._identify(spin, stop)
        except Exception as exc:  # the message names the failed case / worker / file
            if not stop.is_set():
                self._status(ControlState.FAULT, f"identification failed: {exc}")
                print(f"bvi_atr_controller: identification failed: {exc}", file=sys.stderr, flush=True)
                self.exit_code = 1
            executor.remove_node(self.node)
            return
        self.measurements = []  # start the loop on fresh revolutions of the baseline
        self._status(ControlState.SETTLING, "database ready; measuring the baseline")
        while not stop.is_set() and rclpy.ok():
            spin(0.05)
            if not self.finished:
                self._control_step()
        executor.remove_node(self.node)

    def destroy_node(self):
        self.node.destroy_node()


MAX_REJECTIONS = 5  # consecutive rejected measurements (NaN, wrong length) before the controller faults


def main(argv=None) -> int:
    return node_main(ControllerNode, "bvi_atr_controller", argv)


if __name__ == "__main__":
    sys.exit(main())
