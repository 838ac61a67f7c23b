"""`bvi.py demo` / `bvi.py run`: the nodes and the recorder as separate processes on an isolated ROS
domain, the closed loop (identification database, then control steps until converged or a step
limit), a clean stop, and a summary table. The launcher itself is a small monitor node (progress,
summary); it does no physics.
Every run has its own command key (bvi_ros.command_auth): the launcher writes it in a fresh private folder
(or takes --command-key FILE), passes it to the rotor and the controller it starts, and removes the folder
at the end; the controller signs each /atr/torque_command with it and the rotor applies only those.
"""
import argparse
import math
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bvi_rotor_sim.inflow import INFLOW_MODELS
from bvi_atr_controller.states import NO_MEASUREMENT, STEP_FIELDS, STEP_STATES, ControlState, step_line

from .processes import ROOT, Child, isolated_env, node_command

NODES = ("rotor", "acoustics", "controller", "recorder", "workers")
COARSE_CASE = ROOT / "src/bvi_rotor_sim/config/hart2_coarse.yaml"
DEFAULT_CASE = ROOT / "src/bvi_rotor_sim/config/hart2_default.yaml"
PARAMS = {
    "rotor": ROOT / "src/bvi_rotor_sim/config/bvi_rotor_sim.params.yaml",
    "acoustics": ROOT / "src/bvi_acoustics/config/bvi_acoustics.params.yaml",
    "controller": ROOT / "src/bvi_atr_controller/config/bvi_atr_controller.params.yaml",
    "workers": ROOT / "src/bvi_atr_controller/config/bvi_worker.params.yaml",
}
# --quick: J weighs BPF 6-9 only (z keeps the contract's 6-17, but the coarse case's 72 steps carry BPF
# content up to 72 / (2 x 4) = 9: above that z is solver noise), a smaller identification design (each
# input alone at +-0.2 deg, 2 combined cases: 19 coarse free-wake re-solves of ~10 s) and a coarser
# noise map; everything else as configured.
QUICK_CONTROLLER_OVERRIDES = {"weights.wz_per_db2": [1.0] * 4 + [0.0] * 8, "identification.amplitudes_deg": [0.2],
                              "identification.n_combined": 2,
                              "weights.wu_per_rad2": 1.0e8}  # coarse T at the mic under the window (62 dB/deg): the loop on it settles at max |u| 0.22 deg, twist 0.37 deg


# Choice: a paced run's controller waits until the reduced model's response to a command is 99 % settled: the
# wake lag of one revolution (bvi_atr_controller.reduced.WAKE_LAG_REVOLUTIONS) dominates, the torsion transient
# decays by ~0.04 per revolution (validation/reduced_response.py, coarse case)
PACED_SETTLING_REVOLUTIONS = 5
# Choice: after the controller finished, wait this long at most for the free-wake check of its final command (a
# re-solve at the default resolution takes 75-90 s, and it may queue behind the check of the command before)
CHECK_WAIT_S = 300.0


