# Active-twist torque law, a function of a blade's own azimuth, the same for every blade.
std_msgs/Header header
uint32 control_step
float64[] azimuth_rad          # [N_psi]
float64[] actuator_radius_m    # [2]
float64[] torque_nm            # [2 x N_psi]
float64[] u_rad                # [8] commanded twist harmonics
bool limited                   # a twist or torque limit was applied
string note
