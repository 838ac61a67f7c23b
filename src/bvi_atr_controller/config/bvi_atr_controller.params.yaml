# Parameters of the bvi_atr_controller node (python -m bvi_atr_controller.node --ros-args --params-file THIS).
bvi_atr_controller:
  ros__parameters:
    config_file: ""               # empty = src/bvi_atr_controller/config/controller.yaml
    config_overrides: ""          # YAML mapping of dotted keys, e.g. "{plant.model: full}"
    case_file: ""                 # must be the simulator's case
    plant: rotor                  # rotor | synthetic
    settling_revolutions: 1       # revolutions under a new command before z is measured
    max_steps: 0                  # 0 = the controller config's convergence.max_steps
    database: ""                  # empty = cache/identification/<key of every input>
    use_cached_database: true
    min_workers: 1
    wait_workers_s: 300.0
    case_timeout_s: 1800.0
    command_key_file: ""          # this run's command key (the launcher writes one); empty = commands unsigned
