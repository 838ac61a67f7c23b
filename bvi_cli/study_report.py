"""<out>/REPORT.md: every stage's figures and the paper-vs-ours tables, from the stages' bags alone."""
import json
import os
import platform
import time
from collections import namedtuple
from pathlib import Path

import numpy as np
from bvi_atr_controller.states import step_line

from . import study_figures as F
from .processes import ROOT
from .study_analysis import HUB_NAMES, U_NAMES, analyse_bag, check_finite
from .study_config import controller_path

# The paper's Section 4 numbers (Anobile, Bernardini, Gennaretti).
PAPER = {
    "dominant_window_harmonics": [4, 5],
    "table2_deg": [-0.229, +0.001, +0.024, +0.035, +0.144, -0.048, +0.042, -0.002],
    "table3_deg": [-0.092, -0.019, -0.047, +0.068, +0.040, +0.002, +0.018, +0.008],
    "control_torsion_only": {"p2p_deg": 0.6, "bvispl_min_db": -7.0, "bvispl_max_db": 2.5,
                             "oaspl_min_db": -2.0, "oaspl_max_db": 1.0},
    "control_full": {"p2p_deg": 0.45, "bvispl_min_db": -2.7, "bvispl_max_db": 3.0,
                     "oaspl_min_db": -1.5, "oaspl_max_db": 1.5},
    "controller_step_s": 0.1,
    "total_wall_s": 7200.0,  # the target, not a paper number
}
# A closed-loop stage's figure numbers (window, tip torsion, maps, difference maps), title, the paper's table of
# u, the headline rows' tag and the PAPER entry its numbers are compared with.
Fig = namedtuple("Fig", "win tip map diff title table tag paper")
FIGS = {"control_torsion_only": Fig("5", "6", "7", "8", "only-torsion rotor (Sec. 4.2)", "Table 2",
                                    "4.2 only-torsion", "control_torsion_only"),
        "control_full": Fig("9", "10", "11", "12",
                            "complete aeroelastic rotor, T from the only-torsion model (Sec. 4.3)", "Table 3",
                            "4.3 full", "control_full")}
# control_full's figure numbers (a suffix would read as a panel, "Fig. 9b"), its own title, tag and files
FIGS["control_full_paper_law"] = FIGS["control_full"]._replace(title="complete rotor, paper's fixed-T law (Sec. 4.3)",
                                                               tag="4.3 full, paper's law")
# Stages compared in one table each: (heading, stages, what differs)
SIDE_BY_SIDE = (("Sec. 4.3 side by side: our controller and the paper's law", ("control_full", "control_full_paper_law")),
                ("Both sides and several microphones: the paper's window and microphone beside them",
                 ("control_torsion_only", "control_both_sides", "control_aft_mics")))


def fig_of(stage) -> Fig:
    """FIGS' entry of a closed-loop stage; another stage gets its model's Sec. 4.2 / 4.3 entry under its name."""
    if stage.name in FIGS:
        return FIGS[stage.name]
    base = FIGS["control_torsion_only" if stage.model == "torsion_only" else "control_full"]
    return base._replace(title=f"{base.title}, stage {stage.name}", tag=f"{base.tag} ({stage.name})")


# Why our numbers can differ from the paper's (referenced from the flagged rows).
REASONS = {
    "inflow": "wake model: our periodic free-wake BEM (bvi_rotor_sim.bem) is a different implementation, at "
              "the study's resolution, of the paper's free-wake BEM; the BVI loads (miss distance, vortex core) "
              "drive every >= 7/rev number",
    "structure": "section properties: ours are uniform and tuned only to Table 1's three frequencies (the "
                 "paper's Fig. 2 mass distribution is not tabulated)",
    "omega": "the paper prints 190.12 rad/s; we use 109.12 rad/s (tip Mach 0.64): 190.12 gives tip Mach 1.1 and a flap frequency below 1/rev",
    "weights": "W_z, W_u (controller.yaml) are not published: the control effort (|u|, tip twist) scales with "
               "W_u; the paper's values are unknown",
    "mic": "controller microphone position: the paper gives none; ours is below the control window's centre "
           "(psi 290 deg, 0.87 R) at skid depth 1.2 m (src/bvi_acoustics/config/observers.yaml); "
           "the plane response depends on it",
    "resolution": "resolution: the window [260, 320] deg holds 30 azimuth samples at 180 steps per revolution "
                  "(12 at the coarse case's 72: window harmonics above 6 alias), the wake and blade panels set how "
                  "sharp a BVI impulse can be",
    "quick": "the --quick run uses the coarse case (72 azimuth steps, 8+8 x 10 panels) and a small "
                  "identification: not comparable with the paper, only a check that every number is produced",
}


