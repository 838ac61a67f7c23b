# The paper's Section 4 study (python3 bvi.py study). Paths relative to the repository root.
# Every stage is one (or two) `bvi.py run` launches: nodes in processes, recorded to <bag_root>/<stage>.
case: src/bvi_rotor_sim/config/hart2_default.yaml
bag_root: bags/study
case_overrides: {}               # dotted keys of the case YAML (a generated case under <bag_root>/ is then run)
workers: 2                       # identification worker processes
controller_overrides: {}         # dotted keys of the controller YAML, for every closed-loop stage
stages:
  - name: baseline_full          # Sec. 4.1, Figs 3-4: trimmed, uncontrolled, complete aeroelastic model
    kind: open_loop              # rotor + acoustics + recorder, stopped after the first noise map
    model: full
    spectra: 2                   # controller-microphone spectra to record before stopping
    timeout_s: 3600               # the complete rotor from rest with the acoustics: 10 min
  - name: control_torsion_only   # Sec. 4.2, Figs 5-8, Table 2
    kind: closed_loop
    model: torsion_only          # rotor node model
    identification_model: torsion_only  # model of the open-loop database (T) and of the plant
    max_steps: 0                 # 0 = the controller config's convergence.max_steps
    timeout_s: 10800              # 37 identification cases take 73 min with start-up, then up to 30 steps of 2-2.5 min each (5400 s ended after 4 steps)
  - name: control_full           # Sec. 4.3, Figs 9-12, Table 3: T identified on the only-torsion model
    kind: closed_loop
    model: full
    identification_model: torsion_only
    max_steps: 0
    timeout_s: 10800              # up to 30 steps of the complete rotor (2-4 min each), after the identification if its database is not cached
  - name: control_full_paper_law # the paper's law (Eq. 6 step, fixed T) beside control_full's trust region + RLS T
    kind: closed_loop
    model: full
    identification_model: torsion_only
    max_steps: 0
    timeout_s: 10800
    controller_overrides:        # this stage only, on top of the study-level controller_overrides
      trust_region.step_control: paper
      adaptive.gradient_update: fixed
  - name: control_both_sides     # beyond the paper (its outlook): a second window and microphone for the advancing side
    kind: closed_loop
    model: torsion_only
    identification_model: torsion_only
    max_steps: 0
    timeout_s: 18000              # twice the identification cases of control_torsion_only (16 inputs: 69 cases, about 130 min)
    controller_overrides:
      windows:
        - {label: retreating, start_deg: 260.0, end_deg: 320.0, harmonics: [4, 5], n_coordinates: 2}
        # choice: the retreating window mirrored about the x axis (psi 70 deg, under right_skid_mic, as
        # controller_mic sits under psi 290 deg), same width and harmonics
        - {label: advancing, start_deg: 40.0, end_deg: 100.0, harmonics: [4, 5], n_coordinates: 2}
      outputs.microphones: [controller_mic, right_skid_mic]
      weights.microphone_weights: [1.0, 1.0]
  - name: control_aft_mics       # beyond the paper: J weighs the controller microphone and three points behind the rotor
    kind: closed_loop
    model: torsion_only
    identification_model: torsion_only
    max_steps: 0
    timeout_s: 10800              # its own database (other microphones in z): 37 cases
    observers: src/bvi_acoustics/config/observers_aft.yaml
    controller_overrides:
      outputs.microphones: [controller_mic, aft_port_mic, aft_centre_mic, aft_starboard_mic]
      # choice: the three aft points share the controller microphone's weight (1/3 each), so J's noise term
      # keeps the scale that weights.wu_per_rad2 was tuned for
      weights.microphone_weights: [1.0, 0.3333, 0.3333, 0.3333]
