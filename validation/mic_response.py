"""Diagnostic (not a test): how the controller microphone and the noise plane respond to each control input.

Re-solves the default case from its only-torsion baseline (cache/baselines/, solved there first if
missing, ~7 min) at u = 0 and at u_j = +AMP deg for each of the 8 inputs, through the identification's
RotorPlant (TorsionInverse torques, warm start from the baseline), radiates each solution to the
microphones of config/observers.yaml, to --mic candidates and to the paper's plane, and prints, per
microphone, the linear multicyclic optimum u = -(T'T + Wu I)^-1 T'z0 (capped at AMP) with its predicted
BVISPL change at the microphone and behind the rotor (plane x > R). About 1 min per re-solve.

    .venv/bin/python validation/mic_response.py [--amp-deg 0.2] [--wu 5e7 2e8] [--mic X,Y,Z ...] [--work DIR]
"""
import argparse
import os
import pickle
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "src" / p) for p in ("bvi_rotor_sim", "bvi_atr_controller", "bvi_acoustics")]


def solve_cases(case, amp_rad, work: Path):
    """Surface pressures of u = 0 (key -1) and u_j = amp_rad (key j), cached as pickles in `work`; solved
    by the identification's own RotorPlant (shared cached baseline, warm start, torsion inverse)."""
    os.environ.setdefault("BVI_BASELINE_CACHE", str(ROOT / "cache" / "baselines"))
    from bvi_atr_controller.plant import RotorPlant
    plant = RotorPlant(case, "torsion_only")
    surfaces = {}
    for j in [-1] + list(range(8)):
        out = work / f"surface_{j}_{amp_rad:.6f}.pkl"
        if not out.exists():
            u = np.zeros(8)
            if j >= 0:
                u[j] = amp_rad
            t0 = time.perf_counter()
            sol = plant.evaluate(u).solution
            print(f"input {j}: re-solved in {time.perf_counter() - t0:.0f} s, converged {sol.converged}", flush=True)
            pickle.dump(sol.surface, open(out, "wb"))
        surfaces[j] = pickle.load(open(out, "rb"))
    return surfaces


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--amp-deg", type=float, default=0.2)
    ap.add_argument("--wu", type=float, nargs="+", default=[5e7, 2e8])
    ap.add_argument("--mic", nargs="*", default=[], help="extra candidate microphones X,Y,Z (hub axes, m)")
    ap.add_argument("--work", default=str(ROOT / "cache" / "mic_response"))
    a = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    from bvi_rotor_sim.case import load_case
    from bvi_acoustics.evaluate import evaluate
    from bvi_acoustics.observers import Microphones, load_microphones
    from bvi_acoustics.source import AcousticSource
    case = load_case(str(ROOT / "src" / "bvi_rotor_sim" / "config" / "hart2_default.yaml"))
    work = Path(a.work)
    work.mkdir(parents=True, exist_ok=True)
    amp = np.radians(a.amp_deg)
    surfaces = solve_cases(case, amp, work)
    cfg = load_microphones()
    extra = [[float(v) for v in m.split(",")] for m in a.mic]
    mics = Microphones(list(cfg.names) + [f"candidate{i}" for i in range(len(extra))],
                       np.vstack([cfg.position_m] + ([np.array(extra)] if extra else [])))
    res = {}
    for j, surface in surfaces.items():
        src = AcousticSource.from_surface(surface, case.rotor.n_blades, case.rotor.omega_rad_s, case.freestream_velocity_m_s,
                                          case.air.speed_of_sound_m_s, case.air.density_kg_m3)
        res[j] = evaluate(src, microphones=mics, plane="paper")
    base = res[-1]
    x, _ = np.meshgrid(base.map.x_m, base.map.y_m)
    behind = (x > case.rotor.radius_m).ravel()
    g_plane = np.stack([(res[j].map.bvispl_db - base.map.bvispl_db).ravel() / amp for j in range(8)], 1)
    print(f"per input j: d(BVISPL behind the rotor, mean)/du_j, dB/deg: {np.round(np.radians(g_plane[behind].mean(0)), 2)}")
    z_cols = [list(base.harmonics).index(k) for k in range(6, 18)]  # z = BPF 6..17 (controller.yaml outputs)
    for i, (name, pos) in enumerate(zip(mics.names, mics.position_m)):
        z0 = base.spl_db[i, z_cols]
        t = np.stack([(res[j].spl_db[i, z_cols] - z0) / amp for j in range(8)], 1)
        g_mic = np.array([(res[j].bvispl_db[i] - base.bvispl_db[i]) / amp for j in range(8)])
        cos = g_mic @ g_plane[behind].mean(0) / np.linalg.norm(g_mic) / np.linalg.norm(g_plane[behind].mean(0))
        print(f"{name} at {np.round(pos, 2).tolist()} m: BVISPL {base.bvispl_db[i]:.1f} dB, |T| {np.linalg.norm(t):.0f} "
              f"dB/rad, cos(BVISPL gradient, behind-rotor gradient) {cos:+.2f}")
        for wu in a.wu:
            u = -np.linalg.solve(t.T @ t + wu * np.eye(8), t.T @ z0)
            u *= min(1.0, amp / np.abs(u).max())
            d_plane = g_plane @ u
            print(f"    Wu {wu:.0e}: max |u| {np.degrees(np.abs(u).max()):.3f} deg; BVISPL change at the mic "
                  f"{g_mic @ u:+.2f} dB, behind the rotor {d_plane[behind].mean():+.2f} dB (mean), plane "
                  f"{d_plane.min():+.2f} / {d_plane.max():+.2f} dB")


if __name__ == "__main__":
    main()