def _fmt(v, nd=3, sign=True):
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "n/a"
    return f"{v:+.{nd}f}" if sign else f"{v:.{nd}f}"


def _flag(paper, ours) -> str:
    """'sign' / 'x2' (factor > 2) / '' comparing ours with the paper's value."""
    if paper is None or ours is None or not np.isfinite(ours):
        return "n/a"
    if paper != 0 and ours != 0 and np.sign(paper) != np.sign(ours):
        return "**sign**"
    if paper == 0:  # no factor to compare with; such rows state a bound instead (_row limit=True)
        return "n/a"
    if abs(ours) > 2 * abs(paper) or abs(ours) < 0.5 * abs(paper):
        return "**x2**"
    return "ok"


def _row(name, paper, ours, unit, src, nd=3, reasons="", limit=False):
    """One headline row; limit=True: the paper's value is an upper bound (ok if ours is below it)."""
    diff = None if (paper is None or ours is None) else ours - paper
    if limit:
        flag = "n/a" if ours is None or not np.isfinite(ours) else ("ok (below)" if ours < paper else "**above**")
        shown = f"< {paper:.{nd}f}"
    else:
        flag = _flag(paper, ours) if paper is not None else ""
        shown = _fmt(paper, nd) if paper is not None else "not given"
    return f"| {name} | {shown} | {_fmt(ours, nd)} | {_fmt(diff, nd)} | {unit} | {flag} | {reasons} | {src} |"


def _src(stamp, stage):
    bag = Path(stamp.get("bag", "")) if stamp else None
    cmds = "; ".join(f"`{c}`" for c in (stamp or {}).get("commands", []))
    return f"bag `{_rel(bag)}` ({stage}); {cmds}" if bag else stage


def _rel(p):
    try:
        return str(Path(p).resolve().relative_to(ROOT))
    except (ValueError, TypeError):
        return str(p)


def _fig_file(no: str, name: str, what: str) -> str:
    return f"fig{int(no):02d}_{name}_{what}.png"


