"""Controller benchmarks: one control step (T from the polynomials, gains, Eq. 6 update, limits, inverse torques),
the inverse problem pieces, and the cost of database cases (BVI_BENCH_PLANT=1: one free-wake plant case;
BVI_BENCH_DATABASE=1 as well: a whole serial database)."""
import os
import sys
import time
from pathlib import Path

import numpy as np

_ROOT = Path(__file__).resolve().parent.parent
for _pkg in ("bvi_rotor_sim", "bvi_acoustics", "bvi_atr_controller"):
    if str(_ROOT / "src" / _pkg) not in sys.path:
        sys.path.insert(0, str(_ROOT / "src" / _pkg))

from bvi_atr_controller.config import load_config, make_controller  # noqa: E402
from bvi_atr_controller.database import DatabaseError, run_database  # noqa: E402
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
    paper = load_config(overrides={"trust_region.step_control": "paper", "adaptive.gradient_update": "fixed"})
    for label, c in (("trust region + adaptive T (default)", cfg), ("paper's law, fixed T", paper)):
        ctrl = make_controller(c, model, inv)
        ctrl.step(plant(ctrl.u))  # one step taken: the loop's state from then on (best point, RLS pair)
        z = plant(ctrl.u)
        rows.append(dict(name=f"control step (Controller.step incl. inverse torques), {label}",
                         value=1e3 * _median_s(lambda: ctrl.step(z), repeats), unit="ms",
                         note=f"median of {repeats}; target < 1 ms (paper: < 100 ms on one 1.7 GHz core)"))
    u = np.deg2rad([-0.229, 0.001, 0.024, 0.035, 0.144, -0.048, 0.042, -0.002])
    rows.append(dict(name="gradient T from polynomials", value=1e6 * _median_s(lambda: model.gradient(u), repeats),
                     unit="us", note="12 x 8, degree 2"))
    rows.append(dict(name="torque histories from u (affine map)", value=1e6 * _median_s(lambda: inv.torque_nm(u), repeats),
                     unit="us", note="(2 x 180) = t0 + G u"))
    rows.append(dict(name="inverse full harmonic-balance solve", value=1e3 * _median_s(lambda: inv.solve(u), 20 if quick else 100),
                     unit="ms", note="no precomputed map: spectral derivatives, free-mode LU solve, 2 x 2 per sample"))
    rows += _rotor_rows(cfg, quick)
    return rows


def _rotor_rows(cfg, quick):
    """Cost of one database case on the rotor simulator (coarse case), and a serial database when FW-H inputs exist."""
    try:
        from bvi_rotor_sim.case import COARSE_CASE, load_case
        from bvi_rotor_sim.solver import solve_rotor
        from bvi_rotor_sim.torsion_only import torsion_operator
    except ImportError as exc:
        return [dict(name="rotor case evaluation", value="n/a", unit="", note=f"rotor simulator not importable: {exc}")]
    from bvi_atr_controller.plant import PlantError, RotorPlant
    case = load_case(COARSE_CASE)
    t = time.perf_counter()
    base = solve_rotor(case, model="torsion_only")
    t_base = time.perf_counter() - t
    inv = TorsionInverse(torsion_operator(case, base), cfg.window)
    u = np.deg2rad([-0.229, 0.001, 0.024, 0.035, 0.144, -0.048, 0.042, -0.002])
    t_case = _median_s(lambda: solve_rotor(case, model="torsion_only", torque_nm=inv.torque_nm(u), initial=base),
                       2 if quick else 5)
    rows = [dict(name="rotor baseline solve (torsion_only, coarse, uniform inflow)", value=t_base, unit="s",
                 note="72 steps, 3 torsion modes, trimmed; once per database"),
            dict(name="rotor solve per database case (torsion_only, coarse, uniform inflow)", value=t_case, unit="s",
                 note=f"warm start from the baseline; x {len(cfg.design.cases())} cases = serial rotor part of the database")]
    if quick or os.environ.get("BVI_BENCH_PLANT") != "1":
        rows.append(dict(name="plant case (rotor + free-wake BEM + FW-H, coarse)", value="skipped", unit="",
                         note="minutes per case on 2 cores: set BVI_BENCH_PLANT=1 (and BVI_BENCH_DATABASE=1 for a database)"))
        return rows
    try:  # one plant case = controlled rotor solve with the free-wake BEM + F1A at the controller mic
        plant = RotorPlant(case, cfg.model, cfg.window)
        t = time.perf_counter()
        plant(np.zeros(cfg.window.n_controls))
        t_base = time.perf_counter() - t
        t = time.perf_counter()
        plant(u)
        rows += [dict(name="plant baseline (rotor + free-wake BEM + FW-H, coarse)", value=t_base, unit="s", note="once"),
                 dict(name="plant case (rotor + free-wake BEM + FW-H, coarse)", value=time.perf_counter() - t, unit="s",
                      note="one database case / one closed-loop revolution of the simulator")]
        if os.environ.get("BVI_BENCH_DATABASE") == "1":
            t = time.perf_counter()
            db = run_database(plant, cfg.design, plant_key=plant.key, model=cfg.model)
            rows.append(dict(name="database generation, serial, rotor + FW-H (coarse)", value=time.perf_counter() - t,
                             unit="s", note=f"{len(db)} cases (baseline reused)"))
    except (PlantError, DatabaseError, RuntimeError, ImportError) as exc:
        rows.append(dict(name="plant case (rotor + free-wake BEM + FW-H, coarse)", value="n/a", unit="", note=str(exc)[:200]))
    return rows


if __name__ == "__main__":
    for r in run(quick="--quick" in sys.argv):
        v = r["value"]
        print(f"{r['name']:70s} {v if isinstance(v, str) else format(v, '10.4g'):>10s} {r['unit']:3s} {r['note']}")
