# BVISPL and OASPL on a horizontal observer plane.
std_msgs/Header header
uint32 revolution
uint32 control_step
float64 plane_z_m
float64[] x_m                  # [N_x]
float64[] y_m                  # [N_y]
float64[] bvispl_db            # [N_y x N_x]
float64[] oaspl_db             # [N_y x N_x]