def parser(prog: str, need_config: bool) -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog=f"bvi.py {prog}")
    if need_config:
        ap.add_argument("--config", required=True, help="rotor case YAML (any case)")
    else:
        ap.add_argument("--quick", action="store_true", help="coarse case (hart2_coarse.yaml) for CI, a few minutes")
    ap.add_argument("--bag", help="bag directory (default bags/<timestamp>_<case>/)")
    ap.add_argument("--no-bag", action="store_true", help="do not start the recorder")
    ap.add_argument("--view", action="store_true", help="stream to rerun while running (view.py --live)")
    ap.add_argument("--model", choices=("full", "torsion_only"), default="torsion_only")
    ap.add_argument("--nodes", default=",".join(NODES),
                    help=f"comma-separated subset of {','.join(NODES)}; the others may run on another host "
                         "(then export the same ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET on both)")
    ap.add_argument("--workers", type=int, default=2, help="identification worker processes (default 2)")
    ap.add_argument("--max-steps", type=int, default=0, help="control step limit (0 = controller config)")
    # Choice: demo runs the rotor in real time (the demonstrator's point); run (the study's stages) as fast as possible
    ap.add_argument("--pace", type=float, default=0.0 if need_config else 1.0,
                    help="rotor revolutions at this multiple of real time (1 = 2 pi / Omega apart in wall time; "
                         "0 = as fast as possible); default %(default)g")
    ap.add_argument("--settling", type=int, default=None,
                    help="settling revolutions after each command (default: with --pace > 0 the reduced model's 99 %% "
                         "settling, %d; else 1)" % PACED_SETTLING_REVOLUTIONS)
    ap.add_argument("--noise-map-every", type=int, default=0, help="noise map every k revolutions (0 = default)")
    ap.add_argument("--timeout-s", type=float, default=0.0, help="give up after this wall time (0 = default)")
    ap.add_argument("--controller-config", default="", help="controller YAML (default: the package's)")
    ap.add_argument("--observers", default="",
                    help="observer YAML (microphones, planes) for the acoustics and the controller's plant alike; "
                         "its first microphone is the controller's (default: bvi_acoustics/config/observers.yaml)")
    ap.add_argument("--no-cache", action="store_true",
                    help="regenerate the identification database and the baseline solution (cache/baselines/)")
    ap.add_argument("--inflow", choices=INFLOW_MODELS, default="free_wake",
                    help="rotor wake model (only free_wake gives the surface pressure the acoustics needs)")
    ap.add_argument("--plant", choices=("rotor", "synthetic"), default="rotor",
                    help="identification plant of the controller and the workers (synthetic: no physics)")
    ap.add_argument("--keep-going", action="store_true",
                    help="keep the other nodes running when one dies (until finished, timeout or Ctrl-C)")
    ap.add_argument("--verbose", action="store_true", help="print every node's log lines")
    ap.add_argument("--command-key", default="", metavar="FILE",
                    help="an existing command key file (mode 0600; python3 -m bvi_ros.command_auth new writes one) "
                         "instead of a new one for this run: give the same FILE to launches that split the rotor "
                         "and the controller between them")
    return ap


class Monitor:
    """Subscribes to the loop's outputs for the progress lines and the summary."""

    def __init__(self, command_key_file: str = ""):
        import rclpy
        from bvi_ros.command_auth import CommandVerifier, load_key_file
        from bvi_ros.wire import message_class, topic_qos
        self.node = rclpy.create_node("bvi_launch_monitor")
        # the summary counts only the commands the rotor applies too: those signed with this run's key
        self.verifier = CommandVerifier(load_key_file(command_key_file)) if command_key_file else None
        T = lambda n: message_class(f"bvi_msgs/msg/{n}")
        sub = lambda t, n, cb: self.node.create_subscription(T(n), t, cb, topic_qos(t))
        self.status, self.harmonics, self.maps, self.commands = [], [], [], []
        self.revolution, self.control_step, self.info = -1, 0, None
        self.actuation, self.peak_torque_nm = "command", 0.0  # what the rotor applies (its watchdog may ramp)
        self.rejected_commands = 0  # /atr/torque_command messages the rotor dropped (authentication)
        self.models = {}  # revolution -> (control step, BladeState.response_model)
        self.reduced_model_error = float("nan")  # the rotor's newest free-wake check of a reduced-model command
        sub("/atr/status", "ControlStatus", self.status.append)
        sub("/acoustics/bpf_harmonics", "BpfHarmonics", self.harmonics.append)
        sub("/acoustics/noise_map", "NoiseMap", self.maps.append)
        sub("/atr/torque_command", "AtrCommand", self._on_command)
        sub("/rotor/blade_state", "BladeState", self._on_state)
        sub("/rotor/info", "RotorInfo", lambda m: setattr(self, "info", m))
        from diagnostic_msgs.msg import DiagnosticArray
        from bvi_ros.diagnostics import DIAGNOSTICS_TOPIC
        self.timing = {}  # node status name -> (level, {key: value}) of its newest /diagnostics report
        self.node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, self._on_diagnostics, 10)

    def _on_diagnostics(self, msg):
        for st in msg.status:
            self.timing[st.name] = (st.message, {kv.key: kv.value for kv in st.values})

    def _on_command(self, msg):
        if self.verifier is None or self.verifier.check(msg).ok:
            self.commands.append(msg)

    def _on_state(self, msg):
        self.revolution, self.control_step = msg.revolution, msg.control_step
        self.rejected_commands = msg.rejected_commands
        self.actuation = msg.actuation or "command"
        self.peak_torque_nm = float(np.max(np.abs(msg.torque_nm), initial=0.0))
        self.models[msg.revolution] = (msg.control_step, msg.response_model)
        self.reduced_model_error = msg.reduced_model_error

    def harmonics_of(self, control_step: int, reduced: bool) -> list:
        """The harmonics of the revolutions of one control step whose fields came from the reduced model
        (reduced=True) or from a solution (False)."""
        return [h for h in self.harmonics if self.models.get(h.revolution, (None, ""))[0] == control_step
                and (self.models[h.revolution][1] == "reduced") == reduced]

    def used_reduced(self) -> bool:
        return any(m == "reduced" for _, m in self.models.values())


