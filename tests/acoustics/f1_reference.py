"""Independent references for the acoustics tests: Farassat Formulation 1 (time derivative taken
numerically on the observer time grid) for point sources on analytic trajectories, observer and air
at rest (notes/fwh-verification.md), with the retarded time found by Newton iteration."""
import numpy as np


def emission_times(t_s, x_obs, traj, c0, tol_s=1e-13):
    """tau solving t - tau - |x - y(tau)| / c0 = 0 (Newton, |dtau| < tol_s) for each t (N_t,) and
    each source point of traj(tau) -> (y (..., 3), v (..., 3)); x_obs (3,) or (N_t, 3);
    returns tau (N_t, N_p)."""
    tau = np.repeat(np.asarray(t_s, dtype=float)[:, None], traj(np.zeros(1))[0].shape[1], axis=1)
    x_obs = np.asarray(x_obs, dtype=float)
    x_obs = x_obs if x_obs.ndim == 1 else x_obs[:, None, :]
    for _ in range(60):
        y, v = traj(tau)
        d = x_obs - y
        r = np.linalg.norm(d, axis=-1)
        g = t_s[:, None] - tau - r / c0
        dg = -1.0 + np.einsum("tpk,tpk->tp", d, v) / (r * c0)
        step = g / dg
        tau -= step
        if np.max(np.abs(step)) < tol_s:
            return tau
    raise RuntimeError("emission_times: Newton did not converge")


def ddt_periodic(f, dt, order=2):
    """Periodic central difference along axis 0 (order 2 or 4)."""
    if order == 2:
        return (np.roll(f, -1, 0) - np.roll(f, 1, 0)) / (2 * dt)
    return (8 * (np.roll(f, -1, 0) - np.roll(f, 1, 0)) - (np.roll(f, -2, 0) - np.roll(f, 2, 0))) / (12 * dt)


def formulation1(t_s, x_obs, traj, q_fn, load_fn, c0, order=2):
    """Formulation 1 at a fixed observer x_obs (air at rest), sum over the points of traj:
    4 pi p_T = d/dt sum[q / (r |1 - M_r|)], 4 pi p_L = (1/c) d/dt sum[L_r / (r |1-M_r|)]
    + sum[L_r / (r^2 |1 - M_r|)]; q_fn(tau) -> (N_t, N_p) = rho0 v_n dS, load_fn(tau) -> (N_t, N_p, 3).
    t_s must be a uniform grid over one period of the (periodic) signal."""
    tau = emission_times(t_s, x_obs, traj, c0)
    y, v = traj(tau)
    d = x_obs - y
    r = np.linalg.norm(d, axis=-1)
    rhat = d / r[..., None]
    one_m_mr = np.abs(1.0 - np.einsum("tpk,tpk->tp", v, rhat) / c0)
    dt = t_s[1] - t_s[0]
    thick = ddt_periodic(np.sum(q_fn(tau) / (r * one_m_mr), axis=1), dt, order)
    lr = np.einsum("tpk,tpk->tp", load_fn(tau), rhat)
    loading = (ddt_periodic(np.sum(lr / (r * one_m_mr), axis=1), dt, order) / c0
               + np.sum(lr / (r ** 2 * one_m_mr), axis=1))
    return thick / (4 * np.pi), loading / (4 * np.pi)


def _retarded_sums(t_s, x_air, traj_air, q_fn, load_fn, c0):
    """sum[q / (r|1-M_r|)], sum[L_r / (r|1-M_r|)], sum[L_r / (r^2 |1-M_r|)] at air points x_air (N_t, 3)."""
    tau = emission_times(t_s, x_air, traj_air, c0)
    y, v = traj_air(tau)
    d = x_air[:, None, :] - y
    r = np.linalg.norm(d, axis=-1)
    rhat = d / r[..., None]
    one_m_mr = np.abs(1.0 - np.einsum("tpk,tpk->tp", v, rhat) / c0)
    lr = np.einsum("tpk,tpk->tp", load_fn(tau), rhat)
    return (np.sum(q_fn(tau) / (r * one_m_mr), 1), np.sum(lr / (r * one_m_mr), 1),
            np.sum(lr / (r ** 2 * one_m_mr), 1))


def formulation1_moving_air(t_s, x_hub, traj_hub, u_m_s, q_fn, load_fn, c0, h_s):
    """Formulation 1 for an observer fixed to the hub with the air moving at U past the hub: in the
    air frame the source path is y - U tau and the observer sits at x - U t; the time derivative is
    taken at FIXED air points (4th-order central differences of step h_s), as the notes require."""
    u = np.asarray(u_m_s, dtype=float)

    def traj_air(tau):
        y, v = traj_hub(tau)
        return y - u * np.asarray(tau)[..., None], v - u

    x_air = np.asarray(x_hub, dtype=float)[None, :] - u * t_s[:, None]
    sums = {k: _retarded_sums(t_s + k * h_s, x_air, traj_air, q_fn, load_fn, c0) for k in (-2, -1, 1, 2)}
    d_dt = [(8 * (sums[1][i] - sums[-1][i]) - (sums[2][i] - sums[-2][i])) / (12 * h_s) for i in range(2)]
    near = _retarded_sums(t_s, x_air, traj_air, q_fn, load_fn, c0)[2]
    return d_dt[0] / (4 * np.pi), (d_dt[1] / c0 + near) / (4 * np.pi)


def rotating_points(radius_m, omega_rad_s, phase_rad=0.0, z_m=0.0):
    """Trajectory of points on circles (counter-clockwise about z): traj(tau) -> (y, v)."""
    radius = np.atleast_1d(radius_m)
    phase = np.broadcast_to(np.atleast_1d(phase_rad), radius.shape)
    z = np.broadcast_to(np.atleast_1d(z_m), radius.shape)

    def traj(tau):
        tau = np.asarray(tau, dtype=float)
        tau = tau if tau.ndim == 2 else tau[:, None]
        ang = omega_rad_s * tau + phase
        y = np.stack([radius * np.cos(ang), radius * np.sin(ang), np.broadcast_to(z, ang.shape)], axis=-1)
        v = omega_rad_s * np.stack([-radius * np.sin(ang), radius * np.cos(ang), np.zeros_like(ang)], axis=-1)
        return y, v

    return traj
