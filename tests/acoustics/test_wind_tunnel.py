"""Wind-tunnel configuration (source and observer fixed to the hub, air moving at U): F1A with the
closed-form retarded time against Formulation 1 differentiated at fixed points of the air,
p_T = rho0 (d/dt + U.grad) [Q(t - s) / (4 pi R*)], p_L = -div [F(t - s) / (4 pi R*)],
with s(x) the convected delay and R* = r (1 - M_r) = sqrt((M.x)^2 + (1 - M^2) |x|^2)
(Garrick's convected Green's function); derivatives by 4th-order central differences."""
import numpy as np
import pytest

from bvi_acoustics.f1a import radiate
from bvi_acoustics.retarded_time import retarded_delay_np
from bvi_acoustics.source import SourceKinematics

C0, RHO0 = 340.0, 1.2
U = np.array([60.0, 0.0, 10.0])
OMEGA = 2 * np.pi * 150.0
PERIOD = 2 * np.pi / OMEGA
Q0 = 1e-3  # m^3/s
F0 = np.array([2.0, -1.0, 5.0])  # N


def _green_arg(x):
    s = retarded_delay_np(x, U, C0)
    mach = U / C0
    r_star = np.sqrt((x @ mach) ** 2 + (1 - mach @ mach) * np.einsum("...k,...k->...", x, x))
    return s, r_star


def _reference(x, t):
    """Closed-form potentials differentiated numerically (4th order) at fixed air points."""
    def mono(xx, tt):
        s, rs = _green_arg(xx)
        return Q0 * np.cos(OMEGA * (tt - s)) / (4 * np.pi * rs)

    def dip(xx, tt, k):
        s, rs = _green_arg(xx)
        return F0[k] * np.cos(OMEGA * (tt - s)) / (4 * np.pi * rs)

    def d4(f, h):
        return (8 * (f(h) - f(-h)) - (f(2 * h) - f(-2 * h))) / (12 * h)

    ht, hx = PERIOD * 1e-3, 1e-4 * np.linalg.norm(x)
    e = np.eye(3)
    dt_mono = d4(lambda h: mono(x, t + h), ht)
    conv = sum(U[k] * d4(lambda h: mono(x + h * e[k], t), hx) for k in range(3))
    p_t = RHO0 * (dt_mono + conv)
    p_l = -sum(d4(lambda h: dip(x + h * e[k], t, k), hx) for k in range(3))
    return p_t, p_l


@pytest.mark.parametrize("x", [[0.5, 0.3, -0.4], [-3.0, 1.0, -2.0], [40.0, -20.0, 10.0]])
def test_fixed_source_in_uniform_stream_matches_convected_formulation1(x):
    x = np.asarray(x, dtype=float)
    j = 128
    tau = np.arange(j) * PERIOD / j
    n = tau.size
    zero = np.zeros((1, n, 3))
    mach = np.broadcast_to(-U / C0, (1, n, 3))  # the source moves at -U through the air
    q = RHO0 * Q0 * np.cos(OMEGA * tau)[None]
    qd = -RHO0 * Q0 * OMEGA * np.sin(OMEGA * tau)[None]
    load = F0[None, None, :] * np.cos(OMEGA * tau)[None, :, None]
    load_d = -F0[None, None, :] * OMEGA * np.sin(OMEGA * tau)[None, :, None]
    kin = SourceKinematics.from_fields(zero, mach, zero, q, qd, load, load_d, PERIOD / j)
    t = np.arange(256) * PERIOD / 256
    thick, loading = radiate(kin, x[None], U, C0, t, periodic=True, period_s=PERIOD)
    ref_t, ref_l = _reference(x, t)
    assert np.max(np.abs(thick[0] - ref_t)) < 1e-4 * np.max(np.abs(ref_t))
    assert np.max(np.abs(loading[0] - ref_l)) < 1e-4 * np.max(np.abs(ref_l))