def _fmt_s(s: float) -> str:
    """Seconds as 'm:ss.s' from a minute on (rounded first, so 539.99 s is 9:00.0, not 8:60.0)."""
    tenths = int(round(s * 10))
    if tenths < 600:
        return f"{tenths / 10:.1f} s"
    minutes, rest = divmod(tenths, 600)
    return f"{minutes}:{rest / 10:04.1f}"


class UsageError(ValueError):
    """A command-line value the launcher refuses; the message names it (exit status 2, no traceback)."""


def _plan(args, case_file: Path, quick: bool) -> dict:
    """Check the inputs and fix what this run is: nodes, case, bag, controller overrides, observers."""
    from bvi_rotor_sim.case import CaseError, load_case

    from .recorder import default_bag_dir
    nodes = [n.strip() for n in args.nodes.split(",") if n.strip()]
    unknown = [n for n in nodes if n not in NODES]
    if unknown:
        raise UsageError(f"--nodes: unknown {unknown}; allowed {list(NODES)}")
    if not nodes:
        raise UsageError(f"--nodes {args.nodes!r}: no node named; allowed {list(NODES)}")
    if args.settling is None:
        args.settling = PACED_SETTLING_REVOLUTIONS if args.pace > 0 else 1
    for flag, value, lo, hi in (("--workers", args.workers, 0, 64), ("--max-steps", args.max_steps, 0, 10000),
                                ("--settling", args.settling, 0, 1000), ("--pace", args.pace, 0.0, 100.0), ("--noise-map-every", args.noise_map_every,
                                                                         0, 100000),
                                ("--timeout-s", args.timeout_s, 0.0, 30 * 86400.0)):
        if not lo <= value <= hi:
            raise UsageError(f"{flag} {value}: allowed {lo} to {hi}")
    if not case_file.is_file():
        raise UsageError(f"case file {case_file} not found")
    try:
        case = load_case(case_file)
    except CaseError as exc:
        raise UsageError(f"case file rejected: {exc}") from None
    overrides = dict(QUICK_CONTROLLER_OVERRIDES) if quick else {}
    overrides["plant.model"] = args.model
    observers = ""
    if args.observers:
        from bvi_acoustics.observers import ObserverError, load_microphones
        observers = str(Path(args.observers).resolve())
        if not Path(observers).is_file():
            raise UsageError(f"--observers {args.observers}: no such file")
        try:
            load_microphones(observers)
        except ObserverError as exc:
            raise UsageError(f"--observers: {exc}") from None
        overrides["plant.observers_file"] = observers  # the database hears what the acoustics node hears
    from bvi_atr_controller.config import ConfigError, load_config
    try:  # the controller and the workers would refuse it too, after start-up
        load_config(args.controller_config or None, overrides)
    except ConfigError as exc:
        raise UsageError(f"--controller-config: {exc}") from None
    bag = None
    if "recorder" in nodes and not args.no_bag:
        # Choice: a relative --bag is the caller's, as for any command-line path; an existing one is refused
        # here, before anything is written into it (the recorder refuses it too).
        bag = Path(args.bag).resolve() if args.bag else default_bag_dir(case.name)
        if bag.exists():
            raise UsageError(f"--bag {args.bag or bag}: {bag} exists; choose a new path (nothing was written)")
        parent = next((p for p in bag.parents if p.exists()), None)  # the deepest folder that exists
        if parent is None or not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
            raise UsageError(f"--bag {args.bag or bag}: cannot create it under {parent} (not a writable folder); "
                             "nothing was started")
    command_key = ""
    if args.command_key:
        from bvi_ros.command_auth import CommandAuthError, load_key_file
        command_key = str(Path(args.command_key).resolve())
        try:
            load_key_file(command_key)
        except CommandAuthError as exc:
            raise UsageError(f"--command-key: {exc}") from None
    return dict(nodes=nodes, case=case, case_file=case_file, quick=quick, bag=bag, overrides=overrides,
                observers=observers, command_key=command_key,
                timeout_s=args.timeout_s or (3600.0 if quick else 6 * 3600.0))


