"""The real-time closed loop: `bvi.py demo --pace 1` (the default case; --quick: the coarse one), recorded,
and what its nodes reported on /diagnostics and what its bag holds.

Rows: the rotor's revolution rate against 2 pi / Omega, its late revolutions (published more than half a
period after due) and worst lateness, the acoustics' revolutions answered against the rotor's, the wall
latency from the rotor's publication of a revolution to its harmonics (p50 / p99, in revolution periods)
and from the harmonics to the command, the missed harmonics deadlines, and the bag's growth per minute by
topic. The demo is run as a user runs it, with the project's caches (cache/). The default case runs it twice:
the first run identifies if the database is not cached (about 45 minutes: the identification re-solves are
the background work the paced loop runs beside, which is what the sustained-rate rows measure), the second
starts from the cached database and measures the closed loop on the reduced model (target: converged in
under 2 minutes of wall time) and the free-wake check of its final command.
Standalone: python3 bench/bench_realtime.py [--full]
"""
import collections
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

_ROOT = Path(__file__).resolve().parents[1]
OMEGA_RAD_S = 109.12  # both cases (hart2_default.yaml, hart2_coarse.yaml)


def _bag_bytes_by_topic(bag: Path) -> dict:
    from mcap.reader import make_reader
    out = collections.Counter()
    for f in sorted(bag.glob("*.mcap")):
        with open(f, "rb") as fh:
            for _, channel, message in make_reader(fh).iter_messages():
                out[channel.topic] += len(message.data)
    return out


def _demo(quick: bool, log_name: str):
    """One `bvi.py demo --pace 1`: its summary.json, wall time, bag size (MB) and raw bytes by topic. Its
    output goes to bags/<log_name> (kept, to follow a long run)."""
    (_ROOT / "bags").mkdir(exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="bench_realtime_", dir=_ROOT / "bags") as tmp:
        bag = Path(tmp) / "bag"
        argv = [sys.executable, str(_ROOT / "bvi.py"), "demo", "--pace", "1", "--bag", str(bag)] + \
            (["--quick"] if quick else [])
        t0 = time.perf_counter()
        log = _ROOT / "bags" / log_name
        with open(log, "w") as out:
            r = subprocess.run(argv, cwd=str(_ROOT), stdout=out, stderr=subprocess.STDOUT, text=True)
        wall_s = time.perf_counter() - t0
        if r.returncode != 0:
            raise RuntimeError(f"demo exited {r.returncode}: {log.read_text()[-2000:]}")
        s = json.loads((bag / "summary.json").read_text())
        file_mb = sum(f.stat().st_size for f in bag.glob("*.mcap")) / 1e6
        raw = _bag_bytes_by_topic(bag)
    return s, wall_s, file_mb, raw


def _timing(s: dict) -> dict:
    return {name.split(":")[0]: {k: (float(v) if k != "level" else v) for k, v in t.items()}
            for name, t in s["timing"].items()}


