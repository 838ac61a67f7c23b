"""Bootstrap: .venv from the lock, ROS wheel fix-ups, colcon build of every package under src/.

Standard library only: this runs under the system python3 before the environment exists.
Each step writes its stamp only after it has succeeded, so a half-finished setup is redone.
"""
import hashlib
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VENV = ROOT / ".venv"
VENV_PYTHON = VENV / "bin" / "python"
LOCK = ROOT / "requirements.lock"
REQUIREMENTS_IN = ROOT / "requirements.in"
WS = ROOT / "ros2_ws"
SRC = ROOT / "src"
MSGS = SRC / "bvi_msgs"
PACKAGES_STAMP = VENV / ".bvi-packages.sha256"
BUILD_STAMP = WS / ".bootstrap-build.sha256"
WHEEL_BUILD_PREFIX = "/opt/python/cp311-cp311"
_PIN = re.compile(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==([A-Za-z0-9.+!_-]+)$")


class BootstrapError(RuntimeError):
    """A set-up step failed; the message names the step, the command and its last output."""


def _fail(step: str, detail: str, command=None, output: str = "") -> None:
    lines = [f"bvi bootstrap: step '{step}' failed: {detail}"]
    if command:
        lines.append("  command: " + " ".join(str(c) for c in command))
    if output:
        tail = output.strip().splitlines()[-25:]
        lines.append("  last output lines:")
        lines.extend("    " + line for line in tail)
    raise BootstrapError("\n".join(lines))


def _run(step: str, command, env=None, cwd=None) -> str:
    print(f"[bootstrap] {step}: {' '.join(str(c) for c in command)}", flush=True)
    proc = subprocess.run(command, env=env, cwd=cwd, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True)
    if proc.returncode != 0:
        _fail(step, f"exit status {proc.returncode}", command, proc.stdout)
    return proc.stdout


def _normalise(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def parse_lock(lock_path: Path = LOCK, requirements_path: Path = REQUIREMENTS_IN) -> dict:
    """Validate the lock: every line `name==version`, every direct requirement pinned."""
    if not lock_path.is_file():
        _fail("lock", f"lock file {lock_path} is missing")
    pins = {}
    for number, raw in enumerate(lock_path.read_text().splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        match = _PIN.match(line)
        if not match:
            _fail("lock", f"{lock_path.name} line {number}: '{line}' is not a 'name==version' pin")
        pins[_normalise(match.group(1))] = match.group(2)
    if requirements_path.is_file():
        for raw in requirements_path.read_text().splitlines():
            line = raw.split("#", 1)[0].strip()
            if not line:
                continue
            name = _normalise(re.split(r"[=<>!~ ;\[]", line, maxsplit=1)[0])
            if name not in pins:
                _fail("lock", f"{lock_path.name} has no pin for '{name}', a direct requirement "
                              f"in {requirements_path.name}")
    return pins


def _digest(paths) -> str:
    sha = hashlib.sha256()
    for path in paths:
        sha.update(str(path.relative_to(ROOT)).encode())
        sha.update(path.read_bytes())
    return sha.hexdigest()


def ros_packages() -> list:
    """Names of the colcon packages: every folder of src/ with a package.xml."""
    return sorted(p.parent.name for p in SRC.glob("*/package.xml"))


def python_packages() -> list:
    """The ament_python packages (those with a setup.py): the nodes, the cores and bvi_ros."""
    return [name for name in ros_packages() if (SRC / name / "setup.py").is_file()]


def _build_inputs():
    """What a colcon build depends on: the interfaces, and each Python package's manifest and the
    names of its installed data files. The Python sources themselves are symlinked (--symlink-install),
    so editing them needs no rebuild."""
    files = [p for p in MSGS.rglob("*") if p.is_file()]
    for name in python_packages():
        pkg = SRC / name
        files += [pkg / f for f in ("package.xml", "setup.py", "setup.cfg") if (pkg / f).is_file()]
        files += [p for p in pkg.glob("resource/*") if p.is_file()]
    names = "\n".join(sorted(p.relative_to(SRC).as_posix() for p in SRC.glob("*/config/*")))
    return sorted(files), names


def _check_python() -> None:
    if sys.version_info[:2] != (3, 11):
        _fail("python", f"CPython 3.11 is required (the ROS 2 Jazzy wheels are cp311); found "
                        f"{sys.version.split()[0]} at {sys.executable}")


def _ensure_venv() -> None:
    if VENV_PYTHON.exists():
        return
    _run("venv", [sys.executable, "-m", "venv", str(VENV)])


def _venv_site_packages() -> Path:
    return VENV / "lib" / f"python{sys.version_info[0]}.{sys.version_info[1]}" / "site-packages"


def _fix_wheel_cmake_paths() -> int:
    """The wheels' *Export.cmake files carry the build machine's Python paths: rewritten to this venv."""
    include_dir = subprocess.run([str(VENV_PYTHON), "-c",
                                  "import sysconfig; print(sysconfig.get_paths()['include'])"],
                                 capture_output=True, text=True, check=True).stdout.strip()
    site = str(_venv_site_packages())
    fixed = 0
    for cmake_file in (VENV / "share").glob("*/cmake/*.cmake"):
        text = cmake_file.read_text(errors="surrogateescape")
        if WHEEL_BUILD_PREFIX not in text:
            continue
        text = text.replace(f"{WHEEL_BUILD_PREFIX}/include/python3.11", include_dir)
        text = text.replace(f"{WHEEL_BUILD_PREFIX}/lib/python3.11/site-packages", site)
        cmake_file.write_text(text, errors="surrogateescape")
        fixed += 1
    return fixed


def _ensure_packages(lock_digest: str) -> bool:
    if PACKAGES_STAMP.is_file() and PACKAGES_STAMP.read_text().strip() == lock_digest:
        return False
    PACKAGES_STAMP.unlink(missing_ok=True)
    _run("packages", [str(VENV_PYTHON), "-m", "pip", "install", "--disable-pip-version-check",
                      "--no-deps", "-q", "-r", str(LOCK)])
    fixed = _fix_wheel_cmake_paths()
    print(f"[bootstrap] fix-ups: rewrote build-machine Python paths in {fixed} CMake export files",
          flush=True)
    PACKAGES_STAMP.write_text(lock_digest + "\n")
    return True


def build_env(base=None) -> dict:
    """Environment for colcon: the venv is the ROS prefix."""
    env = dict(os.environ if base is None else base)
    env["PATH"] = f"{VENV / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    env["VIRTUAL_ENV"] = str(VENV)
    env["CMAKE_PREFIX_PATH"] = str(VENV)
    env["AMENT_PREFIX_PATH"] = str(VENV)
    env.pop("PYTHONPATH", None)
    return env


def _ensure_build(build_digest: str, force: bool) -> bool:
    if not force and BUILD_STAMP.is_file() and BUILD_STAMP.read_text().strip() == build_digest \
            and (WS / "install" / "setup.bash").is_file():
        return False
    BUILD_STAMP.unlink(missing_ok=True)
    shutil.rmtree(WS / "build" / "bvi_msgs", ignore_errors=True)
    command = [str(VENV / "bin" / "colcon"), "--log-base", str(WS / "log"), "build",
               "--base-paths", str(SRC), "--build-base", str(WS / "build"),
               "--install-base", str(WS / "install"), "--symlink-install",
               "--cmake-args", f"-DPython3_EXECUTABLE={VENV_PYTHON}", "-DBUILD_TESTING=OFF"]
    _run("build " + " ".join(ros_packages()), command, env=build_env(), cwd=str(ROOT))
    imports = "; ".join(f"import {name}" for name in python_packages())
    check = [str(VENV_PYTHON), "-c", f"from bvi_msgs.msg import BladeState; {imports}; print('ok')"]
    _run("check the installed packages import", check, env=runtime_env())
    BUILD_STAMP.write_text(build_digest + "\n")
    return True


def console_script(package: str, name: str) -> Path:
    """A node's console_script as colcon installs it (what `ros2 run package name` would start)."""
    return WS / "install" / package / "lib" / package / name


# What runtime_env sets, as `bvi.py env` exports it for a shell of one's own (BVI_IN_ENV stays out: with it
# `python3 bvi.py` would skip the bootstrap).
EXPORTED = ("PYTHONPATH", "LD_LIBRARY_PATH", "AMENT_PREFIX_PATH", "PATH", "VIRTUAL_ENV", "RMW_IMPLEMENTATION",
            "OPENBLAS_NUM_THREADS", "OMP_WAIT_POLICY", "NUMBA_CACHE_DIR")


def runtime_env(base=None) -> dict:
    """What the venv + `source ros2_ws/install/setup.bash` give (every package from the colcon install),
    plus the repository root for the system layer (bvi_cli) and the tests."""
    env = dict(os.environ if base is None else base)
    install = WS / "install"
    py = f"python{sys.version_info[0]}.{sys.version_info[1]}"
    msgs_prefix = install / "bvi_msgs"
    paths = [str(msgs_prefix / "lib" / py / "site-packages")]
    for name in python_packages():  # a --symlink-install package imports from its build folder
        paths += [str(WS / "build" / name), str(install / name / "lib" / py / "site-packages")]
    paths.append(str(ROOT))
    old = env.get("PYTHONPATH")
    env["PYTHONPATH"] = os.pathsep.join(paths + ([old] if old else []))
    ld_old = env.get("LD_LIBRARY_PATH")
    env["LD_LIBRARY_PATH"] = os.pathsep.join([str(msgs_prefix / "lib")] + ([ld_old] if ld_old else []))
    ament_old = env.get("AMENT_PREFIX_PATH")
    prefixes = [str(install / name) for name in ros_packages()]
    env["AMENT_PREFIX_PATH"] = os.pathsep.join(prefixes + [str(VENV)] + ([ament_old] if ament_old else []))
    env["PATH"] = f"{VENV / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    env["VIRTUAL_ENV"] = str(VENV)
    env.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    # Several node processes share 2 cores: BLAS threads per process oversubscribe (measured 2-3x slower).
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    # numba's OpenMP threads spin after each parallel region by default, taking the core from the other
    # processes: beside the identification a default surface's F1A took 109-127 ms spinning, 68-75 ms passive
    # (bench/omp_wait_policy.py; a coarse solve was not slowed).
    env.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    # numba's cache=True misses edits of a jitted function inlined from another file (a stale kernel ran
    # the old code, seen): one cache folder per state of the numerical sources, so an edit recompiles.
    sources = sorted((ROOT / "src").glob("*/*/**/*.py"))
    env.setdefault("NUMBA_CACHE_DIR", str(ROOT / "cache" / "numba" / _digest(sources)[:16]))
    env["BVI_IN_ENV"] = "1"
    return env


def ensure_environment(force_build: bool = False) -> dict:
    """Run every step that is not up to date; return the runtime environment."""
    _check_python()
    parse_lock()
    lock_digest = _digest([LOCK])
    _ensure_venv()
    _ensure_packages(lock_digest)
    files, data_names = _build_inputs()
    _ensure_build(hashlib.sha256((_digest([LOCK] + files) + data_names).encode()).hexdigest(), force_build)
    return runtime_env()
