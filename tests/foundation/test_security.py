"""Which security is in use (bvi_ros.security): the Fast DDS library is inspected for the security plugins;
ROS_SECURITY_ENABLE=true with Enforce where they are missing is refused in one line before anything starts,
Permissive is reported as running without DDS security, and SROS2 with a keystore is named where present."""
import os
import subprocess
import sys

import pytest

from bvi_ros.security import fastdds_library, has_dds_security, security_status
from tests.conftest import ROOT


def test_library_inspection(tmp_path):
    with_sec, without = tmp_path / "libfastdds.so.3", tmp_path / "libfastrtps.so.2"
    with_sec.write_bytes(b"\x7fELF...eprosima8fastdds4rtps8security15SecurityManager...")
    without.write_bytes(b"\x7fELF... since security is disabled ...")
    assert has_dds_security(with_sec) and not has_dds_security(without) and not has_dds_security(None)
    assert fastdds_library() is not None  # the venv's Fast DDS is found


def test_status_lines():
    ok, line = security_status({})
    assert ok and "DDS Security off" in line and "run key" in line
    enforce = {"ROS_SECURITY_ENABLE": "true", "ROS_SECURITY_STRATEGY": "Enforce"}
    ok, line = security_status(enforce, library="/x/libfastrtps.so", has_security=False)
    assert not ok and "no security libraries" in line and "/x/libfastrtps.so" in line and "unset" in line
    ok, line = security_status(dict(enforce, ROS_SECURITY_STRATEGY="Permissive"), library="/x", has_security=False)
    assert ok and "WITHOUT DDS security" in line
    ok, line = security_status(dict(enforce, ROS_SECURITY_KEYSTORE="/ks"), library="/x", has_security=True)
    assert ok and "SROS2 enclaves from ROS_SECURITY_KEYSTORE=/ks" in line and "Enforce" in line
    ok, line = security_status(enforce, library="/x", has_security=True)
    assert not ok and "ROS_SECURITY_KEYSTORE is not set" in line


def _this_fastdds_has_security() -> bool:
    return has_dds_security(fastdds_library())


@pytest.mark.skipif(_this_fastdds_has_security(), reason="this Fast DDS has the security plugins: the refusal "
                    "below does not apply (the SROS2 test does)")
def test_launcher_refuses_enforced_security_it_cannot_have(tmp_path):
    env = dict(os.environ, ROS_SECURITY_ENABLE="true", ROS_SECURITY_STRATEGY="Enforce")
    bag = tmp_path / "bag"
    r = subprocess.run([sys.executable, str(ROOT / "bvi.py"), "demo", "--quick", "--bag", str(bag)], env=env,
                       cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "no security libraries" in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert not bag.exists()  # nothing written
    node = subprocess.run([sys.executable, "-m", "bvi_acoustics.node"], env=env, cwd=ROOT, capture_output=True,
                          text=True, timeout=120)
    assert node.returncode == 2 and "no security libraries" in node.stderr, node.stdout + node.stderr


@pytest.mark.skipif(not _this_fastdds_has_security(), reason="the installed Fast DDS wheels have no security "
                    "plugins (checked in the library): SROS2 enclaves cannot run here")
def test_sros2_enclaves_where_fast_dds_has_security(tmp_path):
    keystore = tmp_path / "keystore"
    made = subprocess.run(["ros2", "security", "create_keystore", str(keystore)], capture_output=True, text=True)
    assert made.returncode == 0, made.stderr
    env = dict(os.environ, ROS_SECURITY_ENABLE="true", ROS_SECURITY_STRATEGY="Enforce",
               ROS_SECURITY_KEYSTORE=str(keystore))
    ok, line = security_status(env)
    assert ok and "SROS2" in line
