"""Controller benchmarks: one control step (T from the polynomials, gains, Eq. 6 update, limits, inverse torques),
the inverse problem pieces, and serial database generation wall time."""
import sys
import time
from pathlib import Path

import numpy as np

_ROOT = Path(__file__).resolve().parent.parent
if str(_ROOT / "src" / "bvi_atr_controller") not in sys.path:
    sys.path.insert(0, str(_ROOT / "src" / "bvi_atr_controller"))

from bvi_atr_controller.config import load_config, make_controller  # noqa: E402
from bvi_atr_controller.database import run_database  # noqa: E402
from bvi_atr_controller.identification import identify  # noqa: E402
from bvi_atr_controller.inverse import TorsionInverse  # noqa: E402
from bvi_atr_controller.synthetic import QuadraticPlant, synthetic_torsion_operator  # noqa: E402


def _median_s(fn, repeats):
    fn()
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def run(quick: bool = False):
    rows = []
    cfg = load_config()
    plant = QuadraticPlant(cfg.n_outputs, cfg.window.n_controls)
    t = time.perf_counter()
    db = run_database(plant, cfg.design, plant_key=plant.key, model="synthetic")
    rows.append(dict(name="database generation, serial, synthetic plant", value=time.perf_counter() - t, unit="s",
                     note=f"{len(db)} cases; evaluate() is a quadratic formula: this is the bookkeeping overhead"))
    model = identify(db, cfg.degree)
    n_modes = 3
    op = synthetic_torsion_operator(n_psi=180, n_modes=n_modes)
    t = time.perf_counter()
    inv = TorsionInverse(op, cfg.window)
    rows.append(dict(name="inverse set-up (LU of free modes + 8 basis solves)", value=1e3 * (time.perf_counter() - t),
                     unit="ms", note=f"once per baseline operator; N_psi=180, {n_modes} torsion modes"))
    repeats = 200 if quick else 2000
    ctrl = make_controller(cfg, model, inv)
    z = plant(ctrl.u)
    rows.append(dict(name="control step (Controller.step incl. inverse torques)",
                     value=1e3 * _median_s(lambda: ctrl.step(z), repeats), unit="ms",
                     note=f"median of {repeats}; target < 1 ms (paper: < 100 ms on one 1.7 GHz core)"))
    u = np.deg2rad([-0.229, 0.001, 0.024, 0.035, 0.144, -0.048, 0.042, -0.002])
    rows.append(dict(name="gradient T from polynomials", value=1e6 * _median_s(lambda: model.gradient(u), repeats),
                     unit="us", note="12 x 8, degree 2"))
    rows.append(dict(name="torque histories from u (affine map)", value=1e6 * _median_s(lambda: inv.torque_nm(u), repeats),
                     unit="us", note="(2 x 180) = t0 + G u"))
    rows.append(dict(name="inverse full harmonic-balance solve", value=1e3 * _median_s(lambda: inv.solve(u), 20 if quick else 100),
                     unit="ms", note="no precomputed map: spectral derivatives, free-mode LU solve, 2 x 2 per sample"))
    return rows


if __name__ == "__main__":
    for r in run(quick="--quick" in sys.argv):
        print(f"{r['name']:55s} {r['value']:10.4g} {r['unit']:3s} {r['note']}")