def _stage_sections(name, fig: Fig, a, stamp, out, figs, lines, rows, checks):
    f_win, f_tip, f_map, f_diff, title, table, tag, paper = fig
    src = _src(stamp, name)
    p = PAPER[paper]
    figs += F.fig_window(out, a, f_win, _fig_file(f_win, name, "window"), title)
    figs += F.fig_tip_torsion(out, a, f_tip, _fig_file(f_tip, name, "tip_torsion"), title)
    if "map_uncontrolled" in a["res"]:
        figs += F.fig_maps(out, a, f_map, _fig_file(f_map, name, "bvispl_maps"), title)
    if "map_stats" in a:
        figs += F.fig_difference(out, a, f_diff, _fig_file(f_diff, name, "difference_maps"), title)
    figs += F.fig_mic(out, a, f"{name}_mic_harmonics.png", title)
    figs += F.fig_history(out, a, f"{name}_history.png", title)
    why = "[inflow], [weights]"
    rows.append(_row(f"{tag}: tip torsion difference, peak-to-peak (Fig. {f_tip})", p["p2p_deg"],
                     a["tip_torsion_difference_p2p_deg"], "deg", src, reasons=why))
    s = a.get("map_stats", {})
    for f, lab in (("bvispl_db", "BVISPL"), ("oaspl_db", "OASPL")):
        if f in s:
            key = lab.lower()
            rows.append(_row(f"{tag}: plane {lab} max reduction (Fig. {f_diff})", p[f"{key}_min_db"],
                             s[f]["min_db"], "dB", src, 2, "[inflow], [mic]"))
            rows.append(_row(f"{tag}: plane {lab} max increase (Fig. {f_diff})", p[f"{key}_max_db"],
                             s[f]["max_db"], "dB", src, 2, "[inflow], [mic]"))
    if "bvispl_db" in s:
        rows.append(_row(f"{tag}: BVISPL change behind the rotor (x > R), mean / min", None,
                         s["bvispl_db"]["behind_mean_db"], "dB", src, 2,
                         f"min {s['bvispl_db']['behind_min_db']:+.2f} dB, "
                         f"{100 * s['bvispl_db']['behind_fraction_reduced']:.0f} % of the points reduced"))
    u, c = a["uncontrolled"], a["controlled"]
    if "mic_bvispl_db" in c:
        rows.append(_row(f"{tag}: controller-mic BVISPL change", None,
                         c["mic_bvispl_db"] - u["mic_bvispl_db"], "dB", src, 2,
                         f"{u['mic_bvispl_db']:.2f} -> {c['mic_bvispl_db']:.2f} dB"))
        rows.append(_row(f"{tag}: controller-mic OASPL change", None,
                         c["mic_oaspl_db"] - u["mic_oaspl_db"], "dB", src, 2,
                         f"{u['mic_oaspl_db']:.2f} -> {c['mic_oaspl_db']:.2f} dB"))
    for k in (4, 5):
        w0, w1 = u["window_amplitude"].get(k), c["window_amplitude"].get(k)
        if w0:
            rows.append(_row(f"{tag}: window harmonic {k} of Cn M^2, controlled / uncontrolled "
                             f"(Fig. {f_win}b)", None, w1 / w0, "-", src, 3,
                             "paper: 'significant reduction' (no number)"))
    hub = max(abs(c["hub_nbrev"][h] - u["hub_nbrev"][h]) / max(abs(u["hub_nbrev"][h]), 1e-9) for h in HUB_NAMES)
    # Choice: the paper's 'no influence' on the N_b/rev hub loads read as a relative change below 10 %.
    rows.append(_row(f"{tag}: largest relative change of an N_b/rev hub load", 0.1, hub, "-", src, 4,
                     "paper: 'no influence' / 'no differences', taken as < 10 %", limit=True))
    if a["step_compute_s"]:
        rows.append(_row(f"{tag}: controller compute per iteration (median)", PAPER["controller_step_s"],
                         float(np.median(a["step_compute_s"])), "s", src, 4,
                         f"paper: one 1.7 GHz AMD core; here {platform.machine()}, {os.cpu_count()} shared cores; "
                         f"max {max(a['step_compute_s']):.4f} s", limit=True))
    # Table 2 / 3 side by side
    paper_u = _paper_u(fig)
    lines += [f"## {title}", "", f"### {table}: control variables, deg", "",
              "| variable | paper | ours | ours / paper |", "|---|---|---|---|"]
    paper_of = dict(zip(U_NAMES, paper_u))  # the paper's window: plain names, or "retreating.<name>"
    for n, ov in a["u_deg"].items():
        pv = paper_of.get(n[len("retreating."):] if n.startswith("retreating.") else n)
        lines.append(f"| {n} | {pv:+.3f} | {ov:+.4f} | {ov / pv:+.2f} |" if pv is not None else
                     f"| {n} | - | {ov:+.4f} | - |")
    norm_p, norm_o = np.linalg.norm(paper_u), np.linalg.norm(list(a["u_deg"].values()))
    lines += [f"| 2-norm | {norm_p:.3f} | {norm_o:.4f} | {norm_o / norm_p:.2f} |", "",
              f"Control steps: {a['control_steps']}; final state: {a['states'][-1] if a['states'] else 'n/a'}; "
              f"{'; '.join(m[:160] for m in a['messages'])}. Peak actuator torque "
              f"{a.get('peak_torque_nm', float('nan')):.1f} N m.", ""]
    lines += [f"N_b/rev hub loads ({title}), amplitudes:", "", "| load | uncontrolled | controlled | change |",
              "|---|---|---|---|"]
    for h in HUB_NAMES:
        unit = "N" if h.startswith("F") else "N m"
        lines.append(f"| {h} ({unit}) | {u['hub_nbrev'][h]:.3f} | {c['hub_nbrev'][h]:.3f} | "
                     f"{c['hub_nbrev'][h] - u['hub_nbrev'][h]:+.4f} |")
    lines.append("")
    mic_ok = "mic_bvispl_db" in c and c["mic_bvispl_db"] < u["mic_bvispl_db"] - REDUCED_BY_DB
    behind_ok = "bvispl_db" in s and s["bvispl_db"]["behind_mean_db"] < -REDUCED_BY_DB
    twist_ok = a["tip_torsion_difference_p2p_deg"] < 1.0
    checks.append((title, mic_ok, behind_ok, twist_ok))


