"""A stage's bag -> the study's numbers and curves (builds on replay.load_run / replay.analyse).

Uncontrolled = the last revolution under control step 0, controlled = the last under the final command
(replay's choice). Adds what the paper's Section 4 reports beyond replay: the dominant window harmonics,
Table 2/3 layout of u, N_b/rev hub loads, the region behind the rotor, the controller cost per step.
"""
import numpy as np
from bvi_atr_controller.harmonics import WindowSpec
from bvi_atr_controller.states import NO_MEASUREMENT, STEP_FIELDS, STEP_STATES, ControlState

from .replay import _pick, analyse, applied_command, final_step, load_run

U_NAMES = tuple(WindowSpec().names())  # the paper's one window (Table 2 order)
HUB_NAMES = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
# Choice: "behind the rotor" (paper Sec. 4.2) = noise-plane points aft of the disc, x > R (x aft).
BEHIND_X_OVER_R = 1.0


def _finite(x) -> float:
    x = float(x)
    if not np.isfinite(x):
        raise ValueError(f"non-finite value {x}")
    return x


def dominant_window_harmonics(harmonics, amplitude, n: int = 2) -> list:
    """The n largest window harmonics (k >= 1), largest first."""
    k, a = np.asarray(harmonics), np.asarray(amplitude)
    order = [int(k[i]) for i in np.argsort(-a) if k[i] >= 1]
    return order[:n]


def hub_nbrev(bs: dict) -> dict:
    amp = np.asarray(bs["hub_loads_nbrev_amplitude"], dtype=float)
    return {name: float(v) for name, v in zip(HUB_NAMES, amp)}


def region_stats(m: dict, diff: np.ndarray, radius_m: float) -> dict:
    """Min / max / mean of a difference map (rows y, columns x) behind the rotor (x > R), on each side
    (advancing y > 0, retreating y < 0) and on the whole plane."""
    x = np.asarray(m["x_m"])
    behind = x > BEHIND_X_OVER_R * radius_m
    d = np.asarray(diff)
    sub = d[:, behind]
    mean = lambda a: float(a.mean()) if a.size else float("nan")  # noqa: E731
    out = {"min_db": float(d.min()), "max_db": float(d.max()), "mean_db": float(d.mean()),
           "behind_min_db": float(sub.min()) if sub.size else float("nan"),
           "behind_mean_db": mean(sub),
           "behind_fraction_reduced": float(np.mean(sub < 0)) if sub.size else float("nan")}
    if "y_m" in m:
        y = np.asarray(m["y_m"])
        out["advancing_mean_db"], out["retreating_mean_db"] = mean(d[y > 0, :]), mean(d[y < 0, :])
    return out


def map_peaks(m: dict, field: str = "bvispl_db") -> dict:
    """Where a map (rows y, columns x) is loudest: {region: [level_db, x_m, y_m]} on the whole plane, the advancing
    side (y > 0) and the retreating side downstream of the hub (y < 0, x > 0), where BVI lobes of a descending
    rotor lie (the issue's HART II comparison, docs/AIRLOADS.md); a region without points is left out."""
    x, y, level = np.asarray(m["x_m"]), np.asarray(m["y_m"]), np.asarray(m[field])
    yy, xx = np.meshgrid(y, x, indexing="ij")
    out = {}
    for region, mask in (("plane", np.ones_like(level, bool)), ("advancing", yy > 0), ("retreating", (yy < 0) & (xx > 0))):
        if mask.any():
            k = np.flatnonzero(mask)[np.argmax(level[mask])]
            out[region] = [float(level.flat[k]), float(xx.flat[k]), float(yy.flat[k])]
    return out


