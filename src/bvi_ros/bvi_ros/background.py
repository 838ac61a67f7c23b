"""Long computations in a child process, so that the calling node's loop never waits on them.

BackgroundProcess spawns one child (the `spawn` start method: a fresh interpreter, no copy of the parent's
DDS threads) at a lower scheduling priority (`nice`). The child builds one object with `factory()` and
then answers `submit(method, *args)` requests one at a time, in order. The parent polls (`poll()` never
blocks on the computation) and may `kill()` a request that runs past its budget: the child is then
replaced by a fresh one that builds its object again. The child dies with the parent (PR_SET_PDEATHSIG)
and ignores SIGINT / SIGTERM: the parent owns the shutdown. No ROS here.
"""
import multiprocessing
import os
import signal
import time
import traceback
from dataclasses import dataclass


@dataclass
class Outcome:
    """The answer to one request: ok with its value, or the error's one-line text."""
    tag: object
    ok: bool
    value: object = None
    error: str = ""
    wall_s: float = 0.0
    over_budget: bool = False  # stopped by the parent: it ran past its budget


def _die_with_parent():
    try:  # Linux: SIGKILL this process when the parent exits, however it exits
        import ctypes
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):
        pass


def _child(conn, factory, nice: int):
    _die_with_parent()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    if nice:
        os.nice(int(nice))
    try:
        target = factory()
    except Exception as exc:  # the parent reports it at its first request
        target, init_error = None, f"{type(exc).__name__}: {exc}"
    else:
        init_error = ""
    conn.send(("ready", init_error))
    while True:
        try:
            tag, method, args = conn.recv()
        except EOFError:
            return
        t0 = time.perf_counter()
        if init_error:
            out = Outcome(tag, False, error=f"background process could not start: {init_error}")
        else:
            try:
                out = Outcome(tag, True, getattr(target, method)(*args))
            except Exception as exc:
                last = traceback.extract_tb(exc.__traceback__)[-1]
                out = Outcome(tag, False, error=f"{type(exc).__name__}: {exc} ({os.path.basename(last.filename)}:"
                                                f"{last.lineno})")
        out.wall_s = time.perf_counter() - t0
        conn.send(out)


class BackgroundProcess:
    """One child process serving method calls on factory()'s object (see the module). factory must be
    picklable (a class or a functools.partial of one)."""

    def __init__(self, factory, nice: int = 10):
        self.factory, self.nice = factory, int(nice)
        self._ctx = multiprocessing.get_context("spawn")
        self._proc = self._conn = None
        self.ready = False
        self.init_error = ""
        self.busy = None  # (tag, started monotonic s, budget_s) of the request in the child
        self.restarts = 0
        self._start()

    def _start(self):
        parent, child = self._ctx.Pipe()
        self._proc = self._ctx.Process(target=_child, args=(child, self.factory, self.nice), daemon=True,
                                       name="bvi-background")
        self._proc.start()
        child.close()
        self._conn, self.ready, self.busy = parent, False, None

    @property
    def idle(self) -> bool:
        return self.busy is None

    def submit(self, tag, method: str, *args, budget_s=None):
        """Ask the child for target.method(*args); one request at a time (RuntimeError if one is running).
        budget_s: poll() kills the request once it has run this long and answers it with an error."""
        if self.busy is not None:
            raise RuntimeError(f"background request {self.busy[0]!r} still running")
        self._conn.send((tag, method, args))
        self.busy = (tag, time.monotonic(), None if budget_s is None else float(budget_s))

    def poll(self):
        """The Outcome of the running request once it is there (or its budget is spent), else None."""
        if self.busy is None:
            return None
        tag, started, budget = self.busy
        try:
            while self._conn.poll():
                item = self._conn.recv()
                if isinstance(item, tuple) and item and item[0] == "ready":
                    self.ready, self.init_error = True, item[1]
                    continue
                self.busy = None
                return item
        except (EOFError, OSError):  # the child died (killed from outside, out of memory)
            code = self._proc.exitcode
            self._replace()
            return Outcome(tag, False, error=f"background process exited (status {code}) during the request")
        if budget is not None and time.monotonic() - started > budget:
            self._replace()
            return Outcome(tag, False, error=f"ran past its budget of {budget:g} s: stopped",
                           wall_s=time.monotonic() - started, over_budget=True)
        return None

    def cancel(self):
        """Abandon the request in flight: the child is killed and a fresh one builds its object again."""
        if self.busy is not None:
            self._replace()

    def _replace(self):
        self.kill()
        self.restarts += 1
        self._start()

    def kill(self):
        """Stop the child now (whatever it is doing) and reap it."""
        if self._proc is not None and self._proc.is_alive():
            self._proc.kill()
        if self._proc is not None:
            self._proc.join(timeout=5.0)
        if self._conn is not None:
            self._conn.close()
        self.busy = None

    def close(self):
        self.kill()
        self._proc = self._conn = None