def _paper_u(fig: Fig) -> list:
    return PAPER["table2_deg" if fig.table == "Table 2" else "table3_deg"]


def _identification(cfg, stage, stamp, a, problems):
    """Identification quality of the stage's database (None with a problem line if not found)."""
    import yaml
    from .study_analysis import find_database, identification_quality
    stem = stamp.get("database")
    if not stem:
        t1 = time.mktime(time.strptime(stamp["finished_utc"], "%Y-%m-%d %H:%M:%S UTC")) - time.timezone \
            if stamp.get("finished_utc") else time.time()
        stem = find_database(stage.identification_model, t1 - float(stamp.get("wall_s", 0)) - 5, t1 + 5)
    if not stem:
        problems.append(f"stage {stage.name}: identification database not named in the controller's log and none "
                        "written during the stage (reused from an earlier run?): no identification-quality numbers")
        return None
    try:
        ctrl = yaml.safe_load(controller_path(cfg, stage).read_text())
        return identification_quality(stem, int(ctrl["identification"]["degree"]), a.get("u_final_rad"),
                                      a.get("z_final_db"), ctrl.get("weights", {}).get("wz_per_db2"))
    except Exception as exc:  # named in the report
        problems.append(f"stage {stage.name}: identification database {stem}: {type(exc).__name__}: {exc}")
        return None


def _identification_lines(title, q) -> list:
    lines = [f"Identification ({title}): database `{_rel(q['database'])}`, model {q['model']}, {q['n_cases']} "
             f"cases, degree {q['degree']}.", "",
             "| quantity | value |", "|---|---|",
             f"| R^2 of the pairwise polynomials, min / median | {q['r2_min']:.3f} / {q['r2_median']:.3f} |",
             f"| superposition error on the combined cases (rms) | {q['combined_rms_db']:.3f} dB |",
             f"| largest spread of one z_i over the database | {q['z_spread_db']:.3f} dB |",
             f"| ||T|| at u = 0 (Frobenius) | {q['t_norm_db_per_deg']:.2f} dB/deg |",
             "| singular values of T at u = 0 | " + ", ".join(f"{v:.2f}" for v in q["t_singular_db_per_deg"])
             + " dB/deg |"]
    if "prediction_rms_error_db" in q:
        which = f"the {len(q['weighted_outputs'])} outputs J weighs" if "weighted_outputs" in q else "all outputs"
        lines += [f"| mean z change at the final u ({which}), predicted by the polynomials / measured | "
                  f"{q['predicted_mean_dz_db']:+.3f} / {q['measured_mean_dz_db']:+.3f} dB |",
                  f"| rms error of the predicted z at the final u ({which}) | {q['prediction_rms_error_db']:.3f} dB |"]
    return lines + [""]


# "Reduced" in the done-when check: by more than this (dB). Choice: 0.1 dB, the spread of the controller
# microphone's BVISPL between converged solutions of one case at the default wake tolerance (0.05-0.15 dB,
# docs/AIRLOADS.md); a loop that undid every step ends within it of the baseline.
REDUCED_BY_DB = 0.1

