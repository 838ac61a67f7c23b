#!/usr/bin/env python3
"""BVI rotor noise, closed-loop active-twist control: the entry script.

Every command first bootstraps what it needs (.venv, pinned packages, the colcon build of src/),
then re-runs itself inside that environment. `python3 bvi.py --help` lists the commands.
"""
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT))


def main() -> int:
    if os.environ.get("BVI_IN_ENV") == "1":
        from bvi_cli.commands import dispatch
        return dispatch(sys.argv[1:])
    if len(sys.argv) > 1 and sys.argv[1] in ("-h", "--help", "help"):
        from bvi_cli.commands import print_help
        print_help()
        return 0
    from bvi_cli.bootstrap import BootstrapError, VENV_PYTHON, ensure_environment
    try:
        env = ensure_environment(force_build="--rebuild" in sys.argv)
    except BootstrapError as error:
        print(error, file=sys.stderr)
        return 2
    argv = [a for a in sys.argv[1:] if a != "--rebuild"]
    os.execve(str(VENV_PYTHON), [str(VENV_PYTHON), str(ROOT / "bvi.py"), *argv], env)
    return 0  # not reached


if __name__ == "__main__":
    sys.exit(main())
