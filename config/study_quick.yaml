# `bvi.py study --quick`: the same stages on the coarse case with a small identification (CI, < 10 min).
case: src/bvi_rotor_sim/config/hart2_coarse.yaml
bag_root: bags/study_quick
case_overrides: {}               # dotted keys of the case YAML (a generated case under <bag_root>/ is then run)
workers: 2
controller_overrides:            # each input alone at +-0.2 deg, 2 combined cases (as `demo --quick`)
  weights.wz_per_db2: [1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # BPF 6-9 only: the coarse case's 72 steps carry BPF content up to 72 / (2 x 4) = 9
  weights.wu_per_rad2: 1.0e8     # tuned on the coarse T at the mic under the window (62 dB/deg), as `demo --quick`
  identification.amplitudes_deg: [0.2]
  identification.n_combined: 2
stages:
  - name: baseline_full
    kind: open_loop
    model: full
    spectra: 2
    timeout_s: 3000
  - name: control_torsion_only
    kind: closed_loop
    model: torsion_only
    identification_model: torsion_only
    max_steps: 6                 # the trust region may undo a step and then needs more than 3 (demo --quick: 8)
    timeout_s: 1800
  - name: control_full
    kind: closed_loop
    model: full
    identification_model: torsion_only
    max_steps: 3
    timeout_s: 1800
  - name: control_full_paper_law # the paper's law (Eq. 6 step, fixed T) beside control_full's trust region + RLS T
    kind: closed_loop
    model: full
    identification_model: torsion_only
    max_steps: 3
    timeout_s: 1800
    controller_overrides:        # this stage only, on top of the study-level controller_overrides
      trust_region.step_control: paper
      adaptive.gradient_update: fixed
