# Multicyclic controller status after each control step.
std_msgs/Header header
uint32 control_step
float64[] u_rad                # [8]
float64[] z_db                 # [12]
float64 cost
float64 step_compute_s
bool converged
string state                   # e.g. "identifying", "settling", "controlling", "converged", "rejected"
string message
bool limited
bool step_halved
