"""Command dispatch of bvi.py (runs inside the bootstrapped environment)."""
import importlib
import subprocess
import sys

from .bootstrap import ROOT

# command -> (module, function, one-line help); modules are imported only when used.
COMMANDS = {
    "bootstrap": ("bvi_cli.commands", "_bootstrap_done", "set up .venv, colcon-build the packages in src/, exit"),
    "test": ("bvi_cli.commands", "run_tests", "run the whole test suite (what .ci/run calls)"),
    "demo": ("bvi_cli.launch", "demo_main", "closed-loop default case, all nodes, recorded to a bag"),
    "run": ("bvi_cli.launch", "run_main", "run the system on any case: run --config FILE"),
    "replay": ("bvi_cli.replay", "main", "offline analysis of a bag: figures + numbers"),
    "view": ("bvi_cli.view", "main", "rerun recording of a bag"),
    "recover": ("bvi_cli.recorder", "recover_main", "make a killed recorder's bag readable by every reader"),
    "study": ("bvi_cli.study", "main", "reproduce the paper's study and write report/"),
    "bench": ("bvi_cli.bench", "main", "run the benchmarks, write BENCHMARKS.md"),
    "sim": ("bvi_rotor_sim.driver", "main", "rotor simulator standalone driver"),
    "acoustics": ("bvi_acoustics.driver", "main", "FW-H acoustics standalone driver"),
    "control": ("bvi_atr_controller.driver", "main", "controller standalone driver"),
    "env": ("bvi_cli.commands", "print_env", "print the shell exports of the environment"),
}


def print_help() -> None:
    print("usage: python3 bvi.py <command> [options]\n\ncommands:")
    for name, (_, _, text) in COMMANDS.items():
        print(f"  {name:<10} {text}")


def _help_only(argv, text: str) -> bool:
    """`bvi.py bootstrap --help` / `env --help`: print what the command does instead of doing it."""
    if any(a in ("-h", "--help") for a in argv):
        print(text)
        return True
    return False


def _bootstrap_done(argv) -> int:
    if _help_only(argv, "usage: python3 bvi.py bootstrap [--rebuild]\n\nset up .venv from requirements.lock and "
                        "colcon-build every package in src/ (--rebuild: build again); a no-op when up to date"):
        return 0
    print("environment ready: .venv and ros2_ws/install are up to date")
    return 0


def print_env(argv) -> int:
    if _help_only(argv, "usage: python3 bvi.py env\n\nprint the shell exports of the environment: "
                        'eval "$(python3 bvi.py env)"'):
        return 0
    import os

    from .bootstrap import EXPORTED
    for key in EXPORTED:
        print(f"export {key}='{os.environ.get(key, '')}'")
    return 0


def run_tests(argv) -> int:
    """pytest over tests/; exit 5 (no tests collected) counts as failure."""
    command = [sys.executable, "-m", "pytest", *argv]
    code = subprocess.call(command, cwd=str(ROOT))
    if code == 5:
        print("bvi.py test: no test ran (pytest collected or selected none): counted as a failure", file=sys.stderr)
        return 1
    return code


def dispatch(argv) -> int:
    if not argv or argv[0] in ("-h", "--help", "help"):
        print_help()
        return 0
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        print(f"bvi.py: unknown command '{name}'; known: {', '.join(COMMANDS)}", file=sys.stderr)
        return 2
    module_name, function_name, _ = COMMANDS[name]
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as error:
        from .bootstrap import ros_packages
        missing = error.name or ""
        if missing and (module_name.startswith(missing) or missing.split(".")[0] in ros_packages()):
            print(f"bvi.py {name}: not built yet ({module_name} needs {missing}, which this environment cannot "
                  f"import; python3 bvi.py bootstrap builds it)", file=sys.stderr)
            return 3
        raise
    result = getattr(module, function_name)(rest)
    return int(result or 0)
