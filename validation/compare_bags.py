"""Diagnostic (not a test): do two recorded runs agree? Per control step, the command's u and torques, the
first BladeState, BpfHarmonics and NoiseMap of the step, and every ControlStatus (z, u, J) in order;
prints the largest difference of each relative to the second bag's largest value (0.0: bit-identical).
Revolution counts differ between runs (the rotor's pacing is wall-clock); what each step computed must not.

    .venv/bin/python validation/compare_bags.py BAG_A BAG_B
"""
import sys
import numpy as np
sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parents[1]))
from bvi_cli.recorder import read_bag
from bvi_ros.wire import arrays

def load(bag):
    out = {}
    for topic, _, msg in read_bag(bag, {"/atr/torque_command", "/atr/status", "/rotor/blade_state", "/acoustics/bpf_harmonics", "/acoustics/noise_map"}):
        out.setdefault(topic, []).append(arrays(msg))
    return out

a, b = load(sys.argv[1]), load(sys.argv[2])
def rel(x, y):
    x, y = np.asarray(x, float), np.asarray(y, float)
    if x.shape != y.shape:
        return f"shape {x.shape} vs {y.shape}"
    fin = np.isfinite(x) & np.isfinite(y)
    if not np.array_equal(np.isfinite(x), np.isfinite(y)):
        return "nan pattern differs"
    s = max(np.abs(y[fin]).max(), 1e-300) if fin.any() else 1.0
    return float(np.abs(x[fin] - y[fin]).max() / s) if fin.any() else 0.0
for topic, fields, key in [("/atr/torque_command", ("u_rad", "torque_nm"), "control_step"),
                           ("/atr/status", ("u_rad", "z_db", "cost"), None),
                           ("/rotor/blade_state", ("cn_m2", "torsion_rad", "thrust_n", "trim_controls_rad"), "control_step"),
                           ("/acoustics/bpf_harmonics", ("spl_db", "bvispl_db", "oaspl_db"), "control_step"),
                           ("/acoustics/noise_map", ("bvispl_db", "oaspl_db"), "control_step")]:
    ma, mb = a.get(topic, []), b.get(topic, [])
    if key:  # first message of each control step
        fa = {}; [fa.setdefault(m[key], m) for m in ma]
        fb = {}; [fb.setdefault(m[key], m) for m in mb]
        steps = sorted(set(fa) | set(fb))
        print(topic, "steps", sorted(fa), "vs", sorted(fb))
        for st in steps:
            if st in fa and st in fb:
                print("  step", st, {f: rel(fa[st][f], fb[st][f]) for f in fields})
    else:
        print(topic, len(ma), "vs", len(mb), "messages; states", [m["state"] for m in ma] == [m["state"] for m in mb])
        for i, (x, y) in enumerate(zip(ma, mb)):
            print("  ", i, x["state"], y["state"], {f: rel(x[f], y[f]) for f in fields})