# The BVI airload model's switchable keys, as the stages' case file has them (each key's choice and reference:
# bvi_rotor_sim/case.py and docs/AIRLOADS.md), with the paper's model (case.PAPER_AIRLOADS) where it differs.
AIRLOAD_KEYS = ("aero.gust_model", "bem.gust_chordwise_points", "bem.gust_min_age_deg", "bem.inflow_substeps",
                "bem.bc_substeps", "bem.core_model", "bem.core_growth", "bem.vortex_core_radius_m",
                "bem.rollup_age_deg", "bem.wake_tolerance_core_fraction", "bem.wake_tolerance_core_region",
                "hhc.harmonic", "hhc.amplitude_deg", "hhc.phase_deg")


def _airload_lines(case_path) -> list:
    """REPORT.md lines: the airload model the stages ran (AIRLOAD_KEYS of their case file)."""
    from bvi_rotor_sim.case import PAPER_AIRLOADS, case_values, load_case
    values = case_values(load_case(case_path))
    lines = ["## BVI airload model of the stages", "",
             f"Keys of `{_rel(case_path)}` (each choice and its reference: `src/bvi_rotor_sim/bvi_rotor_sim/case.py`, "
             "docs/AIRLOADS.md); the paper's model is `bvi_rotor_sim.case.PAPER_AIRLOADS`.", "",
             "| key | stages | the paper's model |", "|---|---|---|"]
    for key in AIRLOAD_KEYS:
        section, name = key.split(".")
        paper = PAPER_AIRLOADS.get(section, {}).get(name)
        lines.append(f"| `{key}` | {values[section][name]} | {'' if paper is None else paper} |")
    return lines + [""]


def _findings(analyses, numbers, closed: dict = None) -> list:
    """Plain statements derived from the numbers: what matches, what does not, and the evidence for why.
    closed: closed-loop stage name -> its Fig (default: the FIGS stages among the analyses)."""
    out = []
    b = analyses.get("baseline_full")
    if b:
        dom = b["uncontrolled"]["dominant_window_harmonics"]
        out.append(f"- Baseline window spectrum: dominant harmonics {dom} (paper 4, 5); Cn M^2 >= 7/rev peak-to-peak "
                   f"{b['uncontrolled']['cn_m2_hf_peak_to_peak']:.4f}.")
        peaks = b.get("map_uncontrolled_peaks", {})
        if peaks:
            where = lambda r: f"{peaks[r][0]:.1f} dB at ({peaks[r][1]:.2f}, {peaks[r][2]:.2f}) m"  # noqa: E731
            out.append(f"- Baseline BVISPL map (plane z {b.get('map_plane_z_m', float('nan')):+.2f} m): maximum "
                       f"{where('plane')}" + "".join(f"; {r} side {where(r)}" for r in ("advancing", "retreating")
                                                     if r in peaks) + ".")
    closed = closed if closed is not None else {n: FIGS[n] for n in FIGS if n in analyses}
    for name, fig in closed.items():
        a = analyses[name]
        title = fig.title
        u, c = a["uncontrolled"], a["controlled"]
        q = numbers[name].get("identification", {})
        d_mic = c.get("mic_bvispl_db", np.nan) - u.get("mic_bvispl_db", np.nan)
        j = a["cost_history"]
        line = (f"- {title}: {a['control_steps']} control steps, J {j[0]:.4g} -> {j[-1]:.4g}; " if j else
                f"- {title}: no control step; ")
        line += (f"controller-mic BVISPL {d_mic:+.2f} dB, tip twist p2p {a['tip_torsion_difference_p2p_deg']:.3f} deg, "
                 f"|u| {_u_norm_deg(a):.4f} deg (paper {np.linalg.norm(_paper_u(fig)):.3f}).")
        if q:
            line += (f" Identification: R^2 min {q['r2_min']:.3f}, superposition rms {q['combined_rms_db']:.3f} dB, "
                     f"||T|| {q['t_norm_db_per_deg']:.2f} dB/deg.")
            if "predicted_mean_dz_db" in q:
                pr, me = q["predicted_mean_dz_db"], q["measured_mean_dz_db"]
                line += f" Mean z change at the final u: predicted {pr:+.3f} dB, measured {me:+.3f} dB"
                if pr < 0 <= me:
                    line += (" -> the polynomials predicted a reduction the plant did not deliver (model error "
                             f"{q['prediction_rms_error_db']:.3f} dB rms: identification / nonlinearity).")
                elif abs(pr) < 0.05:
                    line += " -> the identified T (with W_u) gives almost no predicted benefit: weights or T too small."
                else:
                    line += "."
        ratios = {k: c["window_amplitude"][k] / u["window_amplitude"][k] for k in (4, 5)
                  if u["window_amplitude"].get(k) and k in c["window_amplitude"]}
        if ratios and d_mic < 0 and all(r > 1 for r in ratios.values()):
            line += (" The window harmonics "
                     + ", ".join(f"{k} (x{r:.2f})" for k, r in ratios.items())
                     + " of Cn M^2 at 0.87 R grew where the paper's fell: the microphone's noise came down through other"
                     " changes of the loads (phases, other harmonics or radii), not a smaller 24/30-per-rev amplitude.")
        out.append(line)
        out += [f"  - {step_line(row)}" for row in a.get("steps", [])]
    return out


