"""Tree code (lattice_tree.py) against the direct segment sum."""
import numpy as np

from bvi_rotor_sim.bem.biot_savart import induced_velocity_textbook, lattice_segments
from bvi_rotor_sim.bem.lattice_tree import LatticeTree


def _wavy_lattice():
    j, s = np.meshgrid(np.arange(61), np.arange(10), indexing="ij")
    th = 0.05 * j
    m = np.stack([(1 + 0.1 * s) * np.cos(th), (1 + 0.1 * s) * np.sin(th), -0.01 * j + 0.02 * np.sin(s)], -1)
    g = 1 + 0.3 * np.random.default_rng(4).normal(size=(60, 9))
    return m, g


def _rms_rel(v, ref):
    return np.sqrt(((v - ref) ** 2).sum(1).mean() / (ref ** 2).sum(1).mean())


def test_all_direct_equals_textbook_sum():
    """far_ratio 0: every segment direct, equal to the float64 textbook sum to float32 round-off;
    always-direct extra segments are added exactly."""
    m, g = _wavy_lattice()
    tgt = m[::3, ::2].reshape(-1, 3) + 0.05
    a, b, gg = lattice_segments(m, g)
    extra = (np.array([[0.0, 0.0, 0.5]]), np.array([[0.0, 1.0, 0.5]]), np.array([2.0]))
    ref = induced_velocity_textbook(tgt, np.vstack([a, extra[0]]), np.vstack([b, extra[1]]),
                                    np.concatenate([gg, extra[2]]), 0.01)
    got = LatticeTree([(m, g)], 0.01, far_ratio=0.0, direct=extra).velocity(tgt)
    assert np.abs(got - ref).max() <= 1e-4 * np.abs(ref).max()


def test_multipole_error_falls_as_distance_cubed():
    """One flat cluster of parallelogram rings always taken as far field: the dipole + quadrupole + octupole
    expansion leaves an error falling as (size/d)^3 (dipole + quadrupole: (size/d)^2). The reference is the
    float64 textbook sum: the float32 direct sum cancels ~d/size-fold at these distances and its round-off
    (measured 2e-4 relative at d = 4 and 8 on an AVX-512 machine) would floor the truncation error. The fit
    takes d = 4-16 (size/d <= 1/8), where the expansion is asymptotic (local slopes measured -3.36, -3.20,
    -3.04 from d = 2 to 16)."""
    j, s = np.meshgrid(np.arange(5), np.arange(5), indexing="ij")
    m = np.stack([0.1 * j + 0.03 * s, 0.1 * s, 0.0 * j], -1)
    g = np.random.default_rng(1).normal(size=(4, 4))
    a, b, gg = lattice_segments(m, g)
    multipole = LatticeTree([(m, g)], 0.0, block=(4, 4), far_ratio=1e-6)
    d = np.array([0.3, -0.5, 0.81]) / np.linalg.norm([0.3, -0.5, 0.81])
    dist = np.array([4.0, 8.0, 16.0])
    err = []
    for r in dist:
        t = (m.reshape(-1, 3).mean(0) + r * d)[None]
        ref = induced_velocity_textbook(t, a, b, gg, 0.0)
        err.append(np.linalg.norm(multipole.velocity(t) - ref) / np.linalg.norm(ref))
    slope = np.polyfit(np.log(dist), np.log(err), 1)[0]
    assert -3.3 < slope < -2.7, (slope, err)
    assert 1e-5 < err[0] < 1e-3, err  # measured 2.3e-4 at d = 4


def test_tree_error_small_and_falling_with_ratio():
    """Wavy lattice, two-level and deeper trees: RMS error < 0.5 % at the default ratio and at least
    4x smaller at twice that ratio (the fourth-order truncation alone gives 1/16; the grouped walk is
    already stricter per target, and float32 round-off, ~5e-6, floors it)."""
    from bvi_rotor_sim.bem.settings import BemSettings
    m, g = _wavy_lattice()
    tgt = m[::3, ::2].reshape(-1, 3) + 0.05
    ref = LatticeTree([(m, g)], 0.01, far_ratio=0.0).velocity(tgt)
    ratio = BemSettings().far_field_ratio
    for block in ((3, 3), (2, 2)):
        e1 = _rms_rel(LatticeTree([(m, g)], 0.01, block=block, far_ratio=ratio).velocity(tgt), ref)
        e2 = _rms_rel(LatticeTree([(m, g)], 0.01, block=block, far_ratio=2 * ratio).velocity(tgt), ref)
        assert e1 < 0.005 and e2 < e1 / 4, (block, e1, e2)


