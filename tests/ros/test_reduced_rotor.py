"""The paced rotor node with a reduced model (real process; coarse case, uniform inflow): once /atr/status
names an identification database, the node fits the reduced model to the case fields saved beside it; a
command then moves the published fields at once, revolution by revolution on the settling law, to the
model's prediction (response_model "reduced"), and the command's own solution follows from the background
with the model's error measured (reduced_model_error). The case fields here are synthetic (a known
change per input on top of the rotor's own uncontrolled solution), so every published value is known."""
import json
import math
import sys

import numpy as np
import pytest

from tests.conftest import ROOT, requires_ros
from tests.ros.helpers import InProcessNode, start, stop
from tests.ros.test_command_auth import COARSE, _env

pytestmark = [requires_ros, pytest.mark.ros]
A_RAD = np.deg2rad(0.2)


def _case_fields(tmp_path, solution):
    """A 2-input design (u = 0, each input alone at +-A, one combined case) whose fields change cn_m2 and the
    tip twist by a known pattern per input (linear, plus a small quadratic on input 1)."""
    from bvi_atr_controller.reduced import case_fields_folder, fields_of, save_case_fields, with_fields
    base = fields_of(solution)
    psi = np.asarray(solution.azimuth_rad)[:, None]
    d_cn = [0.05 * np.sin(4 * psi) * np.ones_like(base["cn_m2"]), 0.05 * np.cos(5 * psi) * np.ones_like(base["cn_m2"])]
    d_tip = [0.02 * np.sin(4 * psi[:, 0]), 0.02 * np.cos(5 * psi[:, 0])]

    def fields(u):
        f = dict(base)
        f["cn_m2"] = base["cn_m2"] + (u[0] * d_cn[0] + u[1] * d_cn[1] + 3.0 * u[1] ** 2 * d_cn[1]) / A_RAD
        f["tip_torsion_rad"] = base["tip_torsion_rad"] + (u[0] * d_tip[0] + u[1] * d_tip[1]) / A_RAD * 1e-3
        return f
    design = [np.zeros(2), [A_RAD, 0], [-A_RAD, 0], [0, A_RAD], [0, -A_RAD], [A_RAD, A_RAD]]
    folder = case_fields_folder(tmp_path / "cache")
    keys = []
    for k, u in enumerate(design):
        keys.append(f"case{k}")
        save_case_fields(folder / f"case{k}.npz", u, with_fields(solution, fields(np.asarray(u, float))))
    stem = tmp_path / "cache" / "identification" / "db"
    stem.with_suffix(".json").write_text(json.dumps({"keys": keys}))
    return stem, fields


class Loop(InProcessNode):
    def __init__(self):
        from bvi_ros.wire import message_class, topic_qos
        super().__init__("test_reduced_loop")
        T = lambda n: message_class(f"bvi_msgs/msg/{n}")
        self.T = T
        self.states = []
        deep = topic_qos("/rotor/blade_state")
        deep.depth = 1000  # a busy test process must not lose revolutions from its reader's history
        self.node.create_subscription(T("BladeState"), "/rotor/blade_state", self.states.append, deep)
        self.status = self.node.create_publisher(T("ControlStatus"), "/atr/status", topic_qos("/atr/status"))
        self.command = self.node.create_publisher(T("AtrCommand"), "/atr/torque_command",
                                                  topic_qos("/atr/torque_command"))


