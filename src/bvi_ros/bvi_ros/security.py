"""Which transport security is in use: SROS2 (DDS Security) where the Fast DDS library has it, else the
application-layer run key (bvi_ros.command_auth) alone, said in one line at start-up.

The Fast DDS wheels this project installs are built without the security plugins: with
ROS_SECURITY_ENABLE=true and strategy Enforce rcl cannot initialise, with Permissive it runs without
any DDS security. Both are reported instead of letting a user believe the domain is protected.
"""
import os
import sys
from pathlib import Path

# A Fast DDS built with security (-DSECURITY=ON) links the security manager; one without does not.
SECURITY_MARKER = b"SecurityManager"
LIBRARY_NAMES = ("libfastdds.so", "libfastrtps.so")


def fastdds_library(env=None):
    """Path of the Fast DDS shared library this environment loads (the venv's, else LD_LIBRARY_PATH's), or None."""
    env = os.environ if env is None else env
    dirs = [Path(sys.prefix) / "lib"] + [Path(p) for p in env.get("LD_LIBRARY_PATH", "").split(os.pathsep) if p]
    for folder in dirs:
        for name in LIBRARY_NAMES:
            candidates = sorted(folder.glob(name + "*")) if folder.is_dir() else []
            if candidates:
                return candidates[-1].resolve()
    return None


def has_dds_security(library) -> bool:
    """Whether the Fast DDS library at `library` carries the security plugins."""
    if library is None:
        return False
    with open(library, "rb") as f:
        return SECURITY_MARKER in f.read()


def security_status(env=None, library=None, has_security=None):
    """(may_start, one line): what protects this run, from ROS_SECURITY_ENABLE / _STRATEGY / _KEYSTORE and
    the library. may_start is False where the user asked for enforced DDS Security that cannot be had."""
    env = os.environ if env is None else env
    if env.get("ROS_SECURITY_ENABLE", "").lower() != "true":
        return True, ("DDS Security off (ROS_SECURITY_ENABLE not 'true'): topics are readable by any process on "
                      "the domain; commands and identification are protected by the run key (HMAC)")
    library = fastdds_library(env) if library is None else library
    has_security = has_dds_security(library) if has_security is None else has_security
    strategy = env.get("ROS_SECURITY_STRATEGY", "Permissive")
    if not has_security:
        if strategy == "Enforce":
            return False, (f"ROS_SECURITY_ENABLE=true with ROS_SECURITY_STRATEGY=Enforce, but this Fast DDS "
                           f"({library}) has no security libraries: SROS2 cannot be enforced; unset "
                           "ROS_SECURITY_ENABLE (commands stay protected by the run key)")
        return True, (f"ROS_SECURITY_ENABLE=true with strategy {strategy}, but this Fast DDS ({library}) has no "
                      "security libraries: running WITHOUT DDS security; commands and identification are "
                      "protected by the run key (HMAC) only")
    keystore = env.get("ROS_SECURITY_KEYSTORE", "")
    if not keystore:
        return False, "ROS_SECURITY_ENABLE=true but ROS_SECURITY_KEYSTORE is not set: no SROS2 keystore to use"
    return True, (f"DDS Security: SROS2 enclaves from ROS_SECURITY_KEYSTORE={keystore}, strategy {strategy}, "
                  "with the run key (HMAC) on commands and identification as well")
