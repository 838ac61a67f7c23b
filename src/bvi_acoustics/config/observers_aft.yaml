# The default observers plus three microphones behind the rotor, for a controller that weighs the region aft
# of the disc in J (config/study.yaml, stage control_aft_mics). Hub axes (x aft, y starboard / advancing,
# z up), metres. Choice: on the paper's plane depth, 2.3 m below the hub, at x = 1.25 R = 2.5 m (R = 2 m),
# inside the region x > R where the study reports the mean BVISPL change behind the rotor, at y = -1.0, 0
# and +1.0 m (port, centre line, starboard).
extends: observers.yaml
microphones:
  - name: aft_port_mic
    position_m: [2.50, -1.0, -2.3]
  - name: aft_centre_mic
    position_m: [2.50, 0.0, -2.3]
  - name: aft_starboard_mic
    position_m: [2.50, 1.0, -2.3]
