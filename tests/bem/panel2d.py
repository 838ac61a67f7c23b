"""Reference 2D Hess-Smith panel method (constant sources + uniform vorticity, Kutta condition).

Katz & Plotkin, Low-Speed Aerodynamics, Sec. 11.2 (written independently of the 3D solver).
Nodes (N+1, 2) ordered TE lower -> LE -> TE upper; returns panel midpoints and Cp.
"""
import numpy as np


def _panel_velocities(xc, yc, nodes):
    """Unit source and unit (counter-clockwise) vortex velocities (Nc, Np, 2) in global axes."""
    p0, p1 = nodes[:-1], nodes[1:]
    d = p1 - p0
    length = np.hypot(d[:, 0], d[:, 1])
    t = d / length[:, None]
    n = np.stack([-t[:, 1], t[:, 0]], axis=1)
    rx = xc[:, None] - p0[None, :, 0]
    ry = yc[:, None] - p0[None, :, 1]
    xi = rx * t[None, :, 0] + ry * t[None, :, 1]
    eta = rx * n[None, :, 0] + ry * n[None, :, 1]
    r1 = np.hypot(xi, eta)
    r2 = np.hypot(xi - length[None, :], eta)
    th = np.arctan2(eta, xi - length[None, :]) - np.arctan2(eta, xi)
    diag = np.arange(min(xc.size, nodes.shape[0] - 1))
    th[diag, diag] = np.pi  # self-influence seen from outside
    us = np.log(r1 / r2) / (2 * np.pi)
    vs = th / (2 * np.pi)
    src = us[..., None] * t[None] + vs[..., None] * n[None]
    vor = -vs[..., None] * t[None] + us[..., None] * n[None]
    return src, vor, t, n, length


def hess_smith(nodes, alpha_rad):
    """(x_mid, y_mid, Cp, Cl) for unit chord, free stream at alpha."""
    nodes = np.asarray(nodes, dtype=float)
    mid = 0.5 * (nodes[:-1] + nodes[1:])
    src, vor, t, n, length = _panel_velocities(mid[:, 0], mid[:, 1], nodes)
    m = mid.shape[0]
    vinf = np.array([np.cos(alpha_rad), np.sin(alpha_rad)])
    a = np.zeros((m + 1, m + 1))
    rhs = np.zeros(m + 1)
    a[:m, :m] = (src * n[:, None]).sum(-1)
    a[:m, m] = (vor * n[:, None]).sum(-1).sum(1)
    rhs[:m] = -n @ vinf
    # Kutta: tangential velocities of the first and last panels cancel.
    for k in (0, m - 1):
        a[m, :m] += (src[k] * t[k]).sum(-1)
        a[m, m] += (vor[k] * t[k]).sum(-1).sum()
        rhs[m] -= t[k] @ vinf
    sol = np.linalg.solve(a, rhs)
    vt = (src * t[:, None]).sum(-1) @ sol[:m] + (vor * t[:, None]).sum(-1).sum(1) * sol[m] + t @ vinf
    cp = 1.0 - vt ** 2
    lift_dir = np.array([-np.sin(alpha_rad), np.cos(alpha_rad)])
    cl = -(cp * (n @ lift_dir) * length).sum()
    return mid[:, 0], mid[:, 1], cp, cl