def _u_norm_deg(a) -> float:
    return float(np.linalg.norm(list(a["u_deg"].values())))


# The side-by-side table's rows: label, the cell from a closed-loop stage's analysis (KeyError / IndexError: n/a).
SIDE_ROWS = (
    ("control steps", lambda a: str(a["control_steps"])),
    ("J first -> final", lambda a: f"{a['cost_history'][0]:.4g} -> {a['cost_history'][-1]:.4g}"),
    ("controller-mic BVISPL change (dB)",
     lambda a: _fmt(a["controlled"]["mic_bvispl_db"] - a["uncontrolled"]["mic_bvispl_db"], 2)),
    ("plane BVISPL max reduction (dB)", lambda a: _fmt(a["map_stats"]["bvispl_db"]["min_db"], 2)),
    ("plane BVISPL max increase (dB)", lambda a: _fmt(a["map_stats"]["bvispl_db"]["max_db"], 2)),
    ("mean BVISPL change behind the rotor, x > R (dB)",
     lambda a: _fmt(a["map_stats"]["bvispl_db"]["behind_mean_db"], 2)),
    ("mean BVISPL change, advancing side y > 0 (dB)", lambda a: _fmt(a["map_stats"]["bvispl_db"]["advancing_mean_db"], 2)),
    ("mean BVISPL change, retreating side y < 0 (dB)",
     lambda a: _fmt(a["map_stats"]["bvispl_db"]["retreating_mean_db"], 2)),
    ("right-skid-mic BVISPL change (dB)", lambda a: _fmt(a["controlled"]["bvispl_by_mic_db"]["right_skid_mic"]
                                                         - a["uncontrolled"]["bvispl_by_mic_db"]["right_skid_mic"], 2)),
    ("tip twist p2p (deg)", lambda a: _fmt(a["tip_torsion_difference_p2p_deg"], 3, sign=False)),
    ("2-norm of u (deg)", lambda a: _fmt(_u_norm_deg(a), 4, sign=False)),  # "|u|" would split the cell
)


def _side_cell(name, stamps, analyses, get) -> str:
    if name not in analyses:
        return "not run" if name not in stamps else "not analysed"
    try:
        return get(analyses[name])
    except (KeyError, IndexError):
        return "n/a"


