"""Mutation checks: in a bootstrapped clone (not this working tree: it edits and reverts files), apply one
mutation at a time, run the CI tests that should catch it, revert (git checkout), and append what failed
to RESULTS. Every mutation must make at least one of its tests fail.

    git clone . /tmp/mut && (cd /tmp/mut && python3 bvi.py bootstrap)
    python3 validation/mutations.py /tmp/mut [NAME ...]      # results in /tmp/mut/mutations.txt
"""
import os
import subprocess
import sys
import time

ROOT = sys.argv[1] if len(sys.argv) > 1 else sys.exit(__doc__)
RESULTS = os.path.join(ROOT, "mutations.txt")
MUTS = {
 "bvi_loads_x2": ("src/bvi_rotor_sim/bvi_rotor_sim/aeroelastic.py",
     "eff += indicial_circulatory_downwash(gust,", "eff += 2.0 * indicial_circulatory_downwash(gust,",
     ["tests/rotor/test_parallel_bvi.py", "tests/bem/test_descent_coupled.py"]),
 "gradient_sign": ("src/bvi_atr_controller/bvi_atr_controller/identification.py",
     'return np.einsum("ijd,jd->ij", self.coef, dp)', 'return -np.einsum("ijd,jd->ij", self.coef, dp)',
     ["tests/controller"]),
 "wrong_microphone": ("src/bvi_atr_controller/bvi_atr_controller/plant.py",
     "mic_position_m = load_microphones().position_m[0]", "mic_position_m = load_microphones().position_m[1]",
     ["tests/controller/test_plant_microphone.py", "tests/ros/test_adapters.py"]),
 "dropped_bag_message": ("bvi_cli/recorder.py",
     "        def callback(data, topic=topic):\n            writer.write(topic, data)",
     "        def callback(data, topic=topic):\n            if writer.counts.get(topic, 0) != 2:\n                writer.write(topic, data)\n            else:\n                writer.counts[topic] = 3",
     ["tests/ros/test_recorder.py"]),
 "broken_bootstrap_step": ("bvi_cli/bootstrap.py",
     "    fixed = _fix_wheel_cmake_paths()\n", "    fixed = 0\n",
     ["tests/foundation/test_bootstrap.py"]),
}
names = sys.argv[2:] or list(MUTS)
env = {k: os.environ[k] for k in ("HOME", "PATH") if k in os.environ}
env.update(ROS_DOMAIN_ID="61", ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", FASTDDS_BUILTIN_TRANSPORTS="UDPv4", CI="true")
for name in names:
    path, old, new, tests = MUTS[name]
    p = os.path.join(ROOT, path)
    text = open(p).read()
    assert text.count(old) == 1, (name, text.count(old))
    open(p, "w").write(text.replace(old, new))
    t0 = time.time()
    try:
        r = subprocess.run(["python3", "bvi.py", "test", "-q", "-p", "no:cacheprovider"] + tests, cwd=ROOT, env=env,
                           capture_output=True, text=True, timeout=2400)
        out = r.stdout + r.stderr
    finally:
        subprocess.run(["git", "checkout", "--", path], cwd=ROOT)
    failed = [l for l in out.splitlines() if l.startswith("FAILED") or l.startswith("ERROR")]
    summary = [l for l in out.splitlines() if " passed" in l or " failed" in l][-1:]
    with open(RESULTS, "a") as f:
        f.write(f"== {name} ({path}): rc {r.returncode}, {time.time()-t0:.0f} s, tests {tests}\n")
        f.write(("caught: " if r.returncode != 0 else "NOT CAUGHT: ") + "\n".join(summary + failed) + "\n")
    open(os.path.join(ROOT, f"mutation_{name}.log"), "w").write(out)
