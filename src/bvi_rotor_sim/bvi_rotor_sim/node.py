"""bvi_rotor_sim node: /rotor/info (latched); per revolution /rotor/blade_state, /rotor/surface_pressure
and /clock (simulated time); /atr/torque_command applied from the next revolution on.

    python -m bvi_rotor_sim.node --ros-args --params-file src/bvi_rotor_sim/config/bvi_rotor_sim.params.yaml
A thin adapter over bvi_rotor_sim.case.load_case and bvi_rotor_sim.response.RotorResponse.
Choice: the solver returns the periodic (steady) response to a torque law, so the node solves once per
new command (warm start from the baseline) and publishes that periodic revolution as /rotor/blade_state
at every revolution tick until the next command's solution is in force: the physics is identical and the
loop is not paced by re-solving the same periodic state. The solves run in the node's own solver process
(RotorSolver in a bvi_ros.background.BackgroundProcess, at a lower priority), so the loop never waits on
them: with `pace` > 0 the revolutions go out on a wall-clock schedule (bvi_ros.pacing) during a solve too,
carrying the command in force (control_step, torque_nm) until the new one is solved; with pace 0 no
revolution goes out while a solve runs. /rotor/surface_pressure (MBs) goes out on the first revolution of
each new solution and every `surface_every` revolutions (identical data in between would only fill the
bag). With pace 0, after idle_after_revolutions ticks of one solution it ticks every idle_period_s until
the next command. Without a controller it keeps running on the last command.
With `command_key_file` set (the launcher always sets it) only commands signed with that run's key are
applied (bvi_ros.command_auth); the others are dropped, logged (at most one line per 10 s) and counted
in BladeState.rejected_commands.
Reduced model (bvi_atr_controller.reduced, with `pace` > 0 and `reduced_model`): once the controller names
its identification database on /atr/status, the solver process fits the reduced-order response to the
fields the workers saved for its cases. A command then moves the published fields at once, over the
reduced model's settling revolutions (torsion transient and wake lag), to its prediction
(BladeState.response_model "reduced"); its free-wake solution is still solved in the background, and when
it comes the reduced model's error for that command is measured (BladeState.reduced_model_error) and, if
the command is still in force, the free-wake revolution goes out. With pace 0 every command is solved.
Watchdog (bvi_rotor_sim.watchdog): when the /atr/torque_command writer loses its DDS liveliness and the
controller has not reported a normal end on /atr/status, the torques ramp to zero over
`watchdog_ramp_revolutions` revolutions (one solve each); BladeState.actuation says which.
"""
import functools
import sys
import time

import numpy as np

from bvi_rotor_sim.envelope import envelope_violation, solution_violation
from bvi_rotor_sim.inflow import INFLOW_MODELS
from bvi_rotor_sim.response import RotorResponse
from bvi_rotor_sim.watchdog import CommandWatchdog
from bvi_ros.wire import CLOCK_TOPIC, fill, message_class, qos, stamp, topic_qos
from bvi_ros.runtime import ParameterError, declare, node_main
from bvi_ros.background import BackgroundProcess
from bvi_ros.pacing import Pacer
from bvi_ros.command_auth import CommandAuthError, CommandVerifier, RejectLog, load_key_file
from bvi_ros.diagnostics import DiagnosticsPublisher, TimingStats
from bvi_ros.readers import reader_names, readers_missing

