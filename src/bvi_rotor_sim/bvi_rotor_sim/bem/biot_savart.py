"""Biot-Savart law for straight vortex segments with a Rankine finite core (paper Sec. 2.2).

Segment velocity (Katz & Plotkin, Low-Speed Aerodynamics, Eq. 10.115):
    v = Gamma/(4 pi) (r1 x r2)/|r1 x r2|^2 * r0 . (r1/|r1| - r2/|r2|)
Rankine core: |r1 x r2|^2 = h^2 |r0|^2 is replaced by max(h, a)^2 |r0|^2, so the velocity is
solid-body (proportional to h) inside the core radius a, continuous at h = a, zero on the segment.
Vatistas n = 2 core (Vatistas, Kozel & Mih, Exp. Fluids 11, 1991; Bagai & Leishman, J. AHS 38(3), 1993):
|r1 x r2|^2 is replaced by sqrt(h^4 + a^4) |r0|^2, a smooth profile h / sqrt(h^4 + a^4), peak at h = a.
In the float32 structure of arrays a negative core2l2 = -a^2 |r0|^2 marks a Vatistas segment.
"""
import numba as nb
import numpy as np

_INV_4PI = 1.0 / (4.0 * np.pi)
_TINY = 1e-20


@nb.njit(cache=True, fastmath=False)
def segment_velocity(px, py, pz, ax, ay, az, bx, by, bz, gamma, core_m, vatistas=False):
    """Velocity (3-tuple) at point p of segment a->b of circulation gamma; textbook float64."""
    r1x, r1y, r1z = px - ax, py - ay, pz - az
    r2x, r2y, r2z = px - bx, py - by, pz - bz
    r0x, r0y, r0z = bx - ax, by - ay, bz - az
    cx = r1y * r2z - r1z * r2y
    cy = r1z * r2x - r1x * r2z
    cz = r1x * r2y - r1y * r2x
    c2 = cx * cx + cy * cy + cz * cz
    n1 = np.sqrt(r1x * r1x + r1y * r1y + r1z * r1z)
    n2 = np.sqrt(r2x * r2x + r2y * r2y + r2z * r2z)
    l2 = r0x * r0x + r0y * r0y + r0z * r0z
    ck = core_m * core_m * l2
    den = np.sqrt(c2 * c2 + ck * ck) if vatistas else max(c2, ck)
    if n1 * n2 < _TINY or den < _TINY:
        return 0.0, 0.0, 0.0
    k = gamma * _INV_4PI * ((r0x * r1x + r0y * r1y + r0z * r1z) / n1
                            - (r0x * r2x + r0y * r2y + r0z * r2z) / n2) / den
    return k * cx, k * cy, k * cz


@nb.njit(parallel=True, cache=True)
def induced_velocity_textbook(targets, seg_a, seg_b, gamma, core_m, vatistas=False):
    """(n, 3) velocity at targets (n, 3) from segments seg_a, seg_b (m, 3), gamma (m,); float64."""
    n = targets.shape[0]
    out = np.zeros((n, 3))
    for i in nb.prange(n):
        ux = 0.0
        uy = 0.0
        uz = 0.0
        for k in range(seg_a.shape[0]):
            vx, vy, vz = segment_velocity(targets[i, 0], targets[i, 1], targets[i, 2],
                                          seg_a[k, 0], seg_a[k, 1], seg_a[k, 2],
                                          seg_b[k, 0], seg_b[k, 1], seg_b[k, 2], gamma[k], core_m, vatistas)
            ux += vx
            uy += vy
            uz += vz
        out[i, 0] = ux
        out[i, 1] = uy
        out[i, 2] = uz
    return out


class SegmentSet:
    """Segments in float32 structure-of-arrays form for the fast kernel."""

    def __init__(self, seg_a, seg_b, gamma, core_m, vatistas=False):
        seg_a = np.asarray(seg_a, dtype=np.float64).reshape(-1, 3)
        seg_b = np.asarray(seg_b, dtype=np.float64).reshape(-1, 3)
        gamma = np.asarray(gamma, dtype=np.float64).ravel()
        if not (seg_a.shape == seg_b.shape and gamma.size == seg_a.shape[0]):
            raise ValueError(f"SegmentSet: shapes a {seg_a.shape}, b {seg_b.shape}, gamma {gamma.shape}")
        if not core_m >= 0.0:
            raise ValueError(f"SegmentSet: core_m = {core_m}, must be >= 0")
        keep = gamma != 0.0
        _fill_all(self, seg_a[keep], seg_b[keep], gamma[keep], core_m, vatistas)

    def velocity(self, targets):
        """(n, 3) float64 velocity at targets (n, 3), fast mixed-precision kernel."""
        t = np.asarray(targets, dtype=np.float64).reshape(-1, 3) - self.origin
        tx, ty, tz = (np.ascontiguousarray(t[:, k], dtype=np.float32) for k in range(3))
        out = np.zeros((t.shape[0], 3))
        if self.n:
            _fast_kernel(tx, ty, tz, self.ax, self.ay, self.az, self.r0x, self.r0y, self.r0z,
                         self.g4pi, self.core2l2, out)
        return out


_BLOCK = 512


