# HART II-like 40 % Bo105 model rotor: the paper's Section 4 default case.
# SI units; angles in degrees where the key says _deg.
case_name: hart2_default
rotor:
  radius_m: 2.0
  n_blades: 4
  chord_m: 0.121
  twist_deg: -8.0                 # linear over R
  twist_reference_r_over_r: 0.75  # choice: twist zero at 0.75 R, so collective = pitch at 0.75 R (HART II convention)
  root_cutout_m: 0.44             # 0.22 R: aerodynamic loads outboard of this
  clamp_radius_m: 0.15            # choice: hingeless blade clamped (cantilever) at this radius
  precone_deg: 2.5
  # The paper prints 190.12 rad/s: a typo (tip Mach 1.1, flap frequency below 1/rev).
  # 109.12 rad/s = 1042 rpm, tip speed 218 m/s, tip Mach 0.64.
  omega_rad_s: 109.12
flight:
  advance_ratio: 0.15             # V cos(alpha_s) / (Omega R); V about 32.9 m/s
  descent_angle_deg: 6.0          # represented by the shaft tilt (tunnel convention), informational
  shaft_tilt_deg: 5.4             # positive = tilted back
air:
  density_kg_m3: 1.2055
  speed_of_sound_m_s: 341.7
trim:
  enabled: true
  thrust_n: 3300.0
  initial_controls_deg: [5.0, 0.0, 0.0]   # collective, lateral cyclic (cos), longitudinal cyclic (sin)
  max_iterations: 25
  thrust_tolerance_n: 0.5         # stricter than the required 0.5 % of thrust (16.5 N)
  moment_tolerance_nm: 0.1        # stricter than the required 1 N m
airfoil:
  name: NACA 23012
  lift_slope_per_rad: 6.283185307179586   # thin-airfoil 2 pi (Prandtl-Glauert applied on top)
  zero_lift_angle_deg: -1.2       # NACA 23012 (Abbott & von Doenhoff)
  cm0: -0.010                     # quarter-chord moment at zero lift, NACA 23012
  cd0: 0.008                      # profile drag (in-plane loads, rotor torque)
section:                          # uniform along the flexible span; tuned to Table 1 (tools in structure.py)
  mass_kg_m: 1.30
  torsional_inertia_kg_m: 1.2e-3  # polar mass moment of inertia per length about the elastic axis
  flap_stiffness_n_m2: 2342.16
  lag_stiffness_n_m2: 4854.51
  torsion_stiffness_n_m2: 502.47
  elastic_axis_chord: 0.25        # elastic axis at the quarter chord (fraction of chord from the LE)
  cg_offset_chord: 0.0            # centre of gravity ahead of the elastic axis (fraction of chord)
  structural_damping_ratio: 0.01  # modal viscous damping of the in-vacuo modes
structure:
  n_flap_modes: 4
  n_lag_modes: 3
  n_torsion_modes: 2  # the paper controls and models the first two torsion modes; a 3rd (25/rev) would sit on the 24/rev control harmonic
  n_quadrature: 40
discretisation:
  n_azimuth: 180
  n_radial: 40
actuators:
  radius_m: [1.5, 1.8]            # 0.75 R and 0.90 R
solver:
  periodic_tolerance: 1.0e-9      # relative harmonic-balance residual (required < 1e-6)
  max_newton_iterations: 30
  inflow_tolerance: 1.0e-4        # relative change of the induced field between coupled passes (consistent with the trim tolerance)
  max_inflow_iterations: 30
bem:
  n_chordwise_per_surface: 15     # upper and lower surface each
  n_spanwise: 18
  n_wake_spirals: 2
  vortex_core_radius_m: 0.0121    # choice: 10 % chord Rankine core
  coupling_tolerance: 2.0e-2      # solver.inflow_tolerance for the free-wake inflow: RMS change of the free-wake inflow between coupled passes; the discrete tip vortices passing the blades keep it at ~1e-2 (measured 0.0198 after 6 passes, coarse), 1e-4 is for the smooth momentum/Drees models
  wake_iterations_per_pass: 3     # wake relaxations per coupling pass once a wake exists; the pass loop ends when wake (its own tolerance), blade response and trim have all converged
  rollup_age_deg: 30              # tip-vortex roll-up from 30 deg of wake age (Leishman, Ch. 10); with it the BVI events lie at psi 58 / 320 deg (HART II: near 50 / 305), without it (-1) the advancing one at psi 2 deg (docs/AIRLOADS.md)
hhc:                              # higher-harmonic root pitch added to the trim controls: amplitude cos(harmonic psi - phase)
  harmonic: 3                     # per rev (HART II: 3/rev)
  amplitude_deg: 0.0              # 0 = off (the baseline); HART II: 0.8
  phase_deg: 0.0                  # HART II: 300 (minimum noise), 180 (minimum vibration)