def _reference_blocks(markers, gamma, block):
    """The vectorised numpy split of one lattice into blocks (padded with zero rings): per-block segments
    (as lattice_segments of the block's own rings), centroids, radii, dipole moments and quadrupole
    tensors on the (qj, qs) block grid, and the number of segments per block."""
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
    nb_ = qj * qs
    a = np.concatenate([sub[:, :, :, :-1].reshape(nb_, -1, 3), sub[:, :, :-1, :].reshape(nb_, -1, 3)], 1)
    b = np.concatenate([sub[:, :, :, 1:].reshape(nb_, -1, 3), sub[:, :, 1:, :].reshape(nb_, -1, 3)], 1)
    gg = np.concatenate([g1.reshape(nb_, -1), g2.reshape(nb_, -1)], 1)
    area = 0.5 * np.cross(sub[:, :, 1:, 1:] - sub[:, :, :-1, :-1], sub[:, :, 1:, :-1] - sub[:, :, :-1, 1:])
    ring_m = gs[..., None] * area  # (qj, qs, ba, bs, 3) ring dipoles
    mom = ring_m.sum((2, 3))
    flat = sub.reshape(qj, qs, -1, 3)
    cen = flat.mean(2)
    rad = np.sqrt(((flat - cen[:, :, None]) ** 2).sum(-1).max(2))
    ring_c = 0.25 * (sub[:, :, 1:, 1:] + sub[:, :, :-1, :-1] + sub[:, :, 1:, :-1] + sub[:, :, :-1, 1:])
    d = ring_c - cen[:, :, None, None]
    quad = np.einsum("abijk,abijl->abkl", d, ring_m)  # sum (y - c) (x) m
    side_a = 0.5 * (sub[:, :, 1:, 1:] + sub[:, :, 1:, :-1] - sub[:, :, :-1, 1:] - sub[:, :, :-1, :-1])
    side_b = 0.5 * (sub[:, :, 1:, 1:] + sub[:, :, :-1, 1:] - sub[:, :, 1:, :-1] - sub[:, :, :-1, :-1])
    second = (np.einsum("abiju,abijv->abijuv", d, d) + (np.einsum("abiju,abijv->abijuv", side_a, side_a)
                                                          + np.einsum("abiju,abijv->abijuv", side_b, side_b)) / 12.0)
    octu = np.einsum("abijuv,abijw->abuvw", second, ring_m)  # sum [(y - c)(y - c) + I_ring] (x) m
    age = np.broadcast_to(rows[ri][:, None, :, None].astype(float), sub.shape[:-1])  # marker row of each node
    seg_age = np.concatenate([age[:, :, :, :-1].reshape(nb_, -1), 0.5 * (age[:, :, :-1, :] + age[:, :, 1:, :])
                              .reshape(nb_, -1)], 1)  # spanwise rows at their row, trailed legs mid-ring
    return a.reshape(-1, 3), b.reshape(-1, 3), gg.ravel(), cen, rad, mom, quad, octu, a.shape[1], seg_age.ravel()


def test_block_split_equals_the_vectorised_reference():
    """The loop split of a lattice into blocks (segments, centres, radii, dipole, quadrupole and octupole
    moments, segment ages) equals an independent vectorised formulation of the same sums, on lattices whose
    sizes are and are not multiples of the block (padding rings)."""
    from bvi_rotor_sim.bem.lattice_tree import _lattice_blocks
    m, g = _wavy_lattice()
    rng = np.random.default_rng(7)
    for mk, gk in ((m, g), (m[:12, :6], g[:11, :5]), (rng.normal(size=(8, 5, 3)), rng.normal(size=(7, 4)))):
        for block in ((3, 3), (2, 2), (4, 3)):
            want = _reference_blocks(mk, gk, block)
            got = _lattice_blocks(mk, gk, block)
            for k, (x, y) in enumerate(zip(want, got)):
                x, y = np.asarray(x), np.asarray(y)
                assert x.shape == y.shape, (k, block, x.shape, y.shape)
                assert np.abs(x - y).max() <= 1e-12 * max(1.0, np.abs(x).max()), (k, block)
