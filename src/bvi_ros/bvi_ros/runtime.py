"""Inside a node process: rclpy start-up without rclpy's signal handlers, SIGINT/SIGTERM that stop the
spin loop (and interrupt a long computation), parameters declared with descriptors and ranges, and the
common main of every node."""
import signal
import sys
import threading

def ros_init(argv=None):
    """rclpy.init without rclpy's signal handlers (ours stop the spin loop and let the node finish)."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions
    argv = list(sys.argv if argv is None else argv)
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    return rclpy.utilities.remove_ros_args(argv)


class StopSignal(threading.Event):
    """The process's SIGINT/SIGTERM handler (installed by stop_event): sets itself, and inside an
    `interruptible` computation also raises KeyboardInterrupt there. The handler is the one place that
    knows whether a computation is running (`busy`), so no module state links the two."""

    def __init__(self):
        super().__init__()
        self.busy = threading.Event()

    def __call__(self, signum, frame):
        self.set()
        if self.busy.is_set():
            self.busy.clear()
            raise KeyboardInterrupt(f"signal {signum}")


class interruptible:
    """Context of a long computation (a rotor solve, a case): SIGINT/SIGTERM inside it raises
    KeyboardInterrupt there, so a node stops within one Python-level step instead of finishing it
    (only once stop_event installed the handler; otherwise the signal acts as it would anyway)."""

    def __enter__(self):
        handler = signal.getsignal(signal.SIGTERM)
        self._busy = handler.busy if isinstance(handler, StopSignal) else None
        if self._busy is not None:
            self._busy.set()

    def __exit__(self, *exc):
        if self._busy is not None:
            self._busy.clear()
        return False


def stop_event() -> StopSignal:
    """An event set by SIGINT or SIGTERM (which also interrupt an `interruptible` computation)."""
    event = StopSignal()
    signal.signal(signal.SIGINT, event)
    signal.signal(signal.SIGTERM, event)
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
    """Destroy `node` (an rclpy node, or a node class holding one as `.node`) and shut rclpy down."""
    import rclpy
    if node is not None:
        getattr(node, "node", node).destroy_node()
    if rclpy.ok():
        rclpy.shutdown()


def parameter_error(node_name: str, exc) -> int:
    """A refused parameter: print a message that names it, exit status 2."""
    print(f"{node_name}: parameter error: {exc}", file=sys.stderr, flush=True)
    return 2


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
    import os

    import rclpy
    from rclpy._rclpy_pybind11 import RCLError
    if os.environ.get("ROS_SECURITY_ENABLE", "").lower() == "true":  # say which security is in use, or refuse
        from bvi_ros.security import security_status
        may_start, line = security_status()
        print(f"{name}: {line}", file=sys.stderr if not may_start else sys.stdout, flush=True)
        if not may_start:
            return 2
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
