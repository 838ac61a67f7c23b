"""Periodic free-wake BEM (paper Sec. 2.2, Eq. 3) as the rotor's inflow model.

Per outer iteration: (1) BEM sweep over the N/N_b distinct instants (all blades at once; blade k
at step i is blade 1 at step i + k N/N_b), far-wake strengths Gauss-Seidel from the current
periodic trailing-edge jumps; (2) free-wake velocities at all markers (far + near wake and blade
doublets as vortex rings, Rankine core); (3) relaxation of the periodic wake geometry along its
characteristics. Stops when the induced field and the wake geometry change less than tolerance.
"""
import dataclasses
import copy
import time

import numpy as np

from ..inflow import InflowModel
from ..sectional_aero import lift_weighted_chord_points
from ..surface import SurfacePressureData
from .biot_savart import lattice_segments
from .geometry import BladeGeometry
from .lattice_tree import LatticeTree
from .morino import MorinoSolver
from .panels import PanelSet
from .pressure import bernoulli_pressure, surface_gradient
from .settings import BemRotor, BemSettings
from .wake import PeriodicWake, momentum_inflow_m_s

# Choice: 5 %. The default case's mean bound circulation is flat within 2 % over strips 3-6 (r 0.42-0.67 R);
# re-chosen at every call the boundary moved between strips 3, 4 and 5 within one wake iteration and the
# coupled solution with the roll-up cycled (d_mu 0.08-0.13 per iteration); kept, it fell steadily (measured,
# docs/AIRLOADS.md).
ROLLUP_HYSTERESIS = 1.05


def settings_from_case(case, **overrides):
    """BemSettings from the case's bem section (paper resolution in hart2_default.yaml): the keys of the same
    name in both, and those the section names for the case file; the step and chord come from the case."""
    bem = case.bem
    same = {f.name for f in dataclasses.fields(BemSettings)} & {f.name for f in dataclasses.fields(bem)}
    kw = {name: getattr(bem, name) for name in same}
    if abs(bem.n_wake_spirals - round(bem.n_wake_spirals)) > 1e-9:
        raise ValueError(f"{case.source}: bem.n_wake_spirals = {bem.n_wake_spirals}: whole spirals only")
    kw.update(n_chordwise_per_side=bem.n_chordwise_per_surface, n_spirals=int(round(bem.n_wake_spirals)),
              iterations_per_pass=bem.wake_iterations_per_pass,
              # Choice: the first coupling pass (prescribed wake) relaxes twice as often, not to
              # convergence: its blade response is about to change (coarse case: 25 wake iterations in
              # all with 6 here, 31 with 12).
              max_iterations=2 * bem.wake_iterations_per_pass,
              n_azimuth=case.discretisation.n_azimuth, core_radius_chords=bem.vortex_core_radius_m / case.rotor.chord_m,
              gust_wake=case.aero.gust_model == "indicial")
    kw.update(overrides)
    return BemSettings(**kw)


