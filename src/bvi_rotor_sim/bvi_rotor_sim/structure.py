"""Nonlinear bending-torsion beam of a hingeless rotor blade (the paper's Eq. 1, structural part).

Moderate-deflection beam (flap w, lag v, torsion phi) in the rotating, preconed blade frame,
Galerkin with cantilever shape functions: the non-rotating uniform cantilever bending modes for
w and v, sin((2k-1) pi x / 2L) for phi. Generalised forces by virtual work (Kane's method):
inertia of the section centre of gravity (rotating frame incl. Coriolis and centrifugal terms,
axial foreshortening u = -1/2 int(w'^2 + v'^2) which gives the centrifugal stiffening), rotary
inertia with the propeller moment, and the bending/torsion strain energy with the principal axes
rotated by the total pitch theta + phi (structural flap-lag coupling and the nonlinear
(EI_lag - EI_flap) bending-torsion coupling of Hodges & Dowell, NASA TN D-7818).
Neglected (stated): pretwist-extension coupling, tension-torsion (trapeze) term, precone and
slope effects in the rotary inertia, radial aerodynamic force on the foreshortening.
"""
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import legendre

BENDING_BETA_L = np.array([1.8751040687119611, 4.6940911329741745, 7.8547574382376126,
                           10.995540734875467, 14.137168391046470, 17.278759532088236,
                           20.420352251041251, 23.561944901806445])


def bending_shapes(x, length, n):
    """Cantilever (clamped at 0, free at L) beam modes W_j and W_j', W_j'', shape (n, len(x))."""
    x = np.asarray(x, dtype=float)
    bl = BENDING_BETA_L[:n][:, None]
    z = bl * x[None, :] / length
    k = bl / length
    # sigma = (sinh - sin)/(cosh + cos); cosh z - sigma sinh z written without cancellation
    big = np.cosh(bl) + np.cos(bl)
    one_m_sigma = (np.exp(-bl) + np.cos(bl) + np.sin(bl)) / big
    sigma = 1.0 - one_m_sigma
    one_p_sigma = 1.0 + sigma
    ep, em = np.exp(z - bl), np.exp(-z)  # scaled exponentials
    eb = np.exp(bl)
    ch_sh = 0.5 * (one_m_sigma * eb * ep + one_p_sigma * em)  # cosh z - sigma sinh z
    sh_ch = 0.5 * (one_m_sigma * eb * ep - one_p_sigma * em)  # sinh z - sigma cosh z
    c, s = np.cos(z), np.sin(z)
    w0 = ch_sh - c + sigma * s
    w1 = k * (sh_ch + s + sigma * c)
    w2 = k * k * (ch_sh + c - sigma * s)
    return w0, w1, w2


def torsion_shapes(x, length, n):
    """Fixed-free torsion functions sin((2k-1) pi x / 2L) and their derivative, shape (n, len(x))."""
    k = (2 * np.arange(1, n + 1) - 1)[:, None] * np.pi / (2 * length)
    z = k * np.asarray(x, dtype=float)[None, :]
    return np.sin(z), k * np.cos(z)


