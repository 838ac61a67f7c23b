"""Error paths of the entry script and the launcher: each user mistake gives its exit status (2 for bad
input) and a one-line message naming the bad command, file, key or value, and no Python traceback
reaches the user; a node that dies, a run that times out and pytest's "no tests collected" give exit 1
with the outcome said. (Bad node parameters and case-file keys given to a node directly, and replay/view
of a non-bag: tests/ros/test_errors.py.)"""
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.conftest import requires_ros

ROOT = Path(__file__).resolve().parents[2]
BVI = ROOT / "bvi.py"
PYTHON = sys.executable or "python3"
COARSE_CASE = ROOT / "src/bvi_rotor_sim/config/hart2_coarse.yaml"
# Not UTF-8 (0x89 cannot start a character), so no YAML reader can take it for text.
GARBAGE = b"\x89PNG\r\n\x1a\n\x00\x98\xff\xfe\x00\x01" * 40

pytestmark = requires_ros  # bvi.py outside the environment would bootstrap it first


def _env(**extra) -> dict:
    """This file's own ROS domain, localhost discovery, UDP only (the launcher keeps these)."""
    env = dict(os.environ)
    env.update(ROS_DOMAIN_ID="87", ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", FASTDDS_BUILTIN_TRANSPORTS="UDPv4",
               PYTHONUNBUFFERED="1")
    env.update(extra)
    return env


def _bvi(*args, timeout=60, env=None) -> subprocess.CompletedProcess:
    return subprocess.run([PYTHON, str(BVI), *args], cwd=str(ROOT), capture_output=True, text=True,
                          timeout=timeout, env=_env() if env is None else env)


def _show(r) -> str:
    return f"exit {r.returncode}\n--- stdout\n{r.stdout}\n--- stderr\n{r.stderr}"


def _no_traceback(r) -> None:
    assert "Traceback" not in r.stdout + r.stderr, _show(r)


