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
from bvi_atr_controller.loop import ClosedLoop, Revolution
from bvi_atr_controller.states import ControlState
from bvi_ros.diagnostics import DiagnosticsPublisher, TimingStats, source_age_s
from bvi_ros.runtime import ParameterError, declare, interruptible, node_main, parse_overrides
from bvi_ros.command_auth import CommandAuthError, CommandSigner, load_key_file

PARAMETERS = [
    ("config_file", "", "controller YAML; empty = the package's config/controller.yaml", None),
    ("config_overrides", "", "YAML mapping of dotted controller-config keys, e.g. '{plant.model: full}'", None),
    ("case_file", "", "rotor case YAML (must be the simulator's); empty = the default case", None),
    ("plant", "rotor", "plant of the identification database and the inverse", ("rotor", "synthetic")),
    ("settling_revolutions", 1, "revolutions to wait under a new command before measuring z", (0, 1000)),
    ("average_revolutions", 1, "settled revolutions whose harmonics are energy-averaged into one measurement z "
     "(1 = the first settled revolution, the paper's)", (1, 1000)),
    ("input_deadline_s", 0.0, "deadline QoS on /acoustics/bpf_harmonics: a gap longer than this between two "
     "revolutions' harmonics is a missed deadline, counted on /diagnostics (the acoustics must offer one at "
     "least as short: bvi_acoustics' harmonics_deadline_s); 0 = none", (0.0, 3600.0)),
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
    ("command_key_file", "", "this run's command key file (bvi_ros.command_auth; the launcher writes one per run): "
     "every /atr/torque_command is signed with it, and a rotor with the same key applies only those; "
     "empty = commands go out unsigned, as before authentication (only a rotor without a key applies them)",
     None),
]


def database_stem(cache_dir, plant_key: str, model: str, design: dict) -> Path:
    """Cache path keyed by every input of the database: the plant key (whole case, model, window,
    microphone, inverse and FW-H options, and the cores' code: see database.wire_key), the design."""
    blob = json.dumps({"plant": plant_key, "model": model, "design": design}, sort_keys=True)
    return Path(cache_dir) / "identification" / hashlib.sha256(blob.encode()).hexdigest()[:20]


