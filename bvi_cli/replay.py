"""`bvi.py replay BAG [--out DIR]`: offline analysis of a recorded run from the bag alone (no node running).

Uncontrolled = the last revolution under control step 0; controlled = the last revolution under the
final command. Figures (the paper's): Cn*M^2 at 0.87 R, >= 7/rev content, Hann-windowed retreating
side and its window spectrum (Figs 3-5, 9); tip-torsion difference (Figs 6, 10); BVISPL/OASPL maps and
differences (Figs 7, 8, 11, 12); the control history. PNG + CSV + replay.json.
`--republish [--rate X]` plays the bag back onto its ROS topics at X times the recorded pace.
"""
import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from bvi_atr_controller.states import NO_MEASUREMENT

from .recorder import BagError, bag_file, read_arrays, read_messages, report_completeness

R_OVER_R = 0.87  # the paper's station for Cn*M^2 (Figs 3-5, 9)


def load_run(bag) -> dict:
    """The messages a replay needs, as numpy dicts, in bag order."""
    run = {"info": None, "blade_state": [], "noise_map": [], "status": [], "harmonics": [], "command": [],
           "skipped": [], "counts": {}}
    wanted = {"/rotor/info": "info", "/rotor/blade_state": "blade_state", "/acoustics/noise_map": "noise_map",
              "/atr/status": "status", "/acoustics/bpf_harmonics": "harmonics", "/atr/torque_command": "command"}
    for topic, _, _, values in read_arrays(bag, set(wanted), run["skipped"], run["counts"]):
        key = wanted[topic]
        if key == "info":
            run["info"] = values
        else:
            run[key].append(values)
    return run


def _pick(items, step):
    """The last item recorded under control step `step`."""
    chosen = [m for m in items if m["control_step"] == step]
    return chosen[-1] if chosen else None


def final_step(run) -> int:
    steps = [m["control_step"] for m in run["blade_state"]]
    return max(steps) if steps else 0


def applied_command(run):
    """The recorded command in force at the end: the last one of the final blade state's control step whose
    torques are the torque_nm the rotor reports it applies. A command the rotor dropped (unsigned, forged,
    replayed: the bag records every publisher) matches neither; where none matches (the rotor ramped its
    torques down, or an older bag without torque_nm) the first one of that step, as the rotor applies a
    control step once. None: no command."""
    last = final_step(run)
    bs = _pick(run["blade_state"], last)
    same_step = [c for c in run["command"] if c["control_step"] == last]
    applied = np.asarray(bs.get("torque_nm", [])).reshape(-1) if bs is not None else np.zeros(0)
    for c in reversed(same_step):
        torque = np.asarray(c["torque_nm"]).reshape(-1)
        if applied.size and torque.shape == applied.shape and np.array_equal(torque, applied):
            return c
    return same_step[0] if same_step else None


def station(bs: dict, r_m: float):
    """Cn*M^2 (N_psi,) interpolated at radius r_m."""
    radius = bs["radius_m"]
    return np.array([np.interp(r_m, radius, row) for row in bs["cn_m2"]])