def analyse_bag(bag) -> dict:
    """Everything the report needs from one bag; raises BagError / ValueError naming what is missing."""
    run = load_run(bag)
    res = analyse(run)
    last = final_step(run)
    base_bs, ctrl_bs = _pick(run["blade_state"], 0) or run["blade_state"][0], _pick(run["blade_state"], last)
    out = {"bag": str(bag), "res": res, "final_control_step": int(last)}
    for tag, bs in (("uncontrolled", base_bs), ("controlled", ctrl_bs)):
        r = res[tag]
        out[tag] = {"dominant_window_harmonics": dominant_window_harmonics(r["window_harmonics"],
                                                                           r["window_amplitude"]),
                    "cn_m2_hf_peak_to_peak": float(np.ptp(r["cn_m2_hf"])),
                    "window_amplitude": {int(k): float(a) for k, a in zip(r["window_harmonics"],
                                                                          r["window_amplitude"])},
                    "hub_nbrev": hub_nbrev(bs), "thrust_n": float(bs["thrust_n"]), "model": bs["model"],
                    "converged": bool(bs["converged"]), "residual": float(bs["residual"]),
                    "trim_controls_deg": np.rad2deg(np.asarray(bs["trim_controls_rad"])).tolist(),
                    "solve_wall_s": float(bs.get("solve_wall_s", np.nan))}
        for key in ("bvispl_db", "oaspl_db"):
            if key in r:
                out[tag][f"mic_{key}"] = float(r[key])
        if "bvispl_by_mic_db" in r:
            out[tag]["bvispl_by_mic_db"] = dict(r["bvispl_by_mic_db"])
        if "spl_db" in r:
            out[tag]["mic_spl_db"] = np.asarray(r["spl_db"]).tolist()
            out[tag]["mic_harmonics"] = np.asarray(r["harmonics"]).astype(int).tolist()
    out["tip_torsion_difference_p2p_deg"] = float(np.ptp(res["tip_torsion_difference_deg"]))
    steps = [s for s in run["status"] if s["state"] in STEP_STATES]
    out["control_steps"] = len(steps)
    out["step_compute_s"] = [float(s["step_compute_s"]) for s in steps]
    out["steps"] = [{k: (s.get(k, "") if k == "state" else int(s.get(k, 0)) if k == "control_step" else
                         float(s.get(k, np.nan))) for k in STEP_FIELDS} for s in steps]
    out["cost_history"] = [float(s["cost"]) for s in run["status"]
                           if s["state"] not in NO_MEASUREMENT | {ControlState.FAULT}]
    final_cmd = applied_command(run)
    final_u = final_cmd["u_rad"] if final_cmd is not None else np.zeros(8)
    out["u_final_rad"] = np.asarray(final_u).tolist()
    zs = [s["z_db"] for s in run["status"] if s["state"] not in NO_MEASUREMENT | {ControlState.FAULT}
          and np.all(np.isfinite(s["z_db"]))]
    out["z_final_db"] = np.asarray(zs[-1]).tolist() if zs else None
    # the command's own labels (several windows: "<window>.phiI_4C"); a bag without them has the paper's 8
    labels = list(final_cmd.get("u_labels", [])) if final_cmd is not None else []
    names = labels if len(labels) == np.size(final_u) else U_NAMES
    out["u_deg"] = {str(n): float(v) for n, v in zip(names, np.rad2deg(np.asarray(final_u)))}
    out["states"] = [s["state"] for s in run["status"]]
    ends = {ControlState.FINISHED, ControlState.STEP_LIMIT, ControlState.FAULT, ControlState.CONVERGED}
    out["messages"] = [s["message"] for s in run["status"] if s["state"] in ends][-3:]
    out["identification_messages"] = [s["message"] for s in run["status"]
                                      if s["state"] == ControlState.IDENTIFYING][-2:]
    if final_cmd is not None:
        torque = np.asarray(final_cmd["torque_nm"])
        out["peak_torque_nm"] = float(np.max(np.abs(torque))) if torque.size else float("nan")
    radius_m = res["radius_m"]
    if "map_difference" in res:
        out["map_stats"] = {f: region_stats(res["map_controlled"], d, radius_m)
                            for f, d in res["map_difference"].items()}
    if "map_uncontrolled" in res:
        m = res["map_uncontrolled"]
        out["map_uncontrolled_range"] = {f: [float(np.min(m[f])), float(np.max(m[f]))]
                                         for f in ("bvispl_db", "oaspl_db")}
        out["map_plane_z_m"] = float(m["plane_z_m"])
        out["map_uncontrolled_peaks"] = map_peaks(m)
    return out


