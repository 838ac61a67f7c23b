"""ROS transport benchmark: latency and throughput of /rotor/surface_pressure and /atr/torque_command
between two processes (Fast DDS, UDPv4 as in CI, and the default shared memory + UDP), serialisation cost, the ROS share of a control
step, and identification database generation with 1 vs 2 EvaluateControl workers.

    python3 bvi.py bench            (all areas)     or    python bench/bench_ros.py [--quick]   (inside the env)
run(quick) -> rows {name, value, unit, note}. Latency: one way, publisher stamp (just before publish,
so it includes serialisation, transport and deserialisation into a Python message) to the subscriber
callback, same host clock. Compare with the notes' published Fast DDS figures (rclcpp, Ryzen 5600X):
16 KB about 0.14 ms, 1 MB about 0.5 ms, 2 MB about 0.9 ms mean.
"""
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def _surface_msg(n_psi, n_c, n_s):
    from bvi_ros.wire import fill, message_class
    n_p = n_c * n_s
    rng = np.random.default_rng(0)
    return fill(message_class("bvi_msgs/msg/SurfacePressure")(), n_azimuth=n_psi, n_chordwise=n_c, n_spanwise=n_s,
                azimuth_rad=np.linspace(0, 2 * np.pi, n_psi, endpoint=False), panel_centroid_m=rng.random((n_psi, n_p, 3)),
                panel_normal=rng.random((n_psi, n_p, 3)), panel_area_m2=rng.random(n_p), pressure_pa=rng.random((n_psi, n_p)))


def _command_msg(n_psi):
    from bvi_ros.wire import fill, message_class
    return fill(message_class("bvi_msgs/msg/AtrCommand")(), control_step=1, azimuth_rad=np.zeros(n_psi),
                actuator_radius_m=[1.5, 1.8], torque_nm=np.zeros((2, n_psi)), u_rad=np.zeros(8))


# sizes: the default case (180 steps, 2 x 15 chordwise x 18 spanwise panels) and the coarse case
MESSAGES = {
    "surface_pressure_default": ("/rotor/surface_pressure", lambda: _surface_msg(180, 30, 18)),
    "surface_pressure_coarse": ("/rotor/surface_pressure", lambda: _surface_msg(72, 16, 10)),
    "torque_command": ("/atr/torque_command", lambda: _command_msg(180)),
}


def _child(role, key, n, period_s):
    """Publisher or subscriber process body."""
    import rclpy
    from rclpy.serialization import serialize_message

    from bvi_ros.wire import topic_qos
    topic, make = MESSAGES[key]
    rclpy.init()
    node = rclpy.create_node(f"bench_{role}")
    msg = make()
    qos = topic_qos(topic)
    if role == "sub":
        got = []

        def cb(m):
            now = time.time_ns()
            got.append((now, now - (m.header.stamp.sec * 10**9 + m.header.stamp.nanosec)))
        node.create_subscription(type(msg), topic, cb, qos)
        print("ready", flush=True)
        end = time.time() + 120
        while len(got) < n and time.time() < end:
            rclpy.spin_once(node, timeout_sec=0.1)
            if got and time.time() - got[-1][0] * 1e-9 > 10:
                break
        print(json.dumps({"t_ns": [g[0] for g in got], "lat_ns": [g[1] for g in got]}), flush=True)
    else:
        pub = node.create_publisher(type(msg), topic, qos)
        end = time.time() + 30
        while pub.get_subscription_count() < 1 and time.time() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
        time.sleep(0.5)
        size = len(serialize_message(msg))
        for _ in range(n):
            t = time.time_ns()
            msg.header.stamp.sec, msg.header.stamp.nanosec = t // 10**9, t % 10**9
            pub.publish(msg)
            if period_s:
                time.sleep(period_s)
        print(json.dumps({"bytes": size}), flush=True)
        time.sleep(3.0)
    node.destroy_node()
    rclpy.shutdown()


