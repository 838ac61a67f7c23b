# Parameters of the bvi_acoustics node (python -m bvi_acoustics.node --ros-args --params-file THIS).
bvi_acoustics:
  ros__parameters:
    observers_file: ""            # empty = src/bvi_acoustics/config/observers.yaml
    plane: ""                     # empty = the observer file's default_plane (the paper's, 2.3 m below the hub)
    noise_map_every: 50           # /acoustics/noise_map every k revolutions
    noise_map_on_new_command: true
    map_n_x: 0                    # 0 = the plane's grid
    map_n_y: 0
    upsample: 0                   # 0 = the F1A core's default
    n_samples: 0                  # 0 = n_tau
    interpolate_segments: true    # a settling surface on the line of the last two evaluated in full: from their signals