def gauss_with_cumulative(n, length):
    """Gauss-Legendre nodes/weights on [0, L] and the matrix C with (int_0^x_i f) = C @ f (exact for degree < n)."""
    t, wt = legendre.leggauss(n)
    x = 0.5 * length * (t + 1.0)
    w = 0.5 * length * wt
    vander = legendre.legvander(t, n - 1)  # f(t_i) = V c
    cum = np.zeros((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = 1.0
        cum[:, j] = legendre.legval(t, legendre.legint(e, lbnd=-1.0)) * 0.5 * length
    return x, w, cum @ np.linalg.inv(vander)


@dataclass
class DofLayout:
    n_flap: int
    n_lag: int
    n_torsion: int

    @property
    def n(self):
        return self.n_flap + self.n_lag + self.n_torsion

    @property
    def flap(self):
        return slice(0, self.n_flap)

    @property
    def lag(self):
        return slice(self.n_flap, self.n_flap + self.n_lag)

    @property
    def torsion(self):
        return slice(self.n_flap + self.n_lag, self.n)


class BladeStructure:
    """Shape functions, section properties and structural generalised forces of one blade.

    model="torsion_only": rigid in bending (Eq. 2), only the torsion coordinates, same torsion shapes."""

    def __init__(self, case, model="full", omega_rad_s=None):
        if model not in ("full", "torsion_only"):
            raise ValueError(f"model = {model!r}: allowed 'full' or 'torsion_only'")
        self.case = case
        self.model = model
        self.omega = case.rotor.omega_rad_s if omega_rad_s is None else float(omega_rad_s)
        nw, nv = (case.structure.n_flap_modes, case.structure.n_lag_modes) if model == "full" else (0, 0)
        self.dofs = DofLayout(nw, nv, case.structure.n_torsion_modes)
        self.e = case.rotor.clamp_radius_m
        self.length = case.rotor.radius_m - case.rotor.clamp_radius_m
        self.xq, self.wq, self.cum = gauss_with_cumulative(case.structure.n_quadrature, self.length)
        self.beta_p = case.precone_rad
        m = case.section.mass_kg_m
        self.mass = np.full_like(self.xq, m)
        self.e_g = case.section.cg_offset_chord * case.rotor.chord_m  # cg ahead of the elastic axis
        self.i_cg = np.full_like(self.xq, case.section.torsional_inertia_kg_m - m * self.e_g ** 2)
        self.ei_flap = np.full_like(self.xq, case.section.flap_stiffness_n_m2)
        self.ei_lag = np.full_like(self.xq, case.section.lag_stiffness_n_m2)
        self.gj = np.full_like(self.xq, case.section.torsion_stiffness_n_m2)
        self.shapes_q = self.shapes_at(self.xq)
        self.twist_q = self.twist_rad(self.e + self.xq)
        self.damping = np.zeros((self.dofs.n, self.dofs.n))  # undamped while the modes are computed
        self.damping = self._modal_damping(case.section.structural_damping_ratio)

    def twist_rad(self, r_m):
        r = self.case.rotor
        return np.deg2rad(r.twist_deg) * (np.asarray(r_m) / r.radius_m - r.twist_reference_r_over_r)

    def shapes_at(self, x):
        nb = max(self.case.structure.n_flap_modes, self.case.structure.n_lag_modes)
        w0, w1, w2 = bending_shapes(x, self.length, nb)
        p0, p1 = torsion_shapes(x, self.length, self.dofs.n_torsion)
        d = self.dofs
        return {"wf": (w0[:d.n_flap], w1[:d.n_flap], w2[:d.n_flap]),
                "wl": (w0[:d.n_lag], w1[:d.n_lag], w2[:d.n_lag]),
                "phi": (p0, p1)}

    def torsion_shape_at_radius(self, r_m):
        """(n_torsion, len(r)) torsion shape functions at radii r."""
        return torsion_shapes(np.asarray(r_m, dtype=float) - self.e, self.length, self.dofs.n_torsion)[0]

    def displacements(self, q, qd, qdd, shapes):
        """Physical w, v, phi and derivatives at the points of `shapes`; q (..., n)."""
        d = self.dofs
        out = {}
        for name, sl, key in (("w", d.flap, "wf"), ("v", d.lag, "wl")):
            s0, s1, s2 = shapes[key]
            out[name] = (q[..., sl] @ s0, qd[..., sl] @ s0, qdd[..., sl] @ s0)
            out[name + "1"] = (q[..., sl] @ s1, qd[..., sl] @ s1, qdd[..., sl] @ s1)
            out[name + "2"] = q[..., sl] @ s2
        p0, p1 = shapes["phi"]
        ts = d.torsion
        out["phi"] = (q[..., ts] @ p0, qd[..., ts] @ p0, qdd[..., ts] @ p0)
        out["phi1"] = q[..., ts] @ p1
        return out

    def forces(self, q, qd, qdd, theta, theta_d, theta_dd):
        """Structural residual dU/dq - Q_inertia + C_s qd, shape (..., n), and the section
        inertial loads (rotating axes) for the hub loads.

        theta*: rigid pitch (controls + twist) at the quadrature points, (..., n_q)."""
        om = self.omega
        cb, sb = np.cos(self.beta_p), np.sin(self.beta_p)
        f = self.displacements(q, qd, qdd, self.shapes_q)
        w, wd, wdd = f["w"]
        v, vd, vdd = f["v"]
        w1, w1d, w1dd = f["w1"]
        v1, v1d, v1dd = f["v1"]
        phi, phid, phidd = f["phi"]
        ct = self.cum.T
        u = -0.5 * (w1 * w1 + v1 * v1) @ ct
        ud = -(w1 * w1d + v1 * v1d) @ ct
        udd = -(w1 * w1dd + w1d * w1d + v1 * v1dd + v1d * v1d) @ ct
        th = theta + phi
        thd = theta_d + phid
        thdd = theta_dd + phidd
        cth, sth = np.cos(th), np.sin(th)
        eg = self.e_g
        rad = self.e + self.xq + u
        # centre of gravity in rotating axes (X radial in the rotor plane, Y lead, Z up)
        x_ = rad * cb - w * sb - eg * sth * sb
        y_ = v + eg * cth
        z_ = rad * sb + w * cb + eg * sth * cb
        xd = ud * cb - wd * sb - eg * cth * thd * sb
        yd = vd - eg * sth * thd
        tan_acc = cth * thdd - sth * thd * thd
        xdd = udd * cb - wdd * sb - eg * sb * tan_acc
        ydd = vdd - eg * (sth * thdd + cth * thd * thd)
        zdd = udd * sb + wdd * cb + eg * cb * tan_acc
        m = self.mass
        fx = -m * (xdd - 2 * om * yd - om * om * x_)
        fy = -m * (ydd + 2 * om * xd - om * om * y_)
        fz = -m * zdd
        f_r = fx * cb + fz * sb
        f_f = -fx * sb + fz * cb
        m_rot = -self.i_cg * (thdd + om * om * sth * cth)  # rotary inertia + propeller moment
        wq = self.wq
        g = (wq * f_r) @ self.cum  # adjoint of the foreshortening integral
        d = self.dofs
        s = self.shapes_q
        w_2, v_2 = f["w2"], f["v2"]
        kap1 = w_2 * cth - v_2 * sth  # curvature about the chord (flapwise principal axis)
        kap2 = w_2 * sth + v_2 * cth  # curvature about the section normal (chordwise)
        e1k, e2k = self.ei_flap * kap1, self.ei_lag * kap2
        res = np.empty(q.shape[:-1] + (d.n,))
        wf0, wf1, wf2 = s["wf"]
        wl0, wl1, wl2 = s["wl"]
        res[..., d.flap] = ((wq * (e1k * cth + e2k * sth)) @ wf2.T
                            - (wq * f_f) @ wf0.T + (g * w1) @ wf1.T)
        res[..., d.lag] = ((wq * (-e1k * sth + e2k * cth)) @ wl2.T
                           - (wq * fy) @ wl0.T + (g * v1) @ wl1.T)
        p0, p1 = s["phi"]
        f_n = -fy * sth + f_f * cth
        res[..., d.torsion] = ((wq * self.gj * f["phi1"]) @ p1.T
                               + (wq * (self.ei_lag - self.ei_flap) * kap1 * kap2) @ p0.T
                               - (wq * (eg * f_n + m_rot)) @ p0.T)
        res += qd @ self.damping.T
        inertial = {"pos": np.stack([x_, y_, z_], -1), "force": np.stack([fx, fy, fz], -1),
                    "moment_span": m_rot}
        return res, inertial

    def linearised(self, omega_rad_s=None, collective_rad=0.0):
        """In-vacuo M, C, K at q = 0 (central differences of the exact residual)."""
        om0 = self.omega
        if omega_rad_s is not None:
            self.omega = float(omega_rad_s)
        try:
            n = self.dofs.n
            th = np.broadcast_to(self.twist_q + collective_rad, (1, self.xq.size))
            zero = np.zeros((1, th.shape[1]))
            z = np.zeros((1, n))
            mats = []
            for which in range(3):
                jac = np.zeros((n, n))
                for j in range(n):
                    h = 1e-6
                    args_p = [z.copy(), z.copy(), z.copy()]
                    args_m = [z.copy(), z.copy(), z.copy()]
                    args_p[which][0, j] = h
                    args_m[which][0, j] = -h
                    rp = self._undamped(*args_p, th, zero, zero)
                    rm = self._undamped(*args_m, th, zero, zero)
                    jac[:, j] = (rp[0] - rm[0]) / (2 * h)
                mats.append(jac)
        finally:
            self.omega = om0
        k, c, mm = mats
        return mm, c, k

    def _undamped(self, q, qd, qdd, th, thd, thdd):
        res, _ = self.forces(q, qd, qdd, th, thd, thdd)
        return res - qd @ self.damping.T

    def _modal_damping(self, zeta):
        """C_s = M Phi diag(2 zeta omega) Phi^T M on the in-vacuo rotating modes (zeta each)."""
        if zeta == 0.0:
            return np.zeros((self.dofs.n, self.dofs.n))
        mm, _, k = self.linearised()
        mm = 0.5 * (mm + mm.T)
        ks = 0.5 * (k + k.T)
        lam, vec = _sym_eig(ks, mm)
        om = np.sqrt(np.abs(lam))
        mv = mm @ vec
        return mv @ np.diag(2 * zeta * om) @ mv.T


def _sym_eig(k, m):
    from scipy.linalg import eigh
    return eigh(k, m)


@dataclass
class NaturalMode:
    name: str  # "flap 1", "lag 1", "torsion 1", ...
    frequency_hz: float
    damping_ratio: float
    vector: np.ndarray


def natural_modes(case, omega_rad_s=None, collective_rad=0.0, model="full"):
    """Rotating in-vacuo natural modes from the linearised Eq. (1) (gyroscopic terms included),
    sorted by frequency; each named by the motion that holds most of its kinetic energy."""
    from scipy.linalg import eig

    st = BladeStructure(case.replace(section={"structural_damping_ratio": 0.0}), model, omega_rad_s)
    mm, c, k = st.linearised(omega_rad_s, collective_rad)
    n = st.dofs.n
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(mm, k), -np.linalg.solve(mm, c)]])
    lam, vec = eig(a)
    keep = lam.imag > 1e-9
    lam, vec = lam[keep], vec[:n, keep]
    order = np.argsort(np.abs(lam))
    counts = {"flap": 0, "lag": 0, "torsion": 0}
    modes = []
    d = st.dofs
    for i in order:
        x = vec[:, i]
        energy = np.real(np.conj(x) * (mm @ x))
        parts = {"flap": energy[d.flap].sum(), "lag": energy[d.lag].sum(), "torsion": energy[d.torsion].sum()}
        kind = max(parts, key=parts.get)
        counts[kind] += 1
        wn = abs(lam[i])
        modes.append(NaturalMode(f"{kind} {counts[kind]}", wn / (2 * np.pi), -lam[i].real / wn, x))
    return modes


def first_frequencies_hz(case, omega_rad_s=None):
    """{'lag 1': Hz, 'flap 1': Hz, 'torsion 1': Hz} at the given rotor speed."""
    out = {}
    for mode in natural_modes(case, omega_rad_s):
        out.setdefault(mode.name, mode.frequency_hz)
    return {k: out[k] for k in ("lag 1", "flap 1", "torsion 1")}
