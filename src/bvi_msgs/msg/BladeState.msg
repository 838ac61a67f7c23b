# Periodic aeroelastic response of one blade over one revolution (blade 1).
# Arrays are flat, row-major; dimensions from n_azimuth, n_radial, n_torsion_modes.
std_msgs/Header header
uint32 revolution
uint32 control_step
string model                   # "full" or "torsion_only"
uint32 n_azimuth
uint32 n_radial
uint32 n_torsion_modes
float64[] azimuth_rad          # [N_psi]
float64[] radius_m             # [N_r]
float64[] cn_m2                # [N_psi x N_r] normal-force coefficient times Mach^2
float64[] torsion_rad          # [N_psi x N_r] elastic torsion
float64[] flap_m               # [N_psi x N_r] flap displacement
float64[] lag_m                # [N_psi x N_r] lag displacement
float64[] torsion_modal        # [N_psi x N_tm] torsional Lagrangian coordinates (rad)
float64[] hub_loads            # [N_psi x 6] Fx Fy Fz (N) Mx My Mz (N m), hub axes
float64[] hub_loads_nbrev_amplitude  # [6] N_b/rev vibratory amplitude of hub_loads
float64 thrust_n
float64[] trim_controls_rad    # collective, lateral cyclic (cos), longitudinal cyclic (sin)
float64 residual               # relative periodicity residual of the solution
float64 trim_residual_n        # thrust residual
bool converged
float64 solve_wall_s
float64[] torque_nm              # [2 x N_psi] actuator torques in force (N m; zeros before the first command)
uint32 rejected_commands       # /atr/torque_command messages dropped so far: authentication or the rotor's envelope
string actuation               # why torque_nm is what it is: "command" (the last accepted command, or none yet), "ramp k/N: controller lost", "zero: controller lost" (bvi_rotor_sim.watchdog)
uint32 surface_revolution      # the /rotor/surface_pressure revolution that carried the surface of the solution in force (its first revolution)
string response_model          # what produced this revolution's fields: the solution's inflow model ("free_wake", "uniform", ...), or "reduced" (the reduced-order response, between a command and its free-wake solution)
float64 reduced_model_error    # the reduced model's error for the last command whose free-wake solution came: the share of that command's cn_m2 change it missed (RMS); NaN before any