def _start_children(args, plan: dict, env: dict, on_line, children: dict) -> None:
    """The recorder, the workers, the rotor, the acoustics, the controller (and the live view) as
    child processes, in this order, into `children` {name: Child} (so that a failed start still stops
    the ones already started)."""
    nodes, bag, ov_text = plan["nodes"], plan["bag"], json.dumps(plan["overrides"])
    common = {"case_file": str(plan["case_file"])}
    key = {"command_key_file": plan["command_key"]}  # the rotor applies only what the controller signs with it
    if bag is not None:
        rec = children["recorder"] = Child("recorder", [sys.executable, "-m", "bvi_cli.recorder", "--out", str(bag),
                                                        "--case", plan["case"].name], env, on_line)
        # Choice: the other nodes start once the recorder's readers exist (at most 30 s): what a node publishes
        # before its reader is matched is not in the bag, and the acoustics' wait for its matched readers also
        # counts those of a controller in another launch (the study's control_full stage lost its step 0)
        end = time.monotonic() + 30.0
        while rec.alive() and not any(line.startswith("recorder: writing") for line in rec.lines) \
                and time.monotonic() < end:
            time.sleep(0.05)
    if "workers" in nodes:
        for k in range(args.workers):
            name = f"w{k + 1}"
            argv = node_command("bvi_atr_controller.worker_node", [PARAMS["workers"]],
                                {**common, **key, "worker_name": name, "config_overrides": ov_text, "plant": args.plant,
                                 **({"config_file": args.controller_config} if args.controller_config else {})})
            children[f"worker {name}"] = Child(f"worker {name}", argv + ["-r", f"__node:=bvi_worker_{name}"],
                                               env, on_line)
    if "rotor" in nodes:
        readers = 1 + (bag is not None) + ("acoustics" in nodes)  # of /rotor/blade_state: monitor, recorder, acoustics
        surface_readers = (bag is not None) + ("acoustics" in nodes)
        named = ",".join(n for n, here in (("bvi_recorder", bag is not None), ("bvi_acoustics", "acoustics" in nodes))
                         if here)  # the readers of both topics that must not miss revolution 0
        children["rotor"] = Child("rotor", node_command("bvi_rotor_sim.node", [PARAMS["rotor"]],
                                                        {**common, **key, "model": args.model, "inflow": args.inflow,
                                                         "pace": float(args.pace), "wait_for_subscribers": readers,
                                                         "wait_for_surface_subscribers": surface_readers,
                                                         "wait_for_reader_nodes": named}),
                                  env, on_line)
    # Choice: with a paced rotor, a gap of two revolution periods in the harmonics is a missed deadline (the
    # acoustics offers it, the controller requests it); as fast as possible (pace 0) there is no deadline
    deadline_s = 2.0 * 2.0 * math.pi / plan["case"].rotor.omega_rad_s / args.pace if args.pace > 0 else 0.0
    if "acoustics" in nodes:
        # of /acoustics/bpf_harmonics in this launch: the monitor, the recorder, the controller
        acoustic = {"harmonics_deadline_s": deadline_s,
                    "wait_for_subscribers": 1 + (bag is not None) + ("controller" in nodes),
                    "wait_for_reader_nodes": "bvi_recorder" if bag is not None else ""}
        if plan["quick"]:
            acoustic.update(map_n_x=9, map_n_y=7)
        if args.noise_map_every:
            acoustic["noise_map_every"] = args.noise_map_every
        if plan["observers"]:
            acoustic["observers_file"] = plan["observers"]
        children["acoustics"] = Child("acoustics", node_command("bvi_acoustics.node", [PARAMS["acoustics"]],
                                                                acoustic), env, on_line)
    if "controller" in nodes:
        ctrl = {**common, **key, "config_overrides": ov_text, "settling_revolutions": args.settling,
                "input_deadline_s": deadline_s,
                "plant": args.plant,
                "min_workers": 1, "use_cached_database": not args.no_cache}
        if args.max_steps:
            ctrl["max_steps"] = args.max_steps
        if args.controller_config:
            ctrl["config_file"] = args.controller_config
        children["controller"] = Child("controller", node_command("bvi_atr_controller.node",
                                                                  [PARAMS["controller"]], ctrl), env, on_line)
    if args.view:
        view = [sys.executable, "-m", "bvi_cli.view", "--live"]
        if not os.environ.get("DISPLAY"):
            view += ["--save", str((bag.parent / f"{bag.name}_live.rrd") if bag else ROOT / "bvi_live.rrd")]
        children["view"] = Child("view", view, env, on_line)


