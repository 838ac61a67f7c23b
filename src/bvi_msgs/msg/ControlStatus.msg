# Multicyclic controller status after each control step.
# The values of `state` (the controller core's bvi_atr_controller.states.ControlState):
string STATE_IDENTIFYING="identifying"
string STATE_SETTLING="settling"
string STATE_CONTROLLING="controlling"
string STATE_CONVERGED="converged"
string STATE_HALVING="halving"
string STATE_REJECTED="rejected"
string STATE_STEP_LIMIT="step_limit"
string STATE_FAULT="fault"
string STATE_FINISHED="finished"
std_msgs/Header header
uint32 control_step
float64[] u_rad                # [8]
float64[] z_db                 # [12]
float64 cost
float64 step_compute_s
bool converged
string state                   # one of the STATE_* constants above
string message
bool limited
bool step_halved
