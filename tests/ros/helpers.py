"""Helpers for the ROS tests: child processes on the test's isolated domain, bag checks."""
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CONTRACT = ["/rotor/info", "/rotor/blade_state", "/rotor/surface_pressure", "/acoustics/mic_signals",
            "/acoustics/bpf_harmonics", "/acoustics/noise_map", "/atr/torque_command", "/atr/status"]


def start(argv, env, log_path):
    """Popen with output to a log file, in its own session (signals reach only it)."""
    log = open(log_path, "w")
    return subprocess.Popen(argv, env=env, cwd=str(ROOT), stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True)


def wait_for_line(log_path, text, timeout_s):
    end = time.time() + timeout_s
    while time.time() < end:
        if text in Path(log_path).read_text(errors="replace"):
            return True
        time.sleep(0.2)
    return False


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