@pytest.mark.parametrize("settling", ["paced", "slow"])
def test_a_command_moves_the_fields_through_the_reduced_model_then_its_solution_follows(tmp_path, settling):
    """slow: each settling revolution takes 0.4 s (tests/ros/slow_rotor.py), so the command's solution (about a
    second) comes before the command has settled; it must wait for the last settling revolution, not be lost."""
    from bvi_atr_controller.reduced import Settling, fields_of, torsion_floquet_multiplier
    from bvi_rotor_sim.case import load_case
    from bvi_rotor_sim.inflow import make_inflow
    from bvi_rotor_sim.solver import solve_rotor
    from bvi_rotor_sim.torsion_only import torsion_operator
    from bvi_ros.wire import fill, stamp
    case = load_case(COARSE)
    n_psi = case.discretisation.n_azimuth
    uncontrolled = solve_rotor(case, model="torsion_only", inflow=make_inflow("uniform", case))
    stem, fields = _case_fields(tmp_path, uncontrolled)
    law = Settling(torsion_floquet_multiplier(torsion_operator(case, uncontrolled)))
    log = tmp_path / "rotor.log"
    program = ([str(ROOT / "tests/ros/slow_rotor.py"), "0.4", "--method", "_advance_transition"]
               if settling == "slow" else ["-m", "bvi_rotor_sim.node"])
    rotor = start([sys.executable, *program, "--ros-args", "-p", f"case_file:={COARSE}",
                   "-p", "inflow:=uniform", "-p", "pace:=4.0", "-p", "wait_for_subscribers:=1",
                   "-p", f"cache_dir:={tmp_path / 'cache'}"], _env(), log)
    loop = None
    try:
        loop = Loop()
        assert loop.spin_until(lambda: len(loop.states) >= 5, 240), log.read_text()[-2000:]
        st = fill(loop.T("ControlStatus")(), control_step=0, u_rad=np.zeros(2), z_db=np.zeros(12), cost=1.0,
                  database=str(stem))
        st.state = "settling"
        assert loop.spin_until(lambda: loop.status.get_subscription_count() >= 1
                               and loop.command.get_subscription_count() >= 1, 30)
        loop.status.publish(stamp(st, 0.0))
        assert loop.spin_until(lambda: "reduced model ready" in log.read_text(), 60), log.read_text()[-2000:]
        u = np.array([0.5 * A_RAD, -A_RAD])
        cmd = fill(loop.T("AtrCommand")(), control_step=1, azimuth_rad=2 * np.pi * np.arange(n_psi) / n_psi,
                   actuator_radius_m=[1.0, 1.5], torque_nm=np.full(2 * n_psi, 1.0), u_rad=u, note="test")
        loop.command.publish(stamp(cmd, 0.0))
        done = lambda: any(s.control_step == 1 and s.response_model == "uniform" for s in loop.states)
        assert loop.spin_until(done, 120), log.read_text()[-3000:]
    finally:
        if loop is not None:
            loop.close()
        stop(rotor)
    states = loop.states
    revs = [s.revolution for s in states]
    assert revs == list(range(revs[0], revs[0] + len(revs)))  # every revolution, in order
    assert all(s.response_model == "uniform" and math.isnan(s.reduced_model_error)
               for s in states if s.control_step == 0)
    reduced = [s for s in states if s.response_model == "reduced"]
    n_settle = law.revolutions_to(0.99)
    assert len(reduced) >= n_settle and all(s.control_step == 1 for s in reduced)
    assert np.allclose(reduced[0].torque_nm, 1.0)  # the command's torques at once
    # revolution k after the command: settled(k) of the way from the uncontrolled fields to the prediction
    prev = fields_of(uncontrolled)["cn_m2"]
    target = fields(u)["cn_m2"]
    shape = prev.shape
    for k, s in enumerate(reduced[:n_settle + 2], start=1):
        settled = 1.0 if k >= n_settle else law.settled(k)
        want = prev + settled * (target - prev)
        got = np.asarray(s.cn_m2).reshape(shape)
        assert np.max(np.abs(got - want)) < 1e-5 * np.max(np.abs(target - prev)), k
    # then the command's own solution, with the model's error for it
    checked = [s for s in states if s.control_step == 1 and s.response_model == "uniform"]
    assert checked[0].revolution > reduced[n_settle - 1].revolution
    assert np.isfinite(checked[0].reduced_model_error) and checked[0].reduced_model_error > 0
    assert "check of control step 1 on its uniform solution" in log.read_text()
