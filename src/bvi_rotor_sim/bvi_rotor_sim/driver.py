"""Standalone rotor driver (no ROS): trimmed periodic solution -> npz, JSON, PNG in an output folder.

python3 -m bvi_rotor_sim.driver --case FILE --model full|torsion_only --out DIR [--inflow free_wake|uniform|drees]
With --inflow free_wake (the BEM) it also writes surface_pressure.npz, the input of `bvi.py acoustics`.
"""
import argparse
import json
import sys
from pathlib import Path

import numpy as np

from .case import CaseError, load_case
from .inflow import INFLOW_MODELS, make_inflow
from .postprocess import at_radius, high_pass_per_rev, rotor_info_fields
from .solver import solve_rotor

PLOT_RADIUS_R = 0.87  # the paper's Fig. 3 station


def _progress(info):
    r = info["residual"]
    ctl = np.rad2deg(info["controls_rad"])
    print(f"trim {info['iteration']:2d} (inflow pass {info['inflow_iteration']}): thrust error {r[0]:+10.3f} N, "
          f"Mx {r[1]:+9.3f} N m, My {r[2]:+9.3f} N m, controls [{ctl[0]:.4f}, {ctl[1]:.4f}, {ctl[2]:.4f}] deg",
          flush=True)


def _plots(sol, case, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    psi_deg = np.rad2deg(sol.azimuth_rad)
    cnm2 = at_radius(sol.cn_m2, sol.radius_m, PLOT_RADIUS_R * case.rotor.radius_m)
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ax[0].plot(psi_deg, cnm2)
    ax[0].set_ylabel(r"$C_n M^2$")
    ax[0].set_title(f"{case.name}, {sol.model}: r = {PLOT_RADIUS_R} R")
    ax[1].plot(psi_deg, high_pass_per_rev(cnm2, 7))
    ax[1].set_ylabel(r"$C_n M^2$, $\geq$ 7/rev")
    ax[1].set_xlabel("azimuth [deg]")
    fig.tight_layout()
    fig.savefig(out / "cn_m2_087R.png", dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(psi_deg, np.rad2deg(sol.tip_torsion_rad))
    ax.set_xlabel("azimuth [deg]")
    ax.set_ylabel("elastic torsion at r = R [deg]")
    fig.tight_layout()
    fig.savefig(out / "tip_torsion.png", dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for k, name in enumerate(("Fx", "Fy", "Fz")):
        ax[0].plot(psi_deg, sol.hub_loads[:, k] - sol.hub_loads[:, k].mean(), label=name)
    for k, name in enumerate(("Mx", "My", "Mz")):
        ax[1].plot(psi_deg, sol.hub_loads[:, 3 + k] - sol.hub_loads[:, 3 + k].mean(), label=name)
    ax[0].set_ylabel("hub force - mean [N]")
    ax[1].set_ylabel("hub moment - mean [N m]")
    ax[1].set_xlabel("azimuth of blade 1 [deg]")
    ax[0].legend()
    ax[1].legend()
    fig.tight_layout()
    fig.savefig(out / "hub_loads.png", dpi=120)
    plt.close(fig)


def run(case_path, model, out, inflow_name="uniform", plots=True, fan_plot=True):
    case = load_case(case_path)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    sol = solve_rotor(case, model=model, inflow=make_inflow(inflow_name, case), progress=_progress)
    np.savez(out / "blade_state.npz", **{k: np.asarray(v) for k, v in sol.blade_state_dict().items()})
    if sol.surface is not None:
        sol.surface.save_npz(out / "surface_pressure.npz")
    info = rotor_info_fields(case)
    (out / "rotor_info.json").write_text(json.dumps(info, indent=1))
    tip = np.rad2deg(sol.tip_torsion_rad)
    summary = {
        "case": case.name, "case_file": case.source, "model": model, "inflow": inflow_name,
        "converged": sol.converged, "thrust_n": sol.thrust_n,
        "trim_controls_deg": np.rad2deg(sol.trim_controls_rad).tolist(),
        "trim_residual": {"thrust_n": float(sol.trim_residual[0]), "mx_nm": float(sol.trim_residual[1]),
                          "my_nm": float(sol.trim_residual[2])},
        "periodicity_residual": sol.residual, "inflow_change_history": sol.inflow_history,
        "trim_iterations": len(sol.trim_history), "solve_wall_s": sol.solve_wall_s,
        "hub_loads_mean": dict(zip(("Fx", "Fy", "Fz", "Mx", "My", "Mz"), sol.hub_loads.mean(0).tolist())),
        "hub_loads_nbrev_amplitude": dict(zip(("Fx", "Fy", "Fz", "Mx", "My", "Mz"),
                                              sol.hub_loads_nbrev_amplitude.tolist())),
        "tip_torsion_deg": {"min": float(tip.min()), "max": float(tip.max())},
        "natural_frequency_hz": dict(zip(info["mode_name"], info["natural_frequency_hz"])),
        "message": sol.message,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    if plots:
        _plots(sol, case, out)
    if fan_plot:
        from .fanplot import save_fan_plot

        save_fan_plot(case, out / "fan_plot.png", npz_path=out / "fan_plot.npz")
    return sol, summary


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="bvi.py sim", description="Trimmed periodic aeroelastic rotor solution.")
    p.add_argument("--case", default=None, help="case YAML (default: config/hart2_default.yaml)")
    p.add_argument("--model", default="full", choices=("full", "torsion_only"))
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--inflow", default="uniform", choices=INFLOW_MODELS,
                   help="free_wake: the BEM, which also writes surface_pressure.npz (minutes); default uniform")
    p.add_argument("--no-plots", action="store_true")
    args = p.parse_args(argv)
    try:
        sol, summary = run(args.case, args.model, args.out, args.inflow, plots=not args.no_plots,
                           fan_plot=not args.no_plots)
    except CaseError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"{summary['case']} ({args.model}, {args.inflow} inflow): thrust {sol.thrust_n:.2f} N, controls "
          f"{np.round(summary['trim_controls_deg'], 4).tolist()} deg, periodicity residual {sol.residual:.2e}, "
          f"converged {sol.converged}, {sol.solve_wall_s:.2f} s -> {args.out}")
    if not sol.converged:
        print(f"NOT CONVERGED: {sol.message}", file=sys.stderr)
    return 0 if sol.converged else 1


if __name__ == "__main__":
    sys.exit(main())
