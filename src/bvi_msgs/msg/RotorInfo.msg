# Static description of the simulated rotor (latched on /rotor/info).
std_msgs/Header header
string case_name
uint32 n_blades
float64 radius_m
float64 chord_m
float64 root_cutout_m
float64 omega_rad_s            # rotor angular speed (counter-clockwise seen from above)
float64 precone_rad
float64 shaft_tilt_rad         # positive = tilted back
string[] mode_name             # e.g. "lag 1", "flap 1", "torsion 1"
float64[] natural_frequency_hz # rotating natural frequencies, same order as mode_name
float64[3] freestream_velocity_m_s  # velocity of the air relative to the hub, hub axes
float64 speed_of_sound_m_s
float64 density_kg_m3
float64[] actuator_radius_m    # ATR concentrated-torque stations
uint32 n_azimuth               # azimuth steps per revolution
bool commands_authenticated    # the node applies only commands signed with this run's key
