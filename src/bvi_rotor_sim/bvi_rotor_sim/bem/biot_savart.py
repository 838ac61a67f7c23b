"""Biot-Savart law for straight vortex segments with a Rankine finite core (paper Sec. 2.2).

Segment velocity (Katz & Plotkin, Low-Speed Aerodynamics, Eq. 10.115):
    v = Gamma/(4 pi) (r1 x r2)/|r1 x r2|^2 * r0 . (r1/|r1| - r2/|r2|)
Rankine core: |r1 x r2|^2 = h^2 |r0|^2 is replaced by max(h, a)^2 |r0|^2, so the velocity is
solid-body (proportional to h) inside the core radius a, continuous at h = a, zero on the segment.
"""
import numba as nb
import numpy as np

_INV_4PI = 1.0 / (4.0 * np.pi)
_TINY = 1e-20


@nb.njit(cache=True, fastmath=False)
def segment_velocity(px, py, pz, ax, ay, az, bx, by, bz, gamma, core_m):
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
    den = max(c2, core_m * core_m * l2)
    if n1 * n2 < _TINY or den < _TINY:
        return 0.0, 0.0, 0.0
    k = gamma * _INV_4PI * ((r0x * r1x + r0y * r1y + r0z * r1z) / n1
                            - (r0x * r2x + r0y * r2y + r0z * r2z) / n2) / den
    return k * cx, k * cy, k * cz


@nb.njit(parallel=True, cache=True)
def induced_velocity_textbook(targets, seg_a, seg_b, gamma, core_m):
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
                                          seg_b[k, 0], seg_b[k, 1], seg_b[k, 2], gamma[k], core_m)
            ux += vx
            uy += vy
            uz += vz
        out[i, 0] = ux
        out[i, 1] = uy
        out[i, 2] = uz
    return out


class SegmentSet:
    """Segments in float32 structure-of-arrays form for the fast kernel."""

    def __init__(self, seg_a, seg_b, gamma, core_m):
        seg_a = np.asarray(seg_a, dtype=np.float64).reshape(-1, 3)
        seg_b = np.asarray(seg_b, dtype=np.float64).reshape(-1, 3)
        gamma = np.asarray(gamma, dtype=np.float64).ravel()
        if not (seg_a.shape == seg_b.shape and gamma.size == seg_a.shape[0]):
            raise ValueError(f"SegmentSet: shapes a {seg_a.shape}, b {seg_b.shape}, gamma {gamma.shape}")
        if not core_m >= 0.0:
            raise ValueError(f"SegmentSet: core_m = {core_m}, must be >= 0")
        keep = gamma != 0.0
        a, b, g = seg_a[keep], seg_b[keep], gamma[keep]
        # Shift to a local origin so float32 positions keep their resolution.
        self.origin = a.mean(axis=0) if a.shape[0] else np.zeros(3)
        a = a - self.origin
        b = b - self.origin
        f = np.float32
        self.ax, self.ay, self.az = (np.ascontiguousarray(a[:, k], dtype=f) for k in range(3))
        r0 = b - a
        self.r0x, self.r0y, self.r0z = (np.ascontiguousarray(r0[:, k], dtype=f) for k in range(3))
        self.g4pi = np.ascontiguousarray(g * _INV_4PI, dtype=f)
        self.core2l2 = np.ascontiguousarray(core_m * core_m * (r0 * r0).sum(axis=1), dtype=f)
        self.n = int(g.size)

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


@nb.njit(parallel=True, cache=True, fastmath=True)
def _fast_kernel(tx, ty, tz, ax, ay, az, r0x, r0y, r0z, g4pi, core2l2, out):
    """float32 terms, float32 sums over blocks of _BLOCK segments, float64 sum of blocks."""
    n = tx.size
    m = ax.size
    eps = np.float32(1e-30)
    for i in nb.prange(n):
        px = tx[i]
        py = ty[i]
        pz = tz[i]
        sx = 0.0
        sy = 0.0
        sz = 0.0
        for k0 in range(0, m, _BLOCK):
            k1 = min(k0 + _BLOCK, m)
            bx_ = np.float32(0.0)
            by_ = np.float32(0.0)
            bz_ = np.float32(0.0)
            for k in range(k0, k1):
                r1x = px - ax[k]
                r1y = py - ay[k]
                r1z = pz - az[k]
                r2x = r1x - r0x[k]
                r2y = r1y - r0y[k]
                r2z = r1z - r0z[k]
                cx = r1y * r2z - r1z * r2y
                cy = r1z * r2x - r1x * r2z
                cz = r1x * r2y - r1y * r2x
                c2 = cx * cx + cy * cy + cz * cz
                q1 = r1x * r1x + r1y * r1y + r1z * r1z + eps
                q2 = r2x * r2x + r2y * r2y + r2z * r2z + eps
                den = max(c2, core2l2[k]) + eps
                d1 = r0x[k] * r1x + r0y[k] * r1y + r0z[k] * r1z
                d2 = r0x[k] * r2x + r0y[k] * r2y + r0z[k] * r2z
                kk = g4pi[k] * (d1 / np.sqrt(q1) - d2 / np.sqrt(q2)) / den
                bx_ += kk * cx
                by_ += kk * cy
                bz_ += kk * cz
            sx += bx_
            sy += by_
            sz += bz_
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


