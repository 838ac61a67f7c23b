# Observers for bvi_acoustics, hub axes (x aft, y starboard/advancing, z up), metres.
# The controller microphone is always first (the controller reads BPF harmonics 6-17 there).
microphones:
  # Rear end of the left (port, y < 0, retreating-side) skid, "just below the retreating side region
  # of the disk rotor affected by strong BVI, where the controller is actuated" (paper Sec. 3).
  # Choice: directly below the control window's centre, psi = 290 deg, at the monitored section
  # r = 0.87 R (x = r cos psi, y = r sin psi), at skid depth 1.2 m: the paper's functional statement
  # outranks a Bo105 skid geometry. The earlier (0.8, -0.5, -1.2) m (0.47 R, psi 328 deg, from that
  # geometry) sits inboard of the BVI: the default loop cut BVISPL there by 0.41 dB and raised it
  # behind the rotor by 0.46 dB (mean, x > R); per-input re-solves put its BVISPL gradient nearly
  # orthogonal (cos 0.20) to that of the region behind the rotor. Fixed to the hub/fuselage.
  - name: controller_mic
    position_m: [0.60, -1.64, -1.2]
  # Mirror on the right (advancing-side) skid, as used by Patt et al. (for comparison only).
  - name: right_skid_mic
    position_m: [0.60, 1.64, -1.2]
planes:
  # frame "wind": the plane is horizontal in wind-tunnel axes (contains the freestream direction
  # and the hub y axis; tilted with the shaft relative to the hub disc), as for the HART II
  # traverse; x_m/y_m/plane_z_m are then wind-axis coordinates about the hub centre. In hover
  # (no freestream) wind axes fall back to hub axes. frame "hub": hub axes.
  paper:          # the paper's Sec. 4.2 plane, 2.3 m below the hub (extent as HART II)
    plane_z_m: -2.3
    x_range_m: [-4.0, 4.0]
    y_range_m: [-2.7, 2.7]
    n_x: 17          # 0.5 m in x
    n_y: 13          # 0.45 m in y: 13 points span [-2.7, 2.7] (a 0.5 m step does not fit it)
    frame: wind
  hart2:          # HART II microphone traverse: 2.215 m below the hub, 17 x 13 points
    plane_z_m: -2.215
    x_range_m: [-4.0, 4.0]
    y_range_m: [-2.7, 2.7]
    n_x: 17          # 0.5 m in x
    n_y: 13          # 0.45 m in y: 13 points span [-2.7, 2.7] (a 0.5 m step does not fit it)
    frame: wind
default_plane: paper
