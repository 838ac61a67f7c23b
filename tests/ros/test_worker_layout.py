"""A worker configured with other control windows refuses a goal by name (WorkerNode._solve): the result names
both layouts, the goal is aborted and no case is computed; a goal of its own layout passes that check."""
import pytest

from tests.conftest import requires_ros

pytestmark = [requires_ros, pytest.mark.ros]


class _Handle:
    def __init__(self, request):
        self.request, self.aborted = request, False

    def abort(self):
        self.aborted = True


class _Cases:
    def __init__(self):
        self.submitted = []

    def submit(self, *args):
        self.submitted.append(args)
        raise RuntimeError("submitted")  # stops _solve here: the layout check let the goal through


@pytest.fixture
def worker():
    from bvi_atr_controller.worker_node import EVALUATE_ACTION_TYPE, WorkerNode
    from bvi_ros.wire import message_class
    w = WorkerNode.__new__(WorkerNode)  # no ROS node: only what _solve uses
    w.name, w.key, w.model = "w1", "plant-key", "torsion_only"
    w.u_labels = ["retreating.phiI_4C", "retreating.phiI_4S"]
    w.action = message_class(EVALUATE_ACTION_TYPE)
    w.p = {"save_fields": False}
    w.cases = _Cases()
    return w


def _goal(worker, labels):
    return worker.action.Goal(case_index=3, case_key=worker.key, model=worker.model, u_rad=[0.0, 0.0],
                              u_labels=labels)


def test_a_goal_for_other_windows_is_refused_by_name(worker):
    handle = _Handle(_goal(worker, ["retreating.phiI_4C", "advancing.phiI_4C"]))
    result = worker._solve(handle)
    assert not result.success and handle.aborted and worker.cases.submitted == []
    assert "takes u = [retreating.phiI_4C, retreating.phiI_4S]" in result.message
    assert "goal has [retreating.phiI_4C, advancing.phiI_4C]" in result.message


def test_a_goal_of_its_own_windows_passes_the_layout_check(worker):
    handle = _Handle(_goal(worker, list(worker.u_labels)))
    with pytest.raises(RuntimeError, match="submitted"):
        worker._solve(handle)
    assert not handle.aborted and len(worker.cases.submitted) == 1