def _one_line_error(r) -> str:
    """The refusal: exactly one non-empty stderr line, nothing on stdout; the line."""
    lines = [line for line in r.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and not r.stdout.strip(), _show(r)
    return lines[0]


def _outcome(stdout: str) -> str:
    """The summary table's outcome row ('outcome   <outcome> <detail>'), without the label."""
    rows = re.findall(r"^outcome\s+(.*)$", stdout, re.M)
    assert len(rows) == 1, stdout
    return rows[0]


# --- the entry script ---------------------------------------------------------------------------------

def test_unknown_command_names_it_and_lists_the_commands():
    from bvi_cli.commands import COMMANDS
    r = _bvi("nosuchcommand")
    assert r.returncode == 2, _show(r)
    line = _one_line_error(r)
    assert "'nosuchcommand'" in line
    for name in COMMANDS:
        assert re.search(rf"\b{name}\b", line.split("known:", 1)[-1]), (name, line)


def test_not_built_command_exit_3():
    """A command whose module is not importable (here: the colcon install missing from the path)."""
    env = _env(BVI_IN_ENV="1", PYTHONPATH=str(ROOT))
    r = _bvi("sim", "--help", env=env)
    assert r.returncode == 3, _show(r)
    line = _one_line_error(r)
    assert line.startswith("bvi.py sim: not built yet") and "bvi_rotor_sim.driver" in line


def test_not_built_dependency_exit_3():
    env = _env(BVI_IN_ENV="1", PYTHONPATH=str(ROOT))
    r = _bvi("demo", "--quick", env=env)
    _no_traceback(r)
    assert r.returncode == 3, _show(r)
    assert "not built" in _one_line_error(r)


@pytest.mark.parametrize("lock_text, expected", [
    ("numpy==1.26.4\nthis is not a pin\n", "bad.lock line 2: 'this is not a pin' is not a 'name==version' pin"),
    (None, "bad.lock is missing"),
])
def test_bootstrap_error_exit_2(tmp_path, lock_text, expected):
    """bvi.py outside the environment turns a BootstrapError into its message and exit 2. The broken lock
    is tmp_path's (parse_lock's default path pointed there in a wrapper), so no repository file changes;
    the lock is checked before any step, so nothing is installed or built."""
    lock = tmp_path / "bad.lock"
    if lock_text is not None:
        lock.write_text(lock_text)
    wrapper = (f"import runpy, sys; from pathlib import Path; sys.path.insert(0, {str(ROOT)!r}); "
               f"from bvi_cli import bootstrap; "
               f"bootstrap.parse_lock.__defaults__ = (Path({str(lock)!r}), bootstrap.REQUIREMENTS_IN); "
               f"sys.argv = [{str(BVI)!r}, 'env']; runpy.run_path(sys.argv[0], run_name='__main__')")
    env = {k: v for k, v in _env().items() if k != "BVI_IN_ENV"}
    r = subprocess.run([PYTHON, "-c", wrapper], cwd=str(ROOT), capture_output=True, text=True, timeout=60, env=env)
    assert r.returncode == 2, _show(r)
    line = _one_line_error(r)  # no '[bootstrap] <step>' line on stdout: no step ran
    assert line.startswith("bvi bootstrap: step 'lock' failed: ") and expected in line, line


def test_pytest_collecting_nothing_is_a_failure():
    """pytest's exit 5 (no tests collected) counts as a failure: exit 1, not 0 or 5."""
    r = _bvi("test", "-k", "no_such_test_name_xyz", "tests/foundation/test_layout.py", "-q", "-p", "no:cacheprovider",
             timeout=120)
    assert r.returncode == 1, _show(r)
    assert re.search(r"\b\d+ deselected\b", r.stdout) and " passed" not in r.stdout, _show(r)
    _no_traceback(r)


def test_pytest_collecting_nothing_says_no_test_ran():
    r = _bvi("test", "-k", "no_such_test_name_xyz", "tests/foundation/test_layout.py", "-q", "-p", "no:cacheprovider",
             timeout=120)
    assert r.returncode == 1, _show(r)
    assert re.search(r"no tests? (ran|collected|selected)", (r.stdout + r.stderr).lower()), _show(r)


# --- the launcher: refused before any node starts ---------------------------------------------------------

def test_unknown_node_names_it_and_the_allowed_ones():
    from bvi_cli.launch import NODES
    r = _bvi("demo", "--quick", "--nodes", "rotor,bogus")
    assert r.returncode == 2, _show(r)
    line = _one_line_error(r)  # nothing on stdout: no node started
    assert line.startswith("--nodes:") and "'bogus'" in line
    assert all(f"'{n}'" in line.split("allowed", 1)[-1] for n in NODES), line


def test_run_without_config():
    r = _bvi("run")
    assert r.returncode == 2, _show(r)
    _no_traceback(r)
    assert "bvi.py run: error: the following arguments are required: --config" in r.stderr, _show(r)


def test_missing_case_file(tmp_path):
    missing = tmp_path / "nonexistent.yaml"
    r = _bvi("run", "--config", str(missing))
    assert r.returncode == 2, _show(r)
    assert _one_line_error(r) == f"case file {missing} not found"


def test_case_value_out_of_range(tmp_path):
    text = COARSE_CASE.read_text()
    assert re.search(r"^  n_blades: 4$", text, re.M)
    bad = tmp_path / "case.yaml"
    bad.write_text(re.sub(r"^  n_blades: 4$", "  n_blades: 99", text, flags=re.M))
    r = _bvi("run", "--config", str(bad))
    assert r.returncode == 2, _show(r)
    line = _one_line_error(r)
    assert str(bad) in line and "'rotor.n_blades' = 99" in line and "[1, 12]" in line, line


def test_binary_case_file(tmp_path):
    bad = tmp_path / "case.yaml"
    bad.write_bytes(GARBAGE)
    r = _bvi("run", "--config", str(bad))
    _no_traceback(r)
    assert r.returncode == 2, _show(r)
    assert str(bad) in _one_line_error(r)


def test_missing_observers_file(tmp_path):
    missing = tmp_path / "nonexistent.yaml"
    r = _bvi("demo", "--quick", "--observers", str(missing))
    assert r.returncode == 2, _show(r)
    assert _one_line_error(r) == f"--observers {missing}: no such file"


# --- the launcher: a node refuses its input, dies, or the run times out --------------------------------
# --nodes controller --plant synthetic: one node, no physics; it cannot finish alone (it waits for workers
# or spectra), so only the error path under test ends the run.
CONTROLLER_ONLY = ("demo", "--quick", "--plant", "synthetic", "--nodes", "controller", "--no-bag")


@pytest.mark.ros
def test_garbage_controller_config_reported(tmp_path):
    """The controller node refuses a non-YAML --controller-config with a one-line ConfigError naming the
    file (the launcher checks it with the controller's own loader before any node starts)."""
    bad = tmp_path / "controller.yaml"
    bad.write_bytes(GARBAGE)
    r = _bvi(*CONTROLLER_ONLY, "--controller-config", str(bad), "--timeout-s", "60", timeout=120)
    _no_traceback(r)
    assert r.returncode in (1, 2), _show(r)
    assert f"controller config {bad}: not a readable YAML file" in r.stderr, _show(r)


@pytest.mark.ros
def test_garbage_controller_config_refused_before_start(tmp_path):
    bad = tmp_path / "controller.yaml"
    bad.write_bytes(GARBAGE)
    r = _bvi(*CONTROLLER_ONLY, "--controller-config", str(bad), "--timeout-s", "60", timeout=120)
    assert r.returncode == 2, _show(r)
    _no_traceback(r)
    assert "started controller" not in r.stdout and str(bad) in _one_line_error(r)


@pytest.mark.ros
def test_garbage_observers_file(tmp_path):
    bad = tmp_path / "observers.yaml"
    bad.write_bytes(GARBAGE)
    r = _bvi("demo", "--quick", "--nodes", "acoustics", "--no-bag", "--observers", str(bad), "--timeout-s", "60",
             timeout=120)
    _no_traceback(r)
    assert r.returncode == 2, _show(r)
    assert str(bad) in r.stderr, _show(r)


@pytest.mark.ros
def test_timeout_runs_out():
    t0 = time.monotonic()
    # 8 s: the controller is past its imports by then even on a busy machine (a node stopped while it
    # still imports prints a traceback of its own, which this test would take for the launcher's).
    r = _bvi(*CONTROLLER_ONLY, "--timeout-s", "8", timeout=120)
    wall = time.monotonic() - t0
    assert r.returncode == 1, _show(r)
    _no_traceback(r)
    assert "started controller" in r.stdout and "stopped all processes" in r.stdout, _show(r)
    assert _outcome(r.stdout) == "timeout no result after 8 s", _show(r)
    assert 8.0 <= wall < 50.0, wall  # it waited the 8 s, then stopped the controller


def _launch_and_kill_controller(tmp_path, *extra, timeout_s=60):
    """Start the launcher, SIGKILL its controller once started; (exit status, stdout, stderr, wall s)."""
    out, err = tmp_path / "launch.out", tmp_path / "launch.err"
    t0 = time.monotonic()
    with open(out, "w") as fo, open(err, "w") as fe:
        proc = subprocess.Popen([PYTHON, str(BVI), *CONTROLLER_ONLY, "--timeout-s", str(timeout_s), *extra],
                                cwd=str(ROOT), stdout=fo, stderr=fe, text=True, env=_env(), start_new_session=True)
    try:
        pid = None
        while pid is None and proc.poll() is None and time.monotonic() - t0 < 60:
            m = re.search(r"^started controller \(pid (\d+)\)$", out.read_text(), re.M)
            pid = int(m.group(1)) if m else None
            time.sleep(0.05)
        assert pid is not None, out.read_text() + err.read_text()
        os.kill(pid, signal.SIGKILL)
        code = proc.wait(timeout=timeout_s + 60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return code, out.read_text(), err.read_text(), time.monotonic() - t0


@pytest.mark.ros
def test_node_dying_stops_the_run(tmp_path):
    """Without --keep-going a dead node ends the run at once: 'node died' naming it and its exit status."""
    code, stdout, stderr, wall = _launch_and_kill_controller(tmp_path, timeout_s=60)
    shown = f"exit {code}\n--- stdout\n{stdout}\n--- stderr\n{stderr}"
    assert code == 1, shown
    assert "Traceback" not in stdout + stderr, shown
    assert _outcome(stdout).startswith("node died controller (exit -9)"), shown
    assert "controller (exit -9)" in stderr, shown
    assert "stopped all processes" in stdout and wall < 45.0, (wall, shown)  # well before the 60 s timeout


@pytest.mark.ros
def test_node_dying_with_keep_going(tmp_path):
    """With --keep-going the launcher says which node died and runs on (here: until its timeout)."""
    code, stdout, stderr, wall = _launch_and_kill_controller(tmp_path, "--keep-going", timeout_s=8)
    shown = f"exit {code}\n--- stdout\n{stdout}\n--- stderr\n{stderr}"
    assert code == 1, shown
    assert "Traceback" not in stdout + stderr, shown
    assert re.search(r"node\(s\) died: controller \(exit -9\); the others keep running", stdout), shown
    assert _outcome(stdout) == "timeout no result after 8 s", shown
    assert re.search(r"died: controller +at \d+\.\d s, exit -9", stdout), shown  # the summary says when


# --- the launcher: values its options should refuse ---------------------------------------------------

@pytest.mark.ros
@pytest.mark.parametrize("args, flag, value", [
    pytest.param(["--nodes", "workers", "--workers", "-3", "--timeout-s", "3"], "--workers", "-3"),
    pytest.param(["--plant", "synthetic", "--nodes", "controller", "--timeout-s", "-5"], "--timeout-s", "-5"),
    pytest.param(["--plant", "synthetic", "--nodes", "controller", "--settling", "-1", "--timeout-s", "60"],
                 "--settling", "-1"),
    pytest.param(["--nodes", ",", "--timeout-s", "3"], "--nodes", ""),
])
def test_bad_option_value_refused(args, flag, value):
    r = _bvi("demo", "--quick", "--no-bag", *args, timeout=120)
    assert r.returncode == 2, _show(r)
    _no_traceback(r)
    line = _one_line_error(r)
    assert flag in line and value in line, line


# --- the bag path ------------------------------------------------------------------------------------------

def test_existing_bag_is_refused_and_left_as_it_was(tmp_path):
    bag = tmp_path / "bag"
    bag.mkdir()
    (bag / "summary.json").write_text("earlier run\n")
    r = _bvi("demo", "--quick", "--bag", str(bag))
    assert r.returncode == 2, _show(r)
    _no_traceback(r)
    assert str(bag) in _one_line_error(r) and "exists" in _one_line_error(r)
    assert [p.name for p in bag.iterdir()] == ["summary.json"] and (bag / "summary.json").read_text() == "earlier run\n"


def test_relative_bag_is_the_callers(tmp_path, monkeypatch):
    """A relative --bag lies under the caller's working directory, not under the repository root."""
    from bvi_cli.launch import COARSE_CASE, _plan, parser
    monkeypatch.chdir(tmp_path)
    args = parser("demo", need_config=False).parse_args(["--quick", "--bag", "runs/one"])
    assert _plan(args, COARSE_CASE, True)["bag"] == tmp_path / "runs" / "one"


@pytest.mark.parametrize("seconds, text", [(5.04, "5.0 s"), (59.96, "1:00.0"), (539.99, "9:00.0"),
                                           (125.3, "2:05.3"), (3599.96, "60:00.0")])
def test_durations_print_as_a_clock_reads(seconds, text):
    """The launcher's times: rounded before they are split, so no '8:60.0'."""
    from bvi_cli.launch import _fmt_s
    assert _fmt_s(seconds) == text


@pytest.mark.parametrize("command, absent", [("bootstrap", "environment ready"), ("env", "export ")])
def test_help_of_a_command_without_options_does_not_run_it(command, absent):
    r = _bvi(command, "--help")
    assert r.returncode == 0, _show(r)
    assert r.stdout.startswith(f"usage: python3 bvi.py {command}") and absent not in r.stdout, _show(r)


def test_unwritable_output_paths_are_one_line_errors(tmp_path):
    """--bag, view --save and replay --out under a regular file (unwritable whoever runs it, root included):
    exit 2, one line naming the path, no traceback, nothing started or written."""
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    r = subprocess.run([PYTHON, str(BVI), "demo", "--quick", "--bag", str(blocker / "bag")], cwd=str(ROOT),
                       capture_output=True, text=True, env=_env(), timeout=120)
    assert r.returncode == 2 and "--bag" in r.stderr and "not a writable folder" in r.stderr, _show(r)
    assert "Traceback" not in r.stdout + r.stderr and "started" not in r.stdout, _show(r)
    from tests.study.test_replay_values import write_bag
    bag = tmp_path / "bag"
    write_bag(bag)
    r = subprocess.run([PYTHON, str(BVI), "view", str(bag), "--save", str(blocker / "v.rrd")], cwd=str(ROOT),
                       capture_output=True, text=True, env=_env(), timeout=300)
    assert r.returncode == 2 and "not a folder" in r.stderr and "Traceback" not in r.stderr, _show(r)
    r = subprocess.run([PYTHON, str(BVI), "replay", str(bag), "--out", str(blocker / "out")], cwd=str(ROOT),
                       capture_output=True, text=True, env=_env(), timeout=300)
    assert r.returncode == 2 and "cannot write it" in r.stderr and "Traceback" not in r.stderr, _show(r)