def _stop_children(children: dict, verbose: bool) -> None:
    """Every node at once, the recorder last (so that it has the final messages)."""
    from .processes import stop_all
    t_stop = time.perf_counter()
    codes = stop_all([c for n, c in children.items() if n != "recorder"])
    if "recorder" in children:
        codes["recorder"] = children["recorder"].stop()
    for name, code in codes.items():
        if code not in (0, -2, 130) and verbose:
            print(f"  [{name}] exit status {code}", flush=True)
    print(f"stopped all processes in {time.perf_counter() - t_stop:.1f} s", flush=True)


def launch(args, case_file: Path, quick: bool) -> int:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from bvi_ros.runtime import ros_init, stop_event
    from bvi_ros.security import security_status
    may_start, security_line = security_status()
    if not may_start:  # before anything is written or started
        print(f"bvi: {security_line}", file=sys.stderr)
        return 2
    try:
        plan = _plan(args, case_file, quick)
    except UsageError as exc:
        print(exc, file=sys.stderr)
        return 2
    case, bag = plan["case"], plan["bag"]
    env = isolated_env()
    # One baseline solve shared by the rotor node, the controller and the workers (bvi_rotor_sim.baseline_cache);
    # --no-cache: a fresh folder, shared within this run only.
    from bvi_rotor_sim.baseline_cache import CACHE_ENV
    env[CACHE_ENV] = (tempfile.mkdtemp(prefix="bvi_baselines_") if args.no_cache
                      else str(ROOT / "cache" / "baselines"))
    key_dir = None
    if not plan["command_key"]:  # this run's own key, in a fresh private folder removed at the end
        from bvi_ros.command_auth import write_key_file
        plan["command_key"] = str(write_key_file())
        key_dir = Path(plan["command_key"]).parent
    t_start = time.perf_counter()
    print(f"bvi {('demo --quick' if quick else 'run')}: case {case.name} ({case_file}), model {args.model}, "
          f"ROS_DOMAIN_ID={env['ROS_DOMAIN_ID']} (discovery {env['ROS_AUTOMATIC_DISCOVERY_RANGE']}), "
          f"nodes {','.join(plan['nodes'])}" + (f", bag {bag}" if bag else ""), flush=True)
    from bvi_ros.command_auth import load_key_file
    print(f"command key {plan['command_key']} (run id {load_key_file(plan['command_key']).run_id})" +
          ("" if {"rotor", "controller"} <= set(plan["nodes"]) or not key_dir else
           "; a rotor or controller of another launch must get it with --command-key"), flush=True)
    print(f"security: {security_line}", flush=True)
    os.environ.update({k: env[k] for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE",
                                           "FASTDDS_BUILTIN_TRANSPORTS")})
    verbose = args.verbose

    def on_line(name, line):
        if verbose or any(k in line for k in ("ERROR", "Traceback", "error:", "Error:", "WARN")):
            print(f"  [{name}] {line}", flush=True)

    children = {}
    monitor = executor = None
    result = {"outcome": "failed to start", "detail": "", "identification_s": None}
    try:
        _start_children(args, plan, env, on_line, children)
        for name, child in children.items():
            print(f"started {name} (pid {child.pid})", flush=True)
        ros_init([sys.argv[0]])
        stop = stop_event()
        monitor = Monitor(plan["command_key"])
        executor = SingleThreadedExecutor()
        executor.add_node(monitor.node)
        result = _supervise(monitor, executor, children, stop, plan["timeout_s"], t_start, args.keep_going,
                            _step_limit(args, plan["overrides"]))
    finally:
        _stop_children(children, verbose)
        if key_dir is not None:
            shutil.rmtree(key_dir, ignore_errors=True)
    if monitor is None:
        return 1
    summary = summarise(monitor, result, time.perf_counter() - t_start, bag)
    print_summary(summary)
    if bag is not None and bag.is_dir():
        (bag / "summary.json").write_text(json.dumps(summary, indent=1, default=float))
        print(f"bag: {bag}\n  replay: python3 bvi.py replay {bag}\n  view:   python3 bvi.py view {bag}", flush=True)
    executor.remove_node(monitor.node)
    monitor.node.destroy_node()
    if rclpy.ok():
        rclpy.shutdown()
    return 0 if result["outcome"] in ("finished", "running") else 1


def _step_limit(args, overrides) -> int:
    if args.max_steps:
        return args.max_steps
    try:
        from bvi_atr_controller.config import load_config
        return load_config(args.controller_config or None, overrides).max_steps
    except Exception:  # the controller node reports a bad config itself
        return 0


