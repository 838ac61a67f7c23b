"""Constant-strength source and doublet quadrilateral panels (Morino / Katz & Plotkin, Ch. 10).

With G = -1/(4 pi r) and n the outward normal (paper Eq. 3):
    source influence  B(x) = int_panel G dS = -(1/4 pi) int dS/r
    doublet influence C(x) = -int_panel dG/dn_y dS = Omega(x) / (4 pi)
Omega is the solid angle of the panel seen from x, positive on the side n points to. Panels are
projected on their mean plane (centroid, normal of the diagonals). int dS/r of a plane polygon:
sum_k q_k ln((r_k + r_k+1 + d_k)/(r_k + r_k+1 - d_k)) - |z| |Omega| (divergence theorem in the
plane; q_k signed distance of the projected point to edge k, positive inside). Omega by the
Van Oosterom-Strackee triangle formula. Beyond far_factor panel diameters: point source/doublet.
"""
import numba as nb
import numpy as np

_INV_4PI = 1.0 / (4.0 * np.pi)


class PanelSet:
    """Flat quadrilateral panels from corners (m, 4, 3), ordered counter-clockwise about n."""

    def __init__(self, corners):
        corners = np.asarray(corners, dtype=np.float64)
        if corners.ndim != 3 or corners.shape[1:] != (4, 3):
            raise ValueError(f"PanelSet: corners must have shape (m, 4, 3), got {corners.shape}")
        self.corners = corners
        d1 = corners[:, 2] - corners[:, 0]
        d2 = corners[:, 3] - corners[:, 1]
        cr = np.cross(d1, d2)
        norm = np.linalg.norm(cr, axis=1)
        if np.any(norm <= 0.0):
            raise ValueError(f"PanelSet: {int(np.sum(norm <= 0))} degenerate panel(s) (zero area)")
        self.normal = cr / norm[:, None]
        self.area = 0.5 * norm
        self.centroid = corners.mean(axis=1)
        e1 = corners[:, 1] + corners[:, 2] - corners[:, 0] - corners[:, 3]
        e1 -= (e1 * self.normal).sum(axis=1)[:, None] * self.normal
        self.e1 = e1 / np.linalg.norm(e1, axis=1)[:, None]
        self.e2 = np.cross(self.normal, self.e1)
        rel = corners - self.centroid[:, None, :]
        self.local_xy = np.ascontiguousarray(np.stack([(rel * self.e1[:, None]).sum(2),
                                                       (rel * self.e2[:, None]).sum(2)], axis=2))
        self.diameter = np.maximum(np.linalg.norm(d1, axis=1), np.linalg.norm(d2, axis=1))

    @property
    def n(self):
        return int(self.area.size)

    def influence(self, points, self_index=None, far_factor=5.0, want_source=True):
        """Source B and doublet C matrices (n_points, n_panels).

        self_index (n_points,): panel whose centroid the point is (its C is the principal value 0),
        or -1.
        """
        points = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 3))
        if self_index is None:
            self_index = -np.ones(points.shape[0], dtype=np.int64)
        self_index = np.ascontiguousarray(self_index, dtype=np.int64)
        return _influence(points, self_index, self.centroid, self.normal, self.e1, self.e2,
                          self.local_xy, self.area, self.diameter, float(far_factor), want_source)


@nb.njit(cache=True)
def _tri_solid_angle(x1, y1, x2, y2, x3, y3, z):
    """Van Oosterom-Strackee solid angle of a z=0 triangle from (0, 0, z) (local coordinates)."""
    r1 = np.sqrt(x1 * x1 + y1 * y1 + z * z)
    r2 = np.sqrt(x2 * x2 + y2 * y2 + z * z)
    r3 = np.sqrt(x3 * x3 + y3 * y3 + z * z)
    # R_k = (x_k, y_k, -z): triple product R1 . (R2 x R3)
    trip = -z * ((x2 * y3 - x3 * y2) - (x1 * y3 - x3 * y1) + (x1 * y2 - x2 * y1))
    d12 = x1 * x2 + y1 * y2 + z * z
    d13 = x1 * x3 + y1 * y3 + z * z
    d23 = x2 * x3 + y2 * y3 + z * z
    den = r1 * r2 * r3 + d12 * r3 + d13 * r2 + d23 * r1
    return -2.0 * np.arctan2(trip, den)  # positive when the point is on the +z side


