"""Identification farmed across two hosts, and the acoustics node on another host: two Linux network namespaces joined by a veth pair (each its own
network stack, as two machines on one subnet), SUBNET discovery over UDP with a multicast route. The
controller side (farm client) and one worker run on host 1, a worker on host 2 that dies (SIGKILL) in its
first case, as a worker machine lost mid-identification; the database still completes on host 1's worker
and equals the serial one. Skipped, with the reason, where the test may not create namespaces."""
import os
import subprocess
import sys

import pytest

from tests.conftest import requires_ros
from tests.ros.helpers import ROOT, start, stop, wait_for_line
from tests.ros.test_farm import _same

pytestmark = [requires_ros, pytest.mark.ros]


def _ip(*args):
    return subprocess.run(["ip", *args], capture_output=True, text=True, timeout=30)


@pytest.fixture
def two_hosts():
    """(host1, host2) namespace names, 10.77.<n>.1 and .2/24 on a veth pair, multicast routed over it."""
    tag = f"{os.getpid() % 10000}"
    h1, h2 = f"bvi_h1_{tag}", f"bvi_h2_{tag}"
    made = _ip("netns", "add", h1)
    if made.returncode != 0:
        pytest.skip(f"cannot create a network namespace here (ip netns add: {made.stderr.strip()})")
    try:
        net = f"10.77.{os.getpid() % 250}"
        steps = [("netns", "add", h2),
                 ("link", "add", f"va{tag}", "netns", h1, "type", "veth", "peer", "name", f"vb{tag}", "netns", h2),
                 ("-n", h1, "addr", "add", f"{net}.1/24", "dev", f"va{tag}"),
                 ("-n", h2, "addr", "add", f"{net}.2/24", "dev", f"vb{tag}")]
        for ns, dev in ((h1, f"va{tag}"), (h2, f"vb{tag}")):
            steps += [("-n", ns, "link", "set", "lo", "up"), ("-n", ns, "link", "set", dev, "up"),
                      ("-n", ns, "route", "add", "224.0.0.0/4", "dev", dev)]  # DDS discovery multicast
        for step in steps:
            r = _ip(*step)
            assert r.returncode == 0, f"ip {' '.join(step)}: {r.stderr}"
        yield h1, h2
    finally:
        _ip("netns", "del", h2)
        _ip("netns", "del", h1)


def _env(ros_env):
    env = dict(ros_env, ROS_AUTOMATIC_DISCOVERY_RANGE="SUBNET")  # other hosts on the subnet, not localhost only
    env["ROS_DOMAIN_ID"] = str(int(env.get("ROS_DOMAIN_ID", "42")) % 100 + 1)  # not the suite's own domain
    return env


def _on(host, argv):
    return ["ip", "netns", "exec", host, *argv]


def test_worker_host_lost_mid_identification(tmp_path, ros_env, two_hosts):
    h1, h2 = two_hosts
    env = _env(ros_env)
    worker = [sys.executable, "-m", "bvi_atr_controller.worker_node"]
    lost = start(_on(h2, [sys.executable, str(ROOT / "tests/ros/vanishing_worker.py"), "kill", "--ros-args",
                          "-r", "__node:=bvi_worker_remote", "-p", "worker_name:=remote", "-p", "plant:=synthetic"]),
                 env, tmp_path / "remote.log")
    local = start(_on(h1, worker + ["--ros-args", "-r", "__node:=bvi_worker_local", "-p", "worker_name:=local",
                                    "-p", "plant:=synthetic"]), env, tmp_path / "local.log")
    try:
        for log in ("remote.log", "local.log"):
            assert wait_for_line(tmp_path / log, "serving", 90), (tmp_path / log).read_text()
        farmed = subprocess.run(_on(h1, [sys.executable, "-m", "bvi_atr_controller.farm_client", "--plant",
                                         "synthetic", "--out", str(tmp_path / "farmed"), "--min-workers", "2"]),
                                env=env, cwd=str(ROOT), capture_output=True, text=True, timeout=240)
    finally:
        stop(local)
        stop(lost)
    assert farmed.returncode == 0, farmed.stdout + farmed.stderr
    # the remote worker was found over the veth (discovery across hosts) and took a case before it died
    assert "vanishing (kill) during case" in (tmp_path / "remote.log").read_text()
    assert "vanished during case" in farmed.stdout and "retrying it elsewhere" in farmed.stdout
    serial = subprocess.run([sys.executable, "-m", "bvi_atr_controller.farm_client", "--plant", "synthetic",
                             "--out", str(tmp_path / "serial"), "--serial"], env=env, cwd=str(ROOT),
                            capture_output=True, text=True, timeout=180)
    assert serial.returncode == 0, serial.stderr
    assert _same(tmp_path / "farmed", tmp_path / "serial")