def _supervise(monitor, executor, children, stop, timeout_s, t0, keep_going, max_steps=0) -> dict:
    """Spin the monitor until the controller finishes (and the final noise map arrives), a fault,
    a dead node, a timeout or SIGINT; print progress meanwhile."""
    seen_status, last_beat, finished_at = 0, 0.0, None
    waiting_check = False
    t_loop_end = None
    outcome, detail = "running", ""
    t_ident_end = None
    reported = set()
    deaths = {}  # node -> (elapsed s, exit status) of each node that died while the run went on
    while True:
        executor.spin_once(timeout_sec=0.1)
        elapsed = time.perf_counter() - t0
        for st in monitor.status[seen_status:]:
            if st.state == ControlState.IDENTIFYING:
                print(f"[{_fmt_s(elapsed)}] {st.message}", flush=True)
            else:
                if t_ident_end is None:
                    t_ident_end = elapsed
                if st.state == ControlState.FINISHED:
                    print(f"[{_fmt_s(elapsed)}] controller finished: {st.message}", flush=True)
                elif st.state == ControlState.SETTLING:
                    print(f"[{_fmt_s(elapsed)}] {st.message}", flush=True)
                elif st.state != ControlState.FAULT:
                    steps = [s for s in monitor.status if s.state not in NO_MEASUREMENT | {ControlState.FINISHED}]
                    per = (elapsed - t_ident_end) / max(1, len(steps))
                    print(f"[{_fmt_s(elapsed)}] control step {st.control_step} at revolution {monitor.revolution}: "
                          f"J {st.cost:.5g}, state {st.state}, {st.message[:90]}; ~{per:.1f} s per step" +
                          (f", at most ~{_fmt_s(per * max(0, max_steps - st.control_step))} left" if max_steps else ""),
                          flush=True)
            if st.state == ControlState.FAULT:
                outcome, detail = "fault", st.message
            if st.state == ControlState.FINISHED and finished_at is None:
                finished_at = time.perf_counter()
                t_loop_end = elapsed
        seen_status = len(monitor.status)
        if outcome == "fault":
            break
        if finished_at is not None:
            final = monitor.status[-1]
            last_cmd = monitor.commands[-1].control_step if monitor.commands else 0
            have_map = any(m.control_step == last_cmd for m in monitor.maps)
            # with the reduced model, the free-wake check of the final command too (one re-solve behind)
            checked = not monitor.used_reduced() or bool(monitor.harmonics_of(last_cmd, reduced=False))
            if not checked and not waiting_check:
                waiting_check = True
                print(f"[{_fmt_s(elapsed)}] waiting (at most {_fmt_s(CHECK_WAIT_S)}) for the free-wake check of the "
                      f"final command (step {last_cmd})", flush=True)
            limit = CHECK_WAIT_S if not checked else 60.0
            if (have_map and checked) or time.perf_counter() - finished_at > limit or "acoustics" not in children:
                outcome = "finished"
                detail = final.message
                break
        if time.perf_counter() - last_beat > 15.0:
            last_beat = time.perf_counter()
            if monitor.revolution < 0:
                state = "starting: the rotor solves its baseline, the controller and workers build the plant"
            else:
                state = (f"revolution {monitor.revolution}, control step in force {monitor.control_step}, "
                         f"{len(monitor.harmonics)} spectra received")
            last = monitor.status[-1] if monitor.status else None
            if "controller" in deaths:
                state += f"; controller: died at {_fmt_s(deaths['controller'][0])} (exit {deaths['controller'][1]})"
            elif last:
                state += f"; controller: {last.state}"
            if monitor.actuation != "command":
                state += f"; rotor: {monitor.actuation} (peak torque {monitor.peak_torque_nm:.3g} N m)"
            print(f"[{_fmt_s(elapsed)}] {state}", flush=True)
        dead = [n for n, c in children.items() if not c.alive() and n != "view" and n not in reported]
        if dead and keep_going:
            reported.update(dead)
            deaths.update({n: (elapsed, children[n].proc.returncode) for n in dead})
            print(f"[{_fmt_s(elapsed)}] node(s) died: " + ", ".join(f"{n} (exit {children[n].proc.returncode})"
                                                                  for n in dead) + "; the others keep running",
                  flush=True)
        elif dead:
            outcome = "node died"
            detail = ", ".join(f"{n} (exit {children[n].proc.returncode}): " + " | ".join(children[n].lines[-3:])
                               for n in dead)
            print(f"[{_fmt_s(elapsed)}] {detail}", file=sys.stderr, flush=True)
            break
        if stop.is_set():
            outcome, detail = "interrupted", "SIGINT"
            break
        if elapsed > timeout_s:
            outcome, detail = "timeout", f"no result after {timeout_s:.0f} s"
            break
    loop_s = t_loop_end - t_ident_end if t_loop_end is not None and t_ident_end is not None else None
    return {"outcome": outcome, "detail": detail, "identification_s": t_ident_end, "loop_s": loop_s, "deaths": deaths}


