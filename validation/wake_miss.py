"""Diagnostic (not a test): where the converged free wake passes a blade section, per azimuth.

For blade 1 at every azimuth step, the closest approach of every trailed wake leg (each blade's, at wake
ages >= --min-age-deg) to the blade's trailing-edge point nearest r = --r-over-r R: distance and vertical
offset in chords, which blade shed it, its age, its span node (the outermost node is the tip leg) and its
circulation over the largest bound circulation (a leg between strips j-1 and j trails mu_j - mu_(j-1) of
the rings it bounds, mu the trailing-edge potential jump shed at that age: a doublet sheet of strength mu
is a vortex lattice of ring circulations mu, Katz & Plotkin, Low-Speed Aerodynamics, Sec. 10.4).
The wake of blade k at step i is blade 1's wake at step i + k N / N_b (blades alike, periodic state).
Reads the cached uncontrolled baseline of the case (cache/baselines; solved first if it is not there).

    .venv/bin/python validation/wake_miss.py [--case FILE] [--r-over-r 0.87] [--min-age-deg 45] [--json OUT]
"""
import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "src" / "bvi_rotor_sim")]


def segment_distance(p, a, b):
    """Distance from point p (3,) to the segments a -> b (M, 3), and the parameter of the closest point."""
    d = b - a
    t = np.clip(((p - a) * d).sum(1) / np.maximum((d * d).sum(1), 1e-30), 0.0, 1.0)
    q = a + t[:, None] * d
    return np.linalg.norm(q - p, axis=1), t, q


def miss_table(inflow, r_over_r=0.87, min_age_deg=45.0):
    g, w, rotor = inflow.geometry, inflow.wake, inflow.rotor
    n, nb = g.n_azimuth, rotor.n_blades
    j_sec = int(np.argmin(np.abs(g.r_nodes_m - r_over_r * rotor.radius_m)))
    first = int(np.ceil(min_age_deg / 360.0 * n))
    rows = []
    for i in range(n):
        p = g.te_m[i, j_sec]  # blade 1's trailing edge at the section, step i
        best = None
        for k in range(nb):
            m = w.markers[(i + k * n // nb) % n]  # (ages + 1, Ns + 1, 3): blade k's wake at step i
            lo = first if k == 0 else 1  # the blade's own young wake is its attached near wake
            for j in range(m.shape[1]):
                dist, t, q = segment_distance(p, m[lo:-1, j], m[lo + 1:, j])
                a = int(np.argmin(dist))
                if best is None or dist[a] < best[0]:
                    best = (dist[a], q[a][2] - p[2], k, (lo + a + t[a]) * 360.0 / n, j, lo + a)
        dist, dz, k, age, j, ring = best
        mu = np.concatenate([[0.0], w.mu[((i + k * n // nb) - ring) % n], [0.0]])  # rings shed `ring` steps ago
        rows.append(dict(psi_deg=360.0 * i / n, miss_c=dist / rotor.chord_m, dz_c=dz / rotor.chord_m,
                         blade=k, age_deg=age, span_node=j, tip_leg=j == g.ns,
                         gamma_frac=float((mu[j + 1] - mu[j]) / np.abs(w.mu).max())))
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", type=Path, default=ROOT / "src/bvi_rotor_sim/config/hart2_default.yaml")
    ap.add_argument("--r-over-r", type=float, default=0.87)
    ap.add_argument("--min-age-deg", type=float, default=45.0)
    ap.add_argument("--json", type=Path)
    a = ap.parse_args(argv)
    from bvi_rotor_sim.baseline_cache import solved_baseline
    from bvi_rotor_sim.bem.free_wake import FreeWakeInflow
    from bvi_rotor_sim.case import load_case
    from bvi_rotor_sim.solver import solve_rotor
    case = load_case(a.case)
    _, inflow = solved_baseline(case, "torsion_only", "free_wake", lambda: FreeWakeInflow.from_case(case), solve_rotor,
                                cache_dir=ROOT / "cache" / "baselines")
    rows = miss_table(inflow, a.r_over_r, a.min_age_deg)
    print(" psi   miss/c   dz/c  blade  age_deg  node  gamma/max")
    for r in rows:
        print(f"{r['psi_deg']:5.0f} {r['miss_c']:7.2f} {r['dz_c']:7.2f} {r['blade']:5d} {r['age_deg']:8.1f} {r['span_node']:5d}"
              f" {r['gamma_frac']:9.3f}"
              + ("  tip" if r["tip_leg"] else ""))
    if a.json:
        a.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