@nb.njit(cache=True, fastmath=True, inline="always")
def segment_block_sum(px, py, pz, k0, k1, ax, ay, az, r0x, r0y, r0z, g4pi, core2l2):
    """Velocity at p of segments k0..k1-1 (float32 SoA): float32 terms and sums over runs of
    _BLOCK segments, float64 sum of the runs (Katz & Plotkin Eq. 10.115, Rankine core)."""
    eps = np.float32(1e-30)
    sx = 0.0
    sy = 0.0
    sz = 0.0
    for b0 in range(k0, k1, _BLOCK):
        b1 = min(b0 + _BLOCK, k1)
        # views from 0: indices provably >= 0, so numba adds no wraparound checks and LLVM vectorises
        # (indexing ax[k] from an arbitrary k0 ran 2-4x slower, measured)
        xa, ya, za = ax[b0:b1], ay[b0:b1], az[b0:b1]
        xr, yr, zr = r0x[b0:b1], r0y[b0:b1], r0z[b0:b1]
        gk, ck = g4pi[b0:b1], core2l2[b0:b1]
        bx = np.float32(0.0)
        by = np.float32(0.0)
        bz = np.float32(0.0)
        for k in range(b1 - b0):
            r1x = px - xa[k]
            r1y = py - ya[k]
            r1z = pz - za[k]
            r2x = r1x - xr[k]
            r2y = r1y - yr[k]
            r2z = r1z - zr[k]
            cx = r1y * r2z - r1z * r2y
            cy = r1z * r2x - r1x * r2z
            cz = r1x * r2y - r1y * r2x
            c2 = cx * cx + cy * cy + cz * cz
            q1 = r1x * r1x + r1y * r1y + r1z * r1z + eps
            q2 = r2x * r2x + r2y * r2y + r2z * r2z + eps
            cv = ck[k]
            den = (max(c2, cv) if cv >= 0 else np.sqrt(c2 * c2 + cv * cv)) + eps  # Rankine / Vatistas n = 2
            d1 = xr[k] * r1x + yr[k] * r1y + zr[k] * r1z
            d2 = xr[k] * r2x + yr[k] * r2y + zr[k] * r2z
            kk = gk[k] * (d1 / np.sqrt(q1) - d2 / np.sqrt(q2)) / den
            bx += kk * cx
            by += kk * cy
            bz += kk * cz
        sx += bx
        sy += by
        sz += bz
    return sx, sy, sz


@nb.njit(parallel=True, cache=True, fastmath=True)
def _fast_kernel(tx, ty, tz, ax, ay, az, r0x, r0y, r0z, g4pi, core2l2, out):
    """Every segment on every target (segment_block_sum)."""
    for i in nb.prange(tx.size):
        sx, sy, sz = segment_block_sum(tx[i], ty[i], tz[i], 0, ax.size, ax, ay, az, r0x, r0y, r0z, g4pi, core2l2)
        out[i, 0] = sx
        out[i, 1] = sy
        out[i, 2] = sz


def lattice_segments(markers, gamma):
    """Segments of a structured vortex-ring lattice with shared edges merged.

    markers (J+1, S+1, 3), gamma (J, S): ring (j, s) runs M[j,s] -> M[j,s+1] -> M[j+1,s+1]
    -> M[j+1,s] -> M[j,s] with circulation gamma[j, s]. Returns seg_a, seg_b (m, 3), g (m,).
    """
    markers = np.asarray(markers, dtype=np.float64)
    gamma = np.asarray(gamma, dtype=np.float64)
    nj, ns = gamma.shape
    if markers.shape != (nj + 1, ns + 1, 3):
        raise ValueError(f"lattice_segments: markers {markers.shape} vs gamma {gamma.shape}")
    gp = np.zeros((nj + 2, ns))
    gp[1:-1] = gamma
    # Rows j = 0..J: M[j,s] -> M[j,s+1], strength gamma[j,s] - gamma[j-1,s].
    a1 = markers[:, :-1].reshape(-1, 3)
    b1 = markers[:, 1:].reshape(-1, 3)
    g1 = (gp[1:] - gp[:-1]).ravel()
    gq = np.zeros((nj, ns + 2))
    gq[:, 1:-1] = gamma
    # Columns s = 0..S: M[j,s] -> M[j+1,s], strength gamma[j,s-1] - gamma[j,s].
    a2 = markers[:-1, :].reshape(-1, 3)
    b2 = markers[1:, :].reshape(-1, 3)
    g2 = (gq[:, :-1] - gq[:, 1:]).ravel()
    return np.concatenate([a1, a2]), np.concatenate([b1, b2]), np.concatenate([g1, g2])


def _fill_all(obj, a, b, g, core_m, vatistas=False):
    """SegmentSet fields (float32 structure of arrays about a local origin, so float32 positions
    keep their resolution); zero-strength segments are kept (block offsets stay valid). core_m: a
    radius, or one per segment; vatistas: the n = 2 profile (stored as a negative core2l2)."""
    a = np.ascontiguousarray(a, dtype=np.float64).reshape(-1, 3)
    b = np.ascontiguousarray(b, dtype=np.float64).reshape(-1, 3)
    g = np.ascontiguousarray(g, dtype=np.float64).ravel()
    obj.origin = a.mean(axis=0) if a.shape[0] else np.zeros(3)
    core = np.ascontiguousarray(np.broadcast_to(np.asarray(core_m, dtype=np.float64), g.shape))
    out = np.empty((8, g.size), dtype=np.float32)
    _soa(a, b, g, core, obj.origin, -1.0 if vatistas else 1.0, out)
    obj.ax, obj.ay, obj.az, obj.r0x, obj.r0y, obj.r0z, obj.g4pi, obj.core2l2 = out
    obj.n = int(g.size)


@nb.njit(cache=True)
def _soa(a, b, g, core, origin, sign, out):
    """_fill_all's rows in one pass: a - origin, b - a, Gamma / (4 pi), sign core^2 |b - a|^2, as float32."""
    for k in range(g.size):
        l2 = 0.0
        for u in range(3):
            d = b[k, u] - a[k, u]
            out[u, k] = a[k, u] - origin[u]
            out[3 + u, k] = d
            l2 += d * d
        out[6, k] = g[k] * _INV_4PI
        out[7, k] = sign * core[k] * core[k] * l2
