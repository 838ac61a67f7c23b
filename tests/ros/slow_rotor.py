"""The rotor node with a deliberately slow /atr/torque_command callback (it sleeps SLOW_S before handling
the command): for the late-revolution counter's test. Same arguments as `python -m bvi_rotor_sim.node`.

    python tests/ros/slow_rotor.py SLOW_S --ros-args ...
"""
import sys
import time

from bvi_rotor_sim import node


def main() -> int:
    slow_s = float(sys.argv.pop(1))
    handle = node.RotorSimNode._on_command

    def slow(self, msg):
        time.sleep(slow_s)
        handle(self, msg)
    node.RotorSimNode._on_command = slow
    return node.main()


if __name__ == "__main__":
    sys.exit(main())
