# `bvi.py study --quick`: the same stages on the coarse case with a small identification (CI, < 10 min).
case: src/bvi_rotor_sim/config/hart2_coarse.yaml
bag_root: bags/study_quick
# Choice: coupling of the free-wake BEM with the trim/aeroelastic loop to 2 % RMS change of the induced
# field in at most 6 passes (as tests/bem/test_descent_coupled.py): the case's 1e-4 is meant for the smooth
# momentum/Drees inflows (measured: one coarse full-model solve with it had not finished after 18 min on the
# shared 2 cores). The stages run the case generated under <bag_root>/ (its header names the source).
case_overrides:
  solver.inflow_tolerance: 2.0e-2
  solver.max_inflow_iterations: 6
workers: 2
controller_overrides:            # each input alone at +-0.2 deg, 2 combined cases (as `demo --quick`)
  identification.amplitudes_deg: [0.2]
  identification.n_combined: 2
stages:
  - name: baseline_full
    kind: open_loop
    model: full
    spectra: 2
    timeout_s: 1500
  - name: control_torsion_only
    kind: closed_loop
    model: torsion_only
    identification_model: torsion_only
    max_steps: 3
    timeout_s: 1800
  - name: control_full
    kind: closed_loop
    model: full
    identification_model: torsion_only
    max_steps: 3
    timeout_s: 1800
