"""`bvi.py study [--quick] [--out DIR] [--stage NAME] [--report-only]`: the paper's Section 4 study end to end.

Stages (config/study.yaml; --quick: config/study_quick.yaml) each run the ROS system through `bvi.py run`
(nodes in processes, recorded to <bag_root>/<stage>/), then every bag is analysed and <out>/REPORT.md is
written with the figures and the paper-vs-ours tables. A stage whose bag holds a study stamp with the same
input hash (case, stage settings, controller config, code version) is not recomputed; --stage NAME reruns it.
The stages run <bag_root>/controller.yaml (the study's controller_overrides applied); a stage with
controller_overrides of its own runs <bag_root>/controller_<stage>.yaml (those applied on top).
"""
import argparse
import json
import shutil
import sys
import time
from pathlib import Path

import yaml

from .processes import ROOT, isolated_env
from .study_config import (FULL_CONFIG, QUICK_CONFIG, StudyConfigError, apply_overrides, case_text, code_version,
                           controller_path, load_study, stage_hash)

STAMP = "study_stage.json"


def _rel(p) -> str:
    p = Path(p)
    return str(p.relative_to(ROOT)) if p.is_relative_to(ROOT) else str(p)


def _log(text: str):
    print(f"[study {time.strftime('%H:%M:%S')}] {text}", flush=True)


def controller_yaml(cfg, stage=None) -> str:
    """The package's controller config with the study's dotted overrides applied, then the stage's own
    (YAML text; a stage without its own is the study-level text, byte for byte)."""
    from bvi_atr_controller.config import DEFAULT_CONFIG
    d = apply_overrides(yaml.safe_load(DEFAULT_CONFIG.read_text()), cfg.controller_overrides, str(cfg.path),
                        f"controller_overrides (on {DEFAULT_CONFIG})")
    if stage is not None and stage.controller_overrides:
        apply_overrides(d, stage.controller_overrides, str(cfg.path),
                        f"stage {stage.name}: controller_overrides (on {DEFAULT_CONFIG})")
    return yaml.safe_dump(d, sort_keys=False)


def read_stamp(bag: Path):
    try:
        return json.loads((bag / STAMP).read_text())
    except (OSError, ValueError):
        return None


def _run_args(cfg, stage, bag, controller_file, model, nodes, timeout_s, record=True, command_key=None):
    args = ["--config", cfg.case, "--model", model, "--nodes", nodes, "--timeout-s", f"{timeout_s:.0f}"]
    args += ["--bag", bag] if record else ["--no-bag"]
    if command_key:  # the stage's two launches share one command key (the rotor accepts only its commands)
        args += ["--command-key", command_key]
    if stage.observers:  # the acoustics and the plant hear the same microphones
        args += ["--observers", str(ROOT / stage.observers)]
    if "controller" in nodes:
        # --verbose: the controller's log lines (database path, identified R^2) go to the study log
        args += ["--workers", cfg.workers, "--controller-config", controller_file, "--verbose"]
        if stage.max_steps:
            args += ["--max-steps", stage.max_steps]
    return args


