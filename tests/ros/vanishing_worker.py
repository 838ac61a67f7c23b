"""Test-only workers built on worker_node.WorkerNode.

    vanishing_worker.py leave|kill ...   its first goal ends the process without a result while the farm
                                         waits for that case: `leave` (SIGINT to itself: node_main tears the
                                         node down, the worker leaves the ROS graph at once) or `kill`
                                         (SIGKILL itself: the DDS participant lease, 20 s with Fast DDS
                                         defaults, has to expire)
    vanishing_worker.py slow ...         every case takes an hour (its case process sleeps), so a farm with
                                         a short case timeout cancels the goal
"""
import functools
import os
import signal
import sys
import time

from bvi_atr_controller import worker_node


class SlowEvaluator(worker_node.CaseEvaluator):
    def case(self, u_rad, fields_path=None):
        time.sleep(3600.0)
        return super().case(u_rad, fields_path)


class Vanishing(worker_node.WorkerNode):
    def _factory(self):
        if MODE == "slow":
            return functools.partial(SlowEvaluator, *super()._factory().args)
        return super()._factory()

    def _solve(self, goal_handle):
        if MODE == "slow":
            return super()._solve(goal_handle)
        print(f"worker {self.name}: vanishing ({MODE}) during case {goal_handle.request.case_index}", flush=True)
        os.kill(os.getpid(), signal.SIGKILL if MODE == "kill" else signal.SIGINT)
        self.stop.wait()  # no result: node_main tears the node down meanwhile; then the process ends
        time.sleep(5.0)
        os._exit(0)


MODE = sys.argv.pop(1) if len(sys.argv) > 1 and sys.argv[1] in ("leave", "kill", "slow") else "leave"

if __name__ == "__main__":
    sys.exit(worker_node.node_main(Vanishing, "vanishing_worker"))
