"""Message <-> numpy conversion by field name (the cores' dataclasses use the message field names).

Works on rclpy message objects; `arrays(msg)` gives numpy views with the wire contract's shapes.
"""
import array

import numpy as np

_TYPECODES = {"sequence<double>": "d", "sequence<uint32>": "I", "sequence<float>": "f",
              "sequence<int32>": "i"}
_SCALARS = {"double": float, "float": float, "uint32": int, "int32": int, "uint64": int,
            "int64": int, "uint8": int, "boolean": bool, "string": str}


def _value(source, name):
    if isinstance(source, dict):
        return source.get(name, None)
    return getattr(source, name, None)


def to_sequence(values, typecode: str = "d") -> array.array:
    """Fast flat copy into an array.array (what rclpy stores for sequence<double>)."""
    dtype = {"d": np.float64, "I": np.uint32, "f": np.float32, "i": np.int32}[typecode]
    out = array.array(typecode)
    out.frombytes(np.ascontiguousarray(np.asarray(values, dtype=dtype).reshape(-1)).tobytes())
    return out


def fill(msg, source=None, **values):
    """Set every field of msg found in `source` (object or dict) or in `values`, by name.

    Fields missing from both keep their defaults. Returns msg.
    """
    for name, kind in msg.get_fields_and_field_types().items():
        if name == "header":
            continue
        value = values[name] if name in values else (None if source is None else _value(source, name))
        if value is None:
            continue
        if kind in _TYPECODES:
            setattr(msg, name, to_sequence(value, _TYPECODES[kind]))
        elif kind == "sequence<string>":
            setattr(msg, name, [str(v) for v in value])
        elif kind.startswith("double["):
            setattr(msg, name, np.asarray(value, dtype=np.float64).reshape(-1))
        elif kind in _SCALARS:
            setattr(msg, name, _SCALARS[kind](np.asarray(value).item() if isinstance(value, np.ndarray) else value))
    return msg


def stamp(msg, sim_time_s: float, frame_id: str = "rotor_hub"):
    """Header stamp = simulated time."""
    sec = int(np.floor(sim_time_s))
    msg.header.stamp.sec = sec
    msg.header.stamp.nanosec = int(round((sim_time_s - sec) * 1e9)) % 1_000_000_000
    msg.header.frame_id = frame_id
    return msg


def stamp_s(msg) -> float:
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def _shapes(type_name: str, msg):
    """Contract shapes of the flat arrays of a message (docs/WIRE.md)."""
    if type_name == "BladeState":
        npsi, nr, ntm = msg.n_azimuth, msg.n_radial, msg.n_torsion_modes
        return {"cn_m2": (npsi, nr), "torsion_rad": (npsi, nr), "flap_m": (npsi, nr),
                "lag_m": (npsi, nr), "torsion_modal": (npsi, ntm), "hub_loads": (npsi, 6), "torque_nm": (2, npsi)}
    if type_name == "SurfacePressure":
        npsi, npan = msg.n_azimuth, msg.n_chordwise * msg.n_spanwise
        return {"panel_centroid_m": (npsi, npan, 3), "panel_normal": (npsi, npan, 3),
                "pressure_pa": (npsi, npan)}
    if type_name == "MicrophoneSignals":
        nm = len(msg.names)
        return {"position_m": (nm, 3), "thickness_pa": (nm, -1), "loading_pa": (nm, -1)}
    if type_name == "BpfHarmonics":
        return {"spl_db": (len(msg.names), len(msg.harmonics))}
    if type_name == "NoiseMap":
        shape = (len(msg.y_m), len(msg.x_m))
        return {"bvispl_db": shape, "oaspl_db": shape}
    if type_name == "AtrCommand":
        return {"torque_nm": (2, len(msg.azimuth_rad))}
    return {}


def arrays(msg) -> dict:
    """All fields of msg as Python/numpy values, flat arrays reshaped to the contract shapes."""
    type_name = type(msg).__name__
    shapes = _shapes(type_name, msg)
    out = {}
    for name, kind in msg.get_fields_and_field_types().items():
        value = getattr(msg, name)
        if name == "header":
            out["stamp_s"] = stamp_s(msg)
            continue
        if kind in _TYPECODES or kind.startswith("double["):
            arr = np.array(value, dtype=np.float64 if "double" in kind else None)
            if name in shapes and arr.size:
                arr = arr.reshape(shapes[name])
            out[name] = arr
        elif kind == "sequence<string>":
            out[name] = list(value)
        else:
            out[name] = value
    return out


# --- the wire contract's topics and QoS (docs/WIRE.md) ---
TOPICS = {
    "/rotor/info": ("bvi_msgs/msg/RotorInfo", "latched"),
    "/rotor/blade_state": ("bvi_msgs/msg/BladeState", "stream"),
    "/rotor/surface_pressure": ("bvi_msgs/msg/SurfacePressure", "stream"),
    "/acoustics/mic_signals": ("bvi_msgs/msg/MicrophoneSignals", "stream"),
    "/acoustics/bpf_harmonics": ("bvi_msgs/msg/BpfHarmonics", "stream"),
    "/acoustics/noise_map": ("bvi_msgs/msg/NoiseMap", "stream"),
    "/atr/torque_command": ("bvi_msgs/msg/AtrCommand", "latched"),
    "/atr/status": ("bvi_msgs/msg/ControlStatus", "stream"),
}
CLOCK_TOPIC = ("/clock", "rosgraph_msgs/msg/Clock")
EVALUATE_ACTION_TYPE = "bvi_msgs/action/EvaluateControl"
WORKER_ACTION_PREFIX = "/bvi/evaluate_control"  # each worker serves the action <prefix>/<worker name>


def qos(kind: str):
    """'latched': reliable, transient_local, depth 1; 'stream': reliable, keep_last 10; 'clock'."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    if kind == "latched":
        return QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
    if kind == "stream":
        return QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
    if kind == "clock":  # the ROS convention for /clock
        return QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.BEST_EFFORT,
                          durability=DurabilityPolicy.VOLATILE)
    raise ValueError(f"unknown QoS kind {kind!r}")


# Liveliness (AUTOMATIC, DDS-asserted) on the two writers whose loss needs a safe state: the rotor ramps its
# torques to zero when the command writer is gone, the controller holds and reports when the harmonics
# writer is. A lease, not a deadline: commands are minutes apart and none come during identification.
# 5 s: a killed process is seen within it, a loaded 2-core machine does not miss it (asserted by DDS threads).
LIVELINESS_LEASE_S = 5.0
WATCHED_TOPICS = ("/atr/torque_command", "/acoustics/bpf_harmonics")


def topic_qos(topic: str, deadline_s: float = 0.0):
    """The contract's QoS of a topic (its kind), with liveliness on WATCHED_TOPICS. deadline_s > 0: deadline
    QoS (a writer offers at most this gap between messages, a reader requests it; DDS matches a reader only
    with writers that offer a deadline no longer than its own, and reports each missed one)."""
    profile = qos(TOPICS[topic][1])
    if deadline_s and deadline_s > 0.0:
        from rclpy.duration import Duration
        profile.deadline = Duration(nanoseconds=int(round(deadline_s * 1e9)))
    if topic in WATCHED_TOPICS:
        from rclpy.duration import Duration
        from rclpy.qos import LivelinessPolicy
        profile.liveliness = LivelinessPolicy.AUTOMATIC
        profile.liveliness_lease_duration = Duration(seconds=LIVELINESS_LEASE_S)
    return profile


def message_class(type_name: str):
    """'pkg/msg/Type' (or pkg/action/Type) -> the generated Python class."""
    import importlib
    pkg, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)
