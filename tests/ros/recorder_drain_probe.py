"""One process: a Recorder that is never spun and a publisher of N /atr/status messages; after the
messages are published the recorder drains (or not, with --no-drain) and prints how many it wrote."""
import sys
import tempfile
import time
from pathlib import Path


def main(n: int, drain: bool) -> int:
    import rclpy
    from bvi_cli.recorder import BagWriter, Recorder
    from bvi_ros.wire import message_class, topic_qos
    rclpy.init()
    out = Path(tempfile.mkdtemp()) / "bag"
    writer = BagWriter(out)
    rec = Recorder(writer)
    node = rclpy.create_node("drain_probe_publisher")
    pub = node.create_publisher(message_class("bvi_msgs/msg/ControlStatus"), "/atr/status", topic_qos("/atr/status"))
    end = time.monotonic() + 30
    while pub.get_subscription_count() < 1 and time.monotonic() < end:
        time.sleep(0.05)
    for k in range(n):
        msg = message_class("bvi_msgs/msg/ControlStatus")()
        msg.control_step = k
        pub.publish(msg)
    from rclpy.duration import Duration
    # reliable: every message acknowledged by the recorder's reader, i.e. in its history, not yet taken:
    # what a stop signal finds
    if not pub.wait_for_all_acked(Duration(seconds=60)):
        print("not acknowledged within 60 s", flush=True)
        return 1
    if drain:
        rec.drain()
    writer.close()
    print(f"written {writer.counts.get('/atr/status', 0)}", flush=True)
    node.destroy_node()
    rec.node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main(int(sys.argv[1]), "--no-drain" not in sys.argv))