def analyse(run) -> dict:
    from bvi_atr_controller.harmonics import WindowSpec, window_spectrum
    from bvi_rotor_sim.postprocess import high_pass_per_rev
    if not run["blade_state"]:
        raise BagError("bag has no /rotor/blade_state messages: nothing to analyse")
    last = final_step(run)
    base, ctrl = _pick(run["blade_state"], 0), _pick(run["blade_state"], last)
    if base is None:
        base = run["blade_state"][0]
    radius_m = run["info"]["radius_m"] if run["info"] else float(base["radius_m"][-1])
    r87 = R_OVER_R * radius_m
    psi = base["azimuth_rad"]
    spec = WindowSpec()
    out = {"final_control_step": int(last), "radius_m": radius_m, "r_station_m": r87, "psi_deg": np.rad2deg(psi)}
    for tag, bs in (("uncontrolled", base), ("controlled", ctrl)):
        cn = station(bs, r87)
        hf = high_pass_per_rev(cn, 7)
        x, windowed, k, amp = window_spectrum(psi, hf, spec, n_harmonics=10)
        out[tag] = {"cn_m2": cn, "cn_m2_hf": hf, "window_x": x, "window_signal": windowed,
                    "window_harmonics": k, "window_amplitude": amp,
                    "tip_torsion_rad": bs["torsion_rad"][:, -1], "revolution": int(bs["revolution"])}
    out["tip_torsion_difference_deg"] = np.rad2deg(out["controlled"]["tip_torsion_rad"]
                                                   - out["uncontrolled"]["tip_torsion_rad"])
    m0, m1 = _pick(run["noise_map"], 0), _pick(run["noise_map"], last)
    if m0 is not None:
        out["map_uncontrolled"] = m0
    if m1 is not None and last != 0:
        out["map_controlled"] = m1
        if m0 is not None and m0["bvispl_db"].shape == m1["bvispl_db"].shape:
            out["map_difference"] = {f: m1[f] - m0[f] for f in ("bvispl_db", "oaspl_db")}
    steps = [s for s in run["status"] if s["state"] not in NO_MEASUREMENT]
    out["history"] = {"control_step": [int(s["control_step"]) for s in steps],
                      "state": [s["state"] for s in steps], "cost": [float(s["cost"]) for s in steps],
                      "u_rad": [s["u_rad"].tolist() for s in steps], "z_db": [s["z_db"].tolist() for s in steps]}
    h0, h1 = _pick(run["harmonics"], 0), _pick(run["harmonics"], last)
    for tag, h in (("uncontrolled", h0), ("controlled", h1)):
        if h is not None:
            out[tag]["bvispl_db"], out[tag]["oaspl_db"] = float(h["bvispl_db"][0]), float(h["oaspl_db"][0])
            out[tag]["spl_db"], out[tag]["harmonics"] = h["spl_db"][0], h["harmonics"]
            out[tag]["bvispl_by_mic_db"] = {str(n): float(b) for n, b in zip(h.get("names", []), h["bvispl_db"])}
    return out


def numbers(res) -> dict:
    """The JSON summary of an analysis."""
    u, c = res["uncontrolled"], res["controlled"]
    k = list(u["window_harmonics"])
    d = {"final_control_step": res["final_control_step"], "r_station_m": res["r_station_m"],
         "cn_m2_hf_peak_to_peak": {"uncontrolled": float(np.ptp(u["cn_m2_hf"])), "controlled": float(np.ptp(c["cn_m2_hf"]))},
         "window_amplitude_h4": {"uncontrolled": float(u["window_amplitude"][k.index(4)]),
                                 "controlled": float(c["window_amplitude"][k.index(4)])},
         "window_amplitude_h5": {"uncontrolled": float(u["window_amplitude"][k.index(5)]),
                                 "controlled": float(c["window_amplitude"][k.index(5)])},
         "tip_torsion_difference_peak_to_peak_deg": float(np.ptp(res["tip_torsion_difference_deg"])),
         "history": res["history"]}
    for tag in ("uncontrolled", "controlled"):
        if "bvispl_db" in res[tag]:
            d[f"{tag}_mic_bvispl_db"], d[f"{tag}_mic_oaspl_db"] = res[tag]["bvispl_db"], res[tag]["oaspl_db"]
    if "map_difference" in res:
        for f, diff in res["map_difference"].items():
            d[f"plane_{f}_max_reduction"], d[f"plane_{f}_max_increase"] = float(-diff.min()), float(diff.max())
    return d


