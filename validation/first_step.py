"""Diagnostic (not a test): the default closed loop's first command, three ways. From a cached identification
database (its cases' fields saved by the workers): the command the controller takes from the baseline, and z
at the controller microphone for it from the identified T's polynomials, from the reduced-order response
(bvi_atr_controller.reduced, the paced rotor's plant) and from a free-wake re-solve (the plant the database
was built on). Says which model misleads the loop when its first step raises J.

    .venv/bin/python validation/first_step.py [--database STEM] [--case FILE]
        STEM: cache/identification/<key> (without .npz/.json; default: the newest there)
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
    from bvi_atr_controller.config import load_config, make_controller
    from bvi_atr_controller.database import Database
    from bvi_atr_controller.identification import identify
    from bvi_atr_controller.plant import RotorPlant, acoustic_outputs
    from bvi_atr_controller.reduced import ReducedResponse, case_fields_folder, load_case_fields, with_fields
    from bvi_cli.launch import DEFAULT_CASE
    from bvi_rotor_sim.baseline_cache import CACHE_ENV
    os.environ.setdefault(CACHE_ENV, str(ROOT / "cache" / "baselines"))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--database", help="database stem (default: the newest under cache/identification)")
    ap.add_argument("--case", default=str(DEFAULT_CASE))
    a = ap.parse_args(argv)
    found = sorted((ROOT / "cache" / "identification").glob("*.json"), key=lambda p: p.stat().st_mtime)
    if not a.database and not found:
        print("first_step: no database under cache/identification: run `python3 bvi.py demo` first", file=sys.stderr)
        return 2
    stem = Path(a.database) if a.database else found[-1].with_suffix("")
    cfg = load_config()
    gradient = identify(Database.load(stem), cfg.degree)
    plant = RotorPlant.from_case_file(a.case, cfg)
    ctrl = make_controller(cfg, gradient, plant.inverse)
    keys = json.loads(stem.with_suffix(".json").read_text())["keys"]
    cases = load_case_fields([case_fields_folder(ROOT / "cache") / f"{k}.npz" for k in keys])
    model = ReducedResponse.fit([(u, f) for u, f in cases if np.count_nonzero(u) <= 1])
    z0 = gradient.predict(np.zeros(cfg.window.n_controls))
    u1 = ctrl.step(z0).u_rad
    base = plant.baseline.solution

    def reduced_z(u):
        return np.asarray(acoustic_outputs(plant.case, with_fields(base, model.predict(u)), plant.mic_position_m,
                                           plant.z_harmonics)[0])
    t0 = time.perf_counter()
    free = plant.evaluate(u1)
    wall = time.perf_counter() - t0
    wz, wu = np.diag(cfg.wz_diagonal()), float(np.asarray(cfg.wu).reshape(-1)[0])
    j = lambda z, u: float(z @ wz @ z + wu * u @ u)  # noqa: E731
    rows = {"identified T (polynomials)": (z0, gradient.predict(u1)), "reduced model": (reduced_z(0 * u1), reduced_z(u1)),
            f"free-wake re-solve ({wall:.0f} s)": (z0, np.asarray(free.z_db))}
    print(f"database {stem}\nfirst command u (deg): {np.round(np.rad2deg(u1), 4).tolist()}, |u| "
          f"{np.rad2deg(np.linalg.norm(u1)):.3f} deg; J at u = 0: {j(z0, 0 * u1):.6g}")
    for name, (za, zb) in rows.items():
        print(f"{name:32s} J {j(zb, u1):.6g}; dz (dB) {np.round(zb - za, 2).tolist()}")
    print(f"free-wake BVISPL at the controller microphone: {free.bvispl_db:.2f} dB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