PARAMETERS = [
    ("case_file", "", "rotor case YAML; empty = src/bvi_rotor_sim/config/hart2_default.yaml", None),
    ("model", "torsion_only", "structural model", ("full", "torsion_only")),
    ("pace", 0.0, "revolutions at pace x real time: one every 2 pi / Omega / pace of wall time (1 = real time), "
     "published on schedule while commands are solved in the background; 0 = as fast as possible: a revolution "
     "every revolution_period_s, none while a solve runs (simulated time waits for the physics)", (0.0, 100.0)),
    ("revolution_period_s", 0.05, "pace 0: wall-clock pause between revolution ticks", (0.0, 60.0)),
    ("max_revolutions", 0, "stop after this many revolutions (0 = run until stopped)", (0, 10_000_000)),
    ("inflow", "free_wake", "wake model; free_wake (the BEM) gives the surface pressure", INFLOW_MODELS),
    ("publish_surface", True, "publish /rotor/surface_pressure (needs the BEM surface)", None),
    ("wait_for_subscribers", 0, "before revolution 0, wait for this many /rotor/blade_state subscribers "
     "(e.g. the recorder)", (0, 1000)),
    # Choice: counted on the surface writer too: a blade-state reader matched says nothing of the same process's
    # surface reader (DDS matches each writer-reader pair on its own), and a missed first surface leaves the
    # acoustics without one until the next repeat (surface_every revolutions)
    ("wait_for_surface_subscribers", 0, "before revolution 0, also wait for this many matched "
     "/rotor/surface_pressure subscribers (e.g. the acoustics and the recorder)", (0, 1000)),
    # Choice: by name as well as by count: the monitor of a second launch (the study's split closed-loop stages)
    # reads the blade state too and can make up the count before the recorder or the acoustics is matched
    ("wait_for_reader_nodes", "", "... and until these nodes (comma-separated names, e.g. bvi_recorder, "
     "bvi_acoustics) subscribe to /rotor/blade_state and /rotor/surface_pressure", None),
    ("wait_for_subscribers_s", 30.0, "at most this long (s)", (0.0, 3600.0)),
    # Choice: 200 (11.5 s at real time): the acoustics answers every revolution from the surface in force
    # (BladeState.surface_revolution), so repeats only serve late subscribers; at 10 a paced default rotor
    # wrote 9 MB/s of identical surfaces and 7 % of its revolutions were late (measured, 2026-12-17).
    ("surface_every", 200, "surface pressure on the first revolution of each new solution and every k-th one",
     (1, 1_000_000)),
    # Choice: once a solution has been published this many times, tick every idle_period_s: while the
    # controller identifies (32 min at the paper's resolution, measured) 20 identical revolutions a second would
    # write ~14 MB/s to the bag (measured, default case); a new command is applied at once either way.
    ("idle_after_revolutions", 100, "pace 0: revolutions of one solution at revolution_period_s before idling",
     (1, 10_000_000)),
    ("idle_period_s", 5.0, "pace 0: wall-clock pause between revolution ticks once idle", (0.0, 3600.0)),
    # Choice: nice 10, so that the paced loop (and the acoustics and the controller, at nice 0) take the
    # cores first and the solver gets what is left.
    ("solver_nice", 10, "scheduling-priority offset of the solver's own process (higher = lower priority)", (0, 19)),
    ("command_key_file", "", "this run's command key file (bvi_ros.command_auth; the launcher writes one per run): "
     "only /atr/torque_command messages signed with it are applied, the others are dropped and counted; "
     "empty = every command is applied unchecked, as before authentication (any process on the domain "
     "can command the rotor)", None),
    # Choice: 3 revolutions, the settling time the controller waits after a command (controller.yaml
    # settling_revolutions' order): the actuators do not step, and a bag shows the ramp.
    ("reduced_model", True, "pace > 0: answer commands at once with the reduced-order response fitted to the "
     "identification cases (their free-wake solutions follow in the background); false: every command waits for "
     "its free-wake solution", None),
    ("cache_dir", "", "the run's cache folder, where the workers keep the identification cases' fields; empty = "
     "the folder of the database the controller names", None),
    ("watchdog_ramp_revolutions", 3, "when the controller is gone without a normal end, ramp the torques to "
     "zero over this many revolutions (0 = hold the last command)", (0, 1000)),
]


