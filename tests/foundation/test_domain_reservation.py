"""An unused ROS domain per launcher (bvi_cli.processes.reserve_domain): a domain another launcher holds, or
one a DDS participant uses, is not chosen; ROS_DOMAIN_ID set by the caller is kept."""
import os
import random
import subprocess
import sys
import textwrap

import pytest

from bvi_cli import processes
from bvi_cli.processes import DOMAIN_RANGE, isolated_env, reserve_domain


@pytest.fixture
def private_tmp(tmp_path, monkeypatch):
    """Lock files in a folder of this test only; this process's reservations dropped afterwards."""
    monkeypatch.setattr(processes.tempfile, "gettempdir", lambda: str(tmp_path))
    held = list(processes._RESERVED)
    yield tmp_path
    for handle in processes._RESERVED[len(held):]:
        handle.close()
    processes._RESERVED[:] = held


def _hold_in_child(tmp_path, domain):
    """A second process holding `domain`'s lock, as another launcher would."""
    code = textwrap.dedent(f"""
        import fcntl, sys, time
        f = open({str(tmp_path / 'bvi_ros_domains' / f'{domain}.lock')!r}, "a")
        fcntl.flock(f, fcntl.LOCK_EX)
        print("held", flush=True)
        sys.stdin.read()
    """)
    (tmp_path / "bvi_ros_domains").mkdir(exist_ok=True)
    proc = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "held"
    return proc


def test_a_domain_held_by_another_launcher_is_skipped(private_tmp):
    first = int(reserve_domain(random.Random(5)))
    processes._RESERVED.pop().close()  # give it back: the same seed would choose it again
    other = _hold_in_child(private_tmp, first)
    try:
        assert int(reserve_domain(random.Random(5))) != first
    finally:
        other.stdin.close()
        other.wait(timeout=10)


def test_two_reservations_in_one_process_differ_and_stay_in_range(private_tmp):
    a, b = reserve_domain(random.Random(1)), reserve_domain(random.Random(1))
    assert a != b and int(a) in DOMAIN_RANGE and int(b) in DOMAIN_RANGE


def test_a_domain_with_a_dds_participant_is_skipped(private_tmp, monkeypatch):
    """The RTPS port of participant 0 is bound: the domain is in use though no lock says so."""
    import socket
    chosen = int(reserve_domain(random.Random(9)))
    processes._RESERVED.pop().close()
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("0.0.0.0", 7400 + 250 * chosen + 10))  # what a Fast DDS participant 0 binds
    try:
        assert not processes._participant_port_free(chosen)
        assert int(reserve_domain(random.Random(9))) != chosen
    finally:
        sock.close()


def test_all_taken_is_one_clear_error(private_tmp, monkeypatch):
    monkeypatch.setattr(processes, "_participant_port_free", lambda d: False)
    with pytest.raises(RuntimeError, match="no unused ROS domain in 1..101 on this host: set ROS_DOMAIN_ID"):
        reserve_domain()


def test_caller_domain_kept(private_tmp):
    assert isolated_env({"ROS_DOMAIN_ID": "33"})["ROS_DOMAIN_ID"] == "33"
    assert isolated_env({}, domain_id=44)["ROS_DOMAIN_ID"] == "44"
    env = isolated_env({k: v for k, v in os.environ.items() if k != "ROS_DOMAIN_ID"})
    assert int(env["ROS_DOMAIN_ID"]) in DOMAIN_RANGE and env["ROS_AUTOMATIC_DISCOVERY_RANGE"]
