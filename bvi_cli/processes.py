"""Process plumbing: clean SIGINT/SIGTERM shutdown inside nodes, and the launcher's child processes."""
import os
import random
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


# --- inside a node process ---
def ros_init(argv=None):
    """rclpy.init without rclpy's signal handlers (ours stop the spin loop and let the node finish)."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions
    argv = list(sys.argv if argv is None else argv)
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    return rclpy.utilities.remove_ros_args(argv)


_BUSY = threading.Event()


class interruptible:
    """Context of a long computation (a rotor solve, a case): SIGINT/SIGTERM inside it raises
    KeyboardInterrupt there, so a node stops within one Python-level step instead of finishing it."""

    def __enter__(self):
        _BUSY.set()

    def __exit__(self, *exc):
        _BUSY.clear()
        return False


def stop_event() -> threading.Event:
    """An event set by SIGINT or SIGTERM (which also interrupt an `interruptible` computation)."""
    event = threading.Event()

    def handler(signum, frame):
        event.set()
        if _BUSY.is_set():
            _BUSY.clear()
            raise KeyboardInterrupt(f"signal {signum}")
    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)
    return event


def spin_until(node, stop: threading.Event, done=lambda: False, period_s: float = 0.05, executor=None):
    """Spin `node` until SIGINT/SIGTERM or done() is true."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    executor = executor or SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while not stop.is_set() and not done() and rclpy.ok():
            executor.spin_once(timeout_sec=period_s)
    finally:
        executor.remove_node(node)


def shutdown(node=None):
    import rclpy
    if node is not None:
        node.destroy_node()
    if rclpy.ok():
        rclpy.shutdown()


def parameter_error(node_name: str, exc) -> int:
    """A refused parameter: print a message that names it, exit status 2."""
    print(f"{node_name}: parameter error: {exc}", file=sys.stderr, flush=True)
    return 2


# --- the launcher side ---
def isolated_env(base=None) -> dict:
    """This run's own ROS domain (unless ROS_DOMAIN_ID is set), localhost discovery, UDP only."""
    env = dict(os.environ if base is None else base)
    if not env.get("ROS_DOMAIN_ID"):
        env["ROS_DOMAIN_ID"] = str(random.Random(os.getpid() ^ int(time.time())).randint(110, 200) % 101 + 1)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env.setdefault("FASTDDS_BUILTIN_TRANSPORTS", "UDPv4")
    env["PYTHONUNBUFFERED"] = "1"
    return env


def stop_all(children, timeout_s: float = 20.0) -> dict:
    """SIGINT to all at once, then SIGTERM, then SIGKILL to whoever is left after timeout_s each."""
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
        live = [c for c in children if c.alive()]
        if not live:
            break
        for c in live:
            c.send(sig)
        end = time.monotonic() + timeout_s
        while time.monotonic() < end and any(c.alive() for c in live):
            time.sleep(0.1)
    return {c.name: c.stop(timeout_s=1.0) for c in children}


class Child:
    """One node process; its output lines go to `on_line(name, line)`."""

    def __init__(self, name, argv, env, on_line):
        self.name, self.argv = name, list(argv)
        self.proc = subprocess.Popen(self.argv, env=env, cwd=str(ROOT), stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True, bufsize=1,
                                     start_new_session=True)
        self.lines = []
        self._thread = threading.Thread(target=self._pump, args=(on_line,), daemon=True)
        self._thread.start()

    def _pump(self, on_line):
        for line in self.proc.stdout:
            line = line.rstrip("\n")
            self.lines.append(line)
            on_line(self.name, line)

    @property
    def pid(self) -> int:
        return self.proc.pid

    def alive(self) -> bool:
        return self.proc.poll() is None

    def send(self, sig) -> None:
        if self.alive():
            try:
                self.proc.send_signal(sig)
            except ProcessLookupError:
                pass

    def stop(self, timeout_s: float = 15.0, sig=signal.SIGINT) -> int:
        """SIGINT, then SIGTERM, then SIGKILL, each after `timeout_s`; returns the exit status."""
        for s in (sig, signal.SIGTERM, signal.SIGKILL):
            if not self.alive():
                break
            try:
                self.proc.send_signal(s)
            except ProcessLookupError:
                break
            try:
                self.proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                continue
        self.proc.wait()
        self._thread.join(timeout=2.0)
        return self.proc.returncode