def write_outputs(res, out: Path) -> list:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out.mkdir(parents=True, exist_ok=True)
    files = []

    def save(fig, name):
        fig.tight_layout()
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        files.append(out / name)
    u, c, psi = res["uncontrolled"], res["controlled"], res["psi_deg"]
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(psi, u["cn_m2_hf"], label="uncontrolled")
    ax.plot(psi, c["cn_m2_hf"], label=f"controlled (step {res['final_control_step']})")
    ax.set(xlabel="azimuth (deg)", ylabel="Cn M^2, >= 7/rev", title=f"Cn M^2 high-frequency content at r/R = {R_OVER_R}")
    ax.legend()
    save(fig, "cn_m2_hf_087R.png")
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for tag, d in (("uncontrolled", u), ("controlled", c)):
        a1.plot(260 + 60 * d["window_x"], d["window_signal"], label=tag)
        a2.bar(d["window_harmonics"] + (0.2 if tag == "controlled" else -0.2), d["window_amplitude"], width=0.4,
               label=tag)
    a1.set(xlabel="azimuth (deg)", ylabel="Hann-windowed Cn M^2 (>= 7/rev)", title="retreating-side window")
    a2.set(xlabel="window harmonic", ylabel="amplitude", title="window spectrum")
    a1.legend()
    a2.legend()
    save(fig, "cn_m2_window_spectrum.png")
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(psi, res["tip_torsion_difference_deg"])
    ax.set(xlabel="azimuth (deg)", ylabel="controlled - uncontrolled (deg)", title="blade tip torsion difference")
    save(fig, "tip_torsion_difference.png")
    maps = [(k, res[k]) for k in ("map_uncontrolled", "map_controlled") if k in res]
    for field in ("bvispl_db", "oaspl_db"):
        panels = [(k.split("_")[1], m["x_m"], m["y_m"], m[field]) for k, m in maps]
        if "map_difference" in res:
            m = res["map_controlled"]
            panels.append(("difference", m["x_m"], m["y_m"], res["map_difference"][field]))
        if not panels:
            continue
        fig, axes = plt.subplots(1, len(panels), figsize=(5 * len(panels), 4), squeeze=False)
        levels = np.concatenate([p[3].ravel() for p in panels if p[0] != "difference"])
        for ax, (tag, x, y, val) in zip(axes[0], panels):
            if tag == "difference":  # symmetric scale about 0 dB
                lim = max(float(np.max(np.abs(val))), 1e-6)
                im = ax.pcolormesh(x, y, val, shading="auto", cmap="RdBu_r", vmin=-lim, vmax=lim)
            else:  # one scale for the uncontrolled and controlled maps
                im = ax.pcolormesh(x, y, val, shading="auto", cmap="viridis", vmin=levels.min(), vmax=levels.max())
            fig.colorbar(im, ax=ax, label=f"{field.split('_')[0].upper()} (dB)")
            ax.set(xlabel="x (m, aft)", ylabel="y (m, advancing side)", title=f"{field.split('_')[0].upper()} {tag}",
                   aspect="equal")
        save(fig, f"map_{field.split('_')[0]}.png")
    h = res["history"]
    if h["cost"]:
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
        a1.semilogy(h["control_step"], h["cost"], "o-")
        a1.set(xlabel="control step", ylabel="J", title="cost")
        a2.plot(h["control_step"], np.rad2deg(np.array(h["u_rad"])), "o-")
        a2.set(xlabel="control step", ylabel="u (deg)", title="control variables")
        save(fig, "control_history.png")
    np.savetxt(out / "cn_m2_087R.csv", np.column_stack([psi, u["cn_m2"], c["cn_m2"], u["cn_m2_hf"], c["cn_m2_hf"],
                                                          res["tip_torsion_difference_deg"]]),
               delimiter=",", header="psi_deg,cn_m2_uncontrolled,cn_m2_controlled,cn_m2_hf_uncontrolled,"
                                     "cn_m2_hf_controlled,tip_torsion_difference_deg", comments="")
    files.append(out / "cn_m2_087R.csv")
    if h["cost"]:
        rows = [[s, j] + list(uu) for s, j, uu in zip(h["control_step"], h["cost"], h["u_rad"])]
        np.savetxt(out / "control_history.csv", np.array(rows), delimiter=",",
                   header="control_step,cost," + ",".join(f"u{k}_rad" for k in range(len(h["u_rad"][0]))), comments="")
        files.append(out / "control_history.csv")
    (out / "replay.json").write_text(json.dumps(numbers(res), indent=1, default=float))
    files.append(out / "replay.json")
    return files


