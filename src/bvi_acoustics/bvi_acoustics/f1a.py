"""Farassat Formulation 1A (paper Eq. 4-5; Brentner & Farassat, AIAA J 36(8) 1998), source-time dominant."""
import warnings
from dataclasses import dataclass

import numba
import numpy as np
from numba import njit, prange

from .compact import compact_kinematics
from .retarded_time import retarded_delay, retarded_delay_np
from .source import SourceError, SourceKinematics

BVISPL_LAST_HARMONIC = 40
SAMPLES_PER_PERIOD = 4  # samples per period a harmonic needs on both grids to count as resolved
OBSERVER_BLOCK = 8  # observers radiated per pass over a point's samples (17 x J doubles stay in L2)


@dataclass
class PressureSignals:
    """Acoustic pressure over one revolution at each observer (observers fixed to the hub)."""

    t_s: np.ndarray  # (N_s,) reception time; t = 0 when blade 1 is at azimuth_rad[0]
    thickness_pa: np.ndarray  # (N_m, N_s)
    loading_pa: np.ndarray  # (N_m, N_s)
    sample_rate_hz: float
    max_resolved_harmonic: int = 0  # highest BPF harmonic resolved by source and observer sampling
    source_bandwidth_harmonic: float = 0.0  # N_psi / (2 N_b): BPF content present in the input data
    n_tau: int = 0  # source-time samples per revolution used

    @property
    def total_pa(self) -> np.ndarray:
        return self.thickness_pa + self.loading_pa


@njit(cache=True, fastmath=True, error_model="numpy", inline="always")
def _emit(d, p, j, tau, ox, oy, oz, vx, vy, vz, c0):
    """F1A integrands x 4 pi of one source sample (Eq. 4-5, all terms incl. n-dot, M-dot);
    returns (reception time, thickness, loading). d: SourceKinematics.data. Eq. 5's first
    numerator is printed "p n.r + p n-dot.r"; implemented as Farassat's dL/dtau . r =
    (p-dot n + p n-dot) . r (a typo in the paper; Brentner & Farassat, AIAA J 36(8), 1998)."""
    dx = ox - d[p, 0, j]
    dy = oy - d[p, 1, j]
    dz = oz - d[p, 2, j]
    s = retarded_delay(dx, dy, dz, vx, vy, vz, c0)
    r = c0 * s
    ir = 1.0 / r
    rx = (dx - vx * s) * ir
    ry = (dy - vy * s) * ir
    rz = (dz - vz * s) * ir
    mx, my, mz = d[p, 3, j], d[p, 4, j], d[p, 5, j]
    mr = mx * rx + my * ry + mz * rz
    m2 = mx * mx + my * my + mz * mz
    mdr = d[p, 6, j] * rx + d[p, 7, j] * ry + d[p, 8, j] * rz
    inv = 1.0 / (1.0 - mr)
    kin = r * mdr + c0 * (mr - m2)  # r Mdot_r + c (M_r - M^2)
    ic = 1.0 / c0
    thick = (d[p, 10, j] + d[p, 9, j] * kin * inv * ir) * ir * inv * inv
    lx, ly, lz = d[p, 11, j], d[p, 12, j], d[p, 13, j]
    lr = lx * rx + ly * ry + lz * rz
    lm = lx * mx + ly * my + lz * mz
    ldr = d[p, 14, j] * rx + d[p, 15, j] * ry + d[p, 16, j] * rz
    loading = (ldr * ic + (lr - lm) * ir + lr * kin * inv * ir * ic) * ir * inv * inv
    return tau + s, thick, loading


@njit(cache=True, fastmath=True, error_model="numpy")
def _emit_row(d, p, tau0, dtau, ox, oy, oz, w, vx, vy, vz, c0, te, fte, fle):
    """_emit for all samples j of point p into te/fte/fle[j + 1]; a loop of its own so that
    LLVM vectorises it (AVX2: 4 samples per instruction; inlined into the kernel it did not)."""
    for j in range(d.shape[2]):
        tau = tau0 + j * dtau
        t, f_t, f_l = _emit(d, p, j, tau, ox + w[0] * tau, oy + w[1] * tau, oz + w[2] * tau, vx, vy, vz, c0)
        te[j + 1] = t
        fte[j + 1] = f_t
        fle[j + 1] = f_l