def check_finite(a: dict, closed_loop: bool) -> list:
    """Names of the headline numbers of a stage that are missing or non-finite (empty = all good)."""
    bad = []

    def need(name, value):
        try:
            _finite(value)
        except (TypeError, ValueError):
            bad.append(name)
    u = a["uncontrolled"]
    need("cn_m2_hf_peak_to_peak", u["cn_m2_hf_peak_to_peak"])
    need("mic_bvispl_db", u.get("mic_bvispl_db"))
    need("mic_oaspl_db", u.get("mic_oaspl_db"))
    for k, v in u["hub_nbrev"].items():
        need(f"hub_nbrev {k}", v)
    if "map_uncontrolled_range" not in a:
        bad.append("noise map (uncontrolled)")
    if closed_loop:
        need("tip_torsion_difference_p2p_deg", a["tip_torsion_difference_p2p_deg"])
        for k, v in a["u_deg"].items():
            need(f"u {k}", v)
        need("controlled mic_bvispl_db", a["controlled"].get("mic_bvispl_db"))
        if "map_stats" not in a:
            bad.append("noise-map difference (controlled - uncontrolled)")
        if not a["step_compute_s"]:
            bad.append("controller step compute time")
    return bad


def identification_quality(stem, degree: int, u_final_rad=None, z_final_db=None, wz_per_db2=None) -> dict:
    """How well the least-squares polynomials (Sec. 3.3) describe the open-loop database, and what they
    predict at the final u against the z measured there. The prediction numbers cover the harmonics J
    weighs (wz_per_db2 > 0; all when not given): the others do not steer the controller."""
    from bvi_atr_controller.database import Database
    from bvi_atr_controller.identification import identify
    db = Database.load(stem)
    g = identify(db, degree)
    r2 = g.r2[np.isfinite(g.r2)]
    t0 = g.gradient(np.zeros(db.u_rad.shape[1]))
    out = {"database": str(stem), "model": db.model, "plant_key": db.plant_key, "n_cases": len(db),
           "degree": int(degree), "r2_min": float(r2.min()) if r2.size else float("nan"),
           "r2_median": float(np.median(r2)) if r2.size else float("nan"),
           "combined_rms_db": float(g.combined_rms_db),
           "z_spread_db": float(np.max(np.ptp(db.z_db, axis=0))),
           "t_norm_db_per_deg": float(np.linalg.norm(t0) * np.deg2rad(1.0)),
           "t_singular_db_per_deg": (np.linalg.svd(t0, compute_uv=False) * np.deg2rad(1.0)).tolist(),
           "z0_db": np.asarray(g.z0_db).tolist()}
    if u_final_rad is not None and z_final_db is not None and np.all(np.isfinite(z_final_db)):
        pred = g.predict(np.asarray(u_final_rad))
        meas, z0 = np.asarray(z_final_db, float), np.asarray(g.z0_db, float)
        w = np.ones(pred.size) if wz_per_db2 is None else np.asarray(wz_per_db2, float).reshape(-1)
        if w.size == 1:  # one value weighs every output alike, as the controller reads it (config.py)
            w = np.full(pred.size, w[0])
        if w.shape != pred.shape:
            raise ValueError(f"weights.wz_per_db2 has {w.size} values, the database {pred.size} outputs")
        on = w > 0
        out["predicted_z_final_db"] = pred.tolist()
        out["measured_z_final_db"] = meas.tolist()
        out["weighted_outputs"] = np.flatnonzero(on).tolist()
        out["prediction_rms_error_db"] = float(np.sqrt(np.mean((pred[on] - meas[on]) ** 2)))
        out["predicted_mean_dz_db"] = float(np.mean(pred[on] - z0[on]))
        out["measured_mean_dz_db"] = float(np.mean(meas[on] - z0[on]))
    return out


def find_database(model: str, after_s: float, before_s: float):
    """Fallback when the controller's log did not name it: the newest cached database of this model written
    while the stage ran (cache/identification/); None if there is none (a database reused from an earlier
    run is found through the controller's log line only)."""
    from .processes import ROOT
    best = None
    for p in (ROOT / "cache" / "identification").glob("*.json"):
        t = p.stat().st_mtime
        if not after_s <= t <= before_s:
            continue
        try:
            import json
            if json.loads(p.read_text()).get("model") != model:
                continue
        except (OSError, ValueError):
            continue
        if best is None or t > best.stat().st_mtime:
            best = p
    return best.with_suffix("") if best else None
