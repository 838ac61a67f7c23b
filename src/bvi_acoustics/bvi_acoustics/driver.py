"""Standalone acoustics driver: `python3 bvi.py acoustics --input DIR --out DIR2`.

Reads DIR/surface_pressure.npz + DIR/rotor_info.json (message field names), writes microphone
signals, BPF spectra, plane maps (npz + CSV), PNG plots and summary.json to DIR2. With
--baseline DIR3 (a simulator folder, or an earlier acoustics output with noise_map.npz) it also
writes controlled-minus-baseline difference maps.
"""
import argparse
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from . import plots
from .evaluate import evaluate
from .maps import NoiseMap, difference_map
from .observers import DEFAULT_CONFIG, ObserverError, load_microphones, load_plane
from .source import AcousticSource, SourceError


def _parse(argv):
    ap = argparse.ArgumentParser(prog="bvi.py acoustics", description=__doc__.splitlines()[0])
    ap.add_argument("--input", required=True, type=Path, help="folder with surface_pressure.npz, rotor_info.json")
    ap.add_argument("--out", required=True, type=Path, help="output folder (created)")
    ap.add_argument("--baseline", type=Path, help="baseline folder for difference maps (controlled - baseline)")
    ap.add_argument("--observers", type=Path, default=DEFAULT_CONFIG, help="observer YAML file")
    ap.add_argument("--plane", default=None, help="plane name in the observer file (default: its default_plane)")
    ap.add_argument("--no-plane", action="store_true", help="microphones only")
    ap.add_argument("--controller-mic", nargs=3, type=float, metavar=("X", "Y", "Z"),
                    help="controller microphone position, hub axes (m)")
    ap.add_argument("--upsample", type=int, default=None, help="source-time samples per azimuth step (default 4)")
    ap.add_argument("--n-samples", type=int, default=None, help="reception samples per revolution")
    ap.add_argument("--loading", choices=("surface", "compact"), default="surface")
    ap.add_argument("--no-plots", action="store_true")
    return ap.parse_args(argv)


def _read_source(folder):
    sp, ri = Path(folder) / "surface_pressure.npz", Path(folder) / "rotor_info.json"
    for f in (sp, ri):
        if not f.is_file():
            raise SourceError(f"{f}: not found (need surface_pressure.npz and rotor_info.json)")
    return AcousticSource.from_npz(sp, ri), json.loads(ri.read_text())


def _write_csv_grid(path, x, y, values):
    header = "y_m\\x_m," + ",".join(f"{v:.4f}" for v in x)
    rows = np.column_stack([y, values])
    np.savetxt(path, rows, delimiter=",", header=header, comments="", fmt="%.4f")


def _save_map(out, stem, nmap):
    np.savez(out / f"{stem}.npz", plane_z_m=nmap.plane_z_m, x_m=nmap.x_m, y_m=nmap.y_m,
             bvispl_db=nmap.bvispl_db, oaspl_db=nmap.oaspl_db, name=nmap.name, frame=nmap.frame)
    _write_csv_grid(out / f"{stem}_bvispl.csv", nmap.x_m, nmap.y_m, nmap.bvispl_db)
    _write_csv_grid(out / f"{stem}_oaspl.csv", nmap.x_m, nmap.y_m, nmap.oaspl_db)


def _baseline_map(folder, args, mics, plane):
    folder = Path(folder)
    if (folder / "noise_map.npz").is_file():
        with np.load(folder / "noise_map.npz") as d:
            return NoiseMap(float(d["plane_z_m"]), d["x_m"], d["y_m"], d["bvispl_db"], d["oaspl_db"],
                            str(d["name"]), str(d["frame"]))
    src, _ = _read_source(folder)
    return evaluate(src, mics, plane, args.n_samples, args.upsample, args.loading).map


def main(argv=None):
    args = _parse(sys.argv[1:] if argv is None else argv)
    try:
        return _run(args)
    except (SourceError, ObserverError, ValueError, OSError) as exc:  # bad input: a clear message, no traceback
        print(f"bvi.py acoustics: {exc}", file=sys.stderr)
        return 2


