# Active-twist torque law, a function of a blade's own azimuth, the same for every blade.
std_msgs/Header header
uint32 control_step
float64[] azimuth_rad          # [N_psi]
float64[] actuator_radius_m    # [2]
float64[] torque_nm            # [2 x N_psi]
float64[] u_rad                # [n_u] commanded twist harmonics (8 for the paper's one window)
string[] u_labels              # [n_u] name of each u_rad entry: "phiI_4C" (one window) or "<window>.phiI_4C"
bool limited                   # a twist or torque limit was applied
string note
# Command authentication (docs/WIRE.md, "Command authentication"): HMAC-SHA256 with the run's key over
# every field of this message except auth_tag; the rotor node drops a command that fails the check.
string run_id                  # the run the command belongs to (random per run, from the key file)
uint64 sequence                # strictly increasing within a run: a replayed or reordered command is dropped
uint8[] auth_tag               # [32] HMAC-SHA256 tag; empty = unsigned (accepted only by a rotor without a key)