@njit(cache=True, fastmath=True, error_model="numpy", inline="always")
def _extend(te, fte, fle, n_j, periodic, period):
    """Node arrays are offset by one (te[j + 1] = t_j); fill the guard nodes 0, n_j + 1, n_j + 2:
    periodic images, or linear extrapolation (never used for deposits) when not periodic."""
    if periodic:
        te[0], fte[0], fle[0] = te[n_j] - period, fte[n_j], fle[n_j]
        for g in (1, 2):
            te[n_j + g], fte[n_j + g], fle[n_j + g] = te[g] + period, fte[g], fle[g]
    else:
        te[0] = 2.0 * te[1] - te[2]
        te[n_j + 1] = 2.0 * te[n_j] - te[n_j - 1]
        te[n_j + 2] = 2.0 * te[n_j + 1] - te[n_j]
        fte[0] = fle[0] = fte[n_j + 1] = fle[n_j + 1] = fte[n_j + 2] = fle[n_j + 2] = 0.0


@njit(parallel=True, cache=True, fastmath=True, error_model="numpy")
def _radiate_kernel(d, tau0, dtau, periodic, period, obs0, w, vmed, c0, t_obs0, dt_obs, n_s, n_chunks):
    """Sum over source points of F1A contributions, each interpolated (cubic Lagrange in reception
    time) onto the uniform observer grid t_obs0 + i dt_obs; periodic: wrap source and observer time."""
    n_p, n_j = d.shape[0], d.shape[2]
    n_m = obs0.shape[0]
    out_t = np.zeros((n_m, n_chunks, n_s))
    out_l = np.zeros((n_m, n_chunks, n_s))
    per_chunk = (n_p + n_chunks - 1) // n_chunks
    n_blocks = (n_m + OBSERVER_BLOCK - 1) // OBSERVER_BLOCK
    vx, vy, vz = vmed[0], vmed[1], vmed[2]
    inv_dt = 1.0 / dt_obs
    for item in prange(n_blocks * n_chunks):
        blk = item // n_chunks
        ch = item % n_chunks
        te = np.empty(n_j + 3)  # reception times of nodes, offset by one (guard node 0)
        fte = np.empty(n_j + 3)
        fle = np.empty(n_j + 3)
        inv1 = np.empty(n_j + 2)  # 1 / (te[i+1] - te[i]), 1 / (te[i+2] - te[i]), 1 / (te[i+3] - te[i])
        inv2 = np.empty(n_j + 1)
        inv3 = np.empty(n_j)
        kk = np.empty(n_j + 3, dtype=np.int64)  # first observer sample at or after each node
        for p in range(ch * per_chunk, min(n_p, (ch + 1) * per_chunk)):
            for m in range(blk * OBSERVER_BLOCK, min(n_m, (blk + 1) * OBSERVER_BLOCK)):
                acc_t = out_t[m, ch]
                acc_l = out_l[m, ch]
                _emit_row(d, p, tau0, dtau, obs0[m, 0], obs0[m, 1], obs0[m, 2], w, vx, vy, vz, c0, te, fte, fle)
                _extend(te, fte, fle, n_j, periodic, period)
                for i in range(n_j + 2):
                    inv1[i] = 1.0 / (te[i + 1] - te[i])
                for i in range(n_j + 1):
                    inv2[i] = 1.0 / (te[i + 2] - te[i])
                for i in range(n_j):
                    inv3[i] = 1.0 / (te[i + 3] - te[i])
                for i in range(n_j + 3):
                    kk[i] = int(np.ceil((te[i] - t_obs0) * inv_dt))
                if periodic:
                    kk[n_j + 1] = kk[1] + n_s  # the period closes exactly: each sample deposited once
                    j_lo, j_hi = 0, n_j
                else:
                    j_lo, j_hi = 1, n_j - 2
                for j in range(j_lo, j_hi):
                    # interval between nodes b = te[j+1] and c = te[j+2]; stencil a, b, c, d = te[j..j+3]
                    k0, k1 = kk[j + 1], kk[j + 2]
                    if not periodic:
                        k0 = max(k0, 0)
                        k1 = min(k1, n_s)
                    if k1 <= k0:
                        continue
                    ta, tb, tc, td = te[j], te[j + 1], te[j + 2], te[j + 3]
                    # cubic Lagrange denominators from the shared reciprocals (no division here)
                    ia = -inv1[j] * inv2[j] * inv3[j]
                    ib = inv1[j] * inv1[j + 1] * inv2[j + 1]
                    ic = -inv2[j] * inv1[j + 1] * inv1[j + 2]
                    id_ = inv3[j] * inv2[j + 1] * inv1[j + 2]
                    ga, gb, gc, gd = fte[j] * ia, fte[j + 1] * ib, fte[j + 2] * ic, fte[j + 3] * id_
                    ha, hb, hc, hd = fle[j] * ia, fle[j + 1] * ib, fle[j + 2] * ic, fle[j + 3] * id_
                    i = k0 % n_s
                    if i < 0:
                        i += n_s
                    for k in range(k0, k1):
                        tt = t_obs0 + k * dt_obs
                        ea, eb, ec, ed = tt - ta, tt - tb, tt - tc, tt - td
                        wa = eb * ec * ed
                        wb = ea * ec * ed
                        wc = ea * eb * ed
                        wd = ea * eb * ec
                        acc_t[i] += wa * ga + wb * gb + wc * gc + wd * gd
                        acc_l[i] += wa * ha + wb * hb + wc * hc + wd * hd
                        i += 1
                        if i == n_s:
                            i = 0
    res_t = np.zeros((n_m, n_s))
    res_l = np.zeros((n_m, n_s))
    for m in prange(n_m):
        for ch in range(n_chunks):
            for i in range(n_s):
                res_t[m, i] += out_t[m, ch, i]
                res_l[m, i] += out_l[m, ch, i]
    scale = 1.0 / (4.0 * np.pi)
    return res_t * scale, res_l * scale