def _run(args):
    t0 = time.perf_counter()
    src, info = _read_source(args.input)
    overrides = {"controller_mic": args.controller_mic} if args.controller_mic else None
    mics = load_microphones(args.observers, overrides)
    plane = None if args.no_plane else load_plane(args.plane, args.observers, src.freestream_velocity_m_s)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = evaluate(src, mics, plane, args.n_samples, args.upsample, args.loading)
    t_eval = time.perf_counter() - t0
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    sig = res.signals
    np.savez(out / "mic_signals.npz", names=np.array(res.names), position_m=res.position_m, t_s=sig.t_s,
             sample_rate_hz=sig.sample_rate_hz, n_samples=sig.t_s.size, thickness_pa=sig.thickness_pa,
             loading_pa=sig.loading_pa)
    cols = ["t_s"] + [f"{n}_{k}_pa" for n in res.names for k in ("thickness", "loading", "total")]
    data = [sig.t_s] + [a[i] for i in range(len(res.names))
                        for a in (sig.thickness_pa, sig.loading_pa, sig.total_pa)]
    np.savetxt(out / "mic_signals.csv", np.column_stack(data), delimiter=",", header=",".join(cols), comments="")
    np.savez(out / "bpf_harmonics.npz", bpf_hz=res.bpf_hz, names=np.array(res.names), harmonics=res.harmonics,
             spl_db=res.spl_db, bvispl_db=res.bvispl_db, oaspl_db=res.oaspl_db, z_db=res.z_db,
             max_resolved_harmonic=res.max_resolved_harmonic)
    np.savetxt(out / "bpf_harmonics.csv", np.column_stack([res.harmonics, res.spl_db.T]), delimiter=",",
               header="harmonic," + ",".join(f"{n}_spl_db" for n in res.names), comments="", fmt="%.4f")
    radius = float(info.get("radius_m", 0.0)) or None
    diff = None
    if res.map is not None:
        _save_map(out, "noise_map", res.map)
        if args.baseline:
            diff = difference_map(res.map, _baseline_map(args.baseline, args, mics, plane))
            _save_map(out, "noise_map_difference", diff)
    if not args.no_plots:
        for i, name in enumerate(res.names):
            plots.plot_signals(sig.t_s, sig.thickness_pa[i], sig.loading_pa[i], name, out / f"signal_{name}.png")
            plots.plot_spectrum(res.harmonics, res.spl_db[i], name, out / f"spectrum_{name}.png",
                                res.max_resolved_harmonic)
        for nmap, stem in ((res.map, "map"), (diff, "diff")):
            if nmap is not None:
                for field in ("bvispl_db", "oaspl_db"):
                    plots.plot_map(nmap, field, out / f"{stem}_{field[:-3]}.png", radius, plane.axes)
    summary = dict(input=str(args.input), n_blades=src.n_blades, bpf_hz=res.bpf_hz, n_azimuth=src.n_azimuth,
                   n_panels=src.n_panels, n_tau=sig.n_tau, n_samples=int(sig.t_s.size),
                   max_resolved_harmonic=res.max_resolved_harmonic,
                   source_bandwidth_harmonic=sig.source_bandwidth_harmonic, loading=args.loading,
                   microphones={n: dict(position_m=res.position_m[i].tolist(), bvispl_db=float(res.bvispl_db[i]),
                                        oaspl_db=float(res.oaspl_db[i])) for i, n in enumerate(res.names)},
                   z_db=res.z_db.tolist(), plane=None if plane is None else plane.name,
                   evaluate_wall_s=t_eval, warnings=[str(w.message) for w in caught])
    if res.map is not None:
        summary["map_bvispl_db_range"] = [float(res.map.bvispl_db.min()), float(res.map.bvispl_db.max())]
    if diff is not None:
        summary["diff_bvispl_db_range"] = [float(diff.bvispl_db.min()), float(diff.bvispl_db.max())]
        summary["diff_oaspl_db_range"] = [float(diff.oaspl_db.min()), float(diff.oaspl_db.max())]
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    for w in caught:
        print(f"warning: {w.message}", file=sys.stderr)
    print(f"acoustics: {len(res.names)} microphones" + ("" if plane is None else f" + plane '{plane.name}' "
          f"{plane.shape[1]}x{plane.shape[0]}") + f", max resolved BPF harmonic {res.max_resolved_harmonic}, "
          f"z = {np.round(res.z_db, 1).tolist()} dB, {t_eval:.2f} s -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