class FreeWakeInflow(InflowModel):
    """Free-wake BEM inflow; also gives the blade surface pressure (SurfacePressureData)."""

    # solve_rotor's coupling tolerance: the case's bem.coupling_tolerance, not solver.inflow_tolerance.
    coupling_tolerance_key = ("bem", "coupling_tolerance")

    def __init__(self, rotor: BemRotor, settings: BemSettings = None, psi_rad=None, r_m=None,
                 thrust_n=0.0, progress=None):
        self.rotor = rotor
        self.settings = settings or BemSettings()
        self.settings.validate(rotor.n_blades)
        self.progress = progress
        self.core_m = self.settings.core_radius_chords * rotor.chord_m
        spacing = rotor.radius_m * 2 * np.pi / self.settings.n_azimuth  # tip markers along age
        self.sheet_core_m = max(self.core_m, self.settings.sheet_core_factor * spacing)
        self.wake = None
        self._rollup_strip = None  # rollup_strip's boundary, kept from step to step and iteration to iteration
        self.geometry = None
        self.phi = None
        self._systems = None
        self._factored_nodes = None  # blade nodes (all steps) the cached systems were factored with
        self.n_factorisations = 0
        self.factor_s = 0.0  # wall time spent building + factoring blade systems
        self.history = []
        self.converged = False
        self._psi = None if psi_rad is None else np.asarray(psi_rad, float)
        self._r = None if r_m is None else np.asarray(r_m, float)
        self._inflow = None
        self._gust = None
        if self._psi is not None and self._r is not None:  # momentum start, before any update
            self._inflow = np.zeros((self._psi.size, self._r.size, 3))
            self._inflow[..., 2] = -momentum_inflow_m_s(thrust_n, rotor)

    @property
    def blade_core_m(self):
        """Rankine core of the wake velocity at blade points (BemSettings.blade_core_chords, >= the physical core)."""
        return max(self.core_m, self.settings.blade_core_chords * self.rotor.chord_m)

    @classmethod
    def from_case(cls, case, settings=None, progress=None):
        from ..geometry import aero_stations, azimuth_grid
        return cls(BemRotor.from_case(case), settings or settings_from_case(case),
                   psi_rad=azimuth_grid(case), r_m=aero_stations(case)[0],
                   thrust_n=case.trim.thrust_n, progress=progress)

    def __deepcopy__(self, memo):
        """A copy that shares the LU-factored Morino solvers (read-only once factored; 80 MB per instant,
        3.6 GB at the paper's resolution) and copies everything else, the system dicts included."""
        for sysm in self._systems or ():
            memo[id(sysm["solver"])] = sysm["solver"]
        new = type(self).__new__(type(self))
        memo[id(self)] = new
        for name, value in self.__dict__.items():
            setattr(new, name, copy.deepcopy(value, memo))
        return new

    # ---- InflowModel -------------------------------------------------------------------------
    def update(self, kinematics) -> float:
        t0 = time.perf_counter()
        st, rotor = self.settings, self.rotor
        geom = BladeGeometry(kinematics, rotor, st)
        fresh = self.wake is None or self.wake.markers.shape[:3] != (st.n_azimuth, st.n_spirals * st.n_azimuth + 1, st.n_spanwise + 1)
        if fresh:
            self._rollup_strip = None
            self.wake = PeriodicWake(geom, rotor, st).prescribe(
                geom, momentum_inflow_m_s(kinematics.thrust_n, rotor), rotor.radius_m, rotor.omega_rad_s)
        else:
            self.wake.attach(geom)
        self._reuse_or_drop_systems(geom)
        if fresh:
            self._systems = None
        self.geometry = geom
        self._psi_out = np.asarray(kinematics.psi_rad, float)
        old = self._inflow
        self.converged = False
        for it in range(st.max_iterations if fresh else st.iterations_per_pass):
            mu_old = self.wake.mu.copy()
            t1 = time.perf_counter()
            for _ in range(st.bem_sweeps):
                self._bem_sweep()
            t2 = time.perf_counter()
            dmu = _rel_rms(self.wake.mu - mu_old, self.wake.mu)
            dx = dx_old = dx_core = 0.0
            if st.free_wake:
                dx, dx_old, dx_core = np.array(self.wake.relax(geom, self._wake_velocities(), st.wake_relaxation,
                                                               self._core_region_m())) / rotor.radius_m
            self.history.append(dict(iteration=it, d_mu=float(dmu), d_wake=float(dx), d_wake_old=float(dx_old),
                                     d_wake_core=float(dx_core),
                                     wall_s=time.perf_counter() - t0, bem_s=t2 - t1,
                                     wake_s=time.perf_counter() - t2))
            if self.progress:
                self.progress(self.history[-1])
            core_ok = st.wake_tolerance_core_fraction <= 0 or (
                dx_core * rotor.radius_m <= st.wake_tolerance_core_fraction * self.core_m)
            if max(dmu, dx) < st.tolerance and core_ok and (it > 0 or not fresh):
                self.converged = True
                break
        new, self._gust = self.section_fields()
        self._inflow = new
        self._r = np.asarray(kinematics.r_m, float)
        if old is None or old.shape != new.shape:
            return 1.0
        return _rel_rms(new - old, new)

    def _core_region_m(self):
        """Horizontal distance from the shaft within which the wake tolerance against the core is measured
        (BemSettings.wake_tolerance_core_region): the disc and one chord beyond its edge; None: everywhere."""
        if self.settings.wake_tolerance_core_region == "first_revolution":
            return None
        return self.rotor.radius_m + self.rotor.chord_m

    def induced_velocity_m_s(self) -> np.ndarray:
        if self._inflow is None:
            raise RuntimeError("FreeWakeInflow: no field yet (give psi_rad and r_m, or call update)")
        return self._inflow.copy()

    def section_fields(self):
        """(induced, gust) at the kinematics sections and azimuths of the last update: the whole wake-induced
        velocity and its gust part (None without gust_wake), (N_psi, N_r, 3) hub axes, at the current wake."""
        g = self.geometry
        if not self.settings.gust_wake:
            return _resample_to(self._strip_inflow_at_sections(), g.psi_rad, self._psi_out), None
        attached, gust = (self._to_sections(u) for u in self._strip_inflow_parts())
        gust = _resample_to(gust, g.psi_rad, self._psi_out)
        return _resample_to(attached, g.psi_rad, self._psi_out) + gust, gust

    def gust_velocity_m_s(self):
        """The part of induced_velocity_m_s() that is a gust (None without gust_wake)."""
        return None if self._gust is None else self._gust.copy()

    # ---- BEM sweep ---------------------------------------------------------------------------
    def _instant(self, i):
        g, nb = self.geometry, self.rotor.n_blades
        return [g.blade_step(i, k, nb) for k in range(nb)]

    def _reuse_or_drop_systems(self, geom):
        """Keep the factorisations if no node moved more than refactor_tolerance_chords; rebuild
        the right-hand-side geometry (centroids, normals, body velocities) of the new blade."""
        old = self._factored_nodes
        tol_m = self.settings.refactor_tolerance_chords * self.rotor.chord_m
        if (self._systems is None or old is None or old.shape != geom.body.shape
                or np.abs(geom.body - old).max() > tol_m):
            self._systems = None
            return
        for sysm in self._systems:
            steps = sysm["steps"]
            pan = PanelSet(np.concatenate([np.concatenate([geom.body[s], geom.caps[s]]) for s in steps]))
            sysm["centroid"], sysm["normal"] = pan.centroid, pan.normal
            sysm["v_b"] = np.concatenate([np.concatenate([geom.body_velocity_m_s[s], geom.cap_velocity_m_s[s]])
                                          for s in steps])

    def _bem_system(self, i):
        """Panels, body velocities and the LU-factored Morino system of instant i (cached).

        Choice: the near-wake panel (one step behind the trailing edge) enters the factorised
        matrix with its geometry when it is factored (first sweep after an update() that moved
        the blade by more than refactor_tolerance_chords); the free wake moves it little, and
        refactoring every sweep would cost more than the rest of the sweep.
        """
        g, w, st, nb = self.geometry, self.wake, self.settings, self.rotor.n_blades
        npb = g.n_body + g.caps.shape[1]
        steps = self._instant(i)
        pan = PanelSet(np.concatenate([np.concatenate([g.body[s], g.caps[s]]) for s in steps]))
        b, c = pan.influence(pan.centroid, self_index=np.arange(pan.n), far_factor=st.far_factor)
        near = PanelSet(np.concatenate([w.near_wake_quads(s) for s in steps]))
        _, cw = near.influence(pan.centroid, want_source=False, far_factor=st.far_factor)
        te_u = np.concatenate([k * npb + g.te_upper for k in range(nb)])
        te_l = np.concatenate([k * npb + g.te_lower for k in range(nb)])
        v_b = np.concatenate([np.concatenate([g.body_velocity_m_s[s], g.cap_velocity_m_s[s]]) for s in steps])
        return dict(steps=steps, centroid=pan.centroid, normal=pan.normal, v_b=v_b,
                    solver=MorinoSolver(b, c, cw, te_u, te_l, dtype=np.dtype(st.factor_precision)))

    def portable(self):
        """A shallow copy to store (baseline_cache): without the LU factors (factor_systems rebuilds them in
        one pass, and they are the bulk of the memory) and the progress callback (not picklable)."""
        out = copy.copy(self)
        out._systems = out._factored_nodes = out.progress = None
        return out

    def save_factors(self, folder):
        """Write the factored blade systems to folder: the source matrices, LU factors and pivots of every
        instant stacked in b.npy, lu.npy, piv.npy (each instant's LU stored transposed, so that its slice read
        back is Fortran-contiguous) and the rest of each system in systems.pkl. map_factors reads them back."""
        import pickle
        from pathlib import Path
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        facs = [s["solver"].factors() for s in self._systems]
        n_inst, n = len(facs), facs[0]["lu"].shape[0]
        for name, shape, dtype in (("b", (n_inst, n, n), facs[0]["b"].dtype), ("lu", (n_inst, n, n), facs[0]["lu"].dtype),
                                   ("piv", (n_inst, n), facs[0]["piv"].dtype)):
            out = np.lib.format.open_memmap(folder / f"{name}.npy", mode="w+", dtype=dtype, shape=shape)
            for i, f in enumerate(facs):
                out[i] = f[name].T if name == "lu" else f[name]
            out.flush()
            del out
        rest = [dict({k: v for k, v in s.items() if k != "solver"}, te_upper=f["te_upper"], te_lower=f["te_lower"])
                for s, f in zip(self._systems, facs)]
        (folder / "systems.pkl").write_bytes(pickle.dumps({"factored_nodes": self._factored_nodes, "systems": rest},
                                                          protocol=pickle.HIGHEST_PROTOCOL))

    def map_factors(self, folder) -> bool:
        """Take the factored blade systems that save_factors wrote at this geometry, memory-mapped read-only:
        every process on a host that maps them shares one copy in the page cache, and none factors them again.
        False (nothing changed) if the folder holds none or systems of another size."""
        import pickle
        from pathlib import Path
        folder = Path(folder)
        try:
            stored = pickle.loads((folder / "systems.pkl").read_bytes())
            rest = stored["systems"]
            b, lu = (np.load(folder / f"{name}.npy", mmap_mode="r") for name in ("b", "lu"))
            # the pivots in memory (a few kB per instant): LAPACK's getrs through scipy crashes on a read-only
            # memory-mapped pivot array (scipy 1.17)
            piv = np.load(folder / "piv.npy")
        except (OSError, EOFError, ValueError, KeyError, TypeError, pickle.UnpicklingError):
            return False
        if (self.geometry is None or len(rest) != self.geometry.n_azimuth // self.rotor.n_blades or len(b) != len(rest)
                or not np.array_equal(stored["factored_nodes"], self.geometry.body)):  # factored at this geometry only
            return False
        self._systems = [dict({k: v for k, v in r.items() if k not in ("te_upper", "te_lower")},
                              solver=MorinoSolver.from_factors(b[i], lu[i].T, piv[i], r["te_upper"], r["te_lower"]))
                         for i, r in enumerate(rest)]
        self._factored_nodes = self.geometry.body.copy()
        return True

    def factor_systems(self):
        """Build and LU-factor the blade systems of every instant at the current geometry (also
        after unpickling a state stored without them, baseline_cache)."""
        if self.geometry is None:
            return
        t0 = time.perf_counter()
        self._systems = [self._bem_system(i) for i in range(self.geometry.n_azimuth // self.rotor.n_blades)]
        self._factored_nodes = self.geometry.body.copy()
        self.n_factorisations += len(self._systems)
        self.factor_s += time.perf_counter() - t0

    def _bem_sweep(self):
        g, w, st, rotor = self.geometry, self.wake, self.settings, self.rotor
        n, p, ncap = g.n_azimuth, g.n_body, g.caps.shape[1]
        npb = p + ncap
        if getattr(self, "phi", None) is None or self.phi.shape != (n, npb):
            self.phi = np.zeros((n, npb))
            self.u_far = np.zeros((n, p, 3))
        if self._systems is None:
            self.factor_systems()
        for sysm in self._systems:
            steps = sysm["steps"]
            u_i = self._bc_velocity([self._blade_lattice(s, first_ring=1) for s in steps], sysm["centroid"])
            sigma = ((sysm["v_b"] - rotor.v_inf - u_i) * sysm["normal"]).sum(1)
            phi = sysm["solver"].solve(sigma)
            for k, s in enumerate(steps):
                blk = slice(k * npb, (k + 1) * npb)
                self.phi[s] = phi[blk]
                self.u_far[s] = u_i[blk][:p]
                mu_new = phi[blk][g.te_upper] - phi[blk][g.te_lower]
                w.mu[s] += st.circulation_relaxation * (mu_new - w.mu[s])

    # ---- wake velocities ---------------------------------------------------------------------
    def _lattices(self, lattices, core_m, direct=None, core_of_age=None, age0=0):
        st = self.settings
        return LatticeTree(lattices, core_m, block=(st.block_ages, st.block_span),
                           far_ratio=st.far_field_ratio, direct=direct, core_of_age=core_of_age, age0=age0,
                           vatistas=core_of_age is not None and st.core_model == "vatistas")

    def _blade_lattice(self, s, first_ring=0, row0=None):
        """Wake lattice of step s, rolled up beyond rollup_age_deg: what the blade points see and what
        convects the markers (one roll-up for both)."""
        st = self.settings
        if st.rollup_age_deg < 0:
            return self.wake.lattice(s, first_ring=first_ring, row0=row0)
        ring = int(round(st.rollup_age_deg / 360.0 * st.n_azimuth))
        return self.wake.lattice(s, first_ring=first_ring, row0=row0, rollup_ring=ring, rollup_strip=self.rollup_strip())

    def rollup_strip(self) -> int:
        """The roll-up boundary: the strip of largest bound circulation averaged over the revolution, kept
        until another strip's exceeds it by ROLLUP_HYSTERESIS (one strip for every step and iteration)."""
        g = np.abs(self.wake.mu).mean(0)
        best = int(np.argmax(g))
        if self._rollup_strip is None or g[best] > ROLLUP_HYSTERESIS * g[self._rollup_strip]:
            self._rollup_strip = best
        return self._rollup_strip

    def core_at_age_m(self, age_steps, floor_m=None):
        """Core radius (m) of the wake velocity at blade points at wake age age_steps (steps): core_m, grown
        with age (BemSettings.core_growth), never below floor_m."""
        st, rotor = self.settings, self.rotor
        r0 = self.core_m if floor_m is None else max(self.core_m, floor_m)
        age = np.asarray(age_steps, float)
        if not st.core_growth:
            return np.full(age.shape, r0)
        # Bhagwat & Leishman (AIAA J. 38(2), 2000): Lamb's alpha, Squire's delta = 1 + a1 Gamma_v / nu
        gamma_v = float(np.abs(self.wake.mu).max(1).mean()) if self.wake is not None else 0.0
        nu = st.kinematic_viscosity_m2_s
        delta = 1.0 + 6.5e-5 * gamma_v / nu
        zeta_rad = age * 2 * np.pi / st.n_azimuth
        return np.sqrt(r0 * r0 + 4 * 1.25643 * delta * nu * zeta_rad / rotor.omega_rad_s)

    def _blade_point_velocity(self, lattices, targets, first_ring=0):
        """Wake velocity at blade points: blade_core_m on rings of age >= blade_core_min_age_deg, the
        physical core on the younger ones (ring sets superpose exactly, split at that age); the core
        model and its growth with age from the settings."""
        st = self.settings
        k = int(round(st.blade_core_min_age_deg / 360.0 * st.n_azimuth)) - first_ring

        def tree(lats, floor_m, age0):
            if st.core_model == "rankine" and not st.core_growth:
                return self._lattices(lats, max(self.core_m, floor_m))
            return self._lattices(lats, max(self.core_m, floor_m), age0=age0,
                                  core_of_age=lambda a: self.core_at_age_m(a, floor_m))

        if k <= 0 or self.blade_core_m == self.core_m:
            return tree(lattices, self.blade_core_m, first_ring).velocity(targets)
        young = [(m[:k + 1], g[:k]) for m, g in lattices]
        old = [(m[k:], g[k:]) for m, g in lattices]
        return (tree(young, self.core_m, first_ring).velocity(targets)
                + tree(old, self.blade_core_m, first_ring + k).velocity(targets))

    def _substep_rotations(self, n_sub):
        """(S, 3, 3) rotations about the shaft (hub z) through the sub-step centres of one azimuth step."""
        from ..geometry import hub_rotation
        return hub_rotation(((np.arange(n_sub) + 0.5) / n_sub - 0.5) * 2 * np.pi / self.settings.n_azimuth)

    def _substep_mean(self, lattices, points, first_ring, n_sub):
        """Wake velocity at points (..., 3) averaged over n_sub positions of the blade rotated through its step
        about the shaft, the wake held at the step, each velocity back in the step's blade frame."""
        rot = self._substep_rotations(n_sub)
        moved = np.einsum("aij,...j->a...i", rot, points)
        vel = self._blade_point_velocity(lattices, moved.reshape(-1, 3), first_ring=first_ring).reshape(moved.shape)
        return np.einsum("aji,a...j->...i", rot, vel) / n_sub

    def _bc_velocity(self, lattices, centroids):
        """Far-wake velocity u_I at the panel centroids of one instant (lattices from ring 1 on): the wake
        younger than gust_min_age_deg at the step, the older wake averaged over bc_substeps (gust_wake)."""
        st = self.settings
        if not st.gust_wake or st.bc_substeps <= 1:
            return self._blade_point_velocity(lattices, centroids, 1)
        k = max(int(round(st.gust_min_age_deg / 360.0 * st.n_azimuth)) - 1, 0)  # rings from ring 1 on
        old = [(m[k:], g[k:]) for m, g in lattices]
        out = self._substep_mean(old, centroids, 1 + k, st.bc_substeps)
        if k > 0:
            out += self._blade_point_velocity([(m[:k + 1], g[:k]) for m, g in lattices], centroids, 1)
        return out

    def _blade_segments(self, s):
        """Blade-1 doublets at step s as vortex rings (body lattice + end caps)."""
        g = self.geometry
        p = g.n_body
        a, b, gam = lattice_segments(g.nodes[s], self.phi[s, :p].reshape(g.nc, g.ns))
        caps = g.caps[s]  # ring of a ccw quad with strength mu: c0 -> c3 -> c2 -> c1
        ca = caps[:, [0, 3, 2, 1]]
        cb = caps[:, [3, 2, 1, 0]]
        cg = np.repeat(self.phi[s, p:], 4)
        return (np.concatenate([a, ca.reshape(-1, 3)]), np.concatenate([b, cb.reshape(-1, 3)]),
                np.concatenate([gam, cg]))

    def _wake_velocities(self):
        g, w, st = self.geometry, self.wake, self.settings
        n, nb = g.n_azimuth, self.rotor.n_blades
        young = np.arange(0, min(n, w.n_rings) + 1, st.wake_velocity_stride)
        old = np.arange(young[-1], w.n_rings + 1, st.wake_velocity_stride_old)
        ages = np.unique(np.concatenate([young, old, [w.n_rings]]))
        u = np.zeros_like(w.markers)
        for i in range(n // nb):
            steps = self._instant(i)
            if st.blade_in_wake == "lifting_line":
                segs = self._lattices([self._blade_lattice(s, row0=g.quarter_chord_m[s]) for s in steps],
                                      self.sheet_core_m)
            else:
                blades = [self._blade_segments(s) for s in steps]
                segs = self._lattices([self._blade_lattice(s) for s in steps], self.sheet_core_m,
                                      direct=tuple(np.concatenate(x) for x in zip(*blades)))
            # A rolled-up vortex's markers move with the velocity at their circulation centroid, so that the
            # vortex the blades meet is where the wake's own convection puts it (Betz: the centroid is kept).
            tgt = np.stack([self._blade_lattice(s)[0][:w.n_rings + 1][ages] for s in steps])
            vel = segs.velocity(tgt.reshape(-1, 3)).reshape(tgt.shape)
            for k, s in enumerate(steps):
                u[s][ages] = vel[k]
        if ages.size < w.n_rings + 1:  # linear interpolation in age between evaluated ages
            j = np.arange(w.n_rings + 1)
            hi = np.clip(np.searchsorted(ages, j), 1, ages.size - 1)
            lo = hi - 1
            t = ((j - ages[lo]) / (ages[hi] - ages[lo]))[None, :, None, None]
            u = u[:, ages[lo]] * (1 - t) + u[:, ages[hi]] * t
        return u

    def _section_inflow(self, targets=None):
        """Wake inflow (N, M, 3) at the kinematics sections (quarter chord) or at targets (N, M, 3).

        Choice: near + far wakes of all blades with the age-0 markers moved from the trailing edge
        to the quarter-chord line (bound vortex + trailed legs over the chord, Weissinger); the
        blade's own bound segment induces nothing on its own line (Rankine core), so this is the
        3D correction a 2D quasi-steady (Greenberg) section lacks.
        """
        g = self.geometry
        n, nb = g.n_azimuth, self.rotor.n_blades
        targets = g.section_qc_m if targets is None else targets
        out = np.zeros(targets.shape)
        for i in range(n // nb):
            steps = self._instant(i)
            tgt = np.stack([targets[s] for s in steps])
            vel = self._blade_point_velocity([self._blade_lattice(s, row0=g.quarter_chord_m[s]) for s in steps],
                                             tgt.reshape(-1, 3)).reshape(tgt.shape)
            for k, s in enumerate(steps):
                out[s] = vel[k]
        return out

    def _strip_inflow_at_sections(self):
        """Inflow at the strip control points (mid-strip quarter chord), linear in r to the
        kinematics stations (constant beyond the end strips).

        Choice: control points between the trailed legs, as in a vortex-lattice lifting line; a
        station near a leg (a span node) would see that discrete leg's core, not the sheet.
        """
        qc = self.geometry.quarter_chord_m
        return self._to_sections(self._section_inflow(0.5 * (qc[:, 1:] + qc[:, :-1])))

    def _to_sections(self, u):
        """Strip values (N, Ns, 3) at the mid-strip radii, linear in r to the kinematics stations."""
        g = self.geometry
        r_mid = 0.5 * (g.r_nodes_m[1:] + g.r_nodes_m[:-1])
        out = np.empty((u.shape[0], g.section_r_m.size, 3))
        for k in range(3):
            out[..., k] = np.array([np.interp(g.section_r_m, r_mid, row) for row in u[..., k]])
        return out

    def _strip_inflow_parts(self):
        """(attached, gust), each (N, Ns, 3) per strip: the wake younger than gust_min_age_deg at mid-strip
        quarter chord (as _strip_inflow_at_sections), and the older wake as the gust the section's
        circulatory lift sees: averaged along the chord with the thin-airfoil lift weighting
        (sectional_aero.lift_weighted_chord_points), and over inflow_substeps positions of the blade rotated
        through its step about the shaft, the wake held at the step (a box filter of one step).

        Choice: the sub-steps move the blade only: the wake older than gust_min_age_deg moves at the
        free-stream and induced speeds (~30 m/s), the blade at Omega r (~200 m/s)."""
        g, st = self.geometry, self.settings
        n, nb = g.n_azimuth, self.rotor.n_blades
        k = int(round(st.gust_min_age_deg / 360.0 * n))
        qc, te = g.quarter_chord_m, g.te_m
        mid_qc, mid_te = 0.5 * (qc[:, 1:] + qc[:, :-1]), 0.5 * (te[:, 1:] + te[:, :-1])
        chord = (mid_te - mid_qc) / 0.75  # leading edge -> trailing edge, length c
        xi, weight = lift_weighted_chord_points(st.gust_chordwise_points)
        points = (mid_qc - 0.25 * chord)[:, None] + xi[None, :, None, None] * chord[:, None]  # (N, nc, Ns, 3)
        attached, gust = np.zeros(mid_qc.shape), np.zeros(mid_qc.shape)
        for i in range(n // nb):
            steps = self._instant(i)
            lats = [self._blade_lattice(s, row0=qc[s]) for s in steps]
            if k > 0:
                tgt = np.stack([mid_qc[s] for s in steps])
                young = [(m[:k + 1], gm[:k]) for m, gm in lats]
                vel = self._blade_point_velocity(young, tgt.reshape(-1, 3)).reshape(tgt.shape)
                for j, s in enumerate(steps):
                    attached[s] = vel[j]
            old = [(m[k:], gm[k:]) for m, gm in lats]
            vel = self._substep_mean(old, np.stack([points[s] for s in steps]), k, st.inflow_substeps)
            mean = np.einsum("c,bcsi->bsi", weight, vel)  # (nb, Ns, 3)
            for j, s in enumerate(steps):
                gust[s] = mean[j]
        return attached, gust

    def lifting_line_loads(self):
        """Kutta-Joukowski strip forces F = rho mu (V_rel x dl) on blade 1's bound segments and the
        rotor thrust (N, along z) and induced power (W): P_i = -sum F . (u_wake + V_inf)."""
        g, rotor = self.geometry, self.rotor
        qc = g.quarter_chord_m
        mid = 0.5 * (qc[:, 1:] + qc[:, :-1])
        dl = qc[:, 1:] - qc[:, :-1]
        u = self._section_inflow(mid)
        v_sec = (np.roll(mid, -1, axis=0) - np.roll(mid, 1, axis=0)) / (2 * g.dt_s)
        v_rel = rotor.v_inf + u - v_sec
        force = rotor.density_kg_m3 * self.wake.mu[..., None] * np.cross(v_rel, dl)
        thrust = rotor.n_blades * force[..., 2].sum(1).mean()
        power = -rotor.n_blades * (force * (u + rotor.v_inf)).sum((1, 2)).mean()
        return dict(force_n=force, thrust_n=float(thrust), induced_power_w=float(power), inflow_m_s=u)

    # ---- outputs -----------------------------------------------------------------------------
    def surface_pressure(self, kinematics=None) -> SurfacePressureData:
        """Unsteady Bernoulli pressure on blade 1's panels at every step (air frame).

        Choice: the time derivative uses the scattered potential only; the incident (far-wake)
        potential is continuous through the thin blade and its rate loads both faces alike.
        """
        if self.geometry is None:
            if kinematics is None:
                raise RuntimeError("FreeWakeInflow.surface_pressure: call update(kinematics) first")
            self.update(kinematics)
        g, rotor = self.geometry, self.rotor
        n, p = g.n_azimuth, g.n_body
        pan = PanelSet(g.body.reshape(-1, 4, 3))
        cen = pan.centroid.reshape(n, g.nc, g.ns, 3)
        nrm = pan.normal.reshape(n, g.nc, g.ns, 3)
        phi = self.phi[:, :p]
        dphi_dt = (np.roll(phi, -1, axis=0) - np.roll(phi, 1, axis=0)) / (2 * g.dt_s)
        grad = surface_gradient(cen, nrm, phi.reshape(n, g.nc, g.ns)).reshape(n, p, 3)
        nrm = nrm.reshape(n, p, 3)
        v_ba = g.body_velocity_m_s - rotor.v_inf  # panel velocity relative to the air
        vn = (v_ba * nrm).sum(-1)
        u_t = self.u_far - (self.u_far * nrm).sum(-1)[..., None] * nrm
        v_air = grad + u_t + vn[..., None] * nrm
        pres = bernoulli_pressure(rotor.density_kg_m3, dphi_dt, v_air, v_ba)
        return SurfacePressureData(azimuth_rad=g.psi_rad.copy(), n_chordwise=g.nc, n_spanwise=g.ns,
                                   panel_centroid_m=cen.reshape(n, p, 3), panel_normal=nrm,
                                   panel_area_m2=pan.area.reshape(n, p)[0].copy(), pressure_pa=pres)

    def tip_vortex_path_m(self, step=0):
        """(n_rings + 1, 3) tip markers of blade 1's wake over age at the given step."""
        return self.wake.tip_path_m(step)


def _rel_rms(delta, ref):
    """RMS of delta over RMS of ref (max norms are dominated by blade-vortex contacts)."""
    return float(np.sqrt(np.mean(delta ** 2)) / max(np.sqrt(np.mean(ref ** 2)), 1e-12))


def _resample_to(values, psi_from, psi_to):
    """Periodic linear resampling of (N, ...) values from psi_from onto arbitrary psi_to."""
    psi_to = np.mod(np.asarray(psi_to, float), 2 * np.pi)
    n = psi_from.size
    if psi_to.size == n and np.allclose(psi_to, psi_from, atol=1e-9):
        return values.copy()
    x = psi_to / (2 * np.pi) * n
    k = np.floor(x).astype(int)
    t = (x - k).reshape((-1,) + (1,) * (values.ndim - 1))
    return values[k % n] * (1 - t) + values[(k + 1) % n] * t


def sectional_loads(surface: SurfacePressureData, geometry, rotor: BemRotor):
    """Strip normal force per unit span (N_psi, Ns) along the strip's upper-surface mean normal,
    strip radii (Ns,), and Cn M^2 = F'_n / (rho c a^2 / 2): the cross-check of the Greenberg loads."""
    n, nc, ns = surface.n_azimuth, surface.n_chordwise, surface.n_spanwise
    f = -(surface.pressure_pa[..., None] * surface.panel_normal * surface.panel_area_m2[None, :, None])
    f = f.reshape(n, nc, ns, 3).sum(1)
    up = surface.panel_normal.reshape(n, nc, ns, 3)[:, nc // 2:].sum(1)
    up /= np.linalg.norm(up, axis=-1, keepdims=True)
    qc = geometry.quarter_chord_m
    width = np.linalg.norm(qc[:, 1:] - qc[:, :-1], axis=-1)
    fn = (f * up).sum(-1) / width
    radius = 0.5 * (geometry.r_nodes_m[1:] + geometry.r_nodes_m[:-1])
    cn_m2 = fn / (0.5 * rotor.density_kg_m3 * rotor.chord_m * rotor.speed_of_sound_m_s ** 2)
    return radius, fn, cn_m2