def _pair(key, n, period_s, transports="UDPv4"):
    env = dict(os.environ)
    env.setdefault("ROS_DOMAIN_ID", str(60 + os.getpid() % 30))
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env["FASTDDS_BUILTIN_TRANSPORTS"] = transports
    me = [sys.executable, str(Path(__file__).resolve())]
    sub = subprocess.Popen(me + ["--child", "sub", key, str(n), "0"], env=env, stdout=subprocess.PIPE, text=True)
    assert sub.stdout.readline().strip() == "ready"
    pub = subprocess.run(me + ["--child", "pub", key, str(n), str(period_s)], env=env, capture_output=True,
                         text=True, timeout=300)
    out, _ = sub.communicate(timeout=200)
    res = json.loads(out.strip().splitlines()[-1])
    size = json.loads(pub.stdout.strip().splitlines()[-1])["bytes"]
    return size, np.array(res["t_ns"]), np.array(res["lat_ns"]) * 1e-6


def _serialisation(key, repeats):
    from rclpy.serialization import deserialize_message, serialize_message
    _, make = MESSAGES[key]
    msg = make()
    ts, td = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        data = serialize_message(msg)
        t1 = time.perf_counter()
        deserialize_message(data, type(msg))
        td.append(time.perf_counter() - t1)
        ts.append(t1 - t0)
    return len(data), float(np.median(ts)) * 1e3, float(np.median(td)) * 1e3


def _farm(n_workers, plant="synthetic"):
    env = dict(os.environ)
    env.setdefault("ROS_DOMAIN_ID", str(60 + os.getpid() % 30))
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env.setdefault("FASTDDS_BUILTIN_TRANSPORTS", "UDPv4")
    workers = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(n_workers):
            workers.append(subprocess.Popen(
                [sys.executable, "-m", "bvi_atr_controller.worker_node", "--ros-args", "-r", f"__node:=bench_w{k}",
                 "-p", f"worker_name:=bench_w{k}", "-p", f"plant:={plant}"], env=env, stdout=subprocess.PIPE,
                text=True, cwd=str(ROOT)))
        for w in workers:
            while "serving" not in w.stdout.readline():
                pass
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "bvi_atr_controller.farm_client", "--plant", plant, "--out",
                            f"{tmp}/db", "--min-workers", str(n_workers)], env=env, capture_output=True, text=True,
                           cwd=str(ROOT), timeout=3600)
        wall = time.perf_counter() - t0
        for w in workers:
            w.send_signal(2)
            w.wait(timeout=30)
        line = [x for x in r.stdout.splitlines() if x.startswith("database:")]
    farm_s = float(line[0].split(",")[1].split()[0]) if line else float("nan")
    return farm_s, wall


def _physics_step_s(repeats):
    """Physics of one control step of `demo --quick`: the coarse free-wake re-solve with torques from the
    converged baseline (cache/baselines, solved once) + F1A at the microphones from its surface pressure."""
    import copy

    from bvi_acoustics import f1a, observers
    from bvi_acoustics.source import AcousticSource
    from bvi_rotor_sim.baseline_cache import solved_baseline
    from bvi_rotor_sim.bem.free_wake import FreeWakeInflow
    from bvi_rotor_sim.case import load_case
    from bvi_rotor_sim.solver import solve_rotor
    case = load_case(ROOT / "src/bvi_rotor_sim/config/hart2_coarse.yaml")
    base, inflow = solved_baseline(case, "torsion_only", "free_wake", lambda: FreeWakeInflow.from_case(case),
                                   solve_rotor, cache_dir=ROOT / "cache" / "baselines", log=lambda _: None)
    torque = np.zeros((2, case.discretisation.n_azimuth))
    torque[0] = 50.0 * np.sin(24 * base.azimuth_rad)
    mics = observers.load_microphones().position_m
    rotor, acoustic = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        sol = solve_rotor(case, model="torsion_only", torque_nm=torque, initial=base, inflow=copy.deepcopy(inflow))
        t1 = time.perf_counter()
        src = AcousticSource.from_surface(sol.surface, case.rotor.n_blades, case.rotor.omega_rad_s, case.freestream_velocity_m_s,
                                          case.air.speed_of_sound_m_s, case.air.density_kg_m3)
        f1a.compute_pressure(src, mics)
        acoustic.append(time.perf_counter() - t1)
        rotor.append(t1 - t0)
    return float(np.median(rotor)), float(np.median(acoustic))