def _side_by_side(cfg, stamps, analyses) -> list:
    """REPORT.md lines: one table per SIDE_BY_SIDE entry of whose stages the config has at least two;
    each stage's controller overrides and observer file named."""
    names = [s.name for s in cfg.stages]
    lines = []
    for heading, stages in SIDE_BY_SIDE:
        here = [n for n in stages if n in names]
        if len(here) < 2:
            continue
        what = "; ".join(f"{n}: {cfg.stage(n).controller_overrides or 'the study controller config'}"
                         + (f", observers {cfg.stage(n).observers}" if cfg.stage(n).observers else "") for n in here)
        lines += [f"## {heading}", "", f"Controller overrides per stage ({what}); docs/CONTROLLER.md.", "",
                  "| quantity | " + " | ".join(here) + " |", "|---" * (1 + len(here)) + "|"]
        for label, get in SIDE_ROWS:
            lines.append(f"| {label} | " + " | ".join(_side_cell(n, stamps, analyses, get) for n in here) + " |")
        lines.append("")
    return lines


def write_report(cfg, stamps: dict, out: Path, quick: bool, run_wall_s: float) -> Path:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob("*.png"):
        old.unlink()
    figs, lines, rows, checks, problems, numbers = [], [], [], [], [], {}
    analyses = {}
    for stage in cfg.stages:
        st = stamps.get(stage.name)
        if not st:
            problems.append(f"stage {stage.name}: not run")
            continue
        st["bag"] = str(cfg.bag_root / stage.name)
        if st.get("outcome") != "finished":
            problems.append(f"stage {stage.name}: {st.get('outcome')} (not analysed)")
            continue
        try:
            a = analyse_bag(st["bag"])
        except Exception as exc:  # the report says which bag could not be analysed and why
            problems.append(f"stage {stage.name}: bag {_rel(st['bag'])} not analysable: {type(exc).__name__}: {exc}")
            continue
        analyses[stage.name] = a
        bad = check_finite(a, stage.kind == "closed_loop")
        if bad:
            problems.append(f"stage {stage.name}: missing or non-finite: {', '.join(bad)}")
        numbers[stage.name] = {k: v for k, v in a.items() if k != "res"}
    if "baseline_full" in analyses:
        a = analyses["baseline_full"]
        src = _src(stamps["baseline_full"], "baseline_full")
        figs += F.fig_hf(out, a, "3", "fig03_baseline_cn_m2_hf.png", "baseline, complete aeroelastic model")
        figs += F.fig_window(out, a, "4", "fig04_baseline_window.png", "baseline, complete aeroelastic model")
        if "map_uncontrolled" in a["res"]:
            for field in ("bvispl_db", "oaspl_db"):
                figs += F.fig_maps(out, a, "11(a) (baseline)", f"baseline_{field.split('_')[0]}_map.png",
                                   "baseline, complete aeroelastic model", field)
        figs += F.fig_mic(out, a, "baseline_mic_harmonics.png", "baseline, complete aeroelastic model")
        u = a["uncontrolled"]
        dom = u["dominant_window_harmonics"]
        rows.append(f"| baseline: dominant window harmonics of Cn M^2 (Fig. 4b) | 4, 5 | "
                    f"{', '.join(map(str, dom))} | {'same' if sorted(dom) == [4, 5] else 'differs'} | - | "
                    f"{'ok' if sorted(dom) == [4, 5] else '**differs**'} | [inflow], [resolution] | {src} |")
        rows.append(_row("baseline: Cn M^2 >= 7/rev peak-to-peak at 0.87 R (Fig. 3)", None,
                         u["cn_m2_hf_peak_to_peak"], "-", src, 4, "paper: plotted, not tabulated"))
        rows.append(_row("baseline: controller-mic BVISPL", None, u.get("mic_bvispl_db"), "dB", src, 2, ""))
        rows.append(_row("baseline: controller-mic OASPL", None, u.get("mic_oaspl_db"), "dB", src, 2, ""))
        rows.append(_row("baseline: thrust (trim target 3300 N)", 3300.0, u["thrust_n"], "N", src, 1, ""))
    closed = {s.name: fig_of(s) for s in cfg.stages if s.kind == "closed_loop" and s.name in analyses}
    for name, fig in closed.items():
        _stage_sections(name, fig, analyses[name], stamps[name], out, figs, lines, rows, checks)
        q = _identification(cfg, cfg.stage(name), stamps[name], analyses[name], problems)
        if q:
            numbers[name]["identification"] = q
            lines += _identification_lines(fig.title, q)
    total = sum(float(s.get("wall_s", 0.0)) for s in stamps.values())
    complete = all(stamps.get(st.name, {}).get("outcome") == "finished" for st in cfg.stages)
    rows.append(_row("total wall time of the stages (target)" + ("" if complete else
                     ": INCOMPLETE, not all stages finished"), PAPER["total_wall_s"], total, "s",
                     "study_stage.json of each bag", 0, "", limit=True))
    lines = (["## Findings (derived from the numbers)", ""] + _findings(analyses, numbers, closed) + [""]
             + _side_by_side(cfg, stamps, analyses) + lines)
    md = _assemble(cfg, stamps, quick, figs, lines, rows, checks, problems, total, run_wall_s)
    (out / "REPORT.md").write_text(md)
    (out / "numbers.json").write_text(json.dumps({"stamps": stamps, "numbers": numbers}, indent=1, default=float))
    return out / "REPORT.md"


