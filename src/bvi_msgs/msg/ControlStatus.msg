# Multicyclic controller status after each control step.
# The values of `state` (the controller core's bvi_atr_controller.states.ControlState):
string STATE_IDENTIFYING="identifying"
string STATE_SETTLING="settling"
string STATE_CONTROLLING="controlling"
string STATE_CONVERGED="converged"
string STATE_STEP_UNDONE="step_undone"
string STATE_REJECTED="rejected"
string STATE_STEP_LIMIT="step_limit"
string STATE_FAULT="fault"
string STATE_FINISHED="finished"
string STATE_HOLDING="holding"
std_msgs/Header header
uint32 control_step
float64[] u_rad                # [n_u] (8 for the paper's one window)
string[] u_labels              # [n_u] name of each u_rad entry (as AtrCommand.u_labels)
float64[] z_db                 # [n_z] (12 per microphone)
string[] z_labels              # [n_z] "<microphone>.bpf<k>" of each z_db entry
float64 cost                   # J = z'Wz z + u'Wu u of z_db at the command it was measured with
float64 cost_output            # z'Wz z
float64 cost_control           # u'Wu u
float64 predicted_cost         # J the controller's model predicts at the command it sends now
float64 cost_ratio             # measured / predicted J decrease of the step just judged (NaN: none)
float64 best_cost              # J of the best measured point (where the next step starts)
float64 trust_radius_rad       # bound on the step from the best point (inf: the paper's unbounded step)
float64 step_compute_s
bool converged
string state                   # one of the STATE_* constants above
string message
bool limited
bool step_undone               # the step missed its predicted decrease: back to the best point
bool gradient_updated          # the adaptive gradient took this measurement
string database                # identification database the gradient came from (path stem, without .npz/.json); empty before it is known
