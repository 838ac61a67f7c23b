"""Aeroelastic blade residual (Eq. 1 / Eq. 2): structure + Greenberg sectional loads + inflow + ATR.

R(q, qd, qdd, psi) = dU/dq - Q_inertia + C_s qd - Q_aero - m(psi), local in time, evaluated in
batches of azimuth steps. The sectional downwash comes from blade motion, free stream and the
inflow model's induced velocity (hub axes), all resolved in the deformed section frame.
"""
import numpy as np

from .airfoil import Airfoil
from .geometry import aero_stations, azimuth_grid, hub_rotation
from .periodic import fourier_interpolate, spectral_derivative_matrix
from .sectional_aero import indicial_circulatory_downwash, section_loads
from .structure import BladeStructure


def _dot(a, b):
    return np.einsum("...k,...k->...", a, b)


class AeroelasticBlade:
    def __init__(self, case, model="full"):
        self.case = case
        self.model = model
        self.st = BladeStructure(case, model)
        self.n = self.st.dofs.n
        self.psi = azimuth_grid(case)
        self.n_t = self.psi.size
        self.omega = case.rotor.omega_rad_s
        self.d_psi = spectral_derivative_matrix(self.n_t)
        self.d1 = self.omega * self.d_psi
        self.d2 = self.d1 @ self.d1
        self.r_a, self.dr_a = aero_stations(case)
        self.shapes_a = self.st.shapes_at(self.r_a - self.st.e)
        self.twist_a = self.st.twist_rad(self.r_a)
        self.airfoil = Airfoil.from_case(case)
        self.rot = hub_rotation(self.psi)  # (N, 3, 3) rotating -> hub
        self.shape_at_actuators = self.st.torsion_shape_at_radius(case.actuators.radius_m)  # (n_t, 2)
        self.set_inflow(np.zeros((self.n_t, self.r_a.size, 3)))

    def actuator_moments(self, torque_nm):
        """Generalised ATR moments (N_psi, n): only the torsion coordinates are forced."""
        from .actuation import check_torque, generalized_moments

        out = np.zeros((self.n_t, self.n))
        out[:, self.st.dofs.torsion] = generalized_moments(check_torque(torque_nm, self.n_t), self.shape_at_actuators)
        return out

    def set_inflow(self, induced_hub_m_s, gust_hub_m_s=None):
        """Fix the induced velocity field (N_psi, N_r, 3, hub axes) the sections see.

        case.aero.gust_model 'quasi_steady': Greenberg with C(k) = 1 on the whole induced velocity, its
        spectral time derivative in the apparent-mass terms (the paper's sectional model as written).
        'indicial': no apparent mass on the induced velocity (it is no motion of the section); the part
        gust_hub_m_s (the wake of other blades and the blade's older wake) enters the circulatory lift
        through the compressible indicial response (sectional_aero.indicial_circulatory_downwash)."""
        v = np.asarray(induced_hub_m_s, dtype=float)
        if v.shape != (self.n_t, self.r_a.size, 3):
            raise ValueError(f"induced velocity has shape {v.shape}: expected {(self.n_t, self.r_a.size, 3)}")
        self.induced_hub = v.copy()
        self.gust_hub = None if gust_hub_m_s is None else np.array(gust_hub_m_s, dtype=float)
        if self.case.aero.gust_model == "quasi_steady":
            self.section_inflow_hub = v.copy()
            self.section_inflow_dot_hub = np.einsum("ij,jrk->irk", self.d1, v)
        else:
            eff = v.copy()
            if gust_hub_m_s is not None:
                gust = np.asarray(gust_hub_m_s, dtype=float)
                if gust.shape != v.shape:
                    raise ValueError(f"gust velocity has shape {gust.shape}: expected {v.shape}")
                speed = self.nominal_speed_m_s()
                eff += indicial_circulatory_downwash(gust, speed, 2 * np.pi / self.n_t / self.omega,
                                                     self.case.rotor.chord_m, speed / self.case.air.speed_of_sound_m_s) - gust
            self.section_inflow_hub = eff
            self.section_inflow_dot_hub = np.zeros_like(eff)
        air = self.case.freestream_velocity_m_s[None, None, :] + self.section_inflow_hub
        rt = np.swapaxes(self.rot, -1, -2)  # hub -> rotating
        self.air_rot = np.einsum("ikl,irl->irk", rt, air)
        self.air_dot_rot = np.einsum("ikl,irl->irk", rt, self.section_inflow_dot_hub)

    def nominal_speed_m_s(self):
        """(N_psi, N_r) chordwise air speed of the rigid, undeformed sections: Omega r plus the free stream's
        in-plane component across the blade (the U of the reduced time s = 2 U t / c)."""
        rt = np.swapaxes(self.rot, -1, -2)
        v_rot = rt @ self.case.freestream_velocity_m_s  # (N, 3) free stream in the rotating frame
        return np.abs(self.omega * self.r_a[None, :] - v_rot[:, 1:2])

    def pitch(self, controls, psi, points):
        """Rigid pitch theta(psi, r) = theta_0 + twist(r) + theta_1c cos psi + theta_1s sin psi (+ the case's
        HHC root pitch A cos(n psi - phase), when A > 0) and its rates."""
        th0, th1c, th1s = controls
        psi = np.asarray(psi)[:, None]
        om = self.omega
        c, s = np.cos(psi), np.sin(psi)
        tw = self.st.twist_q if points == "q" else self.twist_a
        theta = th0 + th1c * c + th1s * s + tw[None, :]
        theta_d = om * (-th1c * s + th1s * c) + 0.0 * tw[None, :]
        theta_dd = -om * om * (th1c * c + th1s * s) + 0.0 * tw[None, :]
        if self.case.hhc.amplitude_deg > 0.0:  # exactly the trim pitch without it
            h, h_d, h_dd = self.case.hhc.pitch_rad(psi, om)
            theta, theta_d, theta_dd = theta + h, theta_d + h_d, theta_dd + h_dd
        return theta, theta_d, theta_dd

    def evaluate(self, q, qd, qdd, controls, gen_moment=None, it=None, full=False, psi_rad=None):
        """Residual (B, n) for rows q[b] at azimuth steps it[b] (default: the whole grid), or at
        arbitrary azimuths psi_rad[b] (inflow and torques Fourier-interpolated from the grid)."""
        if it is None:
            it = np.arange(self.n_t)
        if psi_rad is None:
            psi, air_rot, air_dot = self.psi[it], self.air_rot[it], self.air_dot_rot[it]
            gen = None if gen_moment is None else gen_moment[it]
        else:
            psi = np.asarray(psi_rad, dtype=float)
            rt = np.swapaxes(hub_rotation(psi), -1, -2)
            air = self.case.freestream_velocity_m_s + fourier_interpolate(self.section_inflow_hub, psi)
            air_rot = np.einsum("ikl,irl->irk", rt, air)
            air_dot = np.einsum("ikl,irl->irk", rt, fourier_interpolate(self.section_inflow_dot_hub, psi))
            gen = None if gen_moment is None else fourier_interpolate(gen_moment, psi)
        st = self.st
        om = self.omega
        res, inertial = st.forces(q, qd, qdd, *self.pitch(controls, psi, "q"))
        struct_norm = np.linalg.norm(res)
        cb, sb = np.cos(st.beta_p), np.sin(st.beta_p)
        f = st.displacements(q, qd, qdd, self.shapes_a)
        w, wd, wdd = f["w"]
        v, vd, vdd = f["v"]
        w1, v1 = f["w1"][0], f["v1"][0]
        phi, phid, phidd = f["phi"]
        th, thd, thdd = self.pitch(controls, psi, "a")
        th = th + phi
        thd = thd + phid
        thdd = thdd + phidd
        rad = self.r_a[None, :]  # undeformed station radius (foreshortening neglected at the aero stations)
        pos = np.stack([rad * cb - w * sb, v, rad * sb + w * cb], -1)
        vel = np.stack([-wd * sb, vd, wd * cb], -1)
        acc = np.stack([-wdd * sb, vdd, wdd * cb], -1)
        v_sec = vel + om * np.stack([-pos[..., 1], pos[..., 0], np.zeros_like(w)], -1)
        a_sec = acc + np.stack([-2 * om * vel[..., 1] - om * om * pos[..., 0],
                                2 * om * vel[..., 0] - om * om * pos[..., 1], np.zeros_like(w)], -1)
        e_r = np.array([cb, 0.0, sb])
        e_l = np.array([0.0, 1.0, 0.0])
        e_f = np.array([-sb, 0.0, cb])
        tan = e_r + v1[..., None] * e_l + w1[..., None] * e_f
        tan /= np.linalg.norm(tan, axis=-1, keepdims=True)
        le = np.cos(th)[..., None] * e_l + np.sin(th)[..., None] * e_f
        le = le - _dot(le, tan)[..., None] * tan
        le /= np.linalg.norm(le, axis=-1, keepdims=True)
        nrm = np.cross(tan, le)
        v_rel = air_rot - v_sec
        u_t = -_dot(v_rel, le)
        v_n = _dot(v_rel, nrm)
        z_cross_n = np.stack([-nrm[..., 1], nrm[..., 0], np.zeros_like(w)], -1)
        vn_dot = _dot(air_dot - a_sec, nrm) + om * _dot(v_rel, z_cross_n) + thd * u_t
        c = self.case
        loads = section_loads(u_t, v_n, vn_dot, thd, thdd, chord_m=c.rotor.chord_m, ea_chord=c.section.elastic_axis_chord,
                              airfoil=self.airfoil, density_kg_m3=c.air.density_kg_m3,
                              speed_of_sound_m_s=c.air.speed_of_sound_m_s)
        force = loads.normal_n_m[..., None] * nrm + loads.chordwise_n_m[..., None] * le
        ds = self.dr_a
        d = st.dofs
        q_aero = np.empty_like(res)
        q_aero[..., d.flap] = (ds * _dot(force, e_f)) @ self.shapes_a["wf"][0].T
        q_aero[..., d.lag] = (ds * force[..., 1]) @ self.shapes_a["wl"][0].T
        q_aero[..., d.torsion] = (ds * loads.moment_ea_nm_m) @ self.shapes_a["phi"][0].T
        res = res - q_aero
        scale = struct_norm + np.linalg.norm(q_aero)
        if gen is not None:
            res = res - gen
            scale += np.linalg.norm(gen)
        if not full:
            return res, scale
        out = dict(res=res, loads=loads, pos=pos, vel_rot=v_sec, le=le, nrm=nrm, tan=tan, force=force,
                   pitch=th, w=w, v=v, phi=phi, inertial=inertial, it=it)
        return res, scale, out

    def residual(self, q, qd, qdd, controls, gen_moment=None):
        return self.evaluate(q, qd, qdd, controls, gen_moment)

    def blocks(self, q, qd, qdd, r0, controls, gen_moment=None, central=False):
        """Per-step Jacobians dR/dq, dR/dqd, dR/dqdd (N, n, n) by forward (or central) differences;
        R is local in time, so each perturbation is applied at all steps at once."""
        n_t, n = q.shape
        h = 1e-5 if central else 1e-7
        steps = (h, h * self.omega, h * self.omega ** 2)
        base = (q, qd, qdd)
        it = np.tile(np.arange(n_t), n)
        out = []
        for which in range(3):
            args = [np.tile(a, (n, 1)) for a in base]
            pert = args[which].reshape(n, n_t, n)
            pert[np.arange(n), :, np.arange(n)] += steps[which]
            r, _ = self.evaluate(*args, controls, gen_moment, it=it)
            if central and which < 2:  # R is exactly linear in qdd: one-sided there
                pert[np.arange(n), :, np.arange(n)] -= 2 * steps[which]
                rm, _ = self.evaluate(*args, controls, gen_moment, it=it)
                jac = (r - rm).reshape(n, n_t, n) / (2 * steps[which])
            else:
                jac = (r.reshape(n, n_t, n) - r0[None]) / steps[which]  # [j, i, a] = dR_ia / dx_ij
            out.append(np.transpose(jac, (1, 2, 0)))
        return tuple(out)
