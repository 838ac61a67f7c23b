"""Free-wake boundary-element aerodynamics (paper Sec. 2.2, Eq. 3).

free_wake.FreeWakeInflow  the InflowModel: update(kinematics), induced_velocity_m_s(),
                          surface_pressure(kinematics) -> SurfacePressureData, tip_vortex_path_m(),
                          lifting_line_loads(); FreeWakeInflow.from_case(case[, settings]).
settings.BemSettings      discretisation (paper defaults; BemSettings.coarse() for tests/demo).
settings.BemRotor         rotor data the BEM needs (BemRotor.from_case(case)).
biot_savart               Rankine-core segment kernels (textbook float64, fast float32 SoA) and the
                          two-level block-dipole lattice evaluation.
panels, morino, mesh      quad source/doublet influence, Morino solver, NACA 4/5-digit blade mesh.
wake, geometry, pressure  periodic wake markers/relaxation, blade mesh on the azimuth grid,
                          surface gradient + unsteady Bernoulli.
rigid.rigid_kinematics    BladeKinematics of a rigid blade (tests, benchmarks).
hover                     hover free wake (solve_hover, HOVER_SETTINGS) against momentum theory and
                          Landgrebe's generalised wake.

SurfacePressureData panel order: index c * n_spanwise + s, c = 0..n_chordwise-1 from the
trailing edge along the lower surface to the leading edge and back along the upper surface,
s = 0..n_spanwise-1 root to tip.
"""
