"""Periodic wake of blade 1: markers on the azimuth x wake-age grid and their relaxation.

markers[i, j, s]: position at step i of the point shed from span node s at step i - j (age j
steps); ring (i, j, s) between ages j and j+1 has the trailing-edge jump of step i - j. Ring 0
is the near wake (implicit Kutta condition in the BEM), rings >= 1 the far wake. Blade k at step
i is blade 1 at step i + k N / N_b (identical blades), so this one wake serves all blades.
"""
import numpy as np


def momentum_inflow_m_s(thrust_n, rotor):
    """Uniform induced velocity (downward, m/s) by Glauert's momentum theory."""
    area = np.pi * rotor.radius_m ** 2
    w = rotor.v_inf
    wxy = np.hypot(w[0], w[1])
    v = np.sqrt(max(thrust_n, 0.0) / (2 * rotor.density_kg_m3 * area)) + 1e-9
    for _ in range(200):
        v_new = max(thrust_n, 0.0) / (2 * rotor.density_kg_m3 * area * np.hypot(wxy, v - w[2]) + 1e-12)
        v = 0.5 * (v + v_new)
    return v


class PeriodicWake:
    def __init__(self, geometry, rotor, settings):
        self.n = geometry.n_azimuth
        self.ns = geometry.ns
        self.n_rings = settings.n_spirals * self.n
        self.n_closure_rings = settings.far_wake_closure_spirals * self.n
        self.dt_s = geometry.dt_s
        self.v_inf = rotor.v_inf
        self.markers = np.zeros((self.n, self.n_rings + 1, self.ns + 1, 3))
        self.mu = np.zeros((self.n, self.ns))  # trailing-edge potential jump of blade 1

    def prescribe(self, geometry, v_down_m_s, radius_m, omega_rad_s):
        """Undistorted start: free stream + Drees (1949) linear inflow over the disk.

        v = v0 (1 + kx (r/R) cos psi + ky (r/R) sin psi), kx = 4/3 (1 - cos X - 1.8 mu^2)/sin X,
        ky = -2 mu, X the wake skew angle; outside the disk the value at its edge.
        """
        mu = np.hypot(self.v_inf[0], self.v_inf[1]) / (omega_rad_s * radius_m)
        lam = (v_down_m_s - self.v_inf[2]) / (omega_rad_s * radius_m)
        chi = np.arctan2(mu, abs(lam))
        kx = 4.0 / 3.0 * (1 - np.cos(chi) - 1.8 * mu ** 2) / np.sin(chi) if mu > 0 else 0.0
        ky = -2.0 * mu
        src = (np.arange(self.n)[:, None] - np.arange(self.n_rings + 1)[None, :]) % self.n
        m = geometry.te_m[src].copy()  # (N, J+1, Ns+1, 3) at shed time
        pos = geometry.te_m.copy()
        for j in range(1, self.n_rings + 1):
            rr = np.minimum(np.hypot(pos[..., 0], pos[..., 1]) / radius_m, 1.0)
            ps = np.arctan2(pos[..., 1], pos[..., 0])
            v = v_down_m_s * (1.0 + kx * rr * np.cos(ps) + ky * rr * np.sin(ps))
            pos = np.roll(pos, 1, axis=0) + self.dt_s * (self.v_inf - np.array([0.0, 0.0, 1.0]) * v[..., None])
            m[:, j] = pos
        self.markers = m
        return self

    def attach(self, geometry):
        """Put age-0 markers on the current trailing edge (warm start after a blade change)."""
        self.markers[:, 0] = geometry.te_m

    def ring_gamma(self, i, n_rings=None):
        """(n_rings, Ns) ring strengths of the wake at step i (default: the free wake's rings)."""
        return self.mu[(i - np.arange(self.n_rings if n_rings is None else n_rings)) % self.n]

    def lattice(self, i, first_ring=0, row0=None, rollup_ring=None, rollup_strip=None):
        """(markers, gamma) of the wake at step i, rings first_ring.. (row0 replaces age 0), with
        the far-wake closure rings appended (sources only: never relaxed); rolled up (roll_up) from
        marker row rollup_ring on, if given, outboard of strip rollup_strip (default: roll_up's)."""
        m = self.markers[i]
        if row0 is not None:
            m = m.copy()
            m[0] = row0
        if self.n_closure_rings:
            last = m[-self.n - 1:]  # the last free spiral, ages J - n .. J
            # Its displacement over one revolution of age per span node, averaged over the azimuth
            # steps: the translation (descent, convection); the radial contraction, which points another
            # way at each step, cancels (per step, 8 copies of it carried the hover tip vortex across the axis).
            shift = (self.markers[:, -1] - self.markers[:, -self.n - 1]).mean(0)
            copies = [last[1:] + k * shift for k in range(1, self.n_closure_rings // self.n + 1)]
            m = np.concatenate([m] + copies)
        gamma = self.ring_gamma(i, self.n_rings + self.n_closure_rings)
        if rollup_ring is not None:
            m = roll_up(m, gamma, rollup_ring, rollup_strip)
        return m[first_ring:], gamma[first_ring:]

    def near_wake_quads(self, i):
        """Near-wake panel corners (Ns, 4, 3), normal oriented like the upper surface."""
        m = self.markers[i, :2]
        return np.stack([m[0, :-1], m[1, :-1], m[1, 1:], m[0, 1:]], axis=1)

    def relax(self, geometry, u_m_s, omega, region_radius_m=None):
        """One relaxation sweep X <- X + omega (F(X) - X); returns the RMS of F(X) - X over the
        first revolution of wake age, over the older spirals (0 with one spiral) and over the markers of the
        first revolution within region_radius_m of the shaft (horizontal distance; None: all of them).

        Along each characteristic (fixed shed time), trapezoidal rule with the frozen velocities:
        F(X)(i, j+1) = F(X)(i-1, j) + dt (V_inf + (u(i-1, j) + u(i, j+1)) / 2).
        """
        new = np.empty_like(self.markers)
        new[:, 0] = geometry.te_m
        for j in range(self.n_rings):
            new[:, j + 1] = (np.roll(new[:, j], 1, axis=0) + self.dt_s * (
                self.v_inf + 0.5 * (np.roll(u_m_s[:, j], 1, axis=0) + u_m_s[:, j + 1])))
        delta = new - self.markers
        d2 = (delta ** 2).sum(-1)
        young = min(self.n, self.n_rings) + 1
        d_young = float(np.sqrt(d2[:, :young].mean()))
        d_region = d_young
        if region_radius_m is not None:
            inside = np.hypot(self.markers[:, :young, :, 0], self.markers[:, :young, :, 1]) <= region_radius_m
            d_region = float(np.sqrt(d2[:, :young][inside].mean())) if inside.any() else 0.0
        self.markers = self.markers + omega * delta
        return d_young, float(np.sqrt(d2[:, young:].mean())) if young < d2.shape[1] else 0.0, d_region

    def tip_path_m(self, step=0):
        """Tip-vortex path of blade 1 (the tip node markers over age) at the given step."""
        return self.markers[step, :, -1].copy()


def roll_up(markers, gamma, from_row, peak=None):
    """Tip-vortex roll-up (Betz, ZAMM 12, 1932; Johnson, Rotorcraft Aeromechanics, 2013, Sec. 8.5): for
    marker rows >= from_row, the span nodes outboard of the peak strip move to the centroid of the trailed
    circulation outboard of it, so their trailed legs form one vortex of that strip's circulation.
    markers (J+1, S+1, 3), gamma (J, S); row j takes the strengths of ring min(j, J-1).

    peak: the boundary strip; default the one of largest mean |gamma| over the rows given (one boundary
    for every row: a per-row peak jumps between strips where the loading is flat, and the coupled solution
    stopped converging; the free wake passes one strip for all its steps, FreeWakeInflow.rollup_strip). Legs of the sign opposite to the tip vortex's (negative tip
    loading) move with it but do not weight the centroid, which keeps it within the outboard nodes."""
    m = np.array(markers, dtype=float, copy=True)
    nj = gamma.shape[0]
    rows = np.arange(max(int(from_row), 0), m.shape[0])
    if rows.size == 0 or nj == 0:
        return m
    g = gamma[np.minimum(rows, nj - 1)]  # (R, S)
    peak = int(np.argmax(np.abs(gamma).mean(0))) if peak is None else int(peak)
    sign = np.sign(gamma[:, peak].mean())
    gp = np.zeros((rows.size, g.shape[1] + 2))
    gp[:, 1:-1] = g
    legs = gp[:, :-1] - gp[:, 1:]  # (R, S+1): strength trailed at node s
    out = np.arange(m.shape[1]) > peak  # nodes outboard of the peak strip
    wgt = np.where(out[None, :], np.maximum(sign * legs, 0.0), 0.0)
    tot = wgt.sum(1)
    ok = tot > 0
    cen = np.einsum("rs,rsk->rk", wgt[ok], m[rows[ok]]) / tot[ok, None]
    sel = m[rows[ok]]
    sel[:, out] = cen[:, None, :]
    m[rows[ok]] = sel
    return m
