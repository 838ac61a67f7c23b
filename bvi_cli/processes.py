"""The launcher's side of process plumbing: child node processes, their isolated ROS environment, and
how they are stopped. What runs inside a node is bvi_ros.runtime."""
import fcntl
import os
import random
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# Domains a launcher picks: ROS 2's recommended 0-101 on Linux (above, the RTPS ports reach the ephemeral
# range); 0, the default, is left to tools started by hand.
DOMAIN_RANGE = range(1, 102)
_RESERVED = []  # lock files held open for this process's lifetime (the OS releases them when it exits)


def _participant_port_free(domain: int) -> bool:
    """No DDS participant 0 on `domain` on this host: its RTPS metatraffic unicast port, PB + DG d + d1 =
    7400 + 250 d + 10 (RTPS 2.x default port mapping), can be bound (Fast DDS binds it exclusively)."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        sock.bind(("0.0.0.0", 7400 + 250 * domain + 10))
        return True
    except OSError:
        return False
    finally:
        sock.close()


def reserve_domain(rng: random.Random = None) -> str:
    """An unused ROS domain for this process: one no other bvi launcher on this host holds (a lock file in
    the temp dir, held until this process exits) and no DDS participant uses (its port is free)."""
    folder = Path(tempfile.gettempdir()) / "bvi_ros_domains"
    folder.mkdir(exist_ok=True)
    order = list(DOMAIN_RANGE)
    (rng or random.Random(os.getpid() ^ time.time_ns())).shuffle(order)
    for domain in order:
        try:
            handle = open(folder / f"{domain}.lock", "a")
        except OSError:  # another user's lock file
            continue
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        if _participant_port_free(domain):
            _RESERVED.append(handle)
            return str(domain)
        handle.close()
    raise RuntimeError(f"no unused ROS domain in {DOMAIN_RANGE.start}..{DOMAIN_RANGE.stop - 1} on this host: "
                       "set ROS_DOMAIN_ID")


def shm_segments_in_use(proc="/proc") -> set:
    """Paths under /dev/shm that a live process has open or mapped (its fds and /proc/PID/maps)."""
    used = set()
    for pid in (d for d in os.listdir(proc) if d.isdigit()):
        try:
            for fd in os.listdir(f"{proc}/{pid}/fd"):
                target = os.readlink(f"{proc}/{pid}/fd/{fd}")
                if target.startswith("/dev/shm/"):
                    used.add(target)
            with open(f"{proc}/{pid}/maps") as fh:
                used.update(line.split(None, 5)[5].strip() for line in fh
                            if line.count(" ") >= 5 and "/dev/shm/" in line)
        except OSError:  # gone meanwhile, or not ours to read
            continue
    return {u.removesuffix(" (deleted)") for u in used}


def remove_stale_shm(root="/dev/shm", proc="/proc") -> list:
    """Remove the Fast DDS shared-memory files (fastrtps_*, sem.fastrtps_*) that no live process holds: those
    of killed nodes. Files in use are kept: removing them cuts every running participant on the host off its
    peers (measured: a publisher and a subscriber of another domain, UDPv4-only transports, received nothing
    after `rm /dev/shm/fastrtps_*`; two studies beside a CI run stalled so). The removed paths."""
    root_path = Path(root)
    if not root_path.is_dir():
        return []
    in_use = shm_segments_in_use(proc)
    removed = []
    for f in sorted(root_path.iterdir()):
        if f.name.startswith(("fastrtps_", "sem.fastrtps_")) and str(f) not in in_use:
            try:
                f.unlink()
                removed.append(str(f))
            except OSError:
                pass
    return removed


def isolated_env(base=None, domain_id=None) -> dict:
    """This run's own ROS domain (domain_id, else ROS_DOMAIN_ID if set, else an unused one: reserve_domain),
    localhost discovery unless the environment names another range, UDP only."""
    env = dict(os.environ if base is None else base)
    if domain_id:
        env["ROS_DOMAIN_ID"] = str(domain_id)
    elif not env.get("ROS_DOMAIN_ID"):
        env["ROS_DOMAIN_ID"] = reserve_domain()
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env.setdefault("FASTDDS_BUILTIN_TRANSPORTS", "UDPv4")
    env["PYTHONUNBUFFERED"] = "1"
    return env


def stop_all(children, timeout_s: float = 20.0) -> dict:
    """SIGINT to all at once, then SIGTERM, then SIGKILL to whoever is left after timeout_s each."""
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
        live = [c for c in children if c.alive()]
        if not live:
            break
        for c in live:
            c.send(sig)
        end = time.monotonic() + timeout_s
        while time.monotonic() < end and any(c.alive() for c in live):
            time.sleep(0.1)
    return {c.name: c.stop(timeout_s=1.0) for c in children}


class Child:
    """One node process; its output lines go to `on_line(name, line)`."""

    def __init__(self, name, argv, env, on_line):
        """argv runs in the repository root, in a session of its own (a signal reaches it and its children
        only); every output line goes to on_line(name, line) and is kept in `lines`."""
        self.name, self.argv = name, list(argv)
        self.proc = subprocess.Popen(self.argv, env=env, cwd=str(ROOT), stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True, bufsize=1,
                                     start_new_session=True)
        self.lines = []
        self._thread = threading.Thread(target=self._pump, args=(on_line,), daemon=True)
        self._thread.start()

    def _pump(self, on_line):
        for line in self.proc.stdout:
            line = line.rstrip("\n")
            self.lines.append(line)
            on_line(self.name, line)

    @property
    def pid(self) -> int:
        return self.proc.pid

    def alive(self) -> bool:
        return self.proc.poll() is None

    def send(self, sig) -> None:
        if self.alive():
            try:
                self.proc.send_signal(sig)
            except ProcessLookupError:
                pass

    def stop(self, timeout_s: float = 15.0, sig=signal.SIGINT) -> int:
        """SIGINT, then SIGTERM, then SIGKILL (to its whole process group), each after `timeout_s`; returns
        the exit status."""
        for s in (sig, signal.SIGTERM, signal.SIGKILL):
            if not self.alive():
                break
            try:
                os.killpg(self.proc.pid, s) if s == signal.SIGKILL else self.proc.send_signal(s)
            except ProcessLookupError:
                break
            try:
                self.proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                continue
        self.proc.wait()
        self._thread.join(timeout=2.0)
        return self.proc.returncode


def node_command(module: str, params_files=(), overrides=None, extra_args=()):
    """`python -m module [extra] --ros-args --params-file F ... -p k:=v ...`."""
    argv = [sys.executable, "-m", module, *extra_args, "--ros-args"]
    for f in params_files:
        argv += ["--params-file", str(f)]
    for key, value in (overrides or {}).items():
        if isinstance(value, bool):
            value = "true" if value else "false"
        elif isinstance(value, str):  # YAML single-quoted: stays a string whatever it contains
            value = "'" + value.replace("'", "''") + "'"
        argv += ["-p", f"{key}:={value}"]
    return argv
