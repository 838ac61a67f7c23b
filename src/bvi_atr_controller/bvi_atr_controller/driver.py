"""Standalone controller driver (no ROS): database -> identification -> closed loop, results to a folder.

python3 -m bvi_atr_controller.driver --plant synthetic --out runs/ctrl
python3 -m bvi_atr_controller.driver --plant rotor --case src/bvi_rotor_sim/config/hart2_coarse.yaml --out runs/ctrl
"""
import argparse
import json
import sys
from pathlib import Path

import numpy as np

from .config import load_config, make_controller
from .database import Database, DatabaseError, run_database
from .identification import identify


def ensure_database(cfg, evaluate, plant_key: str, path=None, progress=None) -> Database:
    """Load the database at `path` (default cfg.database_path), evaluate only the design cases it lacks, save."""
    path = Path(path or cfg.database_path)
    cases = cfg.design.cases()
    existing = None
    if path.with_suffix(".json").exists():
        existing = Database.load(path)
        if (existing.plant_key, existing.model) != (plant_key, cfg.model):
            if progress:
                progress(f"{path}: database is for plant {existing.plant_key!r} model {existing.model!r}, not "
                         f"{plant_key!r} {cfg.model!r}: generating a new one (the file is replaced)")
            existing = None
        else:
            try:
                existing.require(cases)
                return existing
            except DatabaseError as exc:
                if progress:
                    progress(f"{exc}: evaluating the missing cases")
    line = (lambda p: progress(p.line())) if progress else None
    db = run_database(evaluate, cases, line, plant_key=plant_key, model=cfg.model, existing=existing,
                      meta={"design": cfg.design.to_dict(), "config": cfg.source})
    db.save(path)
    return db


def closed_loop(controller, evaluate, max_steps: int, log=None):
    """Apply u, measure z = evaluate(u), step the controller, until converged or max_steps; list of StepResult."""
    history = []
    for n in range(max_steps):
        r = controller.step(evaluate(controller.u.copy()), last=n + 1 == max_steps)
        history.append(r)
        if log:
            log(f"step {r.control_step:3d} J={r.cost:12.6g} (z'Wz z {r.cost_output:.6g}, u'Wu u {r.cost_control:.6g}, "
                f"ratio {r.cost_ratio:.3g}, next predicted {r.predicted_cost:.6g}) |du|={r.du_norm_rad:9.3g} rad "
                f"state={r.state} {r.message}")
        if r.converged:
            break
    return history


def write_results(out, history, model, db, names):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    u = np.array([r.u_rad for r in history])
    z = np.array([r.z_db for r in history])
    arrays = dict(u_rad=u, z_db=z, **{k: np.array([getattr(r, k) for r in history]) for k in (
                  "cost", "cost_output", "cost_control", "predicted_cost", "cost_ratio", "best_cost", "trust_radius_rad")},
                  step_compute_s=np.array([r.step_compute_s for r in history]), r2=model.r2,
                  gradient_at_final=model.gradient(history[-1].u_rad))
    if history[-1].torque_nm is not None:
        arrays.update(torque_nm=history[-1].torque_nm, azimuth_rad=history[-1].azimuth_rad)
    np.savez(out / "controller_history.npz", **arrays)
    summary = {"steps": len(history), "converged": bool(history[-1].converged), "final_state": history[-1].state,
               "u_final_deg": dict(zip(names, np.rad2deg(history[-1].u_rad).round(5).tolist())),
               "cost_first": history[0].cost, "cost_final": history[-1].cost, "cost_best": history[-1].best_cost,
               "z_first_db": z[0].round(3).tolist(), "z_final_db": z[-1].round(3).tolist(),
               "median_step_compute_s": float(np.median(arrays["step_compute_s"])),
               "r2_min": float(np.nanmin(model.r2)), "combined_rms_db": model.combined_rms_db,
               "database_cases": len(db)}
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    return summary


def build_plant(kind: str, cfg, case_path=None, need_inverse: bool = True):
    """(evaluate, plant_key, inverse); need_inverse=False gives None for the rotor plant and leaves its
    baseline unloaded until the first evaluate (an idle worker then holds neither the time nor the memory)."""
    if kind == "synthetic":
        from .inverse import TorsionInverse
        from .synthetic import QuadraticPlant, synthetic_torsion_operator
        plant = QuadraticPlant(cfg.n_outputs, cfg.window.n_controls)
        return plant, plant.key, TorsionInverse(synthetic_torsion_operator(), cfg.window, cfg.include_baseline_residual)
    from .plant import RotorPlant
    plant = RotorPlant.from_case_file(case_path, cfg)
    return plant, plant.key, (plant.inverse if need_inverse else None)


def plant_key_of(kind: str, cfg, case_path=None) -> str:
    """build_plant's key without building the plant or solving anything (what a farm client asks for)."""
    if kind == "synthetic":
        from .synthetic import QuadraticPlant
        return QuadraticPlant(cfg.n_outputs, cfg.window.n_controls).key
    from .plant import RotorPlant
    return RotorPlant.from_case_file(case_path, cfg).key


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", help="controller YAML (default config/controller.yaml)")
    ap.add_argument("--plant", choices=("synthetic", "rotor"), default="synthetic")
    ap.add_argument("--case", help="rotor case YAML for --plant rotor")
    ap.add_argument("--database", help="database path stem (default: <out>/database)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--steps", type=int, help="max control steps (default: the config's)")
    a = ap.parse_args(argv)
    cfg = load_config(a.config)
    from .database import wire_key
    evaluate, key, inverse = build_plant(a.plant, cfg, a.case)
    key = wire_key(key)  # the database key carries the plant chain's code digest, as the farmed databases do
    db = ensure_database(cfg, evaluate, key, a.database or Path(a.out) / "database", progress=print)
    model = identify(db, cfg.degree)
    print(f"identified T: degree {cfg.degree}, min R^2 {np.nanmin(model.r2):.5f}, "
          f"combined-case rms {model.combined_rms_db:.3g} dB")
    ctrl = make_controller(cfg, model, inverse)
    history = closed_loop(ctrl, evaluate, a.steps or cfg.max_steps, print)
    s = write_results(a.out, history, model, db, cfg.window.names())
    print(json.dumps({k: s[k] for k in ("steps", "converged", "cost_first", "cost_final", "u_final_deg")}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
