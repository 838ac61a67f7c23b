"""Test-only worker: serves EvaluateControl like worker_node, but its first request ends the process
without an answer while the client waits for that case: `leave` (the exception leaves the spin loop,
node_main tears the node down, the worker leaves the ROS graph at once) or `kill` (SIGKILL itself: the
DDS participant lease, 20 s with Fast DDS defaults, has to expire)."""
import os
import signal
import sys

from bvi_atr_controller import worker_node


class Vanish(Exception):
    pass


class Vanishing(worker_node.WorkerNode):
    def _evaluate(self, request, response):
        print(f"worker {self.name}: vanishing ({MODE}) during case {request.case_index}", flush=True)
        if MODE == "kill":
            os.kill(os.getpid(), signal.SIGKILL)
        raise Vanish()


MODE = sys.argv.pop(1) if len(sys.argv) > 1 and sys.argv[1] in ("leave", "kill") else "leave"

if __name__ == "__main__":
    try:
        worker_node.node_main(Vanishing, "vanishing_worker")
    except Vanish:
        pass
    sys.exit(0)
