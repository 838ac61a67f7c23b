"""Diagnostic (not a test): does a change of the solver's numerics keep the default case's results?

`solve OUT.pkl [--src CHECKOUT] [--setting NAME=VALUE ...]` solves the default case from rest (only-torsion
model, free-wake BEM with the case's airload model, trimmed) with the rotor code of CHECKOUT (default: this
one), so that a change can be solved side by side with the code before it (`git worktree add /tmp/before
HEAD~1`), or with BemSettings fields changed (e.g. wake_relaxation=0.75), and writes the solution with its
wall time, coupling passes, wake iterations and factorisations (OUT.json).
`compare BEFORE.pkl AFTER.pkl` prints the differences the free-wake speed work must keep within, each with
its tolerance: Cn M^2 at 0.87 R (RMS difference over its >= 7/rev peak-to-peak, 2 %), thrust (0.1 %), trim
controls (0.01 deg), the controller microphone's z (BPF 6-17, 0.2 dB) and the BVISPL of the plane 2.3 m below
the hub (0.3 dB); exit status 1 if one is exceeded.

    .venv/bin/python validation/same_results.py solve OUT.pkl [--src CHECKOUT] [--setting NAME=VALUE] [--case FILE]
    .venv/bin/python validation/same_results.py compare BEFORE.pkl AFTER.pkl [--case FILE]
"""
import argparse
import json
import pickle
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("bvi_rotor_sim", "bvi_atr_controller", "bvi_acoustics")
DEFAULT_CASE = ROOT / "src/bvi_rotor_sim/config/hart2_default.yaml"
# The tolerances of the free-wake speed work: a speed-up keeps the results to these.
TOLERANCES = {"cn_m2_rms_over_hf_ptp": 0.02, "thrust_rel": 1e-3, "trim_deg": 0.01, "z_db": 0.2, "plane_bvispl_db": 0.3}


def _use(checkout: Path):
    sys.path[:0] = [str(checkout / "src" / p) for p in PACKAGES]
    sys.path.insert(0, str(ROOT))


def solve(out: Path, case_path: Path, settings=()) -> int:
    import yaml
    from bvi_rotor_sim.case import load_case
    from bvi_rotor_sim.bem.free_wake import FreeWakeInflow, settings_from_case
    from bvi_rotor_sim.solver import solve_rotor
    import bvi_rotor_sim
    case = load_case(case_path)
    changed = {k: yaml.safe_load(v) for k, _, v in (item.partition("=") for item in settings)}
    fw = FreeWakeInflow.from_case(case, settings_from_case(case, **changed))  # make_inflow's, with the changes
    fw.progress = lambda h: print(f"  wake iteration {h['iteration']}: d_mu {h['d_mu']:.2e}, d_wake {h['d_wake']:.2e} R, "
                                  f"{h['wall_s']:.0f} s", file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    sol = solve_rotor(case, model="torsion_only", inflow=fw)
    wall = time.perf_counter() - t0
    out.write_bytes(pickle.dumps(sol))
    info = {"code": str(Path(bvi_rotor_sim.__file__).resolve().parents[2]), "settings": changed, "wall_s": wall, "converged": bool(sol.converged),
            "coupling_passes": len(sol.inflow_history), "wake_iterations": len(fw.history),
            "factorisations": fw.n_factorisations, "factor_s": fw.factor_s}
    out.with_suffix(".json").write_text(json.dumps(info, indent=1))
    print(json.dumps(info, indent=1))
    return 0


def hf_ptp(signal, harmonic=7):
    """Peak-to-peak of the harmonics >= harmonic of a periodic signal sampled uniformly over a revolution."""
    spec = np.fft.rfft(signal)
    spec[:harmonic] = 0.0
    hf = np.fft.irfft(spec, n=len(signal))
    return float(hf.max() - hf.min())


def compare(before: Path, after: Path, case_path: Path) -> int:
    from bvi_acoustics.observers import load_microphones
    from bvi_atr_controller.plant import acoustic_outputs
    from bvi_rotor_sim.case import load_case
    from validation.hhc_sweep import plane_map
    case = load_case(case_path)
    a, b = (pickle.loads(p.read_bytes()) for p in (before, after))
    k = int(np.argmin(np.abs(a.radius_m - 0.87 * case.rotor.radius_m)))
    cn_a, cn_b = a.cn_m2[:, k], b.cn_m2[:, k]
    mics = load_microphones()
    pos = mics.position_m[list(mics.names).index("controller_mic")]
    z_a, z_b = (acoustic_outputs(case, s, pos)[0] for s in (a, b))
    map_a, map_b = (plane_map(case, s.surface).bvispl_db for s in (a, b))
    got = {"cn_m2_rms_over_hf_ptp": float(np.sqrt(np.mean((cn_b - cn_a) ** 2)) / hf_ptp(cn_a)),
           "thrust_rel": abs(b.thrust_n - a.thrust_n) / abs(a.thrust_n),
           "trim_deg": float(np.degrees(np.abs(b.trim_controls_rad - a.trim_controls_rad).max())),
           "z_db": float(np.abs(z_b - z_a).max()), "plane_bvispl_db": float(np.abs(map_b - map_a).max())}
    ok = True
    for name, value in got.items():
        within = value <= TOLERANCES[name]
        ok &= within
        print(f"{name}: {value:.4g} (tolerance {TOLERANCES[name]:g}) {'ok' if within else 'EXCEEDED'}")
    print(f"plane BVISPL maximum {map_a.max():.2f} / {map_b.max():.2f} dB; >= 7/rev peak-to-peak of Cn M^2 at "
          f"{a.radius_m[k] / case.rotor.radius_m:.2f} R {hf_ptp(cn_a):.4f} / {hf_ptp(cn_b):.4f}")
    return 0 if ok else 1


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="what", required=True)
    s = sub.add_parser("solve")
    s.add_argument("out", type=Path)
    s.add_argument("--src", type=Path, default=ROOT, help="the checkout whose rotor code solves")
    s.add_argument("--case", type=Path, default=DEFAULT_CASE)
    s.add_argument("--setting", action="append", default=[], metavar="NAME=VALUE", help="a BemSettings field")
    c = sub.add_parser("compare")
    c.add_argument("before", type=Path)
    c.add_argument("after", type=Path)
    c.add_argument("--case", type=Path, default=DEFAULT_CASE)
    a = ap.parse_args(argv)
    _use(a.src.resolve() if a.what == "solve" else ROOT)
    return solve(a.out, a.case, a.setting) if a.what == "solve" else compare(a.before, a.after, a.case)


if __name__ == "__main__":
    sys.exit(main())
