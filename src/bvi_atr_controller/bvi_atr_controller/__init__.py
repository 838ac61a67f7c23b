"""Multicyclic active-twist BVI controller (paper Sec. 3, 4.1). Core modules (no ROS):

harmonics      Hann-window control variables u, twist increment, extraction, windowed Cn*M^2 spectrum
multicyclic    Eq. (6) law, cost J, convergence, Controller.step(z) -> StepResult
trust_region   step control: quadratic model of J, step within a radius, acceptance on measured/predicted
adaptive       AdaptiveGradient: T = T_identified + C, C by guarded recursive least squares
safety         z validation, twist/torque limits
database       DatabaseDesign, case keys, Database (npz + json), run_database (serial)
identification pairwise least-squares polynomials -> PolynomialGradient.gradient(u) = T
inverse        TorsionInverse: harmonic balance of Eq. (2) -> torque_nm (2, N_psi)
plant          RotorPlant: u -> rotor sim -> FW-H -> z
config         config/controller.yaml -> ControllerConfig, make_controller
driver         standalone closed loop (python3 -m bvi_atr_controller.driver)
"""

# The controller modules an identification case runs (u -> torques -> rotor -> z). Choice: the control law
# (multicyclic, safety, identification fit, config) is left out of the database key, so tuning it keeps the
# database (37 cases, 32 min at the paper's resolution); ROS adapters and drivers too.
PLANT_CHAIN = ("plant.py", "inverse.py", "harmonics.py")