class BlockedLattices:
    """Vortex lattices split in blocks: direct segments near a target, the block's doublet
    (vortex-ring dipole, m = sum Gamma A) beyond far_ratio block radii (two-level tree code).

    lattices: list of (markers (J+1, S+1, 3), gamma (J, S)); direct: optional (a, b, g) segments
    always evaluated directly. far_ratio = 0 disables the far field (all direct).
    """

    def __init__(self, lattices, core_m, block=(6, 3), far_ratio=3.0, direct=None):
        parts = [_lattice_blocks(np.asarray(m, float), np.asarray(g, float), block) for m, g in lattices]
        if direct is not None and len(direct[2]):
            a = np.asarray(direct[0], float).reshape(-1, 3)
            parts.append((a, np.asarray(direct[1], float).reshape(-1, 3), np.asarray(direct[2], float).ravel(),
                          a.mean(0)[None], np.array([np.inf]), np.zeros((1, 3)), np.array([a.shape[0]])))
        a, b, g, cen, rad, mom, count = (np.concatenate(x) for x in zip(*parts))
        self.segments = SegmentSet.__new__(SegmentSet)
        _fill_all(self.segments, a, b, g, core_m)  # keeps zero-strength segments: offsets stay valid
        f = np.float32
        cen = cen - self.segments.origin
        self.cx, self.cy, self.cz = (np.ascontiguousarray(cen[:, k], dtype=f) for k in range(3))
        far2 = np.full(rad.shape, np.inf) if far_ratio <= 0 else (far_ratio * rad) ** 2
        self.far2 = np.ascontiguousarray(far2, dtype=f)
        mom = mom * _INV_4PI
        self.mx, self.my, self.mz = (np.ascontiguousarray(mom[:, k], dtype=f) for k in range(3))
        self.start = np.concatenate([[0], np.cumsum(count)]).astype(np.int64)

    def velocity(self, targets):
        t = np.asarray(targets, dtype=np.float64).reshape(-1, 3) - self.segments.origin
        tx, ty, tz = (np.ascontiguousarray(t[:, k], dtype=np.float32) for k in range(3))
        out = np.zeros((t.shape[0], 3))
        s = self.segments
        _blocked_kernel(tx, ty, tz, self.cx, self.cy, self.cz, self.far2, self.mx, self.my, self.mz,
                        self.start, s.ax, s.ay, s.az, s.r0x, s.r0y, s.r0z, s.g4pi, s.core2l2, out)
        return out