def rotor_info_fields(case, n_azimuth: int) -> dict:
    """RotorInfo fields of a case (natural frequencies from the structural model when available)."""
    names, freqs = [], []
    try:
        from bvi_rotor_sim.structure import natural_modes
        seen = set()
        for mode in natural_modes(case):
            kind = mode.name.split()[0]
            if mode.name not in seen and sum(n.startswith(kind) for n in names) < 3:
                names.append(mode.name)
                freqs.append(mode.frequency_hz)
                seen.add(mode.name)
    except Exception as exc:  # informational message only; the loop does not depend on it
        print(f"bvi_rotor_sim: natural frequencies unavailable ({exc})", file=sys.stderr)
    return dict(case_name=case.name, n_blades=case.rotor.n_blades, radius_m=case.rotor.radius_m, chord_m=case.rotor.chord_m,
                root_cutout_m=case.rotor.root_cutout_m, omega_rad_s=case.rotor.omega_rad_s, precone_rad=case.precone_rad,
                shaft_tilt_rad=case.shaft_tilt_rad, mode_name=names, natural_frequency_hz=freqs,
                freestream_velocity_m_s=np.asarray(case.freestream_velocity_m_s),
                speed_of_sound_m_s=case.air.speed_of_sound_m_s, density_kg_m3=case.air.density_kg_m3,
                actuator_radius_m=np.asarray(case.actuators.radius_m, dtype=float), n_azimuth=n_azimuth)


class RotorSolver:
    """The node's solver, run in its own process (bvi_ros.background): the periodic response to a torque law
    through RotorResponse, the identification plant's path (None: the baseline); the reduced model."""

    def __init__(self, case, model: str, inflow: str):
        self.case = case
        self.response = RotorResponse(case, model, inflow)

    def solve(self, torque_nm):
        return self.response.baseline if torque_nm is None else self.response.solve(torque_nm)

    def reduced(self, database_stem: str, cache_dir: str):
        """(ReducedResponse, Settling, superposition miss) from the cases of the identification database at
        database_stem (its .json lists their case keys), whose fields the workers saved under cache_dir."""
        import json
        from pathlib import Path

        from bvi_atr_controller.reduced import ReducedResponse, Settling, case_fields_folder, load_case_fields, \
            torsion_floquet_multiplier
        from bvi_rotor_sim.torsion_only import torsion_operator
        stem = Path(database_stem)
        keys = json.loads(stem.with_suffix(".json").read_text())["keys"]
        folder = case_fields_folder(cache_dir or stem.parent.parent)
        cases = load_case_fields([folder / f"{k}.npz" for k in keys])
        model = ReducedResponse.fit([(u, f) for u, f in cases if np.count_nonzero(u) <= 1])
        combined = [(u, f) for u, f in cases if np.count_nonzero(u) > 1]
        miss = [row["cn_m2"] for row in model.errors(combined)]
        settling = Settling(torsion_floquet_multiplier(torsion_operator(self.case, self.response.baseline)))
        return model, settling, float(np.sqrt(np.mean(np.square(miss)))) if miss else float("nan")


