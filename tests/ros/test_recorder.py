"""Recorder -> rosbag2 MCAP bag, read back by three independent readers; SIGKILL safety.

A synthetic producer publishes every contract topic with correctly shaped content (the physics is
not under test here; tests/ros/test_closed_loop.py records the real loop).
"""
import signal
import sys
import time

import pytest
import yaml

from tests.conftest import requires_ros
from tests.ros.helpers import CONTRACT, ROOT, counts_mcap_ros2, counts_rosbags, rerun_mcap_check, start, stop, \
    wait_for_line

pytestmark = [requires_ros, pytest.mark.ros]
PRODUCER = str(ROOT / "tests/ros/synthetic_producer.py")


def _record(tmp_path, ros_env, n_rev, kill=None, pause_s=1.0):
    bag = tmp_path / "bag"
    rec = start([sys.executable, "-m", "bvi_cli.recorder", "--out", str(bag)], ros_env, tmp_path / "rec.log")
    assert wait_for_line(tmp_path / "rec.log", "recorder: writing", 30), (tmp_path / "rec.log").read_text()
    prod = start([sys.executable, PRODUCER, str(n_rev), "0.05", str(pause_s)], ros_env, tmp_path / "prod.log")
    assert wait_for_line(tmp_path / "prod.log", "done publishing", 60), (tmp_path / "prod.log").read_text()
    if kill is not None:
        time.sleep(2.5)  # > FLUSH_PERIOD_S: everything published is in closed chunks
        rec.send_signal(kill)
        rec.wait(timeout=20)
    prod.wait(timeout=30)
    if kill is None:
        assert stop(rec) == 0, (tmp_path / "rec.log").read_text()
    return bag


def test_bag_read_by_independent_readers(tmp_path, ros_env):
    n_rev = 6
    bag = _record(tmp_path, ros_env, n_rev)
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    assert meta["relative_file_paths"] == ["bag_0.mcap"]
    topics = {t["topic_metadata"]["name"]: t for t in meta["topics_with_message_count"]}
    for t in CONTRACT:
        assert topics[t]["topic_metadata"]["offered_qos_profiles"], t
        assert topics[t]["topic_metadata"]["type_description_hash"].startswith("RIHS01_"), t
    expected = {t: (1 if t == "/rotor/info" else n_rev) for t in CONTRACT}
    counts, stats = counts_mcap_ros2(bag / "bag_0.mcap")
    assert {t: counts[t] for t in CONTRACT} == expected
    assert stats.message_count == sum(expected.values())
    assert {t: counts_rosbags(bag)[t] for t in CONTRACT} == expected
    check = rerun_mcap_check(bag / "bag_0.mcap")
    assert check.returncode == 0, check.stdout + check.stderr
    for t in CONTRACT:
        assert t in check.stdout
    # channel metadata as ros2 bag play wants it, schemas ros2msg with dependencies appended
    from mcap.reader import make_reader
    with open(bag / "bag_0.mcap", "rb") as f:
        summary = make_reader(f).get_summary()
    assert all("offered_qos_profiles" in c.metadata for c in summary.channels.values())
    for schema in summary.schemas.values():
        assert schema.encoding == "ros2msg"
        assert "MSG: std_msgs/Header" in schema.data.decode() or schema.name == "rosgraph_msgs/msg/Clock"
    assert summary.chunk_indexes  # chunked


def test_sigkill_recorder_keeps_closed_chunks(tmp_path, ros_env):
    """SIGKILL while the producer idles: every message published >= 1 s before is readable by our
    reader as is, and by all three readers after `recorder --recover`."""
    from bvi_cli.recorder import read_bag
    n_rev = 5
    bag = _record(tmp_path, ros_env, n_rev, kill=signal.SIGKILL, pause_s=6.0)
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())
    assert meta["rosbag2_bagfile_information"]["version"] == 9
    got = {}
    for topic, _, msg in read_bag(bag):
        got[topic] = got.get(topic, 0) + 1
    assert {t: got.get(t, 0) for t in CONTRACT} == {t: (1 if t == "/rotor/info" else n_rev) for t in CONTRACT}
    assert not (bag / "bag_0.mcap").read_bytes().endswith(b"\x89MCAP0\r\n")  # really unfinished
    # recovered, every reader opens it with the same messages
    import subprocess
    r = subprocess.run([sys.executable, "-m", "bvi_cli.recorder", "--recover", str(bag)], env=ros_env,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    expected = {t: got[t] for t in CONTRACT}
    assert {t: counts_mcap_ros2(bag / "bag_0.mcap")[0][t] for t in CONTRACT} == expected
    assert {t: counts_rosbags(bag)[t] for t in CONTRACT} == expected
    assert rerun_mcap_check(bag / "bag_0.mcap").returncode == 0


def test_republish_rerecords_the_same_bytes(tmp_path, ros_env):
    """replay --republish puts the bag back on the wire: a second recorder gets the same CDR bytes."""
    import subprocess
    from bvi_cli.recorder import read_messages
    bag = _record(tmp_path, ros_env, 4)
    bag2 = tmp_path / "bag2"
    rec = start([sys.executable, "-m", "bvi_cli.recorder", "--out", str(bag2)], ros_env, tmp_path / "rec2.log")
    assert wait_for_line(tmp_path / "rec2.log", "recorder: writing", 30)
    time.sleep(2.0)
    r = subprocess.run([sys.executable, str(ROOT / "bvi.py"), "replay", str(bag), "--republish", "--rate", "5"],
                       env=ros_env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    time.sleep(2.0)
    assert stop(rec) == 0
    original = sorted((t, bytes(d)) for t, _, _, d in read_messages(bag) if t in CONTRACT)
    again = sorted((t, bytes(d)) for t, _, _, d in read_messages(bag2) if t in CONTRACT)
    assert again == original
