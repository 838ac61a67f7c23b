"""Tree code for the Biot-Savart velocity of vortex-ring lattices (Barnes & Hut, Nature 324, 1986).

Leaves are blocks of block_ages x block_span rings with their own segments; parents merge 2 x 2
children on the lattice's block grid up to one root per lattice. A target takes a node's far field
(ring dipole M = sum Gamma A, the quadrupole Q = sum (y - c) (x) Gamma A and the octupole
O = sum [(y - c) (x) (y - c) + I_ring] (x) Gamma A of the closed vortex rings, I_ring = (a a + b b) / 12 the
second area moment of a parallelogram ring with sides a, b) when it is beyond far_ratio node radii,
else descends; leaves near the target are summed segment by segment (Rankine core), adjacent leaves
as one run. Targets are walked in groups of _GROUP consecutive along the Morton curve (one walk per
group, the far test on the group's bounding sphere), which shares the traversal among them.
"""
import numba as nb
import numpy as np

from .biot_savart import _INV_4PI, SegmentSet, _fill_all, segment_block_sum

_STACK = 512  # traversal stack per target group: roots + 3 x depth entries
_GROUP = 16  # targets per group (one tree walk), consecutive along the Morton curve
_NEAR = 2048  # near leaves collected per target group, merged into contiguous segment runs before summing


def _lattice_blocks(markers, gamma, block):
    """Split of one lattice into blocks of block = (ages, strips) rings (padded with zero rings): per-block
    segments (as lattice_segments of the block's own rings), centroids, radii, dipole moments, quadrupole and
    octupole tensors on the (qj, qs) block grid, the number of segments per block and each segment's age."""
    markers = np.ascontiguousarray(markers, dtype=np.float64)
    gamma = np.ascontiguousarray(gamma, dtype=np.float64)
    nj, ns = gamma.shape
    ba, bs = min(block[0], nj), min(block[1], ns)
    a, b, g, cen, rad, mom, quad, octu, age = _blocks(markers, gamma, ba, bs)
    return a.reshape(-1, 3), b.reshape(-1, 3), g.ravel(), cen, rad, mom, quad, octu, a.shape[1], age.ravel()


