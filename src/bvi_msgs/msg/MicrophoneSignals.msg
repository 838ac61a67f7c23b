# Acoustic pressure over one revolution at each microphone; controller microphone first.
std_msgs/Header header
uint32 revolution
uint32 control_step
string[] names
float64[] position_m           # [N_m x 3] hub axes
float64 sample_rate_hz
uint32 n_samples
float64[] thickness_pa         # [N_m x N_s]
float64[] loading_pa           # [N_m x N_s]
