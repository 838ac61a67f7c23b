"""Every bvi_msgs type builds, serializes and deserializes with realistic array sizes."""
import numpy as np
import pytest

from tests.conftest import requires_ros

pytestmark = [requires_ros, pytest.mark.ros]

N_PSI, N_R, N_P = 180, 18, 540


def _roundtrip(message):
    from rclpy.serialization import deserialize_message, serialize_message
    data = serialize_message(message)
    return data, deserialize_message(data, type(message))


def test_blade_state_180_by_18_roundtrip():
    from bvi_msgs.msg import BladeState
    rng = np.random.default_rng(1)
    msg = BladeState(revolution=3, model="full", n_azimuth=N_PSI, n_radial=N_R, n_torsion_modes=2)
    msg.header.frame_id = "rotor_hub"
    msg.azimuth_rad = np.linspace(0, 2 * np.pi, N_PSI, endpoint=False)
    msg.radius_m = np.linspace(0.44, 2.0, N_R)
    cn_m2 = rng.normal(size=N_PSI * N_R)
    msg.cn_m2 = cn_m2
    msg.torsion_rad = rng.normal(size=N_PSI * N_R)
    msg.hub_loads = rng.normal(size=N_PSI * 6)
    msg.trim_controls_rad = [0.1, 0.01, -0.02]
    data, back = _roundtrip(msg)
    assert len(data) > 8 * (2 * N_PSI * N_R + 6 * N_PSI)
    np.testing.assert_array_equal(np.asarray(back.cn_m2), cn_m2)
    assert back.header.frame_id == "rotor_hub" and back.model == "full"
    assert back.n_azimuth == N_PSI and len(back.hub_loads) == N_PSI * 6


def test_surface_pressure_180_by_540_roundtrip():
    from bvi_msgs.msg import SurfacePressure
    rng = np.random.default_rng(2)
    centroids = rng.normal(size=N_PSI * N_P * 3)
    pressure = rng.normal(size=N_PSI * N_P) * 1e3
    msg = SurfacePressure(revolution=1, n_azimuth=N_PSI, n_chordwise=30, n_spanwise=18)
    msg.panel_centroid_m = centroids
    msg.panel_normal = centroids
    msg.panel_area_m2 = np.full(N_P, 1e-4)
    msg.pressure_pa = pressure
    data, back = _roundtrip(msg)
    assert len(data) > 2.5e6  # the ~2.5 MB message of the wire contract
    np.testing.assert_array_equal(np.asarray(back.pressure_pa), pressure)
    np.testing.assert_array_equal(np.asarray(back.panel_centroid_m), centroids)


@pytest.mark.parametrize("type_name, fields", [
    ("RotorInfo", {"n_blades": 4, "radius_m": 2.0, "chord_m": 0.121, "omega_rad_s": 109.12,
                   "mode_name": ["lag 1", "flap 1", "torsion 1"],
                   "natural_frequency_hz": [13.54, 20.80, 89.15],
                   "freestream_velocity_m_s": [32.9, 0.0, 0.0],
                   "speed_of_sound_m_s": 341.7, "density_kg_m3": 1.2055}),
    ("MicrophoneSignals", {"names": ["skid_left_rear", "p1"], "position_m": [0.0] * 6,
                           "sample_rate_hz": 12500.0, "thickness_pa": [0.5] * 1440,
                           "loading_pa": [1.5] * 1440}),
    ("BpfHarmonics", {"bpf_hz": 69.47, "names": ["m"], "harmonics": list(range(1, 41)),
                      "spl_db": [90.0] * 40, "bvispl_db": [95.0], "oaspl_db": [110.0]}),
    ("NoiseMap", {"plane_z_m": -2.3, "x_m": [0.0] * 17, "y_m": [0.0] * 13,
                  "bvispl_db": [80.0] * 221, "oaspl_db": [100.0] * 221}),
    ("AtrCommand", {"control_step": 2, "azimuth_rad": [0.0] * 180, "actuator_radius_m": [1.5, 1.8],
                    "torque_nm": [0.1] * 360, "u_rad": [0.001] * 8}),
    ("ControlStatus", {"control_step": 2, "u_rad": [0.0] * 8, "z_db": [80.0] * 12, "cost": 1.0,
                       "step_compute_s": 1e-3, "converged": False, "state": "controlling"}),
])
def test_contract_messages_roundtrip(type_name, fields):
    import bvi_msgs.msg as msgs
    msg = getattr(msgs, type_name)(**fields)
    msg.header.frame_id = "rotor_hub"
    _, back = _roundtrip(msg)
    for key, value in fields.items():
        got = getattr(back, key)
        if isinstance(value, list) and isinstance(value[0], str):
            assert list(got) == value
        elif isinstance(value, list):
            np.testing.assert_array_equal(np.asarray(got, dtype=float), np.asarray(value, dtype=float))
        else:
            assert got == value


def test_evaluate_control_action_types():
    from bvi_msgs.action import EvaluateControl
    goal = EvaluateControl.Goal(case_key="abc", case_index=3, model="torsion_only", u_rad=[0.001] * 8)
    result = EvaluateControl.Result(success=True, z_db=[80.0] * 12, worker_name="w1")
    feedback = EvaluateControl.Feedback(stage="solving", elapsed_s=1.5)
    _, back_goal = _roundtrip(goal)
    _, back_result = _roundtrip(result)
    _, back_feedback = _roundtrip(feedback)
    assert back_goal.case_index == 3 and len(back_goal.u_rad) == 8
    assert back_result.success and len(back_result.z_db) == 12
    assert (back_feedback.stage, back_feedback.elapsed_s) == ("solving", 1.5)


def test_control_status_constants_are_the_controller_states():
    """ControlStatus.STATE_* (what other ROS tools compare `state` with) are exactly the controller core's
    ControlState values, one constant per state."""
    from bvi_msgs.msg import ControlStatus

    from bvi_atr_controller.states import ControlState
    constants = {name[len("STATE_"):]: getattr(ControlStatus, name) for name in dir(ControlStatus)
                 if name.startswith("STATE_")}
    assert constants == {s.name: s.value for s in ControlState}
