"""Synthetic HART II-like rotor surface data (geometry, kinematics, pressure) for tests and benchmarks.

Not a flow solution: a paneled NACA 00xx blade with precone, 1/rev flap and pitch, and a
prescribed pressure (thin-airfoil lift shape scaled to a thrust, plus optional BVI-like impulses).
"""
import numpy as np

from .source import AcousticSource

HART2 = dict(radius_m=2.0, chord_m=0.121, root_cutout_m=0.44, omega_rad_s=109.12, n_blades=4,
             speed_of_sound_m_s=341.7, density_kg_m3=1.2055, thrust_n=3300.0)
# 32.9 m/s along the wind axis, disc tilted back by 5.4 deg: the air rises through the disc.
HART2_FREESTREAM_M_S = 32.9 * np.array([np.cos(np.radians(5.4)), 0.0, np.sin(np.radians(5.4))])


def blade_panels(n_chordwise, n_spanwise, radius_m, chord_m, root_cutout_m, thickness_ratio):
    """Blade-frame vertex grid (n_chordwise+1, n_spanwise+1, 3): span x, chord y (aft of the quarter
    chord), z up; chordwise lower TE -> LE -> upper TE, spanwise root -> tip. Panel index
    i_chord * n_spanwise + i_span, the layout of bvi_rotor_sim.bem (mesh.py, panels.grid_quads)."""
    n_half = n_chordwise // 2
    if n_chordwise != 2 * n_half or n_half < 2:
        raise ValueError(f"n_chordwise={n_chordwise}: must be even and >= 4 (upper + lower)")
    beta = np.linspace(0.0, np.pi, n_half + 1)
    xi = 0.5 * (1.0 - np.cos(beta))  # cosine spacing LE (0) -> TE (1)
    half = 5.0 * thickness_ratio * (0.2969 * np.sqrt(xi) - 0.1260 * xi - 0.3516 * xi ** 2
                                    + 0.2843 * xi ** 3 - 0.1036 * xi ** 4)  # NACA 4-digit, closed TE
    xs = np.concatenate([xi[::-1], xi[1:]])  # lower TE -> LE -> upper TE
    zs = np.concatenate([-half[::-1], half[1:]])
    r = np.linspace(root_cutout_m, radius_m, n_spanwise + 1)
    verts = np.empty((n_chordwise + 1, n_spanwise + 1, 3))
    verts[..., 0] = r[None, :]
    verts[..., 1] = (xs[:, None] - 0.25) * chord_m  # y: chordwise from the quarter chord, aft positive
    verts[..., 2] = zs[:, None] * chord_m
    return verts


def _quad_panels(verts):
    """Centroid, area-weighted normal of quads from a vertex grid (..., n_c+1, n_s+1, 3)."""
    a = verts[..., :-1, :-1, :]
    b = verts[..., 1:, :-1, :]
    c = verts[..., 1:, 1:, :]
    d = verts[..., :-1, 1:, :]
    centroid = 0.25 * (a + b + c + d)
    normal = 0.5 * np.cross(c - a, b - d)
    return centroid, normal