def test_the_hosts_do_not_see_each_other_on_localhost_discovery(tmp_path, ros_env, two_hosts):
    """The control: with LOCALHOST discovery (the launcher's default) the remote worker is not found, so
    the test above shows the SUBNET set-up, not a shared loopback."""
    h1, h2 = two_hosts
    env = dict(_env(ros_env), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    remote = start(_on(h2, [sys.executable, "-m", "bvi_atr_controller.worker_node", "--ros-args", "-r",
                            "__node:=bvi_worker_remote", "-p", "worker_name:=remote", "-p", "plant:=synthetic"]),
                   env, tmp_path / "remote.log")
    try:
        assert wait_for_line(tmp_path / "remote.log", "serving", 90)
        farmed = subprocess.run(_on(h1, [sys.executable, "-m", "bvi_atr_controller.farm_client", "--plant",
                                         "synthetic", "--out", str(tmp_path / "farmed"), "--min-workers", "1",
                                         "--wait-workers-s", "8"]),
                                env=env, cwd=str(ROOT), capture_output=True, text=True, timeout=120)
    finally:
        stop(remote)
    assert farmed.returncode != 0 and "worker" in (farmed.stdout + farmed.stderr).lower()


def test_acoustics_node_on_the_second_host(tmp_path, ros_env, two_hosts):
    """The rotor side (rotor node, surface stand-in, recorder) on host 1, the acoustics node on host 2: the
    surface pressure crosses the veth and the acoustics outputs come back, equal to the core computed here
    on the recorded surface (tests/ros/test_adapters.py's check, on this bag)."""
    from tests.ros.helpers import wait_for_bag_counts, wait_for_graph
    from tests.ros.test_adapters import COARSE, test_acoustics_outputs_equal_the_core
    h1, h2 = two_hosts
    env = _env(ros_env)
    bag = tmp_path / "bag"
    procs = [start(_on(h1, [sys.executable, "-m", "bvi_cli.recorder", "--out", str(bag)]), env, tmp_path / "rec.log")]
    try:
        assert wait_for_line(tmp_path / "rec.log", "recorder: writing", 60), (tmp_path / "rec.log").read_text()
        procs.append(start(_on(h1, [sys.executable, str(ROOT / "tests/ros/surface_stand_in.py"), "--subscribers", "2"]), env,
                           tmp_path / "stand.log"))
        procs.append(start(_on(h2, [sys.executable, "-m", "bvi_acoustics.node", "--ros-args", "-p", "map_n_x:=5",
                                    "-p", "map_n_y:=4"]), env, tmp_path / "acoustics.log"))
        assert wait_for_line(tmp_path / "acoustics.log", "waiting for /rotor/info", 90), \
            (tmp_path / "acoustics.log").read_text()
        # the host-2 acoustics node subscribes to host 1's surface pressure before the rotor starts
        ok, seen = wait_for_graph(env, {"/rotor/surface_pressure": (1, 2), "/rotor/blade_state": (0, 3),
                                        "/acoustics/bpf_harmonics": (1, 1)}, 90, prefix=_on(h1, []))
        assert ok, seen
        # the stand-in's writer has matched both readers, the remote one included (a probe seeing them is not that)
        assert wait_for_line(tmp_path / "stand.log", "matched 2 subscribers", 90), (tmp_path / "stand.log").read_text()
        rotor = start(_on(h1, [sys.executable, "-m", "bvi_rotor_sim.node", "--ros-args", "-p", f"case_file:={COARSE}",
                               "-p", "inflow:=uniform", "-p", "max_revolutions:=3", "-p", "revolution_period_s:=1.0",
                               "-p", "wait_for_subscribers:=3"]), env, tmp_path / "rotor.log")
        procs.append(rotor)
        rotor.wait(timeout=300)
        assert rotor.returncode == 0, (tmp_path / "rotor.log").read_text()
        ok, counts = wait_for_bag_counts(bag, {"/rotor/surface_pressure": 3, "/acoustics/bpf_harmonics": 3,
                                               "/acoustics/mic_signals": 3, "/acoustics/noise_map": 1}, 120)
        assert ok, f"recorded {counts}\n" + (tmp_path / "acoustics.log").read_text()[-3000:]
    finally:
        for p in reversed(procs):
            stop(p)
    test_acoustics_outputs_equal_the_core(bag)
