"""The rotor node with one deliberately slow method: by default the /atr/torque_command callback (it sleeps
SLOW_S before handling the command), for the late-revolution counter's test; `--method NAME` slows another
(e.g. _advance_transition: each settling revolution of a reduced-model command). Same arguments as
`python -m bvi_rotor_sim.node` after these.

    python tests/ros/slow_rotor.py SLOW_S [--method NAME] --ros-args ...
"""
import sys
import time

from bvi_rotor_sim import node


def main() -> int:
    slow_s = float(sys.argv.pop(1))
    name = "_on_command"
    if sys.argv[1:2] == ["--method"]:
        name = sys.argv[2]
        del sys.argv[1:3]
    handle = getattr(node.RotorSimNode, name)

    def slow(self, *args):
        time.sleep(slow_s)
        return handle(self, *args)
    setattr(node.RotorSimNode, name, slow)
    return node.main()


if __name__ == "__main__":
    sys.exit(main())