@nb.njit(cache=True)
def quad_influence(x, y, z, xy):
    """(source int dS/r, solid angle) of the z=0 polygon xy (4, 2) seen from local (x, y, z)."""
    xs0 = xy[0, 0] - x
    ys0 = xy[0, 1] - y
    xs1 = xy[1, 0] - x
    ys1 = xy[1, 1] - y
    xs2 = xy[2, 0] - x
    ys2 = xy[2, 1] - y
    xs3 = xy[3, 0] - x
    ys3 = xy[3, 1] - y
    omega = 0.0
    if z != 0.0:
        omega = (_tri_solid_angle(xs0, ys0, xs1, ys1, xs2, ys2, z)
                 + _tri_solid_angle(xs0, ys0, xs2, ys2, xs3, ys3, z))
    s = 0.0
    for k in range(4):
        k1 = (k + 1) % 4
        xa = xy[k, 0]
        ya = xy[k, 1]
        xb = xy[k1, 0]
        yb = xy[k1, 1]
        d = np.sqrt((xb - xa) ** 2 + (yb - ya) ** 2)
        if d < 1e-14:
            continue
        q = ((y - ya) * (xb - xa) - (x - xa) * (yb - ya)) / d  # > 0 inside (left of edge)
        ra = np.sqrt((x - xa) ** 2 + (y - ya) ** 2 + z * z)
        rb = np.sqrt((x - xb) ** 2 + (y - yb) ** 2 + z * z)
        num = ra + rb + d
        den = ra + rb - d
        if abs(q) > 1e-14 and den > 1e-15 * num:
            s += q * np.log(num / den)
    return s - abs(z) * abs(omega), omega


@nb.njit(parallel=True, cache=True)
def _influence(points, self_index, cen, nrm, e1, e2, xy, area, diam, far_factor, want_source):
    npt = points.shape[0]
    m = cen.shape[0]
    bmat = np.zeros((npt, m)) if want_source else np.zeros((1, 1))
    cmat = np.zeros((npt, m))
    for i in nb.prange(npt):
        for j in range(m):
            dx = points[i, 0] - cen[j, 0]
            dy = points[i, 1] - cen[j, 1]
            dz = points[i, 2] - cen[j, 2]
            z = dx * nrm[j, 0] + dy * nrm[j, 1] + dz * nrm[j, 2]
            r2 = dx * dx + dy * dy + dz * dz
            if r2 > (far_factor * diam[j]) ** 2:
                r = np.sqrt(r2)
                if want_source:
                    bmat[i, j] = -_INV_4PI * area[j] / r
                cmat[i, j] = _INV_4PI * area[j] * z / (r2 * r)
                continue
            x = dx * e1[j, 0] + dy * e1[j, 1] + dz * e1[j, 2]
            y = dx * e2[j, 0] + dy * e2[j, 1] + dz * e2[j, 2]
            if self_index[i] == j:
                z = 0.0
            src, omega = quad_influence(x, y, z, xy[j])
            if want_source:
                bmat[i, j] = -_INV_4PI * src
            cmat[i, j] = _INV_4PI * omega
    return bmat, cmat


def grid_quads(nodes):
    """Corners (n0*n1, 4, 3) of the quads of a structured node grid (n0+1, n1+1, 3).

    Quad (a, b): N[a,b], N[a+1,b], N[a+1,b+1], N[a,b+1]; the normal is (dN/da) x (dN/db).
    """
    nodes = np.asarray(nodes, dtype=np.float64)
    c = np.stack([nodes[:-1, :-1], nodes[1:, :-1], nodes[1:, 1:], nodes[:-1, 1:]], axis=2)
    return c.reshape(-1, 4, 3)
