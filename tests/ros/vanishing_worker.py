"""Test-only worker: serves EvaluateControl like worker_node, but its first request ends the process
without an answer (the exception leaves the spin loop; node_main tears the node down, so the worker
leaves the ROS graph) while the client waits for that case."""
import sys

from bvi_atr_controller import worker_node


class Vanish(Exception):
    pass


class Vanishing(worker_node.WorkerNode):
    def _evaluate(self, request, response):
        print(f"worker {self.name}: vanishing during case {request.case_index}", flush=True)
        raise Vanish()


if __name__ == "__main__":
    try:
        worker_node.node_main(Vanishing, "vanishing_worker")
    except Vanish:
        pass
    sys.exit(0)
