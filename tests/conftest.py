"""Shared fixtures: ROS availability and an isolated DDS environment for subprocess tests."""
import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def ros_available() -> bool:
    try:
        import rclpy  # noqa: F401
        from bvi_msgs.msg import BladeState  # noqa: F401
    except ImportError:
        return False
    return True


requires_ros = pytest.mark.skipif(
    not ros_available() and os.environ.get("BVI_IN_ENV") != "1",
    reason="ROS 2 environment not active (run through `python3 bvi.py test`)")


@pytest.fixture
def ros_env():
    """Environment for child processes: this test run's domain, localhost discovery, UDP only."""
    env = dict(os.environ)
    env.setdefault("ROS_DOMAIN_ID", "42")
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.setdefault("FASTDDS_BUILTIN_TRANSPORTS", "UDPv4")
    env["PYTHONUNBUFFERED"] = "1"
    return env


@pytest.fixture
def python_exe():
    return sys.executable
