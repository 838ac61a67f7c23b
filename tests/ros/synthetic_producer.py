"""Test-only producer: publishes every contract topic with synthetic, correctly shaped content.

    python tests/ros/synthetic_producer.py N_REVOLUTIONS [PERIOD_S] [FINAL_PAUSE_S]
Used to exercise the recorder and the bag readers independently of the physics cores.
"""
import sys
import time

import numpy as np
import rclpy

from bvi_ros.wire import TOPICS, fill, message_class, qos, stamp


def main():
    n_rev = int(sys.argv[1])
    period_s = float(sys.argv[2]) if len(sys.argv) > 2 else 0.1
    rclpy.init()
    node = rclpy.create_node("synthetic_producer")
    pubs = {t: node.create_publisher(message_class(ty), t, qos(kind)) for t, (ty, kind) in TOPICS.items()}
    npsi, nr, nc, ns, nm, nh = 36, 12, 10, 6, 3, 20
    psi = 2 * np.pi * np.arange(npsi) / npsi
    info = fill(message_class("bvi_msgs/msg/RotorInfo")(), case_name="synthetic", n_blades=4, radius_m=2.0,
                chord_m=0.121, omega_rad_s=109.12, mode_name=["flap 1", "torsion 1"],
                natural_frequency_hz=[20.8, 89.15], freestream_velocity_m_s=[-32.9, 0.0, 3.0],
                speed_of_sound_m_s=341.7, density_kg_m3=1.2055, actuator_radius_m=[1.5, 1.8], n_azimuth=npsi)
    pubs["/rotor/info"].publish(stamp(info, 0.0))
    end = time.time() + 30  # discovery: every publisher matched before the first revolution
    while time.time() < end and min(p.get_subscription_count() for p in pubs.values()) < 1:
        rclpy.spin_once(node, timeout_sec=0.1)
    time.sleep(0.3)
    period = 2 * np.pi / 109.12
    for rev in range(n_rev):
        t = rev * period
        step = rev // 3
        pubs["/rotor/blade_state"].publish(stamp(fill(message_class("bvi_msgs/msg/BladeState")(),
            revolution=rev, control_step=step, model="torsion_only", n_azimuth=npsi, n_radial=nr,
            n_torsion_modes=2, azimuth_rad=psi, radius_m=np.linspace(0.44, 2.0, nr),
            cn_m2=np.outer(np.sin(psi), np.ones(nr)) * 0.1 * (1 + 0.1 * step),
            torsion_rad=np.zeros((npsi, nr)), flap_m=np.zeros((npsi, nr)), lag_m=np.zeros((npsi, nr)),
            torsion_modal=np.zeros((npsi, 2)), hub_loads=np.zeros((npsi, 6)), thrust_n=3300.0), t))
        pubs["/rotor/surface_pressure"].publish(stamp(fill(message_class("bvi_msgs/msg/SurfacePressure")(),
            revolution=rev, control_step=step, n_azimuth=npsi, n_chordwise=nc, n_spanwise=ns, azimuth_rad=psi,
            panel_centroid_m=np.random.rand(npsi, nc * ns, 3), panel_normal=np.random.rand(npsi, nc * ns, 3),
            panel_area_m2=np.full(nc * ns, 0.01), pressure_pa=np.random.rand(npsi, nc * ns)), t))
        names = ["controller", "mic2", "mic3"]
        pubs["/acoustics/mic_signals"].publish(stamp(fill(message_class("bvi_msgs/msg/MicrophoneSignals")(),
            revolution=rev, control_step=step, names=names, position_m=np.zeros((nm, 3)), sample_rate_hz=1000.0,
            n_samples=64, thickness_pa=np.zeros((nm, 64)), loading_pa=np.ones((nm, 64))), t))
        pubs["/acoustics/bpf_harmonics"].publish(stamp(fill(message_class("bvi_msgs/msg/BpfHarmonics")(),
            revolution=rev, control_step=step, bpf_hz=69.5, names=names, harmonics=np.arange(1, nh + 1),
            spl_db=np.full((nm, nh), 80.0 - step), bvispl_db=np.full(nm, 90.0 - step), oaspl_db=np.full(nm, 100.0),
            max_resolved_harmonic=nh), t))
        pubs["/acoustics/noise_map"].publish(stamp(fill(message_class("bvi_msgs/msg/NoiseMap")(),
            revolution=rev, control_step=step, plane_z_m=-2.3, x_m=np.linspace(-4, 4, 5), y_m=np.linspace(-3, 3, 4),
            bvispl_db=np.full((4, 5), 90.0 - step), oaspl_db=np.full((4, 5), 100.0)), t))
        pubs["/atr/torque_command"].publish(stamp(fill(message_class("bvi_msgs/msg/AtrCommand")(),
            control_step=step, azimuth_rad=psi, actuator_radius_m=[1.5, 1.8], torque_nm=np.zeros((2, npsi)),
            u_rad=np.full(8, 1e-3 * step)), t))
        pubs["/atr/status"].publish(stamp(fill(message_class("bvi_msgs/msg/ControlStatus")(),
            control_step=step, u_rad=np.zeros(8), z_db=np.full(12, 70.0), cost=1.0 / (1 + step), state="controlling"), t))
        print(f"published revolution {rev}", flush=True)
        time.sleep(period_s)
    print("done publishing", flush=True)
    time.sleep(float(sys.argv[3]) if len(sys.argv) > 3 else 1.0)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
