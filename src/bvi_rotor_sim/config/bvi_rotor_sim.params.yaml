# Parameters of the bvi_rotor_sim node (python -m bvi_rotor_sim.node --ros-args --params-file THIS).
bvi_rotor_sim:
  ros__parameters:
    case_file: ""                 # empty = src/bvi_rotor_sim/config/hart2_default.yaml
    model: torsion_only           # full | torsion_only
    pace: 0.0                     # revolutions at pace x real time (1 = real time, 57.6 ms apart); 0 = as fast as possible
    revolution_period_s: 0.05     # pace 0: wall-clock pause between revolution ticks
    max_revolutions: 0            # 0 = run until stopped
    inflow: free_wake             # free_wake (BEM, gives the surface pressure) | uniform | drees
    publish_surface: true
    wait_for_subscribers: 0       # before revolution 0, wait for this many /rotor/blade_state subscribers
    wait_for_surface_subscribers: 0  # and for this many matched /rotor/surface_pressure subscribers
    wait_for_reader_nodes: ""     # and until these nodes (comma-separated) subscribe to both topics
    wait_for_subscribers_s: 30.0
    surface_every: 200            # surface pressure on the first revolution of a new solution and every k-th
    idle_after_revolutions: 100   # pace 0: revolutions of one solution at revolution_period_s, then ...
    idle_period_s: 5.0            # ... one tick every idle_period_s until the next command (bounds the bag)
    solver_nice: 10               # the solver process's priority offset: the paced loop comes first
    command_key_file: ""          # this run's command key (the launcher writes one); empty = commands unchecked