def summarise(monitor, result, wall_s, bag) -> dict:
    steps = [s for s in monitor.status if s.state in STEP_STATES]
    final_cmd = monitor.commands[-1].control_step if monitor.commands else 0
    base = [h for h in monitor.harmonics if h.control_step == 0]
    last = [h for h in monitor.harmonics if h.control_step == final_cmd]
    out = {"outcome": result["outcome"], "detail": result["detail"], "wall_s": wall_s,
           "identification_s": result["identification_s"], "loop_s": result.get("loop_s"), "control_steps": len(steps),
           "revolutions": monitor.revolution + 1, "final_control_step": final_cmd,
           "rejected_commands": int(monitor.rejected_commands),
           "nodes_died": {n: {"at_s": float(t), "exit": code} for n, (t, code) in result.get("deaths", {}).items()},
           "rotor_actuation": monitor.actuation, "rotor_peak_torque_nm": monitor.peak_torque_nm,
           "bag": str(bag) if bag else None}
    if base:
        out["baseline_bvispl_db"], out["baseline_oaspl_db"] = base[-1].bvispl_db[0], base[-1].oaspl_db[0]
        out["microphone"] = base[-1].names[0]
    if last:
        out["final_bvispl_db"], out["final_oaspl_db"] = last[-1].bvispl_db[0], last[-1].oaspl_db[0]
    if monitor.used_reduced():  # the loop ran on the reduced model: its result and the free-wake check apart
        reduced, checked = monitor.harmonics_of(final_cmd, True), monitor.harmonics_of(final_cmd, False)
        if reduced:
            out["final_reduced_bvispl_db"], out["final_reduced_oaspl_db"] = reduced[-1].bvispl_db[0], reduced[-1].oaspl_db[0]
        if checked:
            out["final_free_wake_bvispl_db"], out["final_free_wake_oaspl_db"] = checked[-1].bvispl_db[0], checked[-1].oaspl_db[0]
            out["final_bvispl_db"], out["final_oaspl_db"] = out["final_free_wake_bvispl_db"], out["final_free_wake_oaspl_db"]
        out["reduced_model_error"] = float(monitor.reduced_model_error)
    out["cost_history"] = [float(s.cost) for s in steps]
    kind = {"state": str, "control_step": int}
    out["steps"] = [{k: kind.get(k, float)(getattr(s, k)) for k in STEP_FIELDS} for s in steps]
    out["u_history_deg"] = [np.rad2deg(np.asarray(s.u_rad)).round(5).tolist() for s in steps]
    out["step_compute_s"] = [float(s.step_compute_s) for s in steps]
    out["timing"] = {name: {"level": level, **values} for name, (level, values) in monitor.timing.items()}
    final_status = [s for s in monitor.status if s.state == ControlState.FINISHED]
    if final_status:
        out["final_cost"] = float(final_status[-1].cost)
    m0 = [m for m in monitor.maps if m.control_step == 0]
    m1 = [m for m in monitor.maps if m.control_step == final_cmd]
    if m0 and m1 and final_cmd:
        for field in ("bvispl_db", "oaspl_db"):
            d = np.asarray(getattr(m1[-1], field)) - np.asarray(getattr(m0[-1], field))
            out[f"plane_{field}_max_reduction"] = float(-d.min())
            out[f"plane_{field}_max_increase"] = float(d.max())
    return out


# the values every node's /diagnostics carries; a node's own come after them
def _standard_timing() -> tuple:
    from bvi_ros.diagnostics import TimingStats
    return ("level", *TimingStats().values())


