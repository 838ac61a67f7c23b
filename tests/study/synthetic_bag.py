"""Test-only: a bag written directly (BagWriter + CDR serialisation) with synthetic, correctly shaped
content for one study stage: baseline revolutions (control step 0), then `n_steps` control steps.

The baseline Cn M^2 carries a Hann-shaped burst of window harmonics 4 and 5 in [260, 320] deg, so the
window spectrum's dominant harmonics are known (4, 5); control scales the burst by `reduction` per step.
"""
import numpy as np


def write_stage_bag(bag_dir, n_steps: int = 2, reduction: float = 0.5, model: str = "torsion_only"):
    from rclpy.serialization import serialize_message

    from bvi_ros.wire import TOPICS, fill, message_class, qos, stamp
    from bvi_cli.recorder import BagWriter, qos_dict
    writer = BagWriter(bag_dir)
    for topic, (type_name, kind) in TOPICS.items():
        writer.add_topic(topic, type_name, [qos_dict(qos(kind))])
    M = lambda n: message_class(f"bvi_msgs/msg/{n}")()
    npsi, nr = 180, 12  # 2 deg: 30 samples in the window resolve its harmonics 4 and 5
    psi = 2 * np.pi * np.arange(npsi) / npsi
    r = np.linspace(0.44, 2.0, nr)
    x = (np.rad2deg(psi) - 260.0) / 60.0
    hann = np.where((x >= 0) & (x <= 1), np.sin(np.pi * np.clip(x, 0, 1)) ** 2, 0.0)
    burst = hann * (np.cos(2 * np.pi * 4 * x) + 0.8 * np.sin(2 * np.pi * 5 * x))
    xm, ym = np.linspace(-4, 4, 9), np.linspace(-2.7, 2.7, 7)
    harmonics = np.arange(1, 41)
    t = [0.0]

    def put(topic, msg):
        t[0] += 0.06
        writer.write(topic, serialize_message(stamp(msg, t[0])), log_time_ns=int(t[0] * 1e9))
    put("/rotor/info", fill(M("RotorInfo"), case_name="synthetic", n_blades=4, radius_m=2.0, chord_m=0.121,
                            omega_rad_s=109.12, freestream_velocity_m_s=[-32.9, 0.0, 3.0], speed_of_sound_m_s=341.7,
                            density_kg_m3=1.2055, actuator_radius_m=[1.5, 1.8], n_azimuth=npsi))
    rev = 0
    for step in range(n_steps + 1):
        scale = reduction ** step
        u = np.full(8, 1e-3 * step)
        if step:
            put("/atr/status", fill(M("ControlStatus"), control_step=step, u_rad=u, z_db=np.full(12, 80.0 - step),
                                    cost=100.0 * scale, step_compute_s=0.004, state="controlling", message="step"))
            put("/atr/torque_command", fill(M("AtrCommand"), control_step=step, azimuth_rad=psi,
                                            actuator_radius_m=[1.5, 1.8], torque_nm=np.zeros((2, npsi)), u_rad=u))
        for _ in range(2):
            cn = 0.1 + 0.05 * np.sin(psi)[:, None] * np.ones(nr) + 0.02 * scale * np.outer(burst, r / 2.0)
            tors = np.outer(np.deg2rad(0.1 * step) * hann * np.sin(2 * np.pi * 4 * x), r / 2.0)
            hub = np.outer(np.ones(npsi), [10.0, 5.0, 3300.0, 1.0, 2.0, 300.0])
            put("/rotor/blade_state", fill(M("BladeState"), revolution=rev, control_step=step, model=model,
                                           n_azimuth=npsi, n_radial=nr, n_torsion_modes=2, azimuth_rad=psi,
                                           radius_m=r, cn_m2=cn, torsion_rad=tors, flap_m=np.zeros((npsi, nr)),
                                           lag_m=np.zeros((npsi, nr)), torsion_modal=np.zeros((npsi, 2)),
                                           hub_loads=hub, hub_loads_nbrev_amplitude=[1.0, 1.0, 20.0, 2.0, 2.0, 3.0],
                                           thrust_n=3300.0, trim_controls_rad=[0.1, 0.0, 0.0], residual=1e-10,
                                           converged=True, solve_wall_s=1.0))
            spl = np.vstack([90.0 - 0.5 * harmonics - 3.0 * step * ((harmonics >= 6) & (harmonics <= 17)),
                             85.0 - 0.5 * harmonics])
            put("/acoustics/bpf_harmonics", fill(M("BpfHarmonics"), revolution=rev, control_step=step, bpf_hz=69.5,
                                                 names=["controller_mic", "right_skid_mic"], harmonics=harmonics,
                                                 spl_db=spl, bvispl_db=[80.0 - 2 * step, 75.0],
                                                 oaspl_db=[95.0 - 0.5 * step, 92.0], max_resolved_harmonic=40))
            if _ == 0:
                field = 100.0 + np.add.outer(0.5 * ym, 0.3 * xm)
                put("/acoustics/noise_map", fill(M("NoiseMap"), revolution=rev, control_step=step, plane_z_m=-2.3,
                                                 x_m=xm, y_m=ym, bvispl_db=field - 2.0 * step * (xm > 2.0),
                                                 oaspl_db=field + 3 - 0.5 * step * (xm > 2.0)))
            rev += 1
    if n_steps:
        put("/atr/status", fill(M("ControlStatus"), control_step=n_steps, u_rad=np.full(8, 1e-3 * n_steps),
                                z_db=np.full(12, 70.0), cost=10.0, state="finished", message="final measurement"))
    writer.close()
    return bag_dir


def write_linear_database(stem, t_db_per_rad: np.ndarray, z0_db: float = 80.0, model: str = "torsion_only"):
    """An open-loop database z = z0 + T u (exactly linear: the identified T must be T, R^2 = 1)."""
    from bvi_atr_controller.database import Database, DatabaseDesign, case_key
    design = DatabaseDesign(amplitudes_rad=(np.deg2rad(0.2),), n_combined=2)
    cases = design.cases()
    z = {case_key("synthetic", model, c.u_rad): z0_db + t_db_per_rad @ c.u_rad for c in cases}
    Database.assemble(cases, z, "synthetic", model).save(stem)
    return stem