class RotorSimNode:
    def __init__(self, args):
        import rclpy
        from bvi_rotor_sim.case import CaseError, load_case
        self.node = rclpy.create_node("bvi_rotor_sim")
        self.p = declare(self.node, PARAMETERS)
        try:
            self.case = load_case(self.p["case_file"] or None)
        except CaseError as exc:
            raise ParameterError(f"parameter 'case_file': {exc}") from None
        self.model = self.p["model"]
        T = lambda n: message_class(f"bvi_msgs/msg/{n}")
        self.pub_info = self.node.create_publisher(T("RotorInfo"), "/rotor/info", topic_qos("/rotor/info"))
        self.pub_state = self.node.create_publisher(T("BladeState"), "/rotor/blade_state",
                                                    topic_qos("/rotor/blade_state"))
        self.pub_surface = self.node.create_publisher(T("SurfacePressure"), "/rotor/surface_pressure",
                                                      topic_qos("/rotor/surface_pressure"))
        self.pub_clock = self.node.create_publisher(message_class(CLOCK_TOPIC[1]), CLOCK_TOPIC[0], qos("clock"))
        from rclpy.event_handler import SubscriptionEventCallbacks
        self.watchdog = CommandWatchdog(self.p["watchdog_ramp_revolutions"])
        self.actuation = "command"
        self.node.create_subscription(T("AtrCommand"), "/atr/torque_command", self._on_command,
                                      topic_qos("/atr/torque_command"), event_callbacks=SubscriptionEventCallbacks(
                                          liveliness=self._on_command_writers))
        self.node.create_subscription(T("ControlStatus"), "/atr/status", self._on_status, topic_qos("/atr/status"))
        self.verifier = None
        if self.p["command_key_file"]:
            try:
                self.verifier = CommandVerifier(load_key_file(self.p["command_key_file"]),
                                                T("AtrCommand").get_fields_and_field_types())
            except CommandAuthError as exc:
                raise ParameterError(f"parameter 'command_key_file': {exc}") from None
        self.rejected_commands = 0  # dropped by the authentication check
        self._reject_log = RejectLog(10.0)
        self.pending = None  # newest command not yet applied
        self.step = 0  # control step in force
        self.torque_nm = None
        self.solution = None
        self.solver = None  # the BackgroundProcess that solves (RotorSolver), started in run()
        self.job = None  # (kind, control step, torque_nm) of the solve in the solver process
        self.failed = ""  # why the last collected solve was not adopted
        self.wall_s = 0.0  # solve wall time of the solution in force
        self._ramp_note = ""
        self._surface_revolution = 0  # revolution of the first surface message of the solution in force
        self.reduced = self.settling = None  # the reduced model and its settling law, once fitted
        self._reduced_wanted = ""  # database stem to fit the reduced model to (from /atr/status)
        self._reduced_tried = set()
        self.transition = None  # a command moving the fields: dict(prev, target, n, n_settle)
        self._predicted = {}  # control step -> the reduced model's fields for it (until its free-wake check)
        self._check_wanted = None  # (control step, torque) of the newest command applied by the reduced model
        self._held_check = None  # (control step, solution, wall s) of a check that came before its command settled
        self.response_model = self.p["inflow"]
        self.reduced_error = float("nan")
        self._fresh = False
        self._published = 0
        self.revolution = 0
        self.period_s = 2 * np.pi / self.case.rotor.omega_rad_s
        self.exit_code = 0
        # Paced: one revolution every 2 pi / Omega / pace of wall time, whatever the solver does (bvi_ros.pacing)
        self.pacer = Pacer.for_pace(self.period_s, self.p["pace"])
        # /diagnostics: revolution rate and jitter against the paced period (pace 0: revolution_period_s, or
        # idle_period_s), late revolutions, solve times
        self.timing = TimingStats(deadline_s=self.pacer.period_s if self.pacer else (self.p["revolution_period_s"] or None))
        self.diagnostics = DiagnosticsPublisher(self.node, self.timing, extra=lambda: {
            **(self.pacer.values() if self.pacer else {}), "reduced_model_error": self.reduced_error})

    def _on_command(self, msg):
        if self.verifier is not None:
            verdict = self.verifier.check(msg)
            if not verdict.ok:  # dropped: never reaches `pending`, the torques in force stay
                self.rejected_commands += 1
                line = self._reject_log.note(msg.control_step, verdict.reason)
                if line:
                    self.node.get_logger().warning(line)
                return
        if self.pending is None or msg.control_step >= self.pending.control_step:
            self.pending = msg

    def _on_status(self, msg):
        self.watchdog.status(msg.state)
        if (msg.database and self.pacer is not None and self.p["reduced_model"] and self.reduced is None
                and msg.database not in self._reduced_tried):
            self._reduced_wanted = msg.database

    def _on_command_writers(self, info):
        self.watchdog.liveliness(info.alive_count, time.monotonic())
        if self.watchdog.controller_lost:
            self.node.get_logger().warning(
                f"revolution {self.revolution}: the /atr/torque_command writer lost its liveliness without a normal "
                f"end of the controller: torques ramp to zero over {self.watchdog.ramp_revolutions} revolutions")

    def _log(self, text):
        self.node.get_logger().info(text)

    def _submit(self, kind: str, step: int, torque_nm, budget_s=None):
        """Ask the solver process for the periodic response to torque_nm (None: the baseline); the loop goes
        on publishing the solution in force until _collect adopts the new one."""
        self.job = (kind, step, torque_nm)
        self.solver.submit(kind, "solve", torque_nm, budget_s=budget_s)

    def _collect(self) -> bool:
        """Adopt the solver's answer once it is there (True then). A command whose solve overruns its budget,
        fails, diverges or twists the blade beyond the envelope is refused: the command in force stays."""
        out = self.solver.poll()
        if out is None:
            return False
        kind, step, torque = self.job
        self.job = None
        if kind == "reduced":
            self._adopt_reduced(out)
            return True
        self.timing.compute(out.wall_s)
        if kind == "check":
            self._checked(step, out)
            return True
        why = ""
        if not out.ok:
            why = (f"the solve ran past envelope.max_solve_wall_s {self.case.envelope.max_solve_wall_s:g} s"
                   if out.over_budget else f"the solve failed: {out.error}")
        elif kind == "command":
            why = solution_violation(self.case, self.uncontrolled, out.value)
        if why:
            if kind == "command":
                self.rejected_commands += 1
                self.node.get_logger().error(f"/atr/torque_command step {step} refused after solving "
                                             f"({self.case.source}): {why}; the previous command stays in force")
            else:
                self.node.get_logger().error(f"{kind}: {why}; the torques in force stay")
            self.failed = why
            return True
        self.solution, self.wall_s = out.value, out.wall_s
        self.response_model, self.transition = self.p["inflow"], None
        if kind in ("command", "ramp"):
            self.step, self.torque_nm = step, torque
        if kind == "ramp":
            self.actuation = self._ramp_note
        elif kind == "command":
            self.actuation = "command"
        self._fresh = True  # the next published revolution carries the new surface pressure
        self._published = 0  # revolutions of this solution published so far
        self._log(f"solved control step {self.step} ({kind}): residual {out.value.residual:.2e}, thrust "
                  f"{out.value.thrust_n:.1f} N, {out.wall_s:.2f} s")
        return True

    def _adopt_reduced(self, out):
        stem, self._reduced_wanted = self._reduced_wanted, ""
        self._reduced_tried.add(stem)
        if not out.ok:
            self.node.get_logger().warning(f"no reduced model from {stem}: {out.error}; every command waits for "
                                           "its free-wake solution")
            return
        self.reduced, self.settling, miss = out.value
        self._log(f"reduced model ready ({out.wall_s:.1f} s): superposition miss on the combined cases {100 * miss:.2f} % "
                  f"of their cn_m2 change; torsion transient x{self.settling.torsion_multiplier:.3g} per revolution, wake "
                  f"lag {self.settling.wake_lag_revolutions:g} revolution: 99 % settled after "
                  f"{self.settling.revolutions_to(0.99)} revolutions")

    def _apply_reduced(self):
        """A new command through the reduced model: the fields start moving now; its free-wake solution is
        queued for the solver (the newest command only). False when the reduced model cannot take it."""
        msg = self.pending
        u = np.asarray(msg.u_rad, dtype=float)
        if u.size != self.reduced.n_inputs:
            return False
        self.pending = None
        torque = self._check(msg)
        if torque is None:
            return True
        from bvi_atr_controller.reduced import fields_of, with_fields
        target = self.reduced.predict(u)
        why = solution_violation(self.case, self.uncontrolled, with_fields(self.uncontrolled, target))
        if why:
            self.rejected_commands += 1
            self.node.get_logger().error(f"/atr/torque_command step {msg.control_step} refused ({self.case.source}): "
                                         f"its reduced-model response: {why}; the previous command stays in force")
            return True
        self.watchdog.command_applied()
        prev = fields_of(self.solution)
        self.transition = dict(prev=prev, target=target, n=0, n_settle=self.settling.revolutions_to(0.99))
        self._predicted = {k: v for k, v in self._predicted.items() if k == self.step}  # the one in check, if any
        self._predicted[int(msg.control_step)] = target
        self.step, self.torque_nm, self.actuation = int(msg.control_step), torque, "command"
        self._check_wanted = (self.step, torque)
        self._log(f"revolution {self.revolution}: control step {self.step} through the reduced model "
                  f"(settles over {self.transition['n_settle']} revolutions; free-wake check queued)")
        return True

    def _advance_transition(self):
        """The fields of the next revolution of a command moving through the reduced model."""
        from bvi_atr_controller.reduced import blend, with_fields
        tr = self.transition
        tr["n"] += 1
        settled = 1.0 if tr["n"] >= tr["n_settle"] else self.settling.settled(tr["n"])
        self.solution = with_fields(self.uncontrolled, blend(tr["prev"], tr["target"], settled))
        self.response_model, self.wall_s, self._fresh = "reduced", 0.0, True
        if tr["n"] >= tr["n_settle"]:
            self.transition = None

    def _checked(self, step: int, out):
        """A free-wake solution of a command applied through the reduced model: the model's error for it;
        published once the command has settled, if it is still in force."""
        target = self._predicted.pop(step, None)
        if not out.ok:
            self.node.get_logger().error(f"check of control step {step} on its {self.p['inflow']} solution: {out.error}")
            return
        hf = out.value
        note = "no reduced prediction kept for it"
        if target is not None:
            from bvi_atr_controller.reduced import missed_share
            share = missed_share(target["cn_m2"], hf.cn_m2, self.uncontrolled.cn_m2)
            if np.isfinite(share):  # u = 0 (the controller's first measurement) changes nothing: no error to measure
                self.reduced_error = share
                note = f"the reduced model missed {100 * self.reduced_error:.2f} % of its cn_m2 change"
            else:
                note = "it does not change cn_m2 (nothing for the reduced model to miss)"
        why = solution_violation(self.case, self.uncontrolled, hf)
        self._log(f"check of control step {step} on its {self.p['inflow']} solution ({out.wall_s:.1f} s): {note}"
                  + (f"; {why}" if why else ""))
        if step == self.step and not why:
            # a check faster than the settling revolutions waits for the last of them (_adopt_check)
            self._held_check = (step, hf, out.wall_s)
            self._adopt_check()

    def _adopt_check(self):
        """Publish the checked free-wake solution from the next revolution on, once its command has settled
        and is still in force."""
        if self._held_check is None or self.transition is not None:
            return
        step, hf, wall_s = self._held_check
        self._held_check = None
        if step == self.step:
            self.solution, self.wall_s, self._fresh = hf, wall_s, True
            self.response_model = self.p["inflow"]
            self._published = 0

    def _start_next(self):
        """With the solver idle: fit the reduced model once the controller named its database, the free-wake
        check of the newest command the reduced model applied, solve the newest command, or the watchdog's
        next ramp revolution."""
        if self._reduced_wanted:
            self.job = ("reduced", self.step, None)
            self.solver.submit("reduced", "reduced", self._reduced_wanted, self.p["cache_dir"])
            return
        if self._check_wanted is not None:
            step, torque = self._check_wanted
            self._check_wanted = None
            self._submit("check", step, torque, budget_s=self.case.envelope.max_solve_wall_s)
            return
        if self.pending is not None and self.pending.control_step != self.step:
            msg, self.pending = self.pending, None
            torque = self._check(msg)
            if torque is not None:
                self.watchdog.command_applied()
                self._log(f"revolution {self.revolution}: applying control step {msg.control_step}")
                self._submit("command", int(msg.control_step), torque, budget_s=self.case.envelope.max_solve_wall_s)
                return
        elif self.pending is not None:
            self.pending = None
        act = self.watchdog.next(self.torque_nm, time.monotonic())
        if act.torque_nm is not self.torque_nm:
            self._ramp_note = act.note
            self._log(f"revolution {self.revolution}: {act.note}: peak torque "
                      f"{float(np.max(np.abs(act.torque_nm))):.3g} N m")
            self._submit("ramp", self.step, act.torque_nm)
        else:
            self.actuation = act.note

    def _solve_at_start(self, torque_nm, stop, spin):
        """A start-up solve (the baseline, the uncontrolled revolution): spin until the solver answers."""
        self._submit("start-up", self.step, torque_nm)
        while not stop.is_set():
            if self._collect():
                if self.failed:
                    raise RuntimeError(f"start-up solve failed: {self.failed}")
                return True
            spin(0.05)
        return False

    def _flush(self, timeout_s: float = 10.0):
        """Before exiting on max_revolutions: wait (bounded) until every reliable subscriber has acknowledged
        what was published, so the last revolution is not lost with this process (a subscriber on another
        host is a network round trip away)."""
        from rclpy.duration import Duration
        for pub in (self.pub_state, self.pub_surface, self.pub_info):
            pub.wait_for_all_acked(Duration(seconds=timeout_s))

    def _check(self, msg):
        """The command's torques (2, N_psi), or None (refused, logged) if its shape is wrong or it leaves the
        rotor's envelope; the command in force stays then."""
        n_psi = self.case.discretisation.n_azimuth
        torque = np.asarray(msg.torque_nm, dtype=float)
        if torque.size != 2 * n_psi or not np.all(np.isfinite(torque)):
            self.node.get_logger().error(f"/atr/torque_command step {msg.control_step}: torque_nm has "
                                         f"{torque.size} values (expected 2 x {n_psi}) or non-finite ones; "
                                         "ignored, the previous command stays in force")
            return None
        why = envelope_violation(self.case, self.torque_nm, torque.reshape(2, n_psi))
        if why:
            self.rejected_commands += 1
            self.node.get_logger().error(f"/atr/torque_command step {msg.control_step} outside the rotor's "
                                         f"envelope ({self.case.source}): {why}; refused, the previous command "
                                         "stays in force")
            return None
        return torque.reshape(2, n_psi)

    def _publish(self, solution, wall_s):
        t_sim = self.revolution * self.period_s
        T = lambda n: message_class(f"bvi_msgs/msg/{n}")
        state = fill(T("BladeState")(), solution, revolution=self.revolution, control_step=self.step,
                     model=self.model, n_azimuth=solution.azimuth_rad.size, n_radial=solution.radius_m.size,
                     n_torsion_modes=np.asarray(solution.torsion_modal).shape[1], solve_wall_s=wall_s,
                     rejected_commands=self.rejected_commands, actuation=self.actuation,
                     response_model=self.response_model, reduced_model_error=self.reduced_error,
                     torque_nm=np.zeros((2, self.case.discretisation.n_azimuth)) if self.torque_nm is None else self.torque_nm)
        surface = getattr(solution, "surface", None)
        fresh = self._fresh
        self._fresh = False
        if fresh:
            self._surface_revolution = self.revolution
        state.surface_revolution = self._surface_revolution
        # the surface first: a subscriber that pairs each revolution with its surface finds it there
        due = fresh or self.revolution % self.p["surface_every"] == 0
        if surface is not None and self.p["publish_surface"] and due:
            msg = fill(T("SurfacePressure")(), surface, revolution=self.revolution, control_step=self.step,
                       n_azimuth=surface.n_azimuth)
            self.pub_surface.publish(stamp(msg, t_sim))
        self.pub_state.publish(stamp(state, t_sim))
        clock = message_class(CLOCK_TOPIC[1])()
        sec = int(t_sim)
        clock.clock.sec, clock.clock.nanosec = sec, int((t_sim - sec) * 1e9)
        self.pub_clock.publish(clock)

    def _due(self) -> bool:
        """Whether the next revolution goes out now. Paced: on the Pacer's schedule, whatever the solver is
        doing. Pace 0: simulated time waits for the physics (no revolution while a solve runs), then a
        revolution every revolution_period_s (idle_period_s once idle; at once for a new solution)."""
        if self.pacer is not None:
            return self.pacer.due()
        if self._fresh:
            return True
        if self.job is not None:
            return False
        idle = self._published >= self.p["idle_after_revolutions"]
        return time.monotonic() >= self._next_tick_s or (idle and self.pending is not None)

    def _wait_s(self) -> float:
        if self.pacer is not None:
            return self.pacer.wait_s()
        if self.job is not None:
            return 0.05  # the solver's answer is polled at this interval
        return max(0.0, self._next_tick_s - time.monotonic())

    def run(self, stop):
        from rclpy.executors import SingleThreadedExecutor
        executor = SingleThreadedExecutor()
        executor.add_node(self.node)
        spin = lambda s: executor.spin_once(timeout_sec=s)
        info = fill(message_class("bvi_msgs/msg/RotorInfo")(), **rotor_info_fields(self.case, self.case.discretisation.n_azimuth),
                    commands_authenticated=self.verifier is not None)
        self.pub_info.publish(stamp(info, 0.0))
        self._log(f"case {self.case.name} ({self.case.source}), model {self.model}, "
                  + (f"pace {self.p['pace']:g} x real time" if self.pacer else "as fast as possible")
                  + ": solving the baseline; commands "
                  + (f"authenticated (run {self.verifier.key.run_id})" if self.verifier else "NOT authenticated "
                     "(no command_key_file: any process on the domain can command the rotor)"))
        spin(0.0)
        self.solver = BackgroundProcess(functools.partial(RotorSolver, self.case, self.model, self.p["inflow"]),
                                        nice=self.p["solver_nice"])
        try:
            if not self._solve_at_start(None, stop, spin):
                return
            if self.p["inflow"] == "free_wake":  # the uncontrolled revolution on the path of every command (plant.py)
                if not self._solve_at_start(np.zeros((2, self.case.discretisation.n_azimuth)), stop, spin):
                    return
            self.uncontrolled = self.solution  # what the envelope measures the twist change from
            self._wait_for_readers(stop, spin)
            self._loop(stop, spin)
        finally:
            self.solver.close()
            executor.remove_node(self.node)

    def _readers_missing(self) -> str:
        """What revolution 0 still waits for: the counted readers of the blade state and surface writers and the
        wait_for_reader_nodes on both topics ('' when none)."""
        names = reader_names(self.p["wait_for_reader_nodes"])
        return "; ".join(m for m in (
            readers_missing(self.node, self.pub_state, "/rotor/blade_state", self.p["wait_for_subscribers"], names),
            readers_missing(self.node, self.pub_surface, "/rotor/surface_pressure",
                            self.p["wait_for_surface_subscribers"], names if self.p["publish_surface"] else ()))
            if m)

    def _wait_for_readers(self, stop, spin):
        """Before revolution 0: until _readers_missing() is empty, stopped, or wait_for_subscribers_s (then said)."""
        end = time.monotonic() + self.p["wait_for_subscribers_s"]
        while (missing := self._readers_missing()) and not stop.is_set() and time.monotonic() < end:
            spin(0.05)
        if missing and not stop.is_set():
            self.node.get_logger().warning(f"revolution 0 published after {self.p['wait_for_subscribers_s']:g} s "
                                           f"without every reader: {missing}")

    def _loop(self, stop, spin):
        import rclpy
        self._next_tick_s = time.monotonic()
        while not stop.is_set() and rclpy.ok():
            spin(0.0)
            self.failed = ""
            self._collect()
            self._adopt_check()
            if self.reduced is not None and self.pending is not None and self.pending.control_step != self.step:
                self._apply_reduced()
            if self.job is None:
                self._start_next()
            if self._due():
                if self.transition is not None:
                    self._advance_transition()
                self._publish(self.solution, self.wall_s)
                idle = self._published >= self.p["idle_after_revolutions"]
                if self.pacer is not None:
                    self.pacer.passed()
                    self.timing.tick()
                else:
                    self.timing.tick(self.p["idle_period_s"] if idle else None)
                if self.revolution % 20 == 0:
                    self._log(f"revolution {self.revolution}, control step {self.step}")
                self.revolution += 1
                if self.p["max_revolutions"] and self.revolution >= self.p["max_revolutions"]:
                    self._flush()
                    break
                self._published += 1
                idle = self._published >= self.p["idle_after_revolutions"]
                self._next_tick_s = time.monotonic() + self.p["idle_period_s" if idle else "revolution_period_s"]
            spin(min(0.05, self._wait_s()))


def main(argv=None) -> int:
    return node_main(RotorSimNode, "bvi_rotor_sim", argv)


if __name__ == "__main__":
    sys.exit(main())
