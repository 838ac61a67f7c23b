"""The study's ROS side: a small monitor node on the stage's domain that tells when an open-loop stage has
recorded enough (spectra + the first noise map), and `bvi.py run` launches as child processes."""
import os
import sys
import time

from .processes import ROOT, Child, reserve_domain


def study_domain_id() -> str:
    """One ROS domain for this study process (ROS_DOMAIN_ID if set, else an unused one: reserve_domain)."""
    return os.environ.get("ROS_DOMAIN_ID") or reserve_domain()


class Launch(Child):
    """`python bvi.py run ...` as a child process; its lines are printed with the stage's tag and kept."""

    def __init__(self, tag: str, args, env, log):
        argv = [sys.executable, str(ROOT / "bvi.py"), "run", *map(str, args)]
        self.tag = tag
        log(f"[{tag}] $ {' '.join(['python3', 'bvi.py', 'run', *argv[3:]])}")
        super().__init__(tag, argv, env, lambda name, line: log(f"[{name}] {line}"))

    def command_text(self):
        return ["python3", "bvi.py", "run", *self.argv[3:]]

    def stop(self, grace_s: float = 60.0) -> int:
        """SIGINT (the launcher stops its nodes and closes the bag), then SIGTERM, then SIGKILL."""
        return super().stop(timeout_s=grace_s)


class Watcher:
    """Counts what the nodes publish on this domain: spectra, noise maps, commands (by control step)."""

    def __init__(self):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        from bvi_ros.wire import message_class, topic_qos
        from bvi_ros.runtime import ros_init
        if not rclpy.ok():
            ros_init([sys.argv[0]])
        self.node = rclpy.create_node(f"bvi_study_watcher_{os.getpid()}")
        self.harmonics, self.maps, self.commands = [], [], []
        T = lambda n: message_class(f"bvi_msgs/msg/{n}")
        self.verifier = None  # set_key: only commands signed with the stage's key count
        for topic, name, store in (("/acoustics/bpf_harmonics", "BpfHarmonics", self.harmonics),
                                   ("/acoustics/noise_map", "NoiseMap", self.maps)):
            self.node.create_subscription(T(name), topic, lambda m, s=store: s.append(m.control_step),
                                          topic_qos(topic))
        self.node.create_subscription(T("AtrCommand"), "/atr/torque_command", self._on_command,
                                      topic_qos("/atr/torque_command"))
        self.database = None  # the identification database the controller names in its status
        self.node.create_subscription(T("ControlStatus"), "/atr/status", self._on_status, topic_qos("/atr/status"))
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)

    def set_key(self, key_file):
        """Count from now on only the commands signed with this key (None: every command). The verifier keeps
        the last sequence, so a replayed or reordered command does not count either."""
        from bvi_ros.command_auth import CommandVerifier, load_key_file
        self.verifier = CommandVerifier(load_key_file(key_file)) if key_file else None

    def reset(self):
        """Forget what earlier stages published."""
        self.harmonics.clear(), self.maps.clear(), self.commands.clear()
        self.database = None

    def _on_status(self, msg):
        if msg.database:
            self.database = msg.database

    def _on_command(self, msg):
        if self.verifier is None or self.verifier.check(msg).ok:
            self.commands.append(msg.control_step)

    def spin(self, seconds: float):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=min(0.1, max(0.0, end - time.monotonic())))

    def last_command_step(self) -> int:
        return max(self.commands) if self.commands else 0

    def have_map(self, step: int) -> bool:
        return step in self.maps

    def spectra(self, step: int) -> int:
        return sum(1 for s in self.harmonics if s == step)

    def close(self):
        self.executor.remove_node(self.node)
        self.node.destroy_node()
