"""BEM discretisation settings and the rotor data the BEM needs."""
from dataclasses import dataclass, replace

import numpy as np


@dataclass(frozen=True)
class BemSettings:
    """Paper Sec. 4 defaults: 15+15 chordwise, 18 spanwise, 180 steps, 2-spiral wake."""

    n_chordwise_per_side: int = 15
    n_spanwise: int = 18
    n_azimuth: int = 180
    n_spirals: int = 2
    # Choice: Rankine core 0.1 c (HART II PIV tip-vortex cores ~0.1 c at BVI ages); it also
    # spans the wake-panel size at the tip (0.55 c per 2 deg step), keeping the sheet regular.
    core_radius_chords: float = 0.1
    # Choice: the wake's self-convection (free-wake marker velocities) uses a larger Rankine core,
    # this factor times the tip marker spacing along age (Omega R 2 pi / N), never below the
    # physical core: a discrete vortex sheet needs a desingularisation of the order of its spacing
    # (Krasny's delta), or it turns chaotic. Blade boundary condition and inflow: physical core.
    sheet_core_factor: float = 1.0
    # Rankine core (chords) of the wake velocity at blade points (BEM boundary condition, section
    # inflow) where it exceeds the physical core; 0: the physical core. Choice: 0 by default (BVI
    # miss distances ~0.5 c must stay resolved); the coarse hover test uses 0.5 c on wake older than
    # 45 deg: the previous blade's vortex passes ~2 cm under the next blade as a chain of 1.4 c straight
    # segments (kappa 1.06 with the physical core, 1.15 with 0.5 c from 45 deg on; bem/hover.py).
    blade_core_chords: float = 0.0
    # ... applied to wake of this age (deg) and older; the younger wake keeps the physical core (0: all
    # ages). Choice for hover: half the blade spacing, so a blade's own trailed legs next to its tip
    # strips keep the physical core (tip loss) while the previous blade's vortex gets the wide one.
    blade_core_min_age_deg: float = 0.0
    # Blades in the free-wake velocity: "lifting_line" (bound vortex at the quarter chord, wake
    # attached to it; choice: compact, no spurious surface-doublet velocities at markers passing
    # a blade) or "panels" (surface doublets as vortex rings).
    blade_in_wake: str = "lifting_line"
    # Far-wake closure: the last free spiral repeated this many times, each copy shifted by that
    # spiral's displacement over one revolution of age averaged over the azimuth steps (constant
    # descent, no further contraction), as sources only. Choice: 0 in forward flight (the paper's 2-spiral wake, carried
    # ~2 R aft); hover needs it, its wake stays under the disc (bem/hover.py).
    far_wake_closure_spirals: int = 0
    airfoil: str = "23012"
    free_wake: bool = True
    max_iterations: int = 12  # wake relaxations in an update() that starts from a prescribed wake
    # Choice: an update() from an existing wake (the coupling passes of solve_rotor, re-solves)
    # relaxes it this many times only: wake, blade response and trim then converge together in the
    # coupling loop (which also requires the wake's own tolerance) instead of the wake converging
    # in every pass against a blade response that is about to change.
    iterations_per_pass: int = 3
    wake_relaxation: float = 0.5
    circulation_relaxation: float = 1.0  # under-relaxation of the trailing-edge jumps per sweep
    # Choice: one BEM sweep per wake relaxation, TE jumps not under-relaxed. Measured (coarse preset,
    # HART II-like descent): the same iteration counts as 3 sweeps at 0.5 (16 fresh, 9 re-solve),
    # TE jumps within 0.2 % RMS and markers within 1.3 mm RMS of it, a third of the sweep cost.
    # Hover (wake under the disc) needs 3 sweeps at 0.5 (bem/hover.py).
    bem_sweeps: int = 1
    # RMS change per iteration: wake markers (over R; 5e-3 R = 1 cm < the core) and TE jumps.
    # Choice: the markers' change is taken over the first revolution of wake age, the wake that
    # passes the blades and sets the miss distances; the older spirals (reported as d_wake_old)
    # drift 5-8x more per iteration and would take ~2x the iterations (measured: coarse grid,
    # 2 spirals, descent: first revolution below 5e-3 after 15 iterations, the whole wake after 27).
    tolerance: float = 5e-3
    # ... and the markers' RMS change over the first revolution of age at most this fraction of the core
    # radius at blade points (core_radius_chords, its value at age 0), so that the miss distances are
    # converged to a fraction of the core that shapes the BVI pulse; 0: the tolerance alone.
    wake_tolerance_core_fraction: float = 0.0
    # ... measured over the markers of the first revolution that lie over the disc ("disc": horizontal distance
    # from the shaft at most R + one chord, where a blade can meet them) or over all of it ("first_revolution").
    # Choice: "disc". On the converged default wake the RMS change over the disc falls ~0.8 per iteration while
    # that over the whole first revolution stays at ~2e-3 R: >90 % of it lies on the few strongest tip vortices
    # (shed at psi 6-20 deg) drifting 1-2 R downstream of the disc, which no blade meets (docs/AIRLOADS.md).
    wake_tolerance_core_region: str = "disc"
    # Free-wake velocities evaluated on every n-th wake age and interpolated linearly in age:
    # wake_velocity_stride over the first revolution of age (where the blades meet the tip vortices),
    # wake_velocity_stride_old beyond (choice: the older spirals lie >= 1 revolution behind and below
    # the disc, smooth in age; a quarter fewer marker evaluations at 2 spirals).
    wake_velocity_stride: int = 2
    wake_velocity_stride_old: int = 4
    # Choice: update() keeps the LU-factored blade systems while no blade node moved more than this
    # (chords) since they were factored; only the right-hand side (normals, body velocities, far
    # wake) is rebuilt. The matrix is invariant under rigid blade motion and elastic/control
    # changes between coupling passes are near-rigid section rotations. 0: refactor every update.
    refactor_tolerance_chords: float = 0.01
    # Precision of the stored blade systems (source matrix and LU factors): "float32" or "float64". Choice:
    # float32, half the memory of every process's factors and 1.7x faster LU; on the converged default wake the
    # potentials differ from float64 by 1.6e-5 RMS (cond_1(A) ~ 1e3), the surface pressure by 2.1e-5, the
    # controller microphone's z by 0.003 dB, the plane BVISPL by 0.001 dB (BENCHMARKS.md factor_precision).
    factor_precision: str = "float32"
    far_factor: float = 5.0  # panel influence: point singularity beyond this many diameters
    # Biot-Savart of the wake by a tree code (lattice_tree.py): leaves of block_ages x block_span
    # rings summed directly near a target, a node's ring dipole + quadrupole + octupole beyond
    # far_field_ratio node radii of a whole target group (0: all direct). Measured side by side on
    # instant 0 of the converged default wake against every segment direct: ratio 2 gives 0.41 % RMS
    # velocity error at the markers and 0.71 % at the blade points, in 187 ms and 24 ms; the earlier
    # per-target dipole + quadrupole tree at ratio 4: 0.73 % / 0.74 % in 403 ms / 77 ms.
    # The wake of age >= gust_min_age_deg at the sections as a gust (free_wake.py): averaged over
    # gust_chordwise_points along the chord (thin-airfoil lift weighting) and over inflow_substeps of the
    # blade's rotation within each step; False: all wake as one point sample at mid-strip quarter chord.
    gust_wake: bool = False
    gust_min_age_deg: float = 45.0
    gust_chordwise_points: int = 4
    inflow_substeps: int = 8
    # Sub-steps of the same average for the older wake's velocity in the BEM boundary condition (gust_wake),
    # so that the surface pressure the acoustics gets is not aliased either; 1: point samples.
    bc_substeps: int = 4
    # Core of the wake velocity at blade points (BEM boundary condition, section inflow): "rankine" (the
    # paper's) or "vatistas" (n = 2, smooth); core_growth: radius sqrt(r0^2 + 4 alpha delta nu zeta / Omega)
    # from r0 = core_radius_chords at age 0 (Bhagwat & Leishman, AIAA J. 38(2), 2000: alpha = 1.25643,
    # delta = 1 + a1 Gamma_v / nu, a1 = 6.5e-5, Gamma_v the largest bound circulation); rollup_age_deg >= 0:
    # the trailed wake rolls up into one tip vortex from this age on (wake.roll_up), < 0: never.
    core_model: str = "rankine"
    core_growth: bool = False
    rollup_age_deg: float = -1.0
    kinematic_viscosity_m2_s: float = 1.5e-5
    far_field_ratio: float = 2.0
    block_ages: int = 3
    block_span: int = 3

    @classmethod
    def coarse(cls, **kw):
        """Coarse preset for tests and the quick demo (selected explicitly, never silently)."""
        base = dict(n_chordwise_per_side=6, n_spanwise=8, n_azimuth=72, n_spirals=1,
                    wake_velocity_stride=1, wake_velocity_stride_old=1)
        base.update(kw)
        return cls(**base)

    def with_(self, **kw):
        return replace(self, **kw)

    def validate(self, n_blades):
        checks = [("n_chordwise_per_side", self.n_chordwise_per_side >= 2, ">= 2"),
                  ("n_spanwise", self.n_spanwise >= 2, ">= 2"),
                  ("n_azimuth", self.n_azimuth >= 8 and self.n_azimuth % n_blades == 0,
                   f">= 8 and a multiple of n_blades = {n_blades}"),
                  ("n_spirals", self.n_spirals >= 1, ">= 1"),
                  ("far_wake_closure_spirals", 0 <= self.far_wake_closure_spirals <= 50, "in [0, 50]"),
                  ("core_radius_chords", 0.0 < self.core_radius_chords < 1.0, "in (0, 1)"),
                  ("blade_core_chords", 0.0 <= self.blade_core_chords < 2.0, "in [0, 2)"),
                  ("blade_core_min_age_deg", 0.0 <= self.blade_core_min_age_deg < 360.0 * self.n_spirals,
                   f"in [0, {360 * self.n_spirals}) (the free wake's age)"),
                  ("sheet_core_factor", 0.0 <= self.sheet_core_factor <= 3.0, "in [0, 3]"),
                  ("max_iterations", self.max_iterations >= 1, ">= 1"),
                  ("iterations_per_pass", self.iterations_per_pass >= 1, ">= 1"),
                  ("bem_sweeps", self.bem_sweeps >= 1, ">= 1"),
                  ("wake_relaxation", 0.0 < self.wake_relaxation <= 1.0, "in (0, 1]"),
                  ("circulation_relaxation", 0.0 < self.circulation_relaxation <= 1.0, "in (0, 1]"),
                  ("tolerance", self.tolerance > 0.0, "> 0"),
                  ("wake_tolerance_core_fraction", 0.0 <= self.wake_tolerance_core_fraction <= 10.0, "in [0, 10]"),
                  ("wake_tolerance_core_region", self.wake_tolerance_core_region in ("disc", "first_revolution"),
                   "'disc' or 'first_revolution'"),
                  ("wake_velocity_stride", self.wake_velocity_stride >= 1, ">= 1"),
                  ("wake_velocity_stride_old", self.wake_velocity_stride_old >= 1, ">= 1"),
                  ("refactor_tolerance_chords", 0.0 <= self.refactor_tolerance_chords <= 0.1, "in [0, 0.1]"),
                  ("factor_precision", self.factor_precision in ("float32", "float64"), "'float32' or 'float64'"),
                  ("far_factor", self.far_factor >= 2.0, ">= 2"),
                  ("far_field_ratio", self.far_field_ratio == 0 or self.far_field_ratio >= 2.0, "0 or >= 2"),
                  ("gust_min_age_deg", 0.0 <= self.gust_min_age_deg < 360.0 * self.n_spirals,
                   f"in [0, {360 * self.n_spirals}) (the free wake's age)"),
                  ("gust_chordwise_points", self.gust_chordwise_points >= 1, ">= 1"),
                  ("inflow_substeps", self.inflow_substeps >= 1, ">= 1"),
                  ("bc_substeps", self.bc_substeps >= 1, ">= 1"),
                  ("core_model", self.core_model in ("rankine", "vatistas"), "'rankine' or 'vatistas'"),
                  ("rollup_age_deg", self.rollup_age_deg < 360.0 * self.n_spirals, f"< {360 * self.n_spirals}"),
                  ("kinematic_viscosity_m2_s", self.kinematic_viscosity_m2_s > 0.0, "> 0"),
                  ("block_ages", self.block_ages >= 1, ">= 1"),
                  ("block_span", self.block_span >= 1, ">= 1"),
                  ("blade_in_wake", self.blade_in_wake in ("lifting_line", "panels"), "'lifting_line' or 'panels'")]
        for name, ok, allowed in checks:
            if not ok:
                raise ValueError(f"BemSettings.{name} = {getattr(self, name)!r}: allowed {allowed}")


