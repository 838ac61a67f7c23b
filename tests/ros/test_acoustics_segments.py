"""The acoustics node on a settling command (AcousticsNode._result on SurfacePressure messages): a surface on
the line of the last two evaluated in full is answered from their signals (counted as surfaces_interpolated on
/diagnostics), one off that line goes through F1A, and interpolate_segments false turns it off."""
from types import SimpleNamespace

import numpy as np
import pytest

from tests.conftest import requires_ros

pytestmark = [requires_ros, pytest.mark.ros]


def _messages():
    from bvi_acoustics.synthetic import synthetic_source
    from bvi_ros.wire import fill, message_class
    from tests.acoustics.test_segment import _blend, _commanded
    prev = synthetic_source(n_azimuth=72, n_chordwise=16, n_spanwise=8)
    target = _commanded(prev, 1.0)
    other = _commanded(prev, -0.5)
    sources = [prev, _blend(prev, target, 0.35), _blend(prev, target, 0.8), _blend(prev, target, 1.0),
               _blend(prev, other, 0.5)]
    T = message_class("bvi_msgs/msg/SurfacePressure")
    return prev, [fill(T(), s, revolution=k, control_step=1, n_azimuth=s.n_azimuth) for k, s in enumerate(sources)]


def _node(interpolate: bool, prev):
    from bvi_acoustics import observers
    from bvi_acoustics.node import AcousticsNode
    n = AcousticsNode.__new__(AcousticsNode)  # no ROS node: only what _result uses
    n.p = {"interpolate_segments": interpolate, "upsample": 0, "n_samples": 0}
    n.mics = observers.load_microphones()
    n.info = SimpleNamespace(n_blades=prev.n_blades, omega_rad_s=prev.omega_rad_s,
                             freestream_velocity_m_s=prev.freestream_velocity_m_s,
                             speed_of_sound_m_s=prev.speed_of_sound_m_s, density_kg_m3=prev.density_kg_m3)
    n._last, n._anchors, n.interpolated = None, [], 0
    return n


def test_settling_surfaces_are_interpolated_and_others_evaluated():
    from bvi_acoustics.evaluate import microphone_levels
    prev, msgs = _messages()
    on, off = _node(True, prev), _node(False, prev)
    counts = []
    for msg in msgs:
        (src, kin, mic), computed = on._result(msg)
        (_, _, ref), _ = off._result(msg)
        assert computed
        counts.append(on.interpolated)
        full = microphone_levels(src, on.mics, z_harmonics=None)
        np.testing.assert_allclose(ref.spl_db, full.spl_db, rtol=0, atol=1e-9)  # off: F1A every time
        np.testing.assert_allclose(mic.bvispl_db, full.bvispl_db, rtol=0, atol=0.01)
        np.testing.assert_allclose(mic.oaspl_db, full.oaspl_db, rtol=0, atol=0.01)
    # revolutions 2 and 3 lie on the line of 0 and 1; 4 (another command) does not
    assert counts == [0, 0, 1, 2, 2]
    assert off.interpolated == 0
    # an unchanged surface is reused, not counted again
    (_, _, _), computed = on._result(msgs[-1])
    assert not computed and on.interpolated == 2
