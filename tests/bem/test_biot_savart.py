"""Biot-Savart kernels against closed forms."""
import numpy as np
import pytest

from bvi_rotor_sim.bem.biot_savart import (SegmentSet, induced_velocity_textbook, lattice_segments,
                                           segment_velocity)


def _closed_form_segment(p, a, b, gamma):
    """Straight segment: |v| = Gamma/(4 pi h) (cos t1 - cos t2), direction (b-a) x (p-a)."""
    t = (b - a) / np.linalg.norm(b - a)
    foot = a + np.dot(p - a, t) * t
    h = np.linalg.norm(p - foot)
    cos1 = np.dot(p - a, t) / np.linalg.norm(p - a)
    cos2 = np.dot(p - b, t) / np.linalg.norm(p - b)
    e = np.cross(t, p - foot)
    return gamma / (4 * np.pi * h) * (cos1 - cos2) * e / np.linalg.norm(e)


def test_segment_against_closed_form():
    rng = np.random.default_rng(1)
    for _ in range(20):
        a, b, p = rng.normal(size=(3, 3))
        ref = _closed_form_segment(p, a, b, 2.5)
        got = np.array(segment_velocity(*p, *a, *b, 2.5, 0.0))
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-14)


def _ring(radius, n):
    th = np.linspace(0.0, 2 * np.pi, n + 1)
    pts = np.stack([radius * np.cos(th), radius * np.sin(th), 0 * th], axis=1)
    return pts[:-1], pts[1:]


def test_ring_centre_gamma_over_2a():
    a, b = _ring(0.7, 720)
    g = np.full(a.shape[0], 3.0)
    v = induced_velocity_textbook(np.zeros((1, 3)), a, b, g, 0.0)[0]
    # A 720-gon's centre velocity is (n/pi) tan(pi/n) times the circle's: 1 + 6e-6.
    assert v[2] == pytest.approx(3.0 / (2 * 0.7), rel=1e-5)
    assert abs(v[0]) < 1e-12 and abs(v[1]) < 1e-12


def test_rankine_core_solid_body_continuous_finite():
    a = np.array([0.0, 0.0, -50.0])
    b = np.array([0.0, 0.0, 50.0])
    gamma, core = 1.3, 0.05
    speed = []
    hs = np.array([0.0, 0.01, 0.02, 0.04, 0.049999, 0.05, 0.050001, 0.08, 0.2])
    for h in hs:
        v = segment_velocity(h, 0.0, 0.0, *a, *b, gamma, core)
        speed.append(np.hypot(v[0], v[1]))
    speed = np.array(speed)
    assert speed[0] == 0.0  # finite (zero) on the segment
    length = 50.0 / np.sqrt(50.0 ** 2 + hs ** 2)  # (cos t1 - cos t2) / 2 of the finite segment
    inside = hs < core
    np.testing.assert_allclose(speed[inside], length[inside] * gamma * hs[inside] / (2 * np.pi * core ** 2),
                               rtol=1e-9)
    outside = hs > core
    np.testing.assert_allclose(speed[outside], length[outside] * gamma / (2 * np.pi * hs[outside]), rtol=1e-9)
    # Continuous at the core radius.
    assert speed[4] == pytest.approx(speed[6], rel=1e-4)
    # Finite at the segment end points and on the segment itself.
    for p in (a, b, 0.5 * (a + b)):
        assert np.all(np.isfinite(segment_velocity(*p, *a, *b, gamma, core)))


def test_fast_kernel_matches_textbook():
    rng = np.random.default_rng(2)
    t = rng.normal(size=(300, 3))
    a = rng.normal(size=(2000, 3))
    b = a + 0.2 * rng.normal(size=(2000, 3))
    g = rng.normal(size=2000)
    ref = induced_velocity_textbook(t, a, b, g, 0.02)
    got = SegmentSet(a, b, g, 0.02).velocity(t)
    assert np.abs(got - ref).max() <= 1e-4 * np.abs(ref).max()


def test_lattice_merges_shared_edges():
    rng = np.random.default_rng(3)
    m = rng.normal(size=(4, 3, 3))
    g = rng.normal(size=(3, 2))
    sa, sb, sg = lattice_segments(m, g)
    p = rng.normal(size=(5, 3))
    ref = np.zeros((5, 3))
    for j in range(3):
        for s in range(2):
            c = [m[j, s], m[j, s + 1], m[j + 1, s + 1], m[j + 1, s]]
            ref += induced_velocity_textbook(p, np.array(c), np.array(c[1:] + c[:1]), np.full(4, g[j, s]), 0.0)
    np.testing.assert_allclose(induced_velocity_textbook(p, sa, sb, sg, 0.0), ref, rtol=1e-10, atol=1e-12)