def synthetic_source(n_azimuth=180, n_chordwise=30, n_spanwise=18, lift=True, bvi=True, hover=False,
                     thickness_ratio=0.12, omega_rad_s=HART2["omega_rad_s"], freestream_m_s=None,
                     n_blades=HART2["n_blades"], rigid=False):
    """AcousticSource of a HART II-like rotor (hub axes, psi = 0 aft, counter-clockwise)."""
    R, chord, root = HART2["radius_m"], HART2["chord_m"], HART2["root_cutout_m"]
    rho0, c0 = HART2["density_kg_m3"], HART2["speed_of_sound_m_s"]
    u = np.zeros(3) if hover else (HART2_FREESTREAM_M_S if freestream_m_s is None else np.asarray(freestream_m_s))
    psi = 2 * np.pi * np.arange(n_azimuth) / n_azimuth
    verts = blade_panels(n_chordwise, n_spanwise, R, chord, root, thickness_ratio)
    r_v = verts[..., 0]
    # pitch (LE up) and flap: collective, linear twist -8 deg/R, 1/rev cyclic; precone 2.5 deg
    if rigid:
        theta = np.zeros((n_azimuth,) + r_v.shape)
        beta = np.zeros(n_azimuth)
    else:
        theta = (np.radians(8.0) + np.radians(-8.0) * (r_v[None] / R - 0.75)
                 + np.radians(1.5) * np.cos(psi)[:, None, None] - np.radians(2.0) * np.sin(psi)[:, None, None])
        beta = np.radians(2.5) + np.radians(0.8) * np.cos(psi) - np.radians(0.4) * np.sin(psi)
    yc, zc = verts[..., 1][None], verts[..., 2][None]
    # blade frame: chord aft along -e_t; pitch rotates LE up about the span axis
    ychord = yc * np.cos(theta) + zc * np.sin(theta)
    zup = -yc * np.sin(theta) + zc * np.cos(theta)
    cb, sb = np.cos(beta)[:, None, None], np.sin(beta)[:, None, None]
    span_h = r_v[None] * cb - zup * sb  # flap rotation about the tangential axis
    z = r_v[None] * sb + zup * cb
    cp, sp = np.cos(psi)[:, None, None], np.sin(psi)[:, None, None]
    # e_r = (cos psi, sin psi, 0), e_t = (-sin psi, cos psi, 0) (direction of motion), chord along -e_t
    xyz = np.stack([span_h * cp + ychord * sp, span_h * sp - ychord * cp, z], axis=-1)
    centroid, nvec = _quad_panels(xyz)
    area = np.linalg.norm(nvec, axis=-1)
    normal = nvec / area[..., None]
    # outward normals: the lower surface comes first, so check sign against the section "up"
    n_p = n_chordwise * n_spanwise
    centroid = centroid.reshape(n_azimuth, n_p, 3)
    normal = normal.reshape(n_azimuth, n_p, 3)
    area_p = area.reshape(n_azimuth, n_p).mean(axis=0)
    upper = np.repeat(np.arange(n_chordwise) >= n_chordwise // 2, n_spanwise)
    if np.mean(normal[0, upper, 2]) < 0:
        normal = -normal
    pressure = np.zeros((n_azimuth, n_p))
    if lift:
        rc = np.linalg.norm(centroid[0, :, :2], axis=1)
        i_chord = np.repeat(np.arange(n_chordwise), n_spanwise)
        n_half = n_chordwise // 2
        k = np.where(upper, i_chord - n_half, n_half - 1 - i_chord)  # 0 at LE .. n_half-1 at TE
        xi = 0.5 * (1 - np.cos(np.pi * (k + 0.5) / n_half))
        shape = np.sqrt((1 - xi) / xi)  # thin-airfoil flat-plate loading shape
        vt = omega_rad_s * rc[None, :] + np.linalg.norm(u) * np.sin(psi)[:, None]
        span_shape = (rc / R) ** 2 * np.sqrt(np.clip(1 - (rc / R) ** 8, 0, None))
        dp = 0.5 * rho0 * vt ** 2 * span_shape[None, :] * shape[None, :]
        if bvi:  # BVI-like impulses on the advancing (psi ~ 60 deg) and retreating (~ 300 deg) sides
            for psi_c, r_c, amp in ((np.radians(60.0), 0.8 * R, 0.25), (np.radians(300.0), 0.75 * R, 0.3)):
                dpsi = np.angle(np.exp(1j * (psi - psi_c)))
                pulse = amp * np.exp(-0.5 * (dpsi / np.radians(2.0)) ** 2)[:, None] * \
                    np.exp(-0.5 * ((rc - r_c) / (0.15 * R)) ** 2)[None, :]
                dp = dp * (1 + pulse)
        thrust_per_blade = HART2["thrust_n"] / n_blades  # each surface carries half the jump
        dp *= thrust_per_blade / (0.5 * np.sum(dp.mean(axis=0) * area_p * np.abs(normal[0, :, 2])))
        pressure = np.where(upper[None, :], -0.5 * dp, 0.5 * dp)
    return AcousticSource.from_arrays(psi, n_chordwise, n_spanwise, centroid, normal, area_p, pressure,
                                      n_blades, omega_rad_s, u, c0, rho0)