def node_command(module: str, params_files=(), overrides=None, extra_args=()):
    """`python -m module [extra] --ros-args --params-file F ... -p k:=v ...`."""
    argv = [sys.executable, "-m", module, *extra_args, "--ros-args"]
    for f in params_files:
        argv += ["--params-file", str(f)]
    for key, value in (overrides or {}).items():
        if isinstance(value, bool):
            value = "true" if value else "false"
        elif isinstance(value, str):  # YAML single-quoted: stays a string whatever it contains
            value = "'" + value.replace("'", "''") + "'"
        argv += ["-p", f"{key}:={value}"]
    return argv


# --- node parameters ---
class ParameterError(ValueError):
    """A parameter value, type or name refused; the message names the parameter."""


def declare(node, spec) -> dict:
    """Declare parameters with descriptors and ranges; return {name: value}.

    spec: list of (name, default, description, allowed), allowed = (lo, hi) for numbers,
    a tuple of strings for a choice, or None. Values from --params-file / -p are checked here;
    a parameter in the overrides that the node does not declare is refused too.
    """
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
    from rclpy.exceptions import (InvalidParameterTypeException, InvalidParameterValueException,
                                  ParameterException)
    values = {}
    for name, default, text, allowed in spec:
        descriptor = ParameterDescriptor(description=text)
        if isinstance(allowed, tuple) and len(allowed) == 2 and not isinstance(default, (str, bool)) \
                and not isinstance(allowed[0], str):
            lo, hi = allowed
            if isinstance(default, int):
                descriptor.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=0)]
            else:
                descriptor.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi),
                                                                      step=0.0)]
            descriptor.additional_constraints = f"{lo} <= {name} <= {hi}"
        elif allowed:
            descriptor.additional_constraints = f"one of {list(allowed)}"
        try:
            value = node.declare_parameter(name, default, descriptor).value
        except InvalidParameterTypeException as exc:
            raise ParameterError(f"parameter '{name}': wrong type ({exc}); expected "
                                 f"{type(default).__name__}") from None
        except InvalidParameterValueException as exc:
            raise ParameterError(f"parameter '{name}': value out of range "
                                 f"({descriptor.additional_constraints}): {exc}") from None
        except ParameterException as exc:
            raise ParameterError(f"parameter '{name}': {exc}") from None
        if allowed and isinstance(allowed[0], str) and value not in allowed:
            raise ParameterError(f"parameter '{name}' = {value!r}: not one of {list(allowed)}")
        if isinstance(default, float) and isinstance(value, int):
            value = float(value)
        values[name] = value
    unknown = sorted(set(getattr(node, "_parameter_overrides", {})) - set(values) - {"use_sim_time"})
    if unknown:
        raise ParameterError(f"unknown parameter(s) {unknown} for node '{node.get_name()}' "
                             f"(declared: {sorted(values)})")
    return values


def node_main(node_factory, name: str, argv=None, done=None) -> int:
    """Common main: init, build the node (ParameterError -> exit 2), spin until signal/done, clean up."""
    import rclpy
    from rclpy._rclpy_pybind11 import RCLError
    try:
        args = ros_init(argv)
    except (RCLError, RuntimeError) as exc:
        print(f"{name}: bad ROS arguments or parameter file: {exc}", file=sys.stderr, flush=True)
        return 2
    stop = stop_event()
    node = None
    try:
        with interruptible():
            node = node_factory(args)
    except ParameterError as exc:
        if rclpy.ok():
            rclpy.shutdown()
        return parameter_error(name, exc)
    except KeyboardInterrupt:
        print(f"{name}: stopped during start-up", flush=True)
        if rclpy.ok():
            rclpy.shutdown()
        return 0
    try:
        node.run(stop) if hasattr(node, "run") else spin_until(node, stop)
    except KeyboardInterrupt:
        print(f"{name}: stopped during a computation", flush=True)
    finally:
        if hasattr(node, "close"):
            node.close()
        shutdown(node)
    return getattr(node, "exit_code", 0)


def parse_overrides(text: str) -> dict:
    """'{a.b: 1, c: x}' (YAML mapping) -> dict; ParameterError naming config_overrides otherwise."""
    import yaml
    if not text.strip():
        return {}
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ParameterError(f"parameter 'config_overrides' = {text!r}: not YAML ({exc})") from None
    if not isinstance(value, dict):
        raise ParameterError(f"parameter 'config_overrides' = {text!r}: expected a mapping of dotted keys")
    return value
