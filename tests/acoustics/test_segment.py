"""A surface on the line of two others (a command settling through the reduced model blends its fields
linearly): its microphone levels from theirs (evaluate.segment_levels) against the full F1A evaluation, and
the test that decides when a surface is on that line (evaluate.segment_coordinate)."""
import dataclasses

import numpy as np
import pytest

from bvi_acoustics.evaluate import SEGMENT_TOLERANCE, microphone_levels, segment_coordinate, segment_levels
from bvi_acoustics.observers import load_microphones
from bvi_acoustics.synthetic import synthetic_source

Z = (6, 17)


def _rotate(v, axis, angle_rad):
    """Rodrigues' rotation of vectors v about unit axes by angles (broadcast)."""
    c, s = np.cos(angle_rad)[..., None], np.sin(angle_rad)[..., None]
    return v * c + np.cross(axis, v) * s + axis * np.sum(axis * v, -1, keepdims=True) * (1 - c)


def _commanded(src, twist_deg):
    """src under a command: the blade twisted about its radial axis (twist_deg at the tip, linear in r), its
    pressure changed by 10 % at 3/rev and a BVI-like pulse near psi 50 deg."""
    psi = src.azimuth_rad
    e_r = np.stack([np.cos(psi), np.sin(psi), 0 * psi], -1)[:, None, :] * np.ones_like(src.panel_centroid_m)
    r = np.sum(src.panel_centroid_m * e_r, -1)
    angle = np.radians(twist_deg) * r / r.max()
    pulse = 0.05 * np.abs(src.pressure_pa).max() * np.exp(-((psi - 0.9) / 0.05) ** 2)
    return dataclasses.replace(src, panel_centroid_m=_rotate(src.panel_centroid_m, e_r, angle),
                               panel_normal=_rotate(src.panel_normal, e_r, angle),
                               pressure_pa=src.pressure_pa * (1 + 0.1 * np.sin(3 * psi))[:, None] + pulse[:, None])


def _blend(a, b, w):
    """a + w (b - a) field by field, normals renormalised: what the rotor node publishes while it settles
    (bvi_atr_controller.reduced.blend and with_fields)."""
    n = a.panel_normal + w * (b.panel_normal - a.panel_normal)
    return dataclasses.replace(a, pressure_pa=a.pressure_pa + w * (b.pressure_pa - a.pressure_pa),
                               panel_centroid_m=a.panel_centroid_m + w * (b.panel_centroid_m - a.panel_centroid_m),
                               panel_normal=n / np.linalg.norm(n, axis=-1, keepdims=True))


@pytest.fixture(scope="module")
def transition():
    mics = load_microphones()
    prev = synthetic_source()
    target = _commanded(prev, 1.0)
    first = _blend(prev, target, 0.35)  # the first settling revolution
    levels = lambda s: microphone_levels(s, mics, z_harmonics=Z)
    return dict(mics=mics, prev=prev, target=target, first=first, m_prev=levels(prev), m_first=levels(first),
                levels=levels)


@pytest.mark.parametrize("w", [0.2, 0.6, 1.0])
def test_settling_revolutions_from_the_first_two(transition, w):
    """Each later settling revolution (w = 1: settled, an extrapolation to c = 2.86) from the levels of the
    command in force and of the first settling revolution: z within 0.01 dB, BVISPL and OASPL within 0.01 dB,
    every harmonic to 40 within 60 dB of the loudest within 0.2 dB of F1A; the command itself changes z by
    more (0.3-0.4 dB), so the check could fail."""
    t = transition
    new = _blend(t["prev"], t["target"], w)
    c = segment_coordinate(t["prev"], t["first"], new)
    assert c == pytest.approx(w / 0.35, rel=1e-9)
    seg = segment_levels(t["m_prev"], t["m_first"], c, new.n_blades, Z)
    full = t["levels"](new)
    assert np.max(np.abs(full.z_db - t["m_prev"].z_db)) > 0.05
    assert np.max(np.abs(seg.z_db - full.z_db)) < 0.01
    assert np.max(np.abs(seg.bvispl_db - full.bvispl_db)) < 0.01
    assert np.max(np.abs(seg.oaspl_db - full.oaspl_db)) < 0.01
    h = full.harmonics
    loud = (h <= 40) & (full.spl_db >= full.spl_db.max(axis=1, keepdims=True) - 60.0)
    assert np.max(np.abs(seg.spl_db - full.spl_db)[loud]) < 0.2
    assert np.array_equal(seg.signals.t_s, full.signals.t_s)


def test_surfaces_off_the_line_are_not_interpolated(transition):
    t = transition
    prev, first = t["prev"], t["first"]
    other = dataclasses.replace(prev, pressure_pa=prev.pressure_pa * (1 + 0.1 * np.cos(2 * prev.azimuth_rad))[:, None])
    assert segment_coordinate(prev, first, other) is None  # another pressure pattern
    # a 10 deg twist blended: the renormalised normals leave the line by more than SEGMENT_TOLERANCE
    far = _commanded(prev, 10.0)
    assert segment_coordinate(prev, _blend(prev, far, 0.35), _blend(prev, far, 1.0)) is None
    assert segment_coordinate(prev, prev, first) is None  # no segment
    moved_area = dataclasses.replace(first, panel_area_m2=first.panel_area_m2 * 1.01)
    assert segment_coordinate(prev, first, moved_area) is None
    assert SEGMENT_TOLERANCE <= 1e-3
