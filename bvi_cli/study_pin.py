"""Regression pins of a study's headline numbers: a change that moves them is seen, and explained in the
commit that records a new pin. A pin is not a physics bound: its values are what a named commit's run
gave, its tolerances the run-to-run spread measured between runs of the same code (stated in the file).

    python3 -m bvi_cli.study_pin NUMBERS.json --write PIN.json --commit REV --note "what was run"
    python3 -m bvi_cli.study_pin NUMBERS.json --check PIN.json
"""
import argparse
import json
import sys
from pathlib import Path

import numpy as np

CLOSED_LOOP_KEYS = ("mic_bvispl_db", "mic_oaspl_db")


def headline(numbers: dict) -> dict:
    """{name: value} of every stage's headline numbers in a study's numbers.json ("numbers" part)."""
    out = {}
    for stage, a in sorted(numbers.items()):
        u = a["uncontrolled"]
        out[f"{stage}.uncontrolled.mic_bvispl_db"] = u.get("mic_bvispl_db")
        out[f"{stage}.uncontrolled.mic_oaspl_db"] = u.get("mic_oaspl_db")
        out[f"{stage}.uncontrolled.cn_m2_hf_peak_to_peak"] = u["cn_m2_hf_peak_to_peak"]
        out[f"{stage}.uncontrolled.thrust_n"] = u["thrust_n"]
        for i, v in enumerate(u["trim_controls_deg"]):
            out[f"{stage}.uncontrolled.trim_controls_deg[{i}]"] = v
        if not a.get("control_steps"):
            continue
        for key in CLOSED_LOOP_KEYS:
            out[f"{stage}.controlled.{key}"] = a["controlled"].get(key)
        out[f"{stage}.tip_torsion_difference_p2p_deg"] = a["tip_torsion_difference_p2p_deg"]
        for name, v in a["u_deg"].items():
            out[f"{stage}.u_deg.{name}"] = v
        for key in ("min_db", "max_db", "behind_mean_db"):
            out[f"{stage}.map_bvispl.{key}"] = a.get("map_stats", {}).get("bvispl_db", {}).get(key)
        out[f"{stage}.control_steps"] = a["control_steps"]
    return {k: (None if v is None else float(v)) for k, v in out.items()}


def unit(name: str) -> str:
    """The unit a pinned number's tolerance is given in: 'db', 'deg', 'n', 'count' or '1' (dimensionless)."""
    parts = name.split("[")[0].split(".")
    quantity = "u_deg" if len(parts) > 1 and parts[-2] == "u_deg" else parts[-1]
    for suffix, u in (("_db", "db"), ("_deg", "deg"), ("_n", "n"), ("control_steps", "count")):
        if quantity.endswith(suffix):
            return u
    return "1"


def tolerance(name: str, tolerances: dict) -> float:
    """The absolute tolerance of a pinned number, by its unit."""
    u = unit(name)
    if u not in tolerances:
        raise KeyError(f"no tolerance for {name!r} (unit {u!r}; the pin's: {sorted(tolerances)})")
    return float(tolerances[u])


def compare(numbers: dict, pin: dict) -> list:
    """The pinned numbers that moved by more than their tolerance, or are missing / new: one line each."""
    got, want = headline(numbers), pin["values"]
    out = []
    for name in sorted(set(got) | set(want)):
        if name not in got:
            out.append(f"{name}: pinned {want[name]}, not produced")
            continue
        if name not in want:
            out.append(f"{name}: {got[name]} produced, not pinned")
            continue
        g, w = got[name], want[name]
        if g is None or w is None:
            if g != w:
                out.append(f"{name}: {g} (pinned {w})")
            continue
        tol = tolerance(name, pin["tolerances"])
        if not np.isfinite(g) or abs(g - w) > tol:
            out.append(f"{name}: {g:.6g}, pinned {w:.6g} (difference {g - w:+.3g}, tolerance {tol:g})")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python3 -m bvi_cli.study_pin", description=__doc__.splitlines()[0])
    ap.add_argument("numbers", help="a study's numbers.json")
    ap.add_argument("--write", metavar="PIN", help="write a pin of these numbers (tolerances kept from PIN if present)")
    ap.add_argument("--check", metavar="PIN", help="compare these numbers with a pin")
    ap.add_argument("--commit", default="", help="the commit the numbers come from (--write)")
    ap.add_argument("--note", default="", help="what was run, and how the tolerances were measured (--write)")
    args = ap.parse_args(argv)
    numbers = json.loads(Path(args.numbers).read_text())["numbers"]
    if args.write:
        path = Path(args.write)
        old = json.loads(path.read_text()) if path.is_file() else {}
        pin = {"commit": args.commit or old.get("commit", ""), "note": args.note or old.get("note", ""),
               "tolerances": old.get("tolerances", {}), "values": headline(numbers)}
        path.write_text(json.dumps(pin, indent=1, sort_keys=True) + "\n")
        print(f"wrote {path} ({len(pin['values'])} numbers)")
        return 0
    if args.check:
        problems = compare(numbers, json.loads(Path(args.check).read_text()))
        print("\n".join(problems) if problems else "all pinned numbers within their tolerances")
        return 1 if problems else 0
    ap.error("give --write PIN or --check PIN")


if __name__ == "__main__":
    sys.exit(main())