@nb.njit(cache=True)
def _blocks(markers, gamma, ba, bs):
    """_lattice_blocks' arrays, block by block. Block (p, q) has the marker rows p ba .. p ba + ba and columns
    q bs .. q bs + bs (clipped to the lattice: the padding rings have zero strength and zero area). Its segments:
    the spanwise rows i = 0..ba (strength gamma[i] - gamma[i - 1] of its own rings), then the trailed columns
    j = 0..bs (gamma[j - 1] - gamma[j]); each ring's dipole m = Gamma A, A = (d1 x d2) / 2 over its diagonals,
    at its corner mean y; Q = sum (y - c) (x) m, O = sum [(y - c) (x) (y - c) + I_ring] (x) m with
    I_ring = (s_a s_a + s_b s_b) / 12 over the ring's mid-side vectors."""
    nj, ns = gamma.shape
    qj, qs = -(-nj // ba), -(-ns // bs)
    per = (ba + 1) * bs + ba * (bs + 1)
    nb_ = qj * qs
    a = np.empty((nb_, per, 3))
    b = np.empty((nb_, per, 3))
    g = np.empty((nb_, per))
    age = np.empty((nb_, per))
    cen = np.zeros((qj, qs, 3))
    rad = np.zeros((qj, qs))
    mom = np.zeros((qj, qs, 3))
    quad = np.zeros((qj, qs, 3, 3))
    octu = np.zeros((qj, qs, 3, 3, 3))
    sub = np.empty((ba + 1, bs + 1, 3))
    gs = np.zeros((ba, bs))
    row = np.empty(ba + 1)
    for p in range(qj):
        for q in range(qs):
            k = p * qs + q
            for i in range(ba + 1):
                r = min(p * ba + i, nj)
                row[i] = r
                for j in range(bs + 1):
                    c = min(q * bs + j, ns)
                    for u in range(3):
                        sub[i, j, u] = markers[r, c, u]
            for i in range(ba):
                for j in range(bs):
                    r, c = p * ba + i, q * bs + j
                    gs[i, j] = gamma[r, c] if r < nj and c < ns else 0.0
            n = 0
            for i in range(ba + 1):  # spanwise rows
                for j in range(bs):
                    gv = 0.0
                    if i < ba:
                        gv += gs[i, j]
                    if i > 0:
                        gv -= gs[i - 1, j]
                    for u in range(3):
                        a[k, n, u] = sub[i, j, u]
                        b[k, n, u] = sub[i, j + 1, u]
                    g[k, n] = gv
                    age[k, n] = row[i]
                    n += 1
            for i in range(ba):  # trailed columns
                for j in range(bs + 1):
                    gv = 0.0
                    if j > 0:
                        gv += gs[i, j - 1]
                    if j < bs:
                        gv -= gs[i, j]
                    for u in range(3):
                        a[k, n, u] = sub[i, j, u]
                        b[k, n, u] = sub[i + 1, j, u]
                    g[k, n] = gv
                    age[k, n] = 0.5 * (row[i] + row[i + 1])
                    n += 1
            c0 = np.zeros(3)
            for i in range(ba + 1):
                for j in range(bs + 1):
                    for u in range(3):
                        c0[u] += sub[i, j, u]
            c0 /= (ba + 1) * (bs + 1)
            r2 = 0.0
            for i in range(ba + 1):
                for j in range(bs + 1):
                    e = 0.0
                    for u in range(3):
                        e += (sub[i, j, u] - c0[u]) ** 2
                    r2 = max(r2, e)
            cen[p, q] = c0
            rad[p, q] = np.sqrt(r2)
            d1 = np.empty(3)
            d2 = np.empty(3)
            m = np.empty(3)
            d = np.empty(3)
            sa = np.empty(3)
            sb = np.empty(3)
            for i in range(ba):
                for j in range(bs):
                    for u in range(3):
                        d1[u] = sub[i + 1, j + 1, u] - sub[i, j, u]
                        d2[u] = sub[i + 1, j, u] - sub[i, j + 1, u]
                        d[u] = 0.25 * (sub[i + 1, j + 1, u] + sub[i, j, u] + sub[i + 1, j, u] + sub[i, j + 1, u]) - c0[u]
                        sa[u] = 0.5 * (sub[i + 1, j + 1, u] + sub[i + 1, j, u] - sub[i, j + 1, u] - sub[i, j, u])
                        sb[u] = 0.5 * (sub[i + 1, j + 1, u] + sub[i, j + 1, u] - sub[i + 1, j, u] - sub[i, j, u])
                    gv = gs[i, j]
                    m[0] = gv * 0.5 * (d1[1] * d2[2] - d1[2] * d2[1])
                    m[1] = gv * 0.5 * (d1[2] * d2[0] - d1[0] * d2[2])
                    m[2] = gv * 0.5 * (d1[0] * d2[1] - d1[1] * d2[0])
                    for u in range(3):
                        mom[p, q, u] += m[u]
                        for v in range(3):
                            quad[p, q, u, v] += d[u] * m[v]
                            sec = d[u] * d[v] + (sa[u] * sa[v] + sb[u] * sb[v]) / 12.0
                            for w in range(3):
                                octu[p, q, u, v, w] += sec * m[w]
    return a, b, g, cen, rad, mom, quad, octu, age


@nb.njit(cache=True)
def _tree_levels(cen, rad, mom, quad, octu):
    """Leaves (qj, qs grid, flattened row-major) followed by every parent level (2 x 2 merges up to
    one root): centres, radii, dipole moments, quadrupole and octupole tensors (shifted to the parent
    centre, h = c_c - c_p: Q_p = sum Q_c + h (x) M_c, O_p = sum O_c + h (x) Q_c + (h (x) Q_c)^(12) +
    h (x) h (x) M_c), local child indices (-1: none). The root is the last node."""
    qj, qs = rad.shape
    total, a, b = qj * qs, qj, qs
    while a * b > 1:
        a, b = (a + 1) // 2, (b + 1) // 2
        total += a * b
    c_all = np.zeros((total, 3))
    r_all = np.zeros(total)
    m_all = np.zeros((total, 3))
    q_all = np.zeros((total, 3, 3))
    o_all = np.zeros((total, 3, 3, 3))
    child = np.full((total, 4), -1, dtype=np.int64)
    for j in range(qj):
        for s in range(qs):
            k = j * qs + s
            c_all[k] = cen[j, s]
            r_all[k] = rad[j, s]
            m_all[k] = mom[j, s]
            q_all[k] = quad[j, s]
            o_all[k] = octu[j, s]
    base, a, b = 0, qj, qs
    while a * b > 1:
        pa, pb = (a + 1) // 2, (b + 1) // 2
        top = base + a * b
        for pj in range(pa):
            for ps in range(pb):
                p = top + pj * pb + ps
                n = 0
                for dj in range(2):
                    for ds in range(2):
                        j, s = 2 * pj + dj, 2 * ps + ds
                        if j < a and s < b:
                            k = base + j * b + s
                            child[p, 2 * dj + ds] = k
                            c_all[p] += c_all[k]
                            m_all[p] += m_all[k]
                            n += 1
                c_all[p] /= n
                for c in range(4):
                    k = child[p, c]
                    if k >= 0:
                        d = c_all[k] - c_all[p]
                        r_all[p] = max(r_all[p], np.sqrt((d * d).sum()) + r_all[k])
                        for u in range(3):
                            for v in range(3):
                                q_all[p, u, v] += q_all[k, u, v] + d[u] * m_all[k, v]
                                for w in range(3):
                                    o_all[p, u, v, w] += (o_all[k, u, v, w] + d[u] * q_all[k, v, w]
                                                          + d[v] * q_all[k, u, w] + d[u] * d[v] * m_all[k, w])
        base, a, b = top, pa, pb
    return c_all, r_all, m_all, q_all, o_all, child


class LatticeTree:
    """Velocity of vortex lattices (and optional always-direct segments) by the tree code.

    lattices: list of (markers (J+1, S+1, 3), gamma (J, S)); direct: optional (a, b, g) segments
    summed directly for every target; far_ratio = 0: every segment directly (exact sum).
    """

    def __init__(self, lattices, core_m, block=(2, 2), far_ratio=3.0, direct=None, core_of_age=None, age0=0,
                 vatistas=False):
        """core_of_age: optional function of the wake age in steps (float array, age0 + marker row) giving
        the lattice segments' core radii (m); direct segments keep core_m. vatistas: the n = 2 core."""
        seg_parts, nodes, roots, cores = [], [], [], []
        n_nodes, n_seg = 0, 0
        for markers, gamma in lattices:
            a, b, g, cen, rad, mom, quad, octu, per, age = _lattice_blocks(np.asarray(markers, float),
                                                                           np.asarray(gamma, float), block)
            qj, qs = rad.shape
            seg_parts.append((a, b, g))
            cores.append(np.full(g.size, float(core_m)) if core_of_age is None else core_of_age(age0 + age))
            cen, rad_all, mom, quad, octu, child = _tree_levels(cen, rad, mom, quad, octu)
            k = rad_all.size
            start = np.zeros(k, np.int64)
            start[:qj * qs] = n_seg + per * np.arange(qj * qs)
            stop = start.copy()
            stop[:qj * qs] += per
            nodes.append((cen, rad_all, mom, quad.reshape(-1, 9), octu.reshape(-1, 27),
                          np.where(child >= 0, child + n_nodes, -1), start, stop))
            roots.append(n_nodes + k - 1)
            n_nodes += k
            n_seg += a.shape[0]
        if direct is not None and len(direct[2]):
            a = np.asarray(direct[0], float).reshape(-1, 3)
            seg_parts.append((a, np.asarray(direct[1], float).reshape(-1, 3), np.asarray(direct[2], float).ravel()))
            cores.append(np.full(a.shape[0], float(core_m)))
            nodes.append((a.mean(0)[None], np.array([np.inf]), np.zeros((1, 3)), np.zeros((1, 9)), np.zeros((1, 27)),
                          np.full((1, 4), -1), np.array([n_seg]), np.array([n_seg + a.shape[0]])))
            roots.append(n_nodes)
        if not seg_parts:
            raise ValueError("LatticeTree: no lattices and no direct segments")
        a, b, g = (np.concatenate(x) for x in zip(*seg_parts))
        cen, rad, mom, quad, octu, child, s0, s1 = (np.concatenate(x) for x in zip(*nodes))
        self.segments = SegmentSet.__new__(SegmentSet)
        # keeps zero-strength segments: offsets stay valid
        _fill_all(self.segments, a, b, g, np.concatenate(cores), vatistas)
        cen = cen - self.segments.origin
        f = np.float32
        self.cx, self.cy, self.cz = (np.ascontiguousarray(cen[:, k], dtype=f) for k in range(3))
        far_r = np.full(rad.shape, np.inf) if far_ratio <= 0 else far_ratio * rad
        self.far_r = np.ascontiguousarray(far_r, dtype=f)
        mom = mom * _INV_4PI
        self.mx, self.my, self.mz = (np.ascontiguousarray(mom[:, k], dtype=f) for k in range(3))
        self.quad = np.ascontiguousarray(quad * _INV_4PI, dtype=f)  # (n_nodes, 9) row-major Q[j, l]
        self.octu = np.ascontiguousarray(octu * _INV_4PI, dtype=f)  # (n_nodes, 27) row-major O[i, k, j]
        self.child = np.ascontiguousarray(child, dtype=np.int64)
        self.seg0, self.seg1 = np.ascontiguousarray(s0, np.int64), np.ascontiguousarray(s1, np.int64)
        self.roots = np.asarray(roots, dtype=np.int64)
        self.n_nodes = int(rad.size)

    def velocity(self, targets):
        """(n, 3) float64 velocity at targets (n, 3)."""
        t = np.asarray(targets, dtype=np.float64).reshape(-1, 3) - self.segments.origin
        out = np.zeros((t.shape[0], 3))
        if t.shape[0] == 0:
            return out
        lo, span = t.min(0), max(float(np.ptp(t, 0).max()), 1e-12)
        order = _morton_order(((t - lo) * (1023.0 / span)).astype(np.int64))
        ts = t[order]
        tx, ty, tz = (np.ascontiguousarray(ts[:, k], dtype=np.float32) for k in range(3))
        gstart = np.append(np.arange(0, t.shape[0], _GROUP), t.shape[0]).astype(np.int64)
        res = np.empty_like(out)  # every row written by the kernel, in Morton order
        s = self.segments
        _tree_kernel(tx, ty, tz, gstart, self.roots, self.cx, self.cy, self.cz, self.far_r, self.mx, self.my,
                     self.mz, self.quad, self.octu, self.child, self.seg0, self.seg1, s.ax, s.ay, s.az, s.r0x,
                     s.r0y, s.r0z, s.g4pi, s.core2l2, res)
        out[order] = res
        return out


@nb.njit(cache=True, fastmath=True, inline="always")
def _dipole_quadrupole(dx, dy, dz, d2, mx, my, mz, q):
    """Far field of ring dipoles m_k at c + delta_k (all over 4 pi), r = x - c, Q = sum delta (x) m:
    u = (3 (M.r) r / r^2 - M) / r^3 - [3 (tr Q r + Q r + Q^T r) / r^5 - 15 (r.Q r) r / r^7]."""
    inv2 = np.float32(1.0) / d2
    inv3 = inv2 * np.sqrt(inv2)
    inv5 = inv3 * inv2
    mr = (mx * dx + my * dy + mz * dz) * inv2
    qrx = q[0] * dx + q[1] * dy + q[2] * dz  # Q r
    qry = q[3] * dx + q[4] * dy + q[5] * dz
    qrz = q[6] * dx + q[7] * dy + q[8] * dz
    qtx = q[0] * dx + q[3] * dy + q[6] * dz  # Q^T r
    qty = q[1] * dx + q[4] * dy + q[7] * dz
    qtz = q[2] * dx + q[5] * dy + q[8] * dz
    tr = q[0] + q[4] + q[8]
    rqr = (dx * qrx + dy * qry + dz * qrz) * inv2
    three = np.float32(3.0)
    a = three * (tr - np.float32(5.0) * rqr) * inv5
    ux = (three * mr * dx - mx) * inv3 - (a * dx + three * (qrx + qtx) * inv5)
    uy = (three * mr * dy - my) * inv3 - (a * dy + three * (qry + qty) * inv5)
    uz = (three * mr * dz - mz) * inv3 - (a * dz + three * (qrz + qtz) * inv5)
    return ux, uy, uz


@nb.njit(cache=True, fastmath=True, inline="always")
def _octupole(dx, dy, dz, d2, o):
    """Octupole term of the Taylor-expanded dipole kernel (Jackson, Classical Electrodynamics, Sec. 4.1):
    u_l = 1/2 O_ikj d_l d_i d_k d_j (1/r) (O symmetric in i, k; over 4 pi):
    1/2 [105 s r / r^9 - 15 (2 v1 + v3 + r (t.r + 2 q.r)) / r^7 + 3 (2 q + t) / r^5], s = O[r, r, r],
    v1_l = O_lkj r_k r_j, v3_l = O_ikl r_i r_k, t_j = O_iij, q_i = O_ikk."""
    # P[i, j] = O_ikj r_k, O[i, k, j] at 9 i + 3 k + j
    p00 = o[0] * dx + o[3] * dy + o[6] * dz
    p01 = o[1] * dx + o[4] * dy + o[7] * dz
    p02 = o[2] * dx + o[5] * dy + o[8] * dz
    p10 = o[9] * dx + o[12] * dy + o[15] * dz
    p11 = o[10] * dx + o[13] * dy + o[16] * dz
    p12 = o[11] * dx + o[14] * dy + o[17] * dz
    p20 = o[18] * dx + o[21] * dy + o[24] * dz
    p21 = o[19] * dx + o[22] * dy + o[25] * dz
    p22 = o[20] * dx + o[23] * dy + o[26] * dz
    v1x = p00 * dx + p01 * dy + p02 * dz
    v1y = p10 * dx + p11 * dy + p12 * dz
    v1z = p20 * dx + p21 * dy + p22 * dz
    v3x = p00 * dx + p10 * dy + p20 * dz
    v3y = p01 * dx + p11 * dy + p21 * dz
    v3z = p02 * dx + p12 * dy + p22 * dz
    s = v3x * dx + v3y * dy + v3z * dz
    tx = o[0] + o[12] + o[24]  # t_j = O_iij: (i, i, j) -> 9 i + 3 i + j = 12 i + j
    ty = o[1] + o[13] + o[25]
    tz = o[2] + o[14] + o[26]
    qx = o[0] + o[4] + o[8]  # q_i = O_ikk: 9 i + 4 k
    qy = o[9] + o[13] + o[17]
    qz = o[18] + o[22] + o[26]
    inv2 = np.float32(1.0) / d2
    inv5 = inv2 * inv2 * np.sqrt(inv2)
    inv7 = inv5 * inv2
    c = (np.float32(105.0) * s * inv2 - np.float32(15.0) * (tx * dx + ty * dy + tz * dz + np.float32(2.0) * (qx * dx + qy * dy + qz * dz))) * inv7
    half = np.float32(0.5)
    f15 = np.float32(15.0) * inv7
    f3 = np.float32(3.0) * inv5
    ux = half * (c * dx - f15 * (np.float32(2.0) * v1x + v3x) + f3 * (np.float32(2.0) * qx + tx))
    uy = half * (c * dy - f15 * (np.float32(2.0) * v1y + v3y) + f3 * (np.float32(2.0) * qy + ty))
    uz = half * (c * dz - f15 * (np.float32(2.0) * v1z + v3z) + f3 * (np.float32(2.0) * qz + tz))
    return ux, uy, uz


@nb.njit(cache=True)
def _morton_order(q):
    """Order of integer grid points q (n, 3), 0..1023, along the Z-order (Morton) curve."""
    code = np.zeros(q.shape[0], dtype=np.int64)
    for i in range(q.shape[0]):
        c = 0
        for b in range(10):
            for k in range(3):
                c |= ((q[i, k] >> b) & 1) << (3 * b + k)
        code[i] = c
    return np.argsort(code)


@nb.njit(parallel=True, cache=True, fastmath=True)
def _tree_kernel(tx, ty, tz, gstart, roots, cx, cy, cz, far_r, mx, my, mz, quad, octu, child, seg0, seg1,
                 ax, ay, az, r0x, r0y, r0z, g4pi, core2l2, out):
    """Dual traversal: one walk per group of nearby targets (centre g, radius rho); a node is far for
    the whole group when |g - c| - rho > far_ratio r_node (so for each target), its expansion is then
    evaluated at every target of the group; the group's near leaves are summed for each target."""
    for grp in nb.prange(gstart.size - 1):
        i0 = gstart[grp]
        m = gstart[grp + 1] - i0
        stack = np.empty(_STACK, dtype=np.int64)
        near0 = np.empty(_NEAR, dtype=np.int64)
        near1 = np.empty(_NEAR, dtype=np.int64)
        acc = np.zeros((m, 3))  # near field, float64 sums of float32 segment runs
        # The group's targets as float32 SoA padded to _GROUP (the last repeated), and their far field summed in
        # float32: loops of constant trip count over them vectorise whole (measured 1.2-1.6x the kernel on a
        # default wake instant; the far field, 37 of its 77 ms, was scalar over a variable group size)
        px = np.empty(_GROUP, dtype=np.float32)
        py = np.empty(_GROUP, dtype=np.float32)
        pz = np.empty(_GROUP, dtype=np.float32)
        for t in range(_GROUP):
            k = i0 + min(t, m - 1)
            px[t] = tx[k]
            py[t] = ty[k]
            pz[t] = tz[k]
        fx = np.zeros(_GROUP, dtype=np.float32)
        fy = np.zeros(_GROUP, dtype=np.float32)
        fz = np.zeros(_GROUP, dtype=np.float32)
        gx = np.float32(0.0)
        gy = np.float32(0.0)
        gz = np.float32(0.0)
        for t in range(m):
            gx += tx[i0 + t]
            gy += ty[i0 + t]
            gz += tz[i0 + t]
        gx /= m
        gy /= m
        gz /= m
        rho2 = np.float32(0.0)
        for t in range(m):
            ex = tx[i0 + t] - gx
            ey = ty[i0 + t] - gy
            ez = tz[i0 + t] - gz
            rho2 = max(rho2, ex * ex + ey * ey + ez * ez)
        rho = np.sqrt(rho2)
        top = 0
        n_near = 0
        for r in range(roots.size):
            stack[top] = roots[r]
            top += 1
        while top > 0:
            top -= 1
            node = stack[top]
            dx = gx - cx[node]
            dy = gy - cy[node]
            dz = gz - cz[node]
            if np.sqrt(dx * dx + dy * dy + dz * dz) - rho > far_r[node]:
                cxn = cx[node]
                cyn = cy[node]
                czn = cz[node]
                mxn = mx[node]
                myn = my[node]
                mzn = mz[node]
                qn = quad[node]
                on = octu[node]
                for t in range(_GROUP):
                    ex = px[t] - cxn
                    ey = py[t] - cyn
                    ez = pz[t] - czn
                    e2 = ex * ex + ey * ey + ez * ez
                    ux, uy, uz = _dipole_quadrupole(ex, ey, ez, e2, mxn, myn, mzn, qn)
                    ox, oy, oz = _octupole(ex, ey, ez, e2, on)
                    fx[t] += ux + ox
                    fy[t] += uy + oy
                    fz[t] += uz + oz
            elif child[node, 0] < 0 and child[node, 1] < 0 and child[node, 2] < 0 and child[node, 3] < 0:
                if n_near < _NEAR:
                    near0[n_near] = seg0[node]
                    near1[n_near] = seg1[node]
                    n_near += 1
                else:
                    for t in range(m):
                        bx, by, bz = segment_block_sum(tx[i0 + t], ty[i0 + t], tz[i0 + t], seg0[node], seg1[node],
                                                       ax, ay, az, r0x, r0y, r0z, g4pi, core2l2)
                        acc[t, 0] += bx
                        acc[t, 1] += by
                        acc[t, 2] += bz
            else:
                for c in range(4):
                    if child[node, c] >= 0:
                        stack[top] = child[node, c]
                        top += 1
        if n_near > 0:  # adjacent leaves hold adjacent segments: long runs vectorise, 24-segment leaves do not
            order = np.argsort(near0[:n_near])
            k0 = near0[order[0]]
            k1 = near1[order[0]]
            for q in range(1, n_near + 1):
                if q < n_near and near0[order[q]] == k1:
                    k1 = near1[order[q]]
                    continue
                for t in range(m):
                    bx, by, bz = segment_block_sum(tx[i0 + t], ty[i0 + t], tz[i0 + t], k0, k1,
                                                   ax, ay, az, r0x, r0y, r0z, g4pi, core2l2)
                    acc[t, 0] += bx
                    acc[t, 1] += by
                    acc[t, 2] += bz
                if q < n_near:
                    k0 = near0[order[q]]
                    k1 = near1[order[q]]
        for t in range(m):
            out[i0 + t, 0] = acc[t, 0] + fx[t]
            out[i0 + t, 1] = acc[t, 1] + fy[t]
            out[i0 + t, 2] = acc[t, 2] + fz[t]