def print_summary(s: dict):
    rows = [("outcome", f"{s['outcome']} {s['detail'][:80]}")]
    if "baseline_bvispl_db" in s:
        rows.append((f"baseline BVISPL / OASPL at {s.get('microphone', 'mic')}",
                     f"{s['baseline_bvispl_db']:.2f} / {s['baseline_oaspl_db']:.2f} dB"))
    if "final_bvispl_db" in s:
        rows.append((f"final BVISPL / OASPL (step {s['final_control_step']})",
                     f"{s['final_bvispl_db']:.2f} / {s['final_oaspl_db']:.2f} dB"))
        if "baseline_bvispl_db" in s:
            rows.append(("change BVISPL / OASPL", f"{s['final_bvispl_db'] - s['baseline_bvispl_db']:+.2f} / "
                                                  f"{s['final_oaspl_db'] - s['baseline_oaspl_db']:+.2f} dB"))
    if "final_reduced_bvispl_db" in s:
        rows.append(("final BVISPL / OASPL on the reduced model (the loop's)",
                     f"{s['final_reduced_bvispl_db']:.2f} / {s['final_reduced_oaspl_db']:.2f} dB"))
    if "reduced_model_error" in s:
        check = (f"{s['final_free_wake_bvispl_db']:.2f} / {s['final_free_wake_oaspl_db']:.2f} dB"
                 if "final_free_wake_bvispl_db" in s else "not in before the end")
        rows.append(("free-wake check of the final command: BVISPL / OASPL", check))
        rows.append(("reduced model's cn_m2 miss at the last free-wake check", f"{100 * s['reduced_model_error']:.2f} %"))
    if "plane_bvispl_db_max_reduction" in s:
        rows.append(("plane BVISPL max reduction / increase",
                     f"{s['plane_bvispl_db_max_reduction']:.2f} / {s['plane_bvispl_db_max_increase']:.2f} dB"))
        rows.append(("plane OASPL max reduction / increase",
                     f"{s['plane_oaspl_db_max_reduction']:.2f} / {s['plane_oaspl_db_max_increase']:.2f} dB"))
    if s["u_history_deg"]:
        rows.append(("final u (deg)", " ".join(f"{v:+.4f}" for v in s["u_history_deg"][-1])))
    if s["cost_history"]:
        rows.append(("J history", " ".join(f"{j:.4g}" for j in s["cost_history"])))
    for row in s.get("steps", []):
        rows.append((f"control step {row['control_step']}", step_line(row).split(": ", 1)[1] + f" ({row['state']})"))
    if "final_cost" in s:
        rows.append(("final J (settled final command)", f"{s['final_cost']:.5g}"))
    rows.append(("control steps / revolutions", f"{s['control_steps']} / {s['revolutions']}"))
    rows.append(("commands refused by the rotor (unsigned, forged, replayed or outside its envelope)", str(s.get("rejected_commands", 0))))
    for name, d in s.get("nodes_died", {}).items():
        rows.append((f"died: {name}", f"at {_fmt_s(d['at_s'])}, exit {d['exit']}"))
    if s.get("rotor_actuation", "command") != "command":
        rows.append(("rotor actuation at the end", f"{s['rotor_actuation']} (peak torque "
                                                  f"{s['rotor_peak_torque_nm']:.3g} N m)"))
    if s["identification_s"] is not None:
        rows.append(("wall: identification (incl. start-up)", _fmt_s(s["identification_s"])))
    if s.get("loop_s") is not None:
        rows.append(("wall: closed loop (identified to finished)", _fmt_s(s["loop_s"])))
    if s["step_compute_s"]:
        rows.append(("wall: median controller step compute", f"{1e3 * float(np.median(s['step_compute_s'])):.2f} ms"))
    standard = _standard_timing()
    for name, t in sorted(s.get("timing", {}).items()):  # each node's last /diagnostics report
        rows.append((f"{name} ({t['level']})", f"rate {t['rate_hz']} Hz, jitter p50/p99 {t['period_jitter_p50_ms']} / "
                     f"{t['period_jitter_p99_ms']} ms, deadline misses {t['deadline_misses']}, compute p50/max "
                     f"{t['compute_p50_ms']} / {t['compute_max_ms']} ms, latency p50/p99 {t['latency_p50_ms']} / "
                     f"{t['latency_p99_ms']} ms"
                     + "".join(f", {k.replace('_', ' ')} {v}" for k, v in t.items() if k not in standard)))
    rows.append(("wall: total", _fmt_s(s["wall_s"])))
    width = max(len(r[0]) for r in rows)
    print("\n" + "=" * (width + 40))
    for k, v in rows:
        print(f"{k:<{width}}  {v}")
    print("=" * (width + 40), flush=True)


def demo_main(argv) -> int:
    args = parser("demo", need_config=False).parse_args(argv)
    return launch(args, COARSE_CASE if args.quick else DEFAULT_CASE, args.quick)


def run_main(argv) -> int:
    args = parser("run", need_config=True).parse_args(argv)
    return launch(args, Path(args.config).resolve(), quick=False)
