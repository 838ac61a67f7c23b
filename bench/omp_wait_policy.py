"""The acoustics node's F1A of one new default-size surface (AcousticsNode._result, interpolation off: message
to source, digest, kinematics, the microphones) with numba's OpenMP threads spinning after each parallel region
(libgomp's default) or passive (OMP_WAIT_POLICY=PASSIVE, what bvi_cli.bootstrap.runtime_env sets). Run it beside
another load (a solve, the identification) to see what spinning costs processes that share the cores.

    .venv/bin/python bench/omp_wait_policy.py            (bvi.py env first; it runs itself once per policy)
"""
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def one_policy(n_surfaces: int = 12) -> str:
    from bvi_acoustics.synthetic import synthetic_source
    from bvi_ros.wire import fill, message_class
    from tests.acoustics.test_segment import _blend, _commanded
    from tests.ros.test_acoustics_segments import _node
    prev = synthetic_source(n_azimuth=180, n_chordwise=30, n_spanwise=18)  # the default case's grid, 540 panels
    T = message_class("bvi_msgs/msg/SurfacePressure")
    msgs = [fill(T(), _blend(prev, _commanded(prev, 1.0), w), revolution=k, control_step=1, n_azimuth=180)
            for k, w in enumerate(np.linspace(0.1, 1.0, n_surfaces + 2))]
    node = _node(False, prev)
    node._result(msgs[0])  # compiled and warm
    node._result(msgs[1])
    wall, cpu = [], []
    for m in msgs[2:]:
        t0, c0 = time.perf_counter(), time.process_time()
        node._result(m)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return (f"wall median {1e3 * np.median(wall):.0f} ms (min {1e3 * min(wall):.0f}, max {1e3 * max(wall):.0f}), "
            f"CPU median {1e3 * np.median(cpu):.0f} ms, load average {os.getloadavg()[0]:.2f}")


def main() -> int:
    if len(sys.argv) > 1 and sys.argv[1] == "--one":
        print(one_policy(), flush=True)
        return 0
    for policy in ("spinning (libgomp default)", "PASSIVE", "spinning (libgomp default)", "PASSIVE"):
        env = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}
        if policy == "PASSIVE":
            env["OMP_WAIT_POLICY"] = "PASSIVE"
        out = subprocess.run([sys.executable, __file__, "--one"], env=env, capture_output=True, text=True)
        print(f"{policy}: {out.stdout.strip() or out.stderr[-500:]}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
