"""`python3 bvi.py bench`: run bench/bench_*.py and write BENCHMARKS.md with machine details."""
import argparse
import datetime
import importlib
import os
import platform
import subprocess
import sys
import time
import traceback

from .bootstrap import ROOT


def machine_details() -> list:
    cpu = "unknown"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem_gib = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    load = os.getloadavg()
    import numba
    import numpy
    return [f"date: {datetime.datetime.now(datetime.timezone.utc).isoformat(timespec='seconds')}",
            f"cpu: {cpu}, {os.cpu_count()} logical cores, {mem_gib:.1f} GiB memory",
            f"load average at start: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}",
            f"os: {platform.platform()}",
            f"python {platform.python_version()}, numpy {numpy.__version__}, numba {numba.__version__}",
            "git: " + subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                                     capture_output=True, text=True).stdout.strip()]


def discover(only=None) -> list:
    names = sorted(p.stem for p in (ROOT / "bench").glob("bench_*.py"))
    return [n for n in names if not only or any(o in n for o in only)]


def _merge_sections(path, lines, replaced) -> list:
    """--only: keep the other sections of an existing file, each under the machine details of the run
    that measured it (the file's Machine block, or the earlier-run block it sits under)."""
    try:
        old = open(path).read().split("\n## ")
    except OSError:
        return lines
    title = lambda part: part.split("\n", 1)[0].strip()
    groups = []  # [machine lines, kept sections] per run, in file order
    for part in old[1:]:
        if title(part) in ("Machine", "Sections from an earlier run"):
            groups.append(([l for l in part.split("\n")[1:] if l.startswith("- ")], []))
        elif title(part) not in replaced and groups:
            groups[-1][1].append(part.rstrip("\n"))
    for machine, kept in groups:
        if kept:
            lines += ["", "## Sections from an earlier run", ""] + machine
            lines += [line for part in kept for line in ("", "## " + part)]
    return lines


def main(argv) -> int:
    parser = argparse.ArgumentParser(prog="bvi.py bench")
    parser.add_argument("--quick", action="store_true", help="small sizes (smoke run)")
    parser.add_argument("--only", nargs="*", help="substrings of bench module names")
    parser.add_argument("--out", default=str(ROOT / "BENCHMARKS.md"))
    args = parser.parse_args(argv)
    sys.path.insert(0, str(ROOT))
    sections = []
    failed = 0
    for name in discover(args.only):
        print(f"[bench] {name} ...", flush=True)
        start = time.perf_counter()
        try:
            rows = importlib.import_module(f"bench.{name}").run(quick=args.quick)
        except Exception:  # a broken benchmark is reported, the others still run
            failed += 1
            sections.append((name, None, traceback.format_exc(limit=3)))
            continue
        sections.append((name, rows, f"{time.perf_counter() - start:.1f} s"))
    lines = ["# Benchmarks", "", "Written by `python3 bvi.py bench`"
             + (" --quick" if args.quick else "") + ". Medians of repeats; ratios side by side "
             "in one run. This machine is shared and noisy.", "", "## Machine", ""]
    lines += [f"- {d}" for d in machine_details()]
    for name, rows, note in sections:
        lines += ["", f"## {name}", ""]
        if rows is None:
            lines += ["FAILED:", "```", note, "```"]
            continue
        lines += ["| benchmark | value | unit | note |", "|---|---|---|---|"]
        for row in rows:
            value = row.get("value")
            text = f"{value:.4g}" if isinstance(value, float) else str(value)
            lines.append(f"| {row.get('name')} | {text} | {row.get('unit', '')} | {row.get('note', '')} |")
        lines.append(f"\n(wall time of this section: {note})")
    if args.only:
        lines = _merge_sections(args.out, lines, {name for name, _, _ in sections})
    with open(args.out, "w") as handle:
        handle.write("\n".join(lines) + "\n")
    print(f"[bench] wrote {args.out}")
    return 1 if failed else 0