def stale_database_reason(stem: Path, key: str, model: str, design: dict) -> str:
    """Why no cached database matches, when one for the same plant, model and design exists under other code
    (the cores' sources changed since it was built: its cases would not be this code's); empty otherwise."""
    plant = key.split("@code-")[0]
    for other in sorted(stem.parent.glob("*.json")):
        try:
            d = json.loads(other.read_text())
        except (OSError, ValueError):
            continue
        if (other != stem.with_suffix(".json") and str(d.get("plant_key", "")).split("@code-")[0] == plant
                and d.get("model") == model
                and json.dumps((d.get("meta") or {}).get("design"), sort_keys=True) == json.dumps(design, sort_keys=True)):
            return (f"cached database {other.with_suffix('')} is for this plant but other code "
                    f"({d['plant_key'].split('@code-')[-1]}, now {key.split('@code-')[-1]}: the rotor, acoustics "
                    f"or plant sources changed since): identifying again")
    return ""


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
        self.signer = None
        if self.p["command_key_file"]:
            try:
                self.signer = CommandSigner(load_key_file(self.p["command_key_file"]),
                                            T("AtrCommand").get_fields_and_field_types())
            except CommandAuthError as exc:
                raise ParameterError(f"parameter 'command_key_file': {exc}") from None
        self.pub_cmd = self.node.create_publisher(T("AtrCommand"), "/atr/torque_command",
                                                  topic_qos("/atr/torque_command"))
        self.pub_status = self.node.create_publisher(T("ControlStatus"), "/atr/status", topic_qos("/atr/status"))
        from rclpy.event_handler import SubscriptionEventCallbacks
        self.input_deadline_misses = 0
        self.node.create_subscription(T("BpfHarmonics"), "/acoustics/bpf_harmonics", self._on_harmonics,
                                      topic_qos("/acoustics/bpf_harmonics", deadline_s=self.p["input_deadline_s"]),
                                      event_callbacks=SubscriptionEventCallbacks(
                                          liveliness=self._on_acoustics_writers, deadline=self._on_deadline,
                                          incompatible_qos=self._on_incompatible))
        self.acoustics_alive = 0
        self.last_state = ControlState.IDENTIFYING
        self.database = ""  # stem of the identification database, in every status once known
        self.node.create_subscription(T("RotorInfo"), "/rotor/info", self._on_info, topic_qos("/rotor/info"))
        self.info = None
        self.measurements = []
        self.controller = None
        self.loop = None  # the ClosedLoop, once the gradient is identified
        self.sim_time_s = 0.0
        self.exit_code = 0
        self._said_missing = False  # _missing_mics said its line
        # /diagnostics: compute per control step, wall latency from the harmonics' publication to the command
        self.timing = TimingStats()
        self.diagnostics = DiagnosticsPublisher(self.node, self.timing, extra=lambda: {
            "input_deadline_misses": float(self.input_deadline_misses)})

    def _on_info(self, msg):
        self.info = msg

    def _on_deadline(self, info):
        self.input_deadline_misses = info.total_count

    def _on_incompatible(self, info):
        self.node.get_logger().error(
            f"/acoustics/bpf_harmonics: a writer's QoS is incompatible with this reader's (policy {info.last_policy_kind}): "
            f"with input_deadline_s {self.p['input_deadline_s']:g} the acoustics must offer a deadline at most as long "
            "(its harmonics_deadline_s; `bvi.py demo` / `run` set both from --pace)")

    def _on_harmonics(self, msg, info):
        self.measurements.append((msg, info["source_timestamp"]))

    def _on_acoustics_writers(self, info):
        """Liveliness of the harmonics writer: the loop only acts on measurements, so without the acoustics it
        holds the command in force; say so (log and /atr/status) when the writer goes and when it returns."""
        was, self.acoustics_alive = self.acoustics_alive, info.alive_count
        if was > 0 and info.alive_count == 0:
            text = "acoustics lost (/acoustics/bpf_harmonics writer not alive): holding the command in force"
        elif was == 0 and info.alive_count > 0 and self.last_state != ControlState.IDENTIFYING:
            text = f"acoustics back: the loop goes on ({self.last_state}) with its next settled measurement"
        else:
            return
        self.node.get_logger().warning(text)
        if info.alive_count == 0:
            self._status(ControlState.HOLDING, text)

    def _status(self, state, message="", result=None, z=None, cost=np.nan):
        msg = message_class("bvi_msgs/msg/ControlStatus")()
        if result is not None:
            fill(msg, result)
        else:
            fill(msg, control_step=self.loop.in_force if self.loop else 0,
                 u_rad=np.zeros(self.cfg.window.n_controls) if self.controller is None else self.controller.u,
                 z_db=np.full(self.cfg.n_outputs, np.nan) if z is None else z, cost=cost)
        msg.u_labels, msg.z_labels = list(self.cfg.window.names()), self.cfg.z_labels()
        msg.state, msg.message = state, message or msg.message
        msg.database = self.database
        if state != ControlState.HOLDING:
            self.last_state = state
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
        if db is None and existing is None and self.p["use_cached_database"]:
            why = stale_database_reason(stem, key, self.cfg.model, self.cfg.design.to_dict())
            if why:  # a status too: the demo prints the identification's statuses
                self._log(why)
                self._status(ControlState.IDENTIFYING, why)
        if db is None:
            from bvi_ros.command_auth import ServiceAuth
            auth = ServiceAuth(self.signer.key) if self.signer is not None else None  # the workers share the key
            farm = Farm(self.node, spin, key, self.cfg.model, self.p["min_workers"], self.p["wait_workers_s"],
                        self.p["case_timeout_s"], stop=stop, log=self._log, auth=auth,
                        u_labels=self.cfg.window.names(), z_labels=self.cfg.z_labels())

            def progress(p):
                line = "identification " + p.line()
                self._log(line)
                self._status(ControlState.IDENTIFYING, line)
            self._status(ControlState.IDENTIFYING, f"farming {len(cases)} cases to the workers")
            db = farm.run(cases, progress, existing=existing, meta={"design": self.cfg.design.to_dict()})
            db.save(stem)
            self._log(f"identification database saved to {stem} ({len(db)} cases, "
                      f"{time.perf_counter() - t0:.1f} s, per worker {farm.results_by_worker})")
        self.database = str(stem)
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
             u_rad=result.u_rad, u_labels=list(self.cfg.window.names()), limited=result.limited,
             note=result.message[:500])
        stamp(msg, self.sim_time_s)
        if self.signer is not None:  # last: the tag covers every other field, the stamp included
            self.signer.sign(msg)
        self.pub_cmd.publish(msg)

    def _control_step(self):
        """Hand the received revolutions to the loop in order, up to the first settled one (the loop acts
        once per settled measurement; the rest of the batch is dropped); publish what the loop decides."""
        msgs, self.measurements = self.measurements, []
        z = rev = None
        for msg, source_ns in msgs:
            self.sim_time_s = max(self.sim_time_s, stamp_s(msg))
            names = list(msg.names)
            missing = [m for m in self.cfg.microphones if m not in names]
            if missing:  # the acoustics hears other microphones than the controller weighs: nothing to measure
                self._missing_mics(missing, names)
                continue
            rows = [names.index(m) for m in self.cfg.microphones]
            spl = np.asarray(msg.spl_db).reshape(len(names), len(msg.harmonics))[rows]
            z, rev = self.loop.settled([Revolution(msg.control_step, msg.revolution, np.asarray(msg.harmonics),
                                                   spl, float(np.asarray(msg.bvispl_db)[rows[0]]))])
            if z is not None:
                break
        if z is None:
            return
        t0 = time.perf_counter()
        events = self.loop.on_measurement(z, rev)
        self.timing.compute(time.perf_counter() - t0)
        self.timing.tick()
        for event in events:
            if event.log:
                self._log(event.log)
            self._status(event.state, event.message, event.result, z=event.z_db, cost=event.cost)
            if event.command:
                self._command(event.result)
                self.timing.latency(source_age_s(source_ns))
            if event.state == ControlState.FAULT:
                print(f"bvi_atr_controller: {event.message}", file=sys.stderr, flush=True)
                self.exit_code = 1

    def _missing_mics(self, missing, names):
        """Said once: the harmonics lack a configured microphone (the acoustics' observer file is another)."""
        if not self._said_missing:
            self._said_missing = True
            text = (f"/acoustics/bpf_harmonics has microphones [{', '.join(names)}], not {missing} of "
                    f"outputs.microphones: give the acoustics node the controller's observer file (plant.observers_file)")
            self.node.get_logger().error(text)
            self._status(ControlState.HOLDING, text)

    def run(self, stop):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        executor = SingleThreadedExecutor()
        executor.add_node(self.node)
        spin = lambda s: executor.spin_once(timeout_sec=s)
        try:
            self.controller = self._identify(spin, stop)
            self.loop = ClosedLoop(self.controller, self.cfg.z_harmonics, self.p["settling_revolutions"],
                                   self.max_steps, average_revolutions=self.p["average_revolutions"])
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
            if self.loop is not None and not self.loop.finished:
                self._control_step()
        executor.remove_node(self.node)


def main(argv=None) -> int:
    return node_main(ControllerNode, "bvi_atr_controller", argv)


if __name__ == "__main__":
    sys.exit(main())
