# Surface pressure on blade 1 over one periodic revolution, hub axes, deformed and pitched.
# Blade k (0..N_b-1) at the instant blade 1 is at step i has blade 1's data at step i + k N_psi / N_b.
std_msgs/Header header
uint32 revolution
uint32 control_step
uint32 n_azimuth
uint32 n_chordwise             # panels around the section (upper + lower)
uint32 n_spanwise
float64[] azimuth_rad          # [N_psi]
float64[] panel_centroid_m     # [N_psi x N_p x 3], N_p = n_chordwise * n_spanwise
float64[] panel_normal         # [N_psi x N_p x 3] unit, outward
float64[] panel_area_m2        # [N_p]
float64[] pressure_pa          # [N_psi x N_p] gauge pressure p - p0