def _lattice_blocks(markers, gamma, block):
    """Vectorised split of one lattice into blocks (padded with zero rings): per-block segments
    (as lattice_segments of the block's own rings), centroids, radii, dipole moments, counts."""
    nj, ns = gamma.shape
    ba, bs = min(block[0], nj), min(block[1], ns)
    pj, ps = -(-nj // ba) * ba, -(-ns // bs) * bs
    rows = np.minimum(np.arange(pj + 1), nj)
    cols = np.minimum(np.arange(ps + 1), ns)
    m = markers[rows][:, cols]
    g = np.zeros((pj, ps))
    g[:nj, :ns] = gamma
    qj, qs = pj // ba, ps // bs
    ri = (np.arange(qj)[:, None] * ba + np.arange(ba + 1)[None, :])  # (qj, ba+1)
    ci = (np.arange(qs)[:, None] * bs + np.arange(bs + 1)[None, :])  # (qs, bs+1)
    sub = m[ri[:, None, :, None], ci[None, :, None, :]]  # (qj, qs, ba+1, bs+1, 3)
    gs = g.reshape(qj, ba, qs, bs).transpose(0, 2, 1, 3)  # (qj, qs, ba, bs)
    gp = np.zeros((qj, qs, ba + 2, bs))
    gp[:, :, 1:-1] = gs
    g1 = gp[:, :, 1:] - gp[:, :, :-1]  # spanwise rows
    gq = np.zeros((qj, qs, ba, bs + 2))
    gq[:, :, :, 1:-1] = gs
    g2 = gq[:, :, :, :-1] - gq[:, :, :, 1:]  # trailing columns
    nb = qj * qs
    a = np.concatenate([sub[:, :, :, :-1].reshape(nb, -1, 3), sub[:, :, :-1, :].reshape(nb, -1, 3)], 1)
    b = np.concatenate([sub[:, :, :, 1:].reshape(nb, -1, 3), sub[:, :, 1:, :].reshape(nb, -1, 3)], 1)
    gg = np.concatenate([g1.reshape(nb, -1), g2.reshape(nb, -1)], 1)
    area = 0.5 * np.cross(sub[:, :, 1:, 1:] - sub[:, :, :-1, :-1], sub[:, :, 1:, :-1] - sub[:, :, :-1, 1:])
    mom = (gs[..., None] * area).sum((2, 3)).reshape(nb, 3)
    flat = sub.reshape(nb, -1, 3)
    cen = flat.mean(1)
    rad = np.sqrt(((flat - cen[:, None]) ** 2).sum(-1).max(1))
    count = np.full(nb, a.shape[1])
    return a.reshape(-1, 3), b.reshape(-1, 3), gg.ravel(), cen, rad, mom, count


def _fill_all(obj, a, b, g, core_m):
    """SegmentSet fields without dropping zero-strength segments (block offsets stay valid)."""
    obj.origin = a.mean(axis=0)
    a = a - obj.origin
    b = b - obj.origin
    f = np.float32
    obj.ax, obj.ay, obj.az = (np.ascontiguousarray(a[:, k], dtype=f) for k in range(3))
    r0 = b - a
    obj.r0x, obj.r0y, obj.r0z = (np.ascontiguousarray(r0[:, k], dtype=f) for k in range(3))
    obj.g4pi = np.ascontiguousarray(g * _INV_4PI, dtype=f)
    obj.core2l2 = np.ascontiguousarray(core_m * core_m * (r0 * r0).sum(axis=1), dtype=f)
    obj.n = int(g.size)


@nb.njit(parallel=True, cache=True, fastmath=True)
def _blocked_kernel(tx, ty, tz, cx, cy, cz, far2, mx, my, mz, start, ax, ay, az, r0x, r0y, r0z,
                    g4pi, core2l2, out):
    n = tx.size
    nblk = cx.size
    eps = np.float32(1e-30)
    three = np.float32(3.0)
    for i in nb.prange(n):
        px = tx[i]
        py = ty[i]
        pz = tz[i]
        sx = 0.0
        sy = 0.0
        sz = 0.0
        for blk in range(nblk):
            dx = px - cx[blk]
            dy = py - cy[blk]
            dz = pz - cz[blk]
            d2 = dx * dx + dy * dy + dz * dz
            if d2 > far2[blk]:
                # point doublet: u = (3 (m.r) r / r^2 - m) / r^3 (m already over 4 pi)
                inv = np.float32(1.0) / np.sqrt(d2)
                inv3 = inv * inv * inv
                mr = (mx[blk] * dx + my[blk] * dy + mz[blk] * dz) * inv * inv
                sx += (three * mr * dx - mx[blk]) * inv3
                sy += (three * mr * dy - my[blk]) * inv3
                sz += (three * mr * dz - mz[blk]) * inv3
                continue
            bx_ = np.float32(0.0)
            by_ = np.float32(0.0)
            bz_ = np.float32(0.0)
            for k in range(start[blk], start[blk + 1]):
                r1x = px - ax[k]
                r1y = py - ay[k]
                r1z = pz - az[k]
                r2x = r1x - r0x[k]
                r2y = r1y - r0y[k]
                r2z = r1z - r0z[k]
                c_x = r1y * r2z - r1z * r2y
                c_y = r1z * r2x - r1x * r2z
                c_z = r1x * r2y - r1y * r2x
                c2 = c_x * c_x + c_y * c_y + c_z * c_z
                q1 = r1x * r1x + r1y * r1y + r1z * r1z + eps
                q2 = r2x * r2x + r2y * r2y + r2z * r2z + eps
                den = max(c2, core2l2[k]) + eps
                d1 = r0x[k] * r1x + r0y[k] * r1y + r0z[k] * r1z
                d2k = r0x[k] * r2x + r0y[k] * r2y + r0z[k] * r2z
                kk = g4pi[k] * (d1 / np.sqrt(q1) - d2k / np.sqrt(q2)) / den
                bx_ += kk * c_x
                by_ += kk * c_y
                bz_ += kk * c_z
            sx += bx_
            sy += by_
            sz += bz_
        out[i, 0] = sx
        out[i, 1] = sy
        out[i, 2] = sz