def republish(bag, rate: float) -> int:
    """Play the bag back: raw CDR bytes onto each topic with the contract QoS, at `rate` x recorded pace."""
    import rclpy

    from bvi_ros.wire import CLOCK_TOPIC, TOPICS, message_class, qos
    from bvi_ros.runtime import ros_init, shutdown, stop_event
    ros_init([sys.argv[0]])
    stop = stop_event()
    node = rclpy.create_node("bvi_replay")
    # the contract's publishers up front, then a moment for subscribers to match them
    pubs = {t: node.create_publisher(message_class(ty), t, qos(kind)) for t, (ty, kind) in TOPICS.items()}
    pubs[CLOCK_TOPIC[0]] = node.create_publisher(message_class(CLOCK_TOPIC[1]), CLOCK_TOPIC[0], qos("clock"))
    end = time.monotonic() + 3.0
    while time.monotonic() < end and min(p.get_subscription_count() for p in pubs.values()) < 1:
        rclpy.spin_once(node, timeout_sec=0.1)
    time.sleep(0.5)
    t_bag0 = t_wall0 = None
    n = 0
    for topic, type_name, t_ns, data in read_messages(bag):
        if stop.is_set():
            break
        if topic not in pubs:
            pubs[topic] = node.create_publisher(message_class(type_name), topic, qos("stream"))
            time.sleep(0.5)
        if t_bag0 is None:
            t_bag0, t_wall0 = t_ns, time.monotonic()
        wait = (t_ns - t_bag0) * 1e-9 / rate - (time.monotonic() - t_wall0)
        if wait > 0:
            time.sleep(wait)
        pubs[topic].publish(data)
        n += 1
    print(f"replay: republished {n} messages on {len(pubs)} topics", flush=True)
    time.sleep(0.5)
    shutdown(node)
    return 0


def main(argv) -> int:
    ap = argparse.ArgumentParser(prog="bvi.py replay", description=__doc__.splitlines()[0])
    ap.add_argument("bag")
    ap.add_argument("--out", help="output folder (default <bag>/replay)")
    ap.add_argument("--republish", action="store_true", help="play the bag onto ROS topics")
    ap.add_argument("--rate", type=float, default=1.0, help="playback speed factor (> 0)")
    ap.add_argument("--force", action="store_true", help="overwrite an earlier replay's outputs in the folder")
    ap.add_argument("--strict", action="store_true", help="exit 1 (writing nothing) when the bag is incomplete "
                    "against its metadata or holds malformed messages; without it they are warnings")
    a = ap.parse_args(argv)
    out = Path(a.out) if a.out else Path(a.bag) / "replay"
    if not a.republish and not a.force and out.is_dir() and any(out.iterdir()):
        print(f"replay: {out} exists and is not empty (an earlier replay?): --force overwrites it, --out DIR "
              "writes elsewhere; nothing was written", file=sys.stderr)
        return 2
    try:
        bag_file(a.bag)
        if a.republish:
            if not a.rate > 0:
                print(f"replay: --rate {a.rate}: must be > 0", file=sys.stderr)
                return 2
            return republish(a.bag, a.rate)
        run = load_run(a.bag)
        if not report_completeness(a.bag, "replay", run["skipped"], a.strict, run["counts"]):
            return 1
        res = analyse(run)
    except BagError as exc:
        print(f"replay: {exc}", file=sys.stderr)
        return 2
    try:
        files = write_outputs(res, out)
    except OSError as exc:
        print(f"replay: --out {out}: cannot write it ({exc.strerror or exc})", file=sys.stderr)
        return 2
    summary = numbers(res)
    print(f"replay of {a.bag}: final control step {summary['final_control_step']}")
    for key in ("uncontrolled_mic_bvispl_db", "controlled_mic_bvispl_db", "plane_bvispl_db_max_reduction",
                "plane_bvispl_db_max_increase", "tip_torsion_difference_peak_to_peak_deg"):
        if key in summary:
            print(f"  {key}: {summary[key]:.3f}")
    print(f"  wrote {len(files)} files to {out}")
    return 0