def radiate(kin: SourceKinematics, observers_m, medium_velocity_m_s, speed_of_sound_m_s, t_obs_s,
            periodic=True, period_s=None, observer_velocity_m_s=(0.0, 0.0, 0.0)):
    """F1A thickness and loading of the source samples at observers x(t) = x0 + W t (hub axes).

    medium_velocity_m_s: the air relative to the hub (U); observer_velocity_m_s: W (observer at rest
    in the air: W = U). periodic: kin spans one period of period_s and t_obs_s one period too;
    else the emission samples must cover the retarded times of all t_obs_s (checked).
    Returns (thickness_pa, loading_pa), each (N_m, N_s).
    """
    obs = np.ascontiguousarray(np.atleast_2d(np.asarray(observers_m, dtype=float)))
    if obs.ndim != 2 or obs.shape[1] != 3 or not np.all(np.isfinite(obs)):
        raise SourceError(f"observers_m: expected finite (N_m, 3) positions, got shape {obs.shape}")
    t_obs = np.asarray(t_obs_s, dtype=float)
    n_s = t_obs.size
    dt = (t_obs[-1] - t_obs[0]) / (n_s - 1) if n_s > 1 else 1.0
    if n_s < 4 or not np.allclose(np.diff(t_obs), dt, rtol=1e-9, atol=0.0):
        raise SourceError("t_obs_s: need >= 4 uniformly spaced reception times")
    w = np.asarray(observer_velocity_m_s, dtype=float)
    vmed = np.asarray(medium_velocity_m_s, dtype=float) - w  # medium relative to the observer
    c0 = float(speed_of_sound_m_s)
    if np.linalg.norm(vmed) >= c0:
        raise SourceError("medium velocity relative to the observer must be subsonic")
    if _max_mach_sq(kin.data) >= 1.0:
        raise SourceError("source Mach number >= 1: F1A here is for subsonic sources only")
    if periodic:
        if period_s is None or not np.isclose(n_s * dt, period_s, rtol=1e-9):
            raise SourceError("periodic: t_obs_s must be N_s uniform samples of one period_s")
    else:
        _check_coverage(kin, obs, w, vmed, c0, t_obs)
    n_blocks = -(-obs.shape[0] // OBSERVER_BLOCK)
    n_chunks = max(1, min(kin.data.shape[0], -(-2 * numba.get_num_threads() // n_blocks)))
    thick, load = _radiate_kernel(kin.data, float(kin.tau0_s), float(kin.dtau_s), bool(periodic),
                                  float(period_s or 0.0), obs, w, vmed, c0, float(t_obs[0]),
                                  float(dt), int(n_s), int(n_chunks))
    bad = ~(np.isfinite(thick).all(axis=1) & np.isfinite(load).all(axis=1))
    if np.any(bad):
        raise SourceError(f"observers_m rows {np.nonzero(bad)[0].tolist()}: non-finite pressure (observer on "
                          f"the source surface?)")
    return thick, load


def default_upsample(n_azimuth, n_blades):
    """Smallest factor (>= 2) giving SAMPLES_PER_PERIOD samples per period at BPF harmonic 45
    (BVISPL's 40 plus margin): 4 at 180 steps x 4 blades, 10 at 72 steps."""
    n_target = SAMPLES_PER_PERIOD * n_blades * (BVISPL_LAST_HARMONIC + 5)
    return max(2, -(-n_target // n_azimuth))


def _check_coverage(kin, obs, w, vmed, c0, t_obs):
    """Non-periodic mode: the usable emission samples (1 .. J-3) must cover every reception time."""
    reach = []
    for j in (1, kin.n_samples - 2):
        tau = kin.tau0_s + j * kin.dtau_s
        d = obs[:, None, :] + w * tau - kin.data[None, :, 0:3, j]
        reach.append(tau + retarded_delay_np(d, vmed, c0))
    if np.max(reach[0]) > t_obs[0] or np.min(reach[1]) < t_obs[-1]:
        raise SourceError(f"non-periodic radiate: emission samples reach the observers over "
                          f"[{np.max(reach[0]):.6g}, {np.min(reach[1]):.6g}] s, not the requested "
                          f"[{t_obs[0]:.6g}, {t_obs[-1]:.6g}] s; extend the emission window")


@njit(cache=True, error_model="numpy")
def _max_mach_sq(d):
    """max |M|^2 over the source samples of SourceKinematics.data (one pass, no temporaries)."""
    out = 0.0
    for p in range(d.shape[0]):
        for j in range(d.shape[2]):
            out = max(out, d[p, 3, j] * d[p, 3, j] + d[p, 4, j] * d[p, 4, j] + d[p, 5, j] * d[p, 5, j])
    return out


@njit(cache=True, error_model="numpy")
def _bounds(pos):
    """(lo (3,), hi (3,), largest |(x, y)|) of points (..., 3) flattened to (N, 3)."""
    lo, hi = pos[0].copy(), pos[0].copy()
    r2 = 0.0
    for i in range(pos.shape[0]):
        for c in range(3):
            lo[c] = min(lo[c], pos[i, c])
            hi[c] = max(hi[c], pos[i, c])
        r2 = max(r2, pos[i, 0] * pos[i, 0] + pos[i, 1] * pos[i, 1])
    return lo, hi, np.sqrt(r2)


def check_observer_clearance(source, observers_m):
    """Raise if an observer lies within 2 panel sizes of any panel centroid at any azimuth step
    (the panel point quadrature is invalid there); a bounding-box prefilter keeps this cheap."""
    obs = np.atleast_2d(np.asarray(observers_m, dtype=float))
    d_min = 2.0 * np.sqrt(np.max(source.panel_area_m2))
    pos = source.panel_centroid_m
    lo, hi, r_xy = _bounds(np.ascontiguousarray(pos).reshape(-1, 3))
    lo, hi, r_max = lo - d_min, hi + d_min, r_xy + d_min
    near = np.nonzero(np.all((obs >= lo) & (obs <= hi), axis=1) & (np.linalg.norm(obs[:, :2], axis=1) <= r_max))[0]
    for m in near:
        dist = np.min(np.linalg.norm(pos - obs[m], axis=-1))
        if dist < d_min:
            raise SourceError(f"observers_m row {m} at {obs[m].tolist()}: {dist:.3g} m from a panel centroid "
                              f"(< {d_min:.3g} m = 2 panel sizes): on or inside the blade surface")


def max_resolved_harmonic(n_tau, n_samples, n_blades):
    """Highest BPF harmonic with >= SAMPLES_PER_PERIOD samples per period on both time grids."""
    return int(min(n_tau, n_samples) // (SAMPLES_PER_PERIOD * n_blades))


def blade_sum(signal_pa, n_blades):
    """All blades from blade 1's signal: blade k is blade 1 advanced by k T / N_b, so
    p(t) = sum_k p_1(t + k T / N_b) for observers fixed to the hub (exact, time-invariant problem)."""
    n_s = signal_pa.shape[-1]
    shift = n_s // n_blades
    return sum(np.roll(signal_pa, -k * shift, axis=-1) for k in range(n_blades))


def n_source_times(source, upsample=None):
    """Emission samples per revolution: upsample (default_upsample if None) x N_psi."""
    upsample = default_upsample(source.n_azimuth, source.n_blades) if upsample is None else int(upsample)
    if upsample < 1:
        raise SourceError(f"upsample={upsample}: must be >= 1")
    return upsample * source.n_azimuth


def source_kinematics(source, upsample=None) -> SourceKinematics:
    """source.kinematics at compute_pressure's n_tau: compute once per revolution, pass as
    kinematics= to every compute_pressure / evaluate call of that source (mic, plane)."""
    return source.kinematics(n_source_times(source, upsample))


def compute_pressure(source, observers_m, n_samples=None, upsample=None, loading="surface",
                     kinematics=None) -> PressureSignals:
    """F1A thickness and loading over one revolution at observers fixed to the hub (hub axes, m).

    Source time: upsample x N_psi samples per revolution (periodic Fourier interpolation of the
    source data; default_upsample: 4x at 180 steps x 4 blades); n_samples reception samples per
    revolution (default = n_tau).
    loading: "surface" (panels) or "compact" (one chordwise-compact force per spanwise strip).
    kinematics: a precomputed source.kinematics(n_tau) to reuse (mic and plane of one source).
    Warns when fewer than 40 BPF harmonics are resolved (BVISPL needs 6-40).
    """
    if loading not in ("surface", "compact"):
        raise SourceError(f"loading='{loading}': must be 'surface' or 'compact'")
    n_tau = n_source_times(source, upsample)
    n_s = n_tau if n_samples is None else int(n_samples)
    if n_s < 4 or n_s % source.n_blades:
        raise SourceError(f"n_samples={n_s}: must be >= 4 and a multiple of n_blades={source.n_blades}")
    check_observer_clearance(source, observers_m)
    period = source.period_s
    t_obs = np.arange(n_s) * (period / n_s)
    kin = kinematics if kinematics is not None else source.kinematics(n_tau)
    if kin.n_samples != n_tau:
        raise SourceError(f"kinematics: {kin.n_samples} samples, expected n_tau={n_tau}")
    args = (observers_m, source.freestream_velocity_m_s, source.speed_of_sound_m_s, t_obs)
    thick, load = radiate(kin, *args, periodic=True, period_s=period)
    if loading == "compact":
        _, load = radiate(compact_kinematics(source, n_tau), *args, periodic=True, period_s=period)
    n_b = source.n_blades
    h_max = max_resolved_harmonic(n_tau, n_s, n_b)
    if h_max < BVISPL_LAST_HARMONIC:
        warnings.warn(f"acoustics resolves BPF harmonics up to {h_max} only (< {BVISPL_LAST_HARMONIC} "
                      f"needed for BVISPL): n_tau={n_tau}, n_samples={n_s}; raise upsample/n_samples",
                      RuntimeWarning, stacklevel=2)
    return PressureSignals(t_obs, blade_sum(thick, n_b), blade_sum(load, n_b), n_s / period, h_max,
                           source.n_azimuth / (2.0 * n_b), n_tau)