def run_stage(cfg, stage, bag: Path, controller_file: Path, watcher, env) -> dict:
    """Launch the stage's nodes; return {outcome, commands, launch_exit}."""
    from .study_ros import Launch
    t0 = time.perf_counter()
    deadline = t0 + stage.timeout_s
    launches, outcome = [], "failed"
    rotor_nodes = "rotor,acoustics,recorder"
    key_file = None
    if stage.kind == "closed_loop" and stage.split:  # fresh per stage: a later stage cannot take a replay
        from bvi_ros.command_auth import write_key_file
        key_file = write_key_file()  # 0600, in a fresh 0700 temp folder
    watcher.set_key(key_file)  # a split stage: a command not signed with its key is no step of the stage
    try:
        if stage.kind == "open_loop" or stage.split:
            rotor = Launch(stage.name, _run_args(cfg, stage, bag, controller_file, stage.model, rotor_nodes,
                                                 stage.timeout_s + 120, command_key=key_file), env, _log)
            launches.append(rotor)
        if stage.kind == "closed_loop":
            nodes = "controller,workers" if stage.split else "rotor,acoustics,controller,recorder,workers"
            tag = f"{stage.name}/controller" if stage.split else stage.name
            ctrl = Launch(tag, _run_args(cfg, stage, bag, controller_file, stage.identification_model, nodes,
                                         stage.timeout_s, record=not stage.split, command_key=key_file), env, _log)
            launches.append(ctrl)
        beat = time.perf_counter()
        while time.perf_counter() < deadline:
            watcher.spin(0.5)
            if time.perf_counter() - beat > 60:
                beat = time.perf_counter()
                _log(f"{stage.name}: {time.perf_counter() - t0:.0f} s, spectra {len(watcher.harmonics)}, "
                     f"maps {len(watcher.maps)}, last command step {watcher.last_command_step()}")
            if stage.kind == "open_loop":
                if watcher.have_map(0) and watcher.spectra(0) >= stage.spectra:
                    outcome = "finished"
                    break
                if not launches[0].alive():
                    outcome = f"launch exited ({launches[0].proc.returncode}) before the baseline was recorded"
                    break
            else:
                ctrl = launches[-1]
                if not ctrl.alive():
                    if ctrl.proc.returncode != 0:
                        outcome = f"closed loop exited with status {ctrl.proc.returncode}"
                        break
                    if not stage.split:
                        outcome = "finished"
                        break
                    # split: wait (bounded) for the noise map of the final command before stopping the rotor side
                    last, t_wait = watcher.last_command_step(), time.perf_counter()
                    while not watcher.have_map(last) and time.perf_counter() - t_wait < 300 and launches[0].alive():
                        watcher.spin(0.5)
                    outcome = "finished" if watcher.have_map(last) else f"no noise map for control step {last}"
                    break
                if stage.split and not launches[0].alive():
                    outcome = f"rotor side exited ({launches[0].proc.returncode}) during the closed loop"
                    break
        else:
            outcome = f"timeout after {stage.timeout_s:.0f} s"
    finally:
        codes = [launch.stop() for launch in reversed(launches)]
        if key_file is not None:
            shutil.rmtree(key_file.parent, ignore_errors=True)
    database = watcher.database  # ControlStatus.database of the stage's controller
    if outcome != "finished":  # the launches' last lines say why (case rejected, node died, ...)
        outcome += ": " + " | ".join(line.strip() for launch in launches for line in launch.lines[-3:])[-600:]
    return {"outcome": outcome, "launch_exit": codes[::-1], "database": database, "commands": [" ".join(l.command_text()) for l in launches],
            "last_command_step": watcher.last_command_step()}


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="bvi.py study", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="coarse case, small identification (CI, < 10 min)")
    ap.add_argument("--config", help="study YAML (default config/study.yaml, --quick: config/study_quick.yaml)")
    ap.add_argument("--out", help="report folder (default report/, --quick: <bag_root>/report/); "
                                  "bags then go to <out>/bags/")
    ap.add_argument("--stage", action="append", default=[], help="rerun this stage (repeatable)")
    ap.add_argument("--reuse-finished", action="store_true",
                    help="keep finished stages with the same stage settings even if the cores' code changed since "
                         "(the report lists each stage's code version)")
    ap.add_argument("--report-only", action="store_true", help="no stage runs: analyse existing bags, write the report")
    return ap


def _prepare(cfg, a, ctrl_texts: dict, run_case_text: str) -> Path:
    """The report folder; the stages' inputs written under the bag root (ctrl_texts: stage name -> its
    controller YAML, in the shared controller.yaml or the stage's own file, controller_path)."""
    if a.out:
        out = Path(a.out).resolve()
        cfg.bag_root = out / "bags"
    else:
        out = (cfg.bag_root / "report") if a.quick else ROOT / "report"
    cfg.bag_root.mkdir(parents=True, exist_ok=True)
    for stage in cfg.stages:
        controller_path(cfg, stage).write_text(ctrl_texts[stage.name])
    if cfg.case_overrides:  # the stages run this generated case (the report names both files)
        cfg.source_case = cfg.case
        cfg.case = cfg.bag_root / f"case_{cfg.source_case.stem}.yaml"
        cfg.case.write_text(run_case_text)
    return out


def _kept(a, stage, stamp, digest: str, case_rel: str, inputs: str = None):
    """Why a stage's recorded result is kept (None: run it): report only, inputs unchanged, or
    --reuse-finished with the same stage settings, case and inputs (the stage hash without the code version:
    case text, controller config, workers), i.e. only the code changed."""
    finished = bool(stamp) and stamp.get("outcome") == "finished" and stage.name not in a.stage
    same = finished and (stamp.get("hash") == digest or (
        a.reuse_finished and stamp.get("stage") == stage.settings() and stamp.get("case") == case_rel
        and stamp.get("inputs") == inputs))
    if a.report_only:
        return "report only"
    if same:
        return "inputs unchanged" if stamp.get("hash") == digest else "--reuse-finished: code changed since"
    return None


def _watcher():
    """The study's monitor node on a ROS domain of its own: (watcher, environment of the launches)."""
    import os

    from .study_ros import Watcher, study_domain_id
    domain = study_domain_id()
    env = isolated_env(domain_id=domain)
    os.environ.update({k: env[k] for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE",
                                           "FASTDDS_BUILTIN_TRANSPORTS")})
    _log(f"ROS_DOMAIN_ID={domain}")
    return Watcher(), env


