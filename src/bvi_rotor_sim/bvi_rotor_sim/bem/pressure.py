"""Surface velocity and unsteady Bernoulli pressure on the panels (paper Sec. 2.2)."""
import numpy as np


def _d_ds(f, s):
    """d f / d s along axis 0: central chord difference inside (Katz & Plotkin 12.3), 3-point
    second-order one-sided formulas at the ends (the trailing edge)."""
    h = np.diff(s, axis=0)
    h = h.reshape(h.shape + (1,) * (f.ndim - s.ndim))
    out = np.empty_like(f)
    h1, h2 = h[:-1], h[1:]
    out[1:-1] = (f[2:] - f[:-2]) / (h1 + h2)
    a, b = h[0], h[1]
    out[0] = (-(2 * a + b) / (a * (a + b))) * f[0] + ((a + b) / (a * b)) * f[1] - (a / (b * (a + b))) * f[2]
    a, b = h[-1], h[-2]
    out[-1] = ((2 * a + b) / (a * (a + b))) * f[-1] - ((a + b) / (a * b)) * f[-2] + (a / (b * (a + b))) * f[-3]
    return out


def surface_gradient(centroid, normal, phi, periodic0=False):
    """Tangential gradient (..., n0, n1, 3) of phi (..., n0, n1) on a structured panel grid.

    Derivatives along both grid lines by arc length (second order, one-sided at the ends; the
    chordwise ends are the trailing edge, across which phi jumps; periodic0 wraps grid axis 0),
    then g solving
    g . dX/ds0 = dphi/ds0, g . dX/ds1 = dphi/ds1, g . n = 0.
    """
    nd = centroid.ndim
    tang, dphi = [], []
    for ax in (nd - 3, nd - 2):
        x = np.moveaxis(centroid, ax, 0)
        f = np.moveaxis(phi, ax, 0)
        wrap = periodic0 and ax == nd - 3
        if wrap:
            x = np.concatenate([x[-1:], x, x[:1]])
            f = np.concatenate([f[-1:], f, f[:1]])
        s = np.concatenate([np.zeros((1,) + x.shape[1:-1]),
                            np.cumsum(np.linalg.norm(np.diff(x, axis=0), axis=-1), axis=0)])
        dx, df = _d_ds(x, s), _d_ds(f, s)
        if wrap:
            dx, df = dx[1:-1], df[1:-1]
        tang.append(np.moveaxis(dx, 0, ax))
        dphi.append(np.moveaxis(df, 0, ax))
    m = np.stack([tang[0], tang[1], normal], axis=-2)
    rhs = np.stack([dphi[0], dphi[1], np.zeros_like(dphi[0])], axis=-1)
    return np.linalg.solve(m, rhs[..., None])[..., 0]


def bernoulli_pressure(density, dphi_dt_body, v_air, v_body):
    """Gauge pressure, air frame: p = -rho (dphi/dt|panel - v_B . v + |v|^2 / 2).

    dphi/dt|panel is the rate of change following the moving panel (d/dt = partial/dt + v_B . grad);
    v_air the flow velocity relative to the undisturbed air, v_body the panel velocity likewise.
    """
    return -density * (dphi_dt_body - (v_body * v_air).sum(-1) + 0.5 * (v_air * v_air).sum(-1))