def run(quick: bool = True) -> list:
    rows = []
    n_big, n_small = (20, 200) if quick else (60, 1000)
    lat_ms = {}
    for key, n, period in (("torque_command", n_small, 0.01), ("surface_pressure_coarse", n_big, 0.1),
                           ("surface_pressure_default", n_big, 0.2)):
        size, _, lat = _pair(key, n, period)
        lat_ms[key] = float(np.median(lat))
        rows.append(dict(name=f"latency {key} ({size / 1e6:.3f} MB) median", value=float(np.median(lat)), unit="ms",
                         note=f"{lat.size}/{n} received, paced {period} s; Fast DDS rclcpp reference: 16 KB 0.14 ms, "
                              "1 MB 0.5 ms, 2 MB 0.9 ms (mean)"))
        rows.append(dict(name=f"latency {key} p99", value=float(np.percentile(lat, 99)), unit="ms", note=""))
        s_bytes, ser, des = _serialisation(key, 5 if quick else 20)
        rows.append(dict(name=f"serialise / deserialise {key}", value=ser + des, unit="ms",
                         note=f"serialize {ser:.3f} ms + deserialize {des:.3f} ms (rclpy, in process)"))
    size, _, lat = _pair("surface_pressure_default", n_big, 0.2, "DEFAULT")
    rows.append(dict(name="latency surface_pressure_default, shared memory + UDP, median", value=float(np.median(lat)),
                     unit="ms", note=f"FASTDDS_BUILTIN_TRANSPORTS=DEFAULT (the rows above: UDPv4 only, as in CI); "
                                     f"p99 {np.percentile(lat, 99):.1f} ms"))
    for key in ("surface_pressure_default", "torque_command"):
        n = 30 if key.startswith("surface") else 2000
        size, t_ns, lat = _pair(key, n, 0.0)
        span = (t_ns[-1] - t_ns[0]) * 1e-9 if t_ns.size > 1 else float("nan")
        rate = (t_ns.size - 1) / span if span > 0 else float("nan")
        rows.append(dict(name=f"throughput {key}", value=rate * size / 1e6, unit="MB/s",
                         note=f"{rate:.1f} msg/s, {t_ns.size}/{n} delivered back to back (reliable keep_last 10)"))
    rotor_s, acoustic_s = _physics_step_s(2 if quick else 5)
    # per control step the loop moves (settling + 1) revolutions of blade_state + surface + spectra, one command
    revs = 2
    ros_ms = revs * (lat_ms["surface_pressure_coarse"] + 2 * lat_ms["torque_command"]) + 2 * lat_ms["torque_command"]
    phys_ms = 1e3 * (rotor_s + acoustic_s)
    rows.append(dict(name="physics per control step (demo --quick)", value=phys_ms, unit="ms",
                     note=f"coarse free-wake re-solve with torques from the converged baseline {rotor_s * 1e3:.0f} ms "
                          f"+ F1A 2 mics {acoustic_s * 1e3:.0f} ms"))
    rows.append(dict(name="ROS share of a control step", value=100 * ros_ms / (ros_ms + phys_ms), unit="%",
                     note=f"{ros_ms:.1f} ms transport+serialisation ({revs} coarse revolutions: surface + small "
                          "messages, command, status) vs physics; target < 5 %"))
    for n_w in (1, 2):
        farm_s, wall = _farm(n_w)
        rows.append(dict(name=f"database, synthetic plant, {n_w} worker(s)", value=farm_s, unit="s",
                         note=f"37 cases farmed over the EvaluateControl action; {wall:.1f} s incl. client start: "
                              "goal round-trip overhead only (the rotor plant needs the free-wake BEM)"))
    return rows


if __name__ == "__main__":
    if len(sys.argv) > 2 and sys.argv[1] == "--child":
        _child(sys.argv[2], sys.argv[3], int(sys.argv[4]), float(sys.argv[5]))
        sys.exit(0)
    for row in run(quick="--quick" in sys.argv):
        print(f"{row['name']:<60} {row['value']:12.4g} {row['unit']:<6} {row['note']}")