def _run_and_stamp(cfg, stage, bag, controller_file, watcher, env, info: dict):
    """Run one stage and write its stamp into its bag; (stamp, interrupted). info: hash, code_version, case."""
    if bag.exists():
        shutil.rmtree(bag)  # our own stage folder under the bag root: recomputed
    watcher.reset()
    _log(f"stage {stage.name}: start ({stage.kind}, rotor model {stage.model}"
         + (f", identification on {stage.identification_model}" if stage.kind == "closed_loop" else "") + ")")
    t0 = time.perf_counter()
    try:
        result = run_stage(cfg, stage, bag, controller_file, watcher, env)
    except SystemExit as exc:  # SIGTERM: the launches are stopped; report what the other stages have
        _log(f"stage {stage.name}: interrupted ({exc}) after {time.perf_counter() - t0:.0f} s")
        stamp = {"outcome": f"interrupted after {time.perf_counter() - t0:.0f} s", "wall_s": time.perf_counter() - t0,
                 "stage": stage.settings(), "hash": info["hash"], "code_version": info["code_version"], "commands": []}
        if bag.is_dir():
            (bag / STAMP).write_text(json.dumps(stamp, indent=1, default=str))
        return stamp, True
    result.update(hash=info["hash"], stage=stage.settings(), wall_s=time.perf_counter() - t0,
                  code_version=info["code_version"],
                  finished_utc=time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()), case=info["case"],
                  inputs=info.get("inputs"))
    if bag.is_dir():
        (bag / STAMP).write_text(json.dumps(result, indent=1, default=str))
    _log(f"stage {stage.name}: {result['outcome']} in {result['wall_s']:.0f} s")
    return result, False


def main(argv) -> int:
    a = _parser().parse_args(argv)
    import signal

    def _terminate(signum, frame):  # SIGTERM, SIGINT: unwind so that every launch is stopped (finally blocks)
        raise SystemExit(f"study: signal {signum}, stopping the running stage")
    signal.signal(signal.SIGTERM, _terminate)
    # Choice: Ctrl-C as SIGTERM: the running stage is stamped interrupted and the report written from the others
    # (it was a KeyboardInterrupt traceback from wherever the watcher was spinning)
    signal.signal(signal.SIGINT, _terminate)
    try:
        cfg = load_study(a.config or (QUICK_CONFIG if a.quick else FULL_CONFIG))
        for name in a.stage:
            cfg.stage(name)
        ctrl_texts = {stage.name: controller_yaml(cfg, stage) for stage in cfg.stages}
        run_case_text = case_text(cfg)
    except StudyConfigError as exc:
        print(f"study: {exc}", file=sys.stderr)
        return 2
    out = _prepare(cfg, a, ctrl_texts, run_case_text)
    code = code_version()
    _log(f"config {_rel(cfg.path)}, case {_rel(cfg.case)}, bags {cfg.bag_root}, report {out}, code version {code}")
    t_study = time.perf_counter()
    case_rel = _rel(cfg.case)
    stamps, failed = {}, []
    watcher = env = None
    try:
        for stage in cfg.stages:
            bag = cfg.bag_root / stage.name
            digest = stage_hash(cfg, stage, ctrl_texts[stage.name], code, run_case_text)
            stamp = read_stamp(bag)
            inputs = stage_hash(cfg, stage, ctrl_texts[stage.name], "", run_case_text)  # all but the code version
            why = _kept(a, stage, stamp, digest, case_rel, inputs)
            if why:
                if stamp:
                    _log(f"stage {stage.name}: kept ({why}; recorded {stamp.get('finished_utc')}, "
                         f"{stamp.get('wall_s', 0):.0f} s)")
                    stamps[stage.name] = stamp
                else:
                    _log(f"stage {stage.name}: no bag yet (report only)")
                continue
            if watcher is None:
                watcher, env = _watcher()
            result, interrupted = _run_and_stamp(cfg, stage, bag, controller_path(cfg, stage), watcher, env,
                                                 {"hash": digest, "code_version": code, "case": case_rel,
                                                  "inputs": inputs})
            stamps[stage.name] = result
            if result["outcome"] != "finished":
                failed.append(stage.name)
            if interrupted:
                break
    finally:
        if watcher is not None:
            watcher.close()
            import rclpy
            if rclpy.ok():
                rclpy.shutdown()
    from .study_report import write_report
    try:
        report = write_report(cfg, stamps, out, quick=a.quick, run_wall_s=time.perf_counter() - t_study)
    except Exception as exc:  # the report names what could not be analysed; the stages' bags stay
        print(f"study: report failed: {type(exc).__name__}: {exc}", file=sys.stderr)
        raise
    _log(f"report: {report} ({time.perf_counter() - t_study:.0f} s in this invocation)")
    if failed:
        print(f"study: stage(s) not finished: {failed}", file=sys.stderr)
        return 1
    return 0