def _assemble(cfg, stamps, quick, figs, lines, rows, checks, problems, total, run_wall_s) -> str:
    head = [f"# The paper's Section 4 study, reproduced{' (--quick: coarse, not comparable)' if quick else ''}", "",
            f"Generated by `python3 bvi.py study{' --quick' if quick else ''}` on "
            f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; config `{_rel(cfg.path)}`, case "
            f"`{_rel(cfg.case)}`" + (f" (generated from `{_rel(cfg.source_case)}` with the config's case_overrides "
                                     f"{cfg.case_overrides})" if cfg.source_case else "") + f"; machine: {os.cpu_count()} cores ({platform.machine()}), shared with other jobs.",
            f"Total wall time of the stages: **{total / 60:.1f} min** (target < 120 min); this invocation "
            f"{run_wall_s / 60:.1f} min (stages kept from earlier runs are not recomputed).", ""]
    if quick:
        head += [f"> {REASONS['quick']}.", ""]
    head += ["## Stages", "", "| stage | outcome | wall | recorded | code version | bag | command(s) |",
             "|---|---|---|---|---|---|---|"]
    for stage in cfg.stages:
        s = stamps.get(stage.name)
        if s:
            head.append(f"| {stage.name} | {str(s.get('outcome')).replace('|', '/')[:200]} | {s.get('wall_s', 0) / 60:.1f} min | "
                        f"{s.get('finished_utc', '')} | {s.get('code_version', '')} | `{_rel(s.get('bag', ''))}` | "
                        + "<br>".join(f"`{c}`" for c in s.get("commands", [])) + " |")
        else:
            head.append(f"| {stage.name} | not run | | | | | |")
    head.append("")
    if problems:
        head += ["## Problems", ""] + [f"- {p}" for p in problems] + [""]
    if checks:
        head += ["## Done-when check", "",
                 f"| case | BVISPL reduced at the controller mic (by > {REDUCED_BY_DB:g} dB) | BVISPL reduced behind the "
                 f"rotor (mean, x > R, by > {REDUCED_BY_DB:g} dB) | tip twist p2p < 1 deg |", "|---|---|---|---|"]
        for t, m, b, w in checks:
            head.append(f"| {t} | {'yes' if m else '**no**'} | {'yes' if b else '**no**'} | "
                        f"{'yes' if w else '**no**'} |")
        head.append("")
    head += _airload_lines(cfg.case)
    head += ["## Headline numbers: paper vs ours", "",
             "Flag: **sign** = opposite sign, **x2** = more than a factor 2 apart, ok = within a factor 2.", "",
             "| quantity | paper | ours | ours - paper | unit | flag | note / why | bag and command |",
             "|---|---|---|---|---|---|---|---|"] + rows + [""]
    head += lines
    head += ["## Figures", ""]
    for name, cap in figs:
        head += [f"![{name}]({name})", "", f"*{cap}*", ""]
    head += ["## Why we differ (sources of difference referenced above)", ""]
    head += [f"- **[{k}]** {v}." for k, v in REASONS.items()] + [""]
    return "\n".join(head)
