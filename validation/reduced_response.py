"""Diagnostic (not a test): the rotor's reduced-order response (bvi_atr_controller.reduced) against the
free-wake cases it was not fitted to.

Solves the identification design's cases on a case file through the controller's plant (the rotor node's
path: a re-solve from the shared baseline per u), fits the reduced model to the baseline and the
single-input cases, and prints for each combined case (held out) the z error at the controller microphone
and the share of the cn_m2 change the model misses; also the settling dynamics (the torsion Floquet
multiplier of the only-torsion model and the wake lag). Writes the numbers to --out (JSON).

    .venv/bin/python validation/reduced_response.py [--case FILE] [--quick] [--amplitudes-deg A ...]
        [--n-combined N] [--out FILE]
        --quick: the coarse case and the quick demo's design (each input alone at +-0.2 deg, 2 combined cases)
"""
import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT)] + [str(ROOT / "src" / p) for p in ("bvi_rotor_sim", "bvi_atr_controller", "bvi_acoustics",
                                                               "bvi_ros")]


def main(argv=None) -> int:
    from bvi_atr_controller.config import load_config
    from bvi_atr_controller.plant import RotorPlant
    from bvi_atr_controller.reduced import ReducedResponse, Settling, fields_of, held_out_z_errors, \
        torsion_floquet_multiplier
    from bvi_cli.launch import COARSE_CASE, DEFAULT_CASE, QUICK_CONTROLLER_OVERRIDES
    from bvi_rotor_sim.baseline_cache import CACHE_ENV
    os.environ.setdefault(CACHE_ENV, str(ROOT / "cache" / "baselines"))  # the baseline the demo's nodes share
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", help="rotor case YAML (default: the default case; --quick: the coarse case)")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--amplitudes-deg", type=float, nargs="+", help="design: each input alone at +- these "
                    "(default: the controller config's, or the quick design's with --quick)")
    ap.add_argument("--n-combined", type=int, help="design: combined (held-out) cases")
    ap.add_argument("--out", default=str(ROOT / "cache" / "reduced_response.json"))
    a = ap.parse_args(argv)
    overrides = dict(QUICK_CONTROLLER_OVERRIDES) if a.quick else {}
    if a.amplitudes_deg:
        overrides["identification.amplitudes_deg"] = a.amplitudes_deg
    if a.n_combined is not None:
        overrides["identification.n_combined"] = a.n_combined
    cfg = load_config(None, overrides or None)
    plant = RotorPlant.from_case_file(a.case or (COARSE_CASE if a.quick else DEFAULT_CASE), cfg)
    cases = cfg.design.cases()
    t0 = time.perf_counter()
    solved = []
    for c in cases:
        out = plant.evaluate(c.u_rad)
        solved.append((np.asarray(c.u_rad, float), fields_of(out.solution), np.asarray(out.z_db, float)))
        print(f"case {c.index} {c.label}: {time.perf_counter() - t0:.1f} s", flush=True)
    combined = [s for s in solved if np.count_nonzero(s[0]) > 1]
    model = ReducedResponse.fit([(u, f) for u, f, _ in solved if np.count_nonzero(u) <= 1])
    rows = held_out_z_errors(model, plant, combined)
    rho = torsion_floquet_multiplier(plant.baseline.operator)
    settling = Settling(rho)
    z_rms = float(np.sqrt(np.mean([r["z_rms_db"] ** 2 for r in rows])))
    for r in rows:
        print(f"held out u = {np.rad2deg(r['u_rad']).round(3).tolist()} deg: z error RMS {r['z_rms_db']:.3f} dB, "
              f"max {r['z_max_db']:.3f} dB; cn_m2 change missed {100 * r['cn_m2_missed']:.1f} %")
    print(f"z error over the held-out cases: RMS {z_rms:.3f} dB; torsion Floquet multiplier {rho:.4f} per revolution, "
          f"wake lag {settling.wake_lag_revolutions:g} revolution(s): 99 % settled after "
          f"{settling.revolutions_to(0.99)} revolutions")
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(dict(case=str(plant.case.source), design=cfg.design.to_dict(),
                                           n_cases=len(cases), held_out=rows,
                                           z_rms_db=z_rms, torsion_multiplier=rho,
                                           wake_lag_revolutions=settling.wake_lag_revolutions,
                                           revolutions_to_99=settling.revolutions_to(0.99),
                                           wall_s=time.perf_counter() - t0), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