@dataclass(frozen=True)
class BemRotor:
    """Rotor data for the BEM (hub axes: x aft, y starboard, z up; SI)."""

    n_blades: int
    radius_m: float
    chord_m: float
    root_cutout_m: float
    omega_rad_s: float
    freestream_velocity_m_s: tuple  # velocity of the air relative to the hub
    density_kg_m3: float
    speed_of_sound_m_s: float = 340.0

    def __post_init__(self):
        v = np.asarray(self.freestream_velocity_m_s, dtype=float)
        checks = [("n_blades", self.n_blades >= 1, ">= 1"),
                  ("radius_m", self.radius_m > 0, "> 0"),
                  ("chord_m", 0 < self.chord_m < self.radius_m, "in (0, radius_m)"),
                  ("root_cutout_m", 0 <= self.root_cutout_m < self.radius_m, "in [0, radius_m)"),
                  ("omega_rad_s", self.omega_rad_s > 0, "> 0 (counter-clockwise from above)"),
                  ("freestream_velocity_m_s", v.shape == (3,) and np.all(np.isfinite(v)), "3 finite values"),
                  ("density_kg_m3", self.density_kg_m3 > 0, "> 0"),
                  ("speed_of_sound_m_s", self.speed_of_sound_m_s > 0, "> 0")]
        for name, ok, allowed in checks:
            if not ok:
                raise ValueError(f"BemRotor.{name} = {getattr(self, name)!r}: allowed {allowed}")

    @property
    def v_inf(self):
        return np.asarray(self.freestream_velocity_m_s, dtype=float)

    @classmethod
    def from_case(cls, case):
        """The BEM's rotor data of a RotorCase."""
        r, air = case.rotor, case.air
        return cls(n_blades=r.n_blades, radius_m=r.radius_m, chord_m=r.chord_m, root_cutout_m=r.root_cutout_m,
                   omega_rad_s=r.omega_rad_s, freestream_velocity_m_s=tuple(np.asarray(case.freestream_velocity_m_s, float)),
                   density_kg_m3=air.density_kg_m3, speed_of_sound_m_s=air.speed_of_sound_m_s)