def run(quick: bool = False) -> list:
    period_s = 2 * math.pi / OMEGA_RAD_S
    s, wall_s, file_mb, raw = _demo(quick, "bench_realtime_first.log")
    timing = _timing(s)
    rotor, ac, ctrl = timing["bvi_rotor_sim"], timing["bvi_acoustics"], timing["bvi_atr_controller"]
    case = "coarse" if quick else "default"
    minutes = s["wall_s"] / 60.0
    rows = [
        dict(name=f"rotor revolution rate ({case} case, pace 1)", value=rotor["rate_hz"], unit="Hz",
             note=f"2 pi / Omega = {1 / period_s:.2f} Hz; mean over the last 1000 periods of a {s['wall_s'] / 60:.1f} min "
                  f"demo ({s['revolutions']} revolutions, {s['control_steps']} control steps, identification "
                  f"{(s['identification_s'] or 0) / 60:.1f} min incl. start-up)"),
        dict(name="rotor late revolutions", value=100.0 * rotor["late_revolutions"] / max(rotor["ticks"], 1), unit="%",
             note=f"{rotor['late_revolutions']:.0f} of {rotor['ticks']:.0f} published more than half a period late; "
                  f"worst {rotor['worst_lateness_ms']:.1f} ms; period jitter p99 {rotor['period_jitter_p99_ms']:.1f} ms; "
                  "target <= 1 %"),
        dict(name="acoustics revolutions answered / rotor revolutions", value=ac["ticks"] / max(rotor["ticks"], 1),
             unit="", note=f"{ac['ticks']:.0f} harmonics published for {rotor['ticks']:.0f} revolutions (each node's last report)"),
        dict(name="latency rotor revolution -> harmonics, p99 over the run", value=ac["latency_run_p99_ms"], unit="ms",
             note=f"{ac['latency_run_p99_ms'] / 1e3 / period_s:.2f} periods (target < 2 periods); max "
                  f"{ac['latency_run_max_ms']:.0f} ms; the last 1000 revolutions: p50 {ac['latency_p50_ms']:.1f} ms, "
                  f"p99 {ac['latency_p99_ms']:.1f} ms"),
        dict(name="latency harmonics -> command, p50", value=ctrl["latency_p50_ms"], unit="ms",
             note=f"p99 {ctrl['latency_p99_ms']:.1f} ms; controller step compute p50 {ctrl['compute_p50_ms']:.2f} ms"),
        dict(name="missed harmonics deadlines (2 periods)", value=ctrl.get("input_deadline_misses", float("nan")),
             unit="", note=f"requested by the controller; offered side {ac.get('harmonics_deadline_misses', float('nan')):.0f}"),
        dict(name="bag growth", value=file_mb / minutes, unit="MB/min",
             note=f"{file_mb:.0f} MB (zstd chunks) in {minutes:.1f} min; raw by topic, MB/min: "
                  + ", ".join(f"{t} {b / 1e6 / minutes:.1f}" for t, b in raw.most_common(5))),
        dict(name="demo wall time", value=wall_s / 60.0, unit="min", note=f"final BVISPL change "
             f"{s.get('final_bvispl_db', float('nan')) - s.get('baseline_bvispl_db', float('nan')):+.2f} dB"),
    ]
    if quick:
        return rows
    # the second run: the database is cached now, so the loop starts on the reduced model
    s2, wall2_s, _, _ = _demo(quick, "bench_realtime_cached.log")
    rotor2, ac2 = _timing(s2)["bvi_rotor_sim"], _timing(s2)["bvi_acoustics"]
    checked = "final_free_wake_bvispl_db" in s2
    rows += [
        dict(name="closed loop with the database cached (identified to finished)", value=s2.get("loop_s") or float("nan"),
             unit="s", note=f"target < 120 s; {s2['control_steps']} control steps on the "
                            f"{'reduced model' if 'final_reduced_bvispl_db' in s2 else 'free-wake plant'}; "
                            f"start-up incl. loading the database {(s2['identification_s'] or 0):.0f} s; "
                            f"demo wall {wall2_s:.0f} s"),
        dict(name="final BVISPL change, reduced model", value=s2.get("final_reduced_bvispl_db", float("nan"))
             - s2.get("baseline_bvispl_db", float("nan")), unit="dB",
             note="the free-wake check of the final command: " + (
                 f"{s2['final_free_wake_bvispl_db'] - s2['baseline_bvispl_db']:+.2f} dB, model error "
                 f"{100 * s2.get('reduced_model_error', float('nan')):.2f} % of the cn_m2 change" if checked
                 else "not in before the end")),
        dict(name="free-wake re-solve per command, in the background", value=rotor2["compute_p50_ms"] / 1e3, unit="s",
             note=f"median; longest {rotor2['compute_max_ms'] / 1e3:.0f} s (nice 10 beside the paced loop); "
                  f"late revolutions in this run {100 * rotor2['late_revolutions'] / max(rotor2['ticks'], 1):.2f} %, "
                  f"{rotor2['rate_hz']:.2f} rev/s"),
        dict(name="latency rotor revolution -> harmonics, p99 over the cached run", value=ac2["latency_run_p99_ms"],
             unit="ms", note=f"{ac2['latency_run_p99_ms'] / 1e3 / period_s:.2f} periods (target < 2); max "
                             f"{ac2['latency_run_max_ms']:.0f} ms; harmonics deadline misses {ac2.get('harmonics_deadline_misses', float('nan')):.0f}; "
                  f"acoustics compute per new surface p50 {ac2['compute_p50_ms']:.0f} ms, max "
                  f"{ac2['compute_max_ms']:.0f} ms (each command brings a new surface on each of its settling revolutions)"),
    ]
    return rows


if __name__ == "__main__":
    for row in run(quick="--full" not in sys.argv):
        print(f"{row['name']}: {row['value']:.4g} {row['unit']}  {row['note']}")
