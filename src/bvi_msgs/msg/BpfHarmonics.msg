# Blade-passage-frequency harmonic levels at each microphone; controller microphone first.
std_msgs/Header header
uint32 revolution
uint32 control_step
float64 bpf_hz
string[] names
uint32[] harmonics             # [N_h] BPF harmonic numbers
float64[] spl_db               # [N_m x N_h] dB re 20 uPa
float64[] bvispl_db            # [N_m] energy sum of BPF harmonics 6-40
float64[] oaspl_db             # [N_m] all harmonics
uint32 max_resolved_harmonic   # highest BPF harmonic the time resolution supports
