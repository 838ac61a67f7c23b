"""Point monopole in uniform rectilinear motion (M = 0.3), observer at rest in the air: received
frequency f0 / (1 - M cos theta) and far-field amplitude factor 1 / (1 - M cos theta)^2
(Dowling & Ffowcs Williams, Sound and Sources of Sound, Sec. 9.2), within 0.5 %.

Hub frame = source frame: the air moves at U = -V past the source; the observer moves with the
air (W = U); non-periodic reception window.
"""
import numpy as np
import pytest

from bvi_acoustics.f1a import radiate
from bvi_acoustics.source import SourceKinematics

C0, MACH, F0_HZ, Q0 = 340.0, 0.3, 200.0, 1e-3  # q = rho0 Q: kg/s amplitude
V = MACH * C0
L_M = 300.0  # emission distance
TAU_MID = 1.0


@pytest.mark.parametrize("theta_deg", [30.0, 90.0, 135.0])
def test_moving_monopole_doppler_frequency_and_amplitude(theta_deg):
    th = np.radians(theta_deg)
    w0 = 2 * np.pi * F0_HZ
    dtau = 1.0 / (F0_HZ * 64)
    tau = TAU_MID + np.arange(-1600, 1600) * dtau
    q = Q0 * np.sin(w0 * tau)
    qd = Q0 * w0 * np.cos(w0 * tau)
    n = tau.size
    zero = np.zeros((1, n, 3))
    mach = np.zeros((1, n, 3))
    mach[..., 0] = MACH  # source velocity relative to the air: +V x
    kin = SourceKinematics.from_fields(zero, mach, zero, q[None], qd[None], zero, zero, dtau, tau[0])
    u = np.array([-V, 0.0, 0.0])
    # observer fixed in the air where the ray from the source at TAU_MID arrives
    x_air = np.array([V * TAU_MID + L_M * np.cos(th), L_M * np.sin(th), 0.0])
    t_mid = TAU_MID + L_M / C0
    f_dopp = F0_HZ / (1 - MACH * np.cos(th))
    t_obs = t_mid + np.arange(-256, 256) / (f_dopp * 64)
    thick, load = radiate(kin, x_air[None], u, C0, t_obs, periodic=False, observer_velocity_m_s=u)
    p = thick[0]
    assert np.max(np.abs(load)) == 0.0
    # frequency from zero crossings over the window
    sgn = np.signbit(p)
    idx = np.nonzero(sgn[1:] != sgn[:-1])[0]
    tz = t_obs[idx] - p[idx] * (t_obs[idx + 1] - t_obs[idx]) / (p[idx + 1] - p[idx])
    f_meas = (len(tz) - 1) / (2 * (tz[-1] - tz[0]))
    assert abs(f_meas / f_dopp - 1) < 5e-3
    # far-field amplitude near the middle of the window
    mid = slice(200, 312)
    amp = np.max(np.abs(p[mid]))
    amp_theory = Q0 * w0 / (4 * np.pi * L_M * (1 - MACH * np.cos(th)) ** 2)
    assert abs(amp / amp_theory - 1) < 5e-3


def test_short_emission_window_is_rejected():
    n = 64
    zero = np.zeros((1, n, 3))
    q = np.ones((1, n))
    kin = SourceKinematics.from_fields(zero, zero, zero, q, 0 * q, zero, zero, 1e-3)
    with pytest.raises(ValueError, match="extend the emission window"):
        radiate(kin, np.array([[100.0, 0, 0]]), np.zeros(3), C0, np.linspace(0.0, 0.05, 50), periodic=False)
