"""Helpers for the ROS tests: child processes on the test's isolated domain, waiting for conditions
(a log line, the graph, a bag's message counts), bag checks.

    python -m tests.ros.helpers graph JSON TIMEOUT_S   wait until the ROS graph shows JSON's endpoints
    python -m tests.ros.helpers listen TOPIC           one line per message of TOPIC (revolution, control
                                                      step, stamp, the publisher's write time)
"""
import json
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]
CONTRACT = ["/rotor/info", "/rotor/blade_state", "/rotor/surface_pressure", "/acoustics/mic_signals",
            "/acoustics/bpf_harmonics", "/acoustics/noise_map", "/atr/torque_command", "/atr/status"]


def start(argv, env, log_path):
    """Popen with output to a log file, in its own session (signals reach only it)."""
    log = open(log_path, "w")
    return subprocess.Popen(argv, env=env, cwd=str(ROOT), stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True)


def wait_until(condition, timeout_s, period_s=0.2):
    """Poll condition() until it is truthy or timeout_s has passed; its last value (falsy on timeout)."""
    end = time.monotonic() + timeout_s
    while True:
        value = condition()
        if value or time.monotonic() >= end:
            return value
        time.sleep(period_s)


def wait_for_line(log_path, text, timeout_s):
    return bool(wait_until(lambda: text in Path(log_path).read_text(errors="replace"), timeout_s))


def bag_counts(bag_dir) -> dict:
    """Messages per topic in a recording bag's closed chunks: bvi_cli.recorder rewrites metadata.yaml
    (atomically) each time it closes a chunk, so its counts are what a reader of the file gets."""
    meta = Path(bag_dir) / "metadata.yaml"
    if not meta.is_file():
        return {}
    info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
    return {t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]}


def wait_for_bag_counts(bag_dir, minimum: dict, timeout_s):
    """Wait until the bag holds at least minimum[topic] messages on every topic; (reached, counts)."""
    def reached():
        counts = bag_counts(bag_dir)
        return all(counts.get(t, 0) >= n for t, n in minimum.items())
    ok = bool(wait_until(reached, timeout_s))
    return ok, bag_counts(bag_dir)


def wait_for_graph(env, endpoints: dict, timeout_s, prefix=()):
    """Wait until a probe on env's domain sees, per topic, at least (publishers, subscribers) of
    endpoints[topic]: the nodes' endpoints are discovered before the test lets data flow. `prefix`: run
    the probe under it (e.g. `ip netns exec HOST`). (reached, the probe's output)."""
    r = subprocess.run([*prefix, sys.executable, "-m", "tests.ros.helpers", "graph", json.dumps(endpoints),
                        str(timeout_s)],
                       env=env, cwd=str(ROOT), capture_output=True, text=True, timeout=timeout_s + 60)
    return r.returncode == 0, r.stdout + r.stderr


def stop(proc, sig=signal.SIGINT, timeout_s=20):
    if proc.poll() is None:
        proc.send_signal(sig)
        try:
            proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode


def counts_mcap_ros2(mcap_path):
    """Messages per topic decoded by the mcap library with the mcap_ros2 decoder."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    counts = Counter()
    with open(mcap_path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, _, decoded in reader.iter_decoded_messages():
            assert decoded is not None
            counts[channel.topic] += 1
        stats = reader.get_summary().statistics
    return counts, stats


def counts_rosbags(bag_dir):
    """Messages per topic decoded by rosbags' AnyReader from the bag's embedded definitions."""
    from rosbags.highlevel import AnyReader
    counts = Counter()
    with AnyReader([Path(bag_dir)]) as reader:
        for connection, _, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            counts[connection.topic] += 1
    return counts


def rerun_mcap_check(mcap_path):
    rerun = Path(sys.executable).parent / "rerun"
    return subprocess.run([str(rerun), "mcap", "check", str(mcap_path)], capture_output=True, text=True,
                          timeout=120)


def _graph_probe(endpoints: dict, timeout_s: float) -> int:
    import rclpy
    rclpy.init()
    node = rclpy.create_node("test_graph_probe")
    end = time.monotonic() + timeout_s
    while True:
        seen = {t: (node.count_publishers(t), node.count_subscribers(t)) for t in endpoints}
        if all(seen[t][0] >= p and seen[t][1] >= s for t, (p, s) in endpoints.items()):
            print(f"graph ready: {seen}", flush=True)
            code = 0
            break
        if time.monotonic() >= end:
            print(f"graph not ready after {timeout_s} s: (publishers, subscribers) {seen}, wanted {endpoints}",
                  flush=True)
            code = 1
            break
        rclpy.spin_once(node, timeout_sec=0.1)
    node.destroy_node()
    rclpy.shutdown()
    return code


def _listen(topic: str) -> int:
    """One line per message: TOPIC revolution control_step stamp_s source_ns received_ns, where
    source_ns is the publisher's clock when it wrote the message (DDS source timestamp)."""
    import rclpy
    from bvi_ros.runtime import ros_init, shutdown, spin_until, stop_event
    from bvi_ros.wire import TOPICS, message_class, topic_qos
    ros_init()
    stop = stop_event()
    node = rclpy.create_node("test_listener")

    def on_message(msg, info):
        t = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        print(f"{topic} {msg.revolution} {msg.control_step} {t:.9f} {info['source_timestamp']} "
              f"{info['received_timestamp']}", flush=True)
    node.create_subscription(message_class(TOPICS[topic][0]), topic, on_message, topic_qos(topic))
    print(f"listening on {topic}", flush=True)
    spin_until(node, stop)
    shutdown(node)
    return 0


if __name__ == "__main__":
    if sys.argv[1] == "graph":
        sys.exit(_graph_probe(json.loads(sys.argv[2]), float(sys.argv[3])))
    if sys.argv[1] == "listen":
        sys.exit(_listen(sys.argv[2]))
    sys.exit(f"unknown mode {sys.argv[1]!r}; expected graph or listen")


class InProcessNode:
    """An rclpy node in a context of its own, in the test process (the suite's other tests keep rclpy's
    default context): spin_until(condition, timeout_s) and close()."""

    def __init__(self, name: str):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_until(self, condition, timeout_s):
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)
            if condition():
                return True
        return bool(condition())

    def close(self):
        self.executor.remove_node(self.node)
        self.node.destroy_node()
        self.context.try_shutdown()
