# Multicyclic ATR controller defaults (paper Sec. 3-4.1). Angles in deg where the key says so, else SI.
windows:                      # Hann windows; u = cos/sin of each window's harmonics, the windows' u concatenated
  - label: retreating         # the paper's: the retreating-side BVI under the controller microphone
    start_deg: 260.0
    end_deg: 320.0
    harmonics: [4, 5]         # 24/rev and 30/rev for a 60 deg window
    n_coordinates: 2          # first two torsional Lagrangian coordinates (the same for every window)
outputs:
  bpf_harmonics: [6, 17]      # z = SPL (dB) of BPF harmonics 6..17 at each microphone (12 values each)
  microphones: [controller_mic]   # names in the observer file (plant.observers_file); z concatenates them in this order
weights:                      # J = z'Wz z + u'Wu u; scalar or a list of diagonal values
  wz_per_db2: 1.0
  microphone_weights: [1.0]   # one per outputs.microphones: scales that microphone's block of Wz
  wu_per_rad2: 2.0e8           # paper-resolution rotor, mic under the window (|T| ~ 7100 dB/rad at BPF 6-17): the loop on the identified model settles at max |u| 0.14 deg, inside the identified +-0.2 deg; measured in the default study: 5 steps, -2.50 dB BVISPL at the mic, twist 0.55 deg; 1e8 took u past 0.2 deg and J oscillated (ROS loop, 6 steps); --quick uses 1e8 (coarse T)
convergence:
  du_tol_rad: 1.0e-5          # |u_n - u_(n-1)| (2-norm), about 5.7e-4 deg
  dj_tol_rel: 1.0e-3          # |J_n - J_(n-1)| / J_(n-1)
  max_steps: 30
safety:
  max_twist_deg: 1.0          # peak |increment| of every torsion coordinate (free higher modes too, via the inverse)
  max_torque_nm: 300.0        # peak |torque| per actuator; no published value: the paper's Table 2 u needs about 120 N m (hart2 cases)
trust_region:                 # step control (trust_region.py; Nocedal & Wright Alg. 4.1); step_control: paper = the unbounded Eq. 6 step
  step_control: trust_region
  initial_radius_deg: 0.2     # ||u_n - u_best|| (2-norm of the 8 coefficients); choice: the identification amplitude, where T was measured
  max_radius_deg: 1.0         # the twist limit
  accept_ratio: 0.1           # measured / predicted J decrease below this: the step is undone (back to the best point)
  shrink_ratio: 0.25          # below this: radius = shrink_factor x the step
  expand_ratio: 0.75          # above this with the step on the radius: radius doubled
  shrink_factor: 0.25
adaptive:                     # online update of T from the loop's measurements (adaptive.py)
  gradient_update: rls        # rls: T = T_identified + C, C by recursive least squares; fixed: the identified T (the paper)
  forgetting: 0.9             # a measurement's weight falls to 1/e after 10 steps
  prior_step_deg: 0.05        # P0 = I / this^2: a step much larger than it fits its secant dz = T du almost exactly
  min_step_deg: 0.005         # smaller steps do not update T (solver noise ~0.05 dB would dominate the secant)
  max_relative_change: 1.0    # |C| <= this x |T_identified| (Frobenius), else the update is rejected
  max_condition: 1.0e12       # of T'Wz T + Wu, else the update is rejected
  min_signal_to_noise: 2.0    # |T du| below this x the noise of a measured difference (the identification's fit residual): no update
identification:
  degree: 2                   # least-squares polynomial degree of each z_i in each u_j
  amplitudes_deg: [0.1, 0.2]  # each input alone at +- these amplitudes
  n_combined: 4               # combined cases (all inputs, fixed random signs) to check superposition
  combined_amplitude_deg: 0.1
  combined_seed: 6
  database: databases/atr_identification   # path stem (.npz + .json), relative to the working directory
inverse:
  include_baseline_residual: true   # torques realise baseline + increment (the residual of the baseline in Eq. 2 is commanded too)
plant:
  model: torsion_only         # rotor model of the open-loop database and the synthetic closed loop
  observers_file: ""          # observer YAML whose first microphone the plant hears (empty: the acoustics package's); give the acoustics node the same file
