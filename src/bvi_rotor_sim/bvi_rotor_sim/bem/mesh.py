"""Blade surface mesh: NACA 4/5-digit sections, cosine chordwise, tip-refined spanwise panels.

Node grid (2 Nc + 1, Ns + 1, 3): chordwise index runs trailing edge (lower) -> leading edge ->
trailing edge (upper); spanwise index root -> tip. Panel normals (dN/dchord x dN/dspan) point out
of the blade when chord_dir x span_dir = normal_dir (true for the rotor and for the test wings).
"""
import numpy as np


def naca_thickness(x, t):
    """NACA 4-digit half thickness (closed trailing edge, last coefficient -0.1036)."""
    return 5.0 * t * (0.2969 * np.sqrt(x) - 0.1260 * x - 0.3516 * x ** 2 + 0.2843 * x ** 3
                      - 0.1036 * x ** 4)


def naca230_camber(x):
    """NACA 230 mean line (p = 0.15: m = 0.2025, k1 = 15.957; Abbott & von Doenhoff)."""
    m, k1 = 0.2025, 15.957
    yc = np.where(x < m, k1 / 6.0 * (x ** 3 - 3 * m * x ** 2 + m ** 2 * (3 - m) * x),
                  k1 * m ** 3 / 6.0 * (1 - x))
    dyc = np.where(x < m, k1 / 6.0 * (3 * x ** 2 - 6 * m * x + m ** 2 * (3 - m)), -k1 * m ** 3 / 6.0)
    return yc, dyc


def section_coordinates(airfoil, n_per_side):
    """(2 n + 1, 2) section nodes (x from the leading edge, z up) in chord units, TE lower first."""
    if n_per_side < 2:
        raise ValueError(f"section_coordinates: n_per_side = {n_per_side}, must be >= 2")
    name = str(airfoil).upper().replace("NACA", "").strip()
    beta = np.linspace(0.0, np.pi, n_per_side + 1)
    x = 0.5 * (1.0 - np.cos(beta))  # cosine spacing, LE (0) -> TE (1)
    if len(name) == 4 and name.isdigit() and name[:2] == "00":
        t = int(name[2:]) / 100.0
        yc, dyc = np.zeros_like(x), np.zeros_like(x)
    elif len(name) == 5 and name.isdigit() and name[:3] == "230":
        t = int(name[3:]) / 100.0
        yc, dyc = naca230_camber(x)
    else:
        raise ValueError(f"section_coordinates: airfoil {airfoil!r} not supported (NACA 00xx or 230xx)")
    yt = naca_thickness(x, t)
    th = np.arctan(dyc)
    xu, zu = x - yt * np.sin(th), yc + yt * np.cos(th)
    xl, zl = x + yt * np.sin(th), yc - yt * np.cos(th)
    lower = np.stack([xl, zl], axis=1)[::-1]  # TE -> LE
    upper = np.stack([xu, zu], axis=1)[1:]  # LE (excluded, shared) -> TE
    xz = np.concatenate([lower, upper])
    xz[0] = xz[-1] = 0.5 * (xz[0] + xz[-1])  # sharp closed trailing edge
    return xz


def spanwise_stations(r_root_m, r_tip_m, n_span):
    """n_span + 1 radii, half-cosine spacing refined toward the tip."""
    if not (0.0 <= r_root_m < r_tip_m):
        raise ValueError(f"spanwise_stations: need 0 <= r_root ({r_root_m}) < r_tip ({r_tip_m})")
    return r_root_m + (r_tip_m - r_root_m) * np.sin(0.5 * np.pi * np.linspace(0.0, 1.0, n_span + 1))


def blade_nodes(quarter_chord_m, chord_dir, normal_dir, chord_m, xz):
    """Node grid (n_c + 1, n_s + 1, 3) from section frames (..., n_s + 1, 3) and section xz."""
    qc = np.asarray(quarter_chord_m, dtype=np.float64)
    cd = np.broadcast_to(np.asarray(chord_dir, dtype=np.float64), qc.shape)
    nd = np.broadcast_to(np.asarray(normal_dir, dtype=np.float64), qc.shape)
    chord = np.broadcast_to(np.asarray(chord_m, dtype=np.float64), qc.shape[:-1])[..., None]
    x = xz[:, 0][:, None, None]
    z = xz[:, 1][:, None, None]
    return qc[..., None, :, :] + chord[..., None, :, :] * ((x - 0.25) * cd[..., None, :, :]
                                                           + z * nd[..., None, :, :])


def cap_quads(nodes, at_tip):
    """Flat end-cap panels (n, 4, 3) closing the section at the root or tip column.

    Lower node c pairs with upper node (2 Nc - c); the cap normal points away from the blade.
    """
    col = nodes[:, -1] if at_tip else nodes[:, 0]
    nc = (col.shape[0] - 1) // 2
    quads = []
    for c in range(nc):
        lo0, lo1 = col[c], col[c + 1]
        up0, up1 = col[2 * nc - c], col[2 * nc - c - 1]
        q = [lo0, lo1, up1, up0] if at_tip else [lo0, up0, up1, lo1]
        quads.append(q)
    return np.array(quads)


def section_frames(r_nodes_m, r_m, position_m, chord_dir, normal_dir):
    """Interpolate section quarter-chord positions and unit frames (..., N_r, 3) to r_nodes_m.

    Linear in r, linear extrapolation outside r_m; frames re-orthonormalised.
    """
    r_m = np.asarray(r_m, dtype=np.float64)
    if r_m.ndim != 1 or r_m.size < 2 or np.any(np.diff(r_m) <= 0):
        raise ValueError("section_frames: r_m must be increasing with at least 2 stations")
    idx = np.clip(np.searchsorted(r_m, r_nodes_m) - 1, 0, r_m.size - 2)
    w = ((r_nodes_m - r_m[idx]) / (r_m[idx + 1] - r_m[idx]))[:, None]

    def lerp(a):
        a = np.asarray(a, dtype=np.float64)
        return a[..., idx, :] * (1 - w) + a[..., idx + 1, :] * w

    pos, cd, nd = lerp(position_m), lerp(chord_dir), lerp(normal_dir)
    cd = cd / np.linalg.norm(cd, axis=-1, keepdims=True)
    nd = nd - (nd * cd).sum(-1, keepdims=True) * cd
    nd = nd / np.linalg.norm(nd, axis=-1, keepdims=True)
    return pos, cd, nd
