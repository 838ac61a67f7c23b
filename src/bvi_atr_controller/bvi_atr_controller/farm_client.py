"""Distributed identification database: farm the design cases out to every
EvaluateControl action server (worker) on the ROS domain, one goal per case, retry a case whose worker
vanished or timed out (its goal cancelled), assemble the same
Database as the serial run_database (Database.assemble orders results by case key).

    python -m bvi_atr_controller.farm_client --out STEM [--config F] [--case F] [--plant rotor|synthetic]
        [--min-workers N] [--serial]        (--serial: evaluate in this process, no ROS)
"""
import argparse
import dataclasses
import sys
import time

import numpy as np

from bvi_ros.wire import EVALUATE_ACTION_TYPE, WORKER_ACTION_PREFIX, message_class

from .database import Database, DatabaseError, Progress, case_key, wire_key


class FarmError(RuntimeError):
    """No worker, a worker refused a case, or a case failed on every worker."""


def discover_workers(node) -> list:
    """Action names of the EvaluateControl workers visible on the domain."""
    from rclpy.action import get_action_names_and_types
    return sorted(name for name, types in get_action_names_and_types(node)
                  if name.startswith(WORKER_ACTION_PREFIX + "/") and EVALUATE_ACTION_TYPE in types)


def slowest_first(todo) -> list:
    """(index, case) pairs, the largest input first (ties by index). Choice: a re-solve from the baseline
    takes longer the larger the input (bench_coupled: 36 s at 0.2 deg, 75-88 s at the limits), so the
    largest cases go first and the last case to finish is a short one (longest-processing-time-first
    scheduling, Graham, SIAM J. Appl. Math. 17, 1969)."""
    return sorted(todo, key=lambda ic: (-float(np.linalg.norm(np.asarray(ic[1].u_rad, float))), ic[0]))


@dataclasses.dataclass
class _Goal:
    """One case in flight on a worker: its goal, the futures of its acceptance and of its result."""
    index: int
    case: object
    goal: object
    sent: object  # future of the ClientGoalHandle
    t_start: float
    handle: object = None  # the accepted ClientGoalHandle
    result: object = None  # future of its result


@dataclasses.dataclass
class _Round:
    """The state of one Farm.run: cases queued and in flight (worker -> _Goal), attempts per case, results
    by case key, timing."""
    queue: list
    attempts: dict
    results: dict
    n_done: int
    n_cases: int
    progress: object = None
    busy: dict = dataclasses.field(default_factory=dict)
    t_cases: list = dataclasses.field(default_factory=list)
    t0: float = dataclasses.field(default_factory=time.perf_counter)


class Farm:
    """Keeps one goal in flight per worker; a worker that disappears from the graph, or does not finish a
    case within case_timeout_s, is dropped (its goal cancelled) and its case goes back to the queue."""

    def __init__(self, node, spin, plant_key: str, model: str, min_workers: int = 1,
                 wait_workers_s: float = 60.0, case_timeout_s: float = 1800.0, max_attempts: int = 3,
                 stop=None, log=print, auth=None, u_labels=(), z_labels=()):
        """auth: a bvi_ros.command_auth.ServiceAuth of the run's key: goals are signed, and a result
        without a valid tag drops its worker (not this run's) and sends the case elsewhere; None: unsigned.
        u_labels / z_labels: the controller's layout (ControllerConfig), sent with each goal / required of
        each result (empty: not checked)."""
        self.node, self.spin, self.plant_key, self.model = node, spin, plant_key, model
        self.u_labels, self.z_labels = tuple(u_labels), tuple(z_labels)
        self.min_workers, self.wait_workers_s = int(min_workers), float(wait_workers_s)
        self.case_timeout_s, self.max_attempts = float(case_timeout_s), int(max_attempts)
        self.stop, self.log, self.auth = stop, log, auth
        self.action = message_class(EVALUATE_ACTION_TYPE)
        self.clients = {}  # action name -> ActionClient
        self.dead = set()
        self.results_by_worker = {}
        self.feedback_by_worker = {}  # progress feedback messages received, per worker

    def _refresh(self):
        from rclpy.action import ActionClient
        for name in discover_workers(self.node):
            if name not in self.clients and name not in self.dead:
                self.clients[name] = ActionClient(self.node, self.action, name)
                self.log(f"farm: worker {name} joined")

    def _stopped(self) -> bool:
        return self.stop is not None and self.stop.is_set()

    def wait_for_workers(self):
        end = time.monotonic() + self.wait_workers_s
        while True:
            self._refresh()
            ready = [n for n, c in self.clients.items() if c.server_is_ready()]
            if len(ready) >= self.min_workers:
                return ready
            if time.monotonic() > end or self._stopped():
                raise FarmError(f"{len(ready)} EvaluateControl worker(s) ready after {self.wait_workers_s:.0f} s, "
                                f"need {self.min_workers} (actions {WORKER_ACTION_PREFIX}/<name>)")
            self.spin(0.1)

    def run(self, cases, progress=None, existing=None, meta=None) -> Database:
        """The database of `cases`: those of `existing` (same plant and model) kept, the others farmed one per
        worker at a time; a case whose worker vanished, timed out or failed authentication goes to another.
        Goals still in flight when the farm stops or fails are cancelled."""
        cases = list(cases)
        have = {}
        if existing is not None and (existing.plant_key, existing.model) == (self.plant_key, self.model):
            have = dict(zip(existing.keys, existing.z_db))
        todo = slowest_first([(i, c) for i, c in enumerate(cases)
                              if case_key(self.plant_key, self.model, c.u_rad) not in have])
        results = {k: have[k] for k in (case_key(self.plant_key, self.model, c.u_rad) for c in cases) if k in have}
        r = _Round(queue=list(todo), attempts={i: 0 for i, _ in todo}, results=results, n_done=len(results),
                   n_cases=len(cases), progress=progress)
        self.wait_for_workers()
        try:
            self._farm(r)
        except BaseException:
            self._cancel_all(r)
            raise
        sizes = {np.asarray(z).size for z in r.results.values()}
        if len(sizes) > 1:
            raise DatabaseError(f"cases returned z of different lengths {sorted(sizes)}")
        return Database.assemble(cases, r.results, self.plant_key, self.model, meta)

    def _farm(self, r):
        last_refresh = 0.0
        while r.queue or r.busy:
            if self._stopped():
                raise FarmError("stopped before the database was complete")
            now = time.monotonic()
            if now - last_refresh > 0.5:
                self._requeue_lost(r)
                last_refresh = now
            self._dispatch(r)
            if not r.busy and r.queue and not any(c.server_is_ready() for c in self.clients.values()):
                self.log("farm: no worker ready; waiting for one")
                self.min_workers = 1
                self.wait_for_workers()
            self.spin(0.02)
            self._collect(r)

    def _cancel_all(self, r):
        """Cancel every accepted goal in flight (a worker then stops its case at once)."""
        for worker, g in list(r.busy.items()):
            if g.handle is not None:
                g.handle.cancel_goal_async()
                self.log(f"farm: cancelled case {g.index} ({g.case.label}) on {worker}")
        r.busy.clear()
        self.spin(0.1)  # send the cancel requests

    def _requeue_lost(self, r):
        """Cases in flight on a worker that left the graph or passed case_timeout_s go back to the queue (a
        late worker's goal is cancelled first)."""
        self._refresh()
        alive = {w for w, client in self.clients.items() if client.server_is_ready()}
        for worker in list(r.busy):
            g = r.busy[worker]
            gone = worker not in alive
            late = time.perf_counter() - g.t_start > self.case_timeout_s
            if (gone or late) and not (g.result is not None and g.result.done()):
                self.log(f"farm: worker {worker} {'vanished' if gone else 'timed out'} during case {g.index} "
                         f"({g.case.label}); retrying it elsewhere")
                if g.handle is not None and not gone:
                    g.handle.cancel_goal_async()
                del r.busy[worker]
                self._drop(worker)
                r.queue.insert(0, (g.index, g.case))

    def _dispatch(self, r):
        """One queued case to every ready worker without one."""
        for worker, client in list(self.clients.items()):
            if not r.queue:
                break
            if worker in r.busy or not client.server_is_ready():
                continue
            i, c = r.queue.pop(0)
            r.attempts[i] += 1
            if r.attempts[i] > self.max_attempts:
                raise FarmError(f"case {i} ({c.label}) lost its worker {self.max_attempts} times")
            goal = self.action.Goal(case_key=self.plant_key, case_index=i, model=self.model,
                                    u_rad=np.asarray(c.u_rad, dtype=float), u_labels=list(self.u_labels))
            if self.auth is not None:
                self.auth.sign_request(goal)
            on_feedback = lambda _msg, w=worker: self.feedback_by_worker.__setitem__(
                w, self.feedback_by_worker.get(w, 0) + 1)
            r.busy[worker] = _Goal(i, c, goal, client.send_goal_async(goal, feedback_callback=on_feedback),
                                   time.perf_counter())

    def _collect(self, r):
        """Take every finished case: a goal refused by its worker ends the farm (FarmError: the worker is
        another run's, or this farm has no key), an unauthenticated result drops its worker (case retried
        elsewhere), a failed or non-finite one ends the farm."""
        for worker in list(r.busy):
            g = r.busy[worker]
            if g.handle is None:
                if not g.sent.done():
                    continue
                g.handle = g.sent.result()
                if not g.handle.accepted:
                    del r.busy[worker]
                    raise FarmError(f"worker {worker} refused the request for case {g.index} ({g.case.label}): "
                                    "not signed with its run's key (see the worker's log)")
                g.result = g.handle.get_result_async()
            if not g.result.done():
                continue
            del r.busy[worker]
            result = g.result.result().result
            why = self.auth.check_response(g.goal, result) if self.auth else ""
            if why:  # an impostor (or a worker of another run): never let it into the database
                self.log(f"farm: worker {worker}: {why} (not this run's worker?); dropped, case {g.index} "
                         f"({g.case.label}) retried elsewhere")
                self._drop(worker)
                r.queue.insert(0, (g.index, g.case))
                continue
            if not result.success:
                raise FarmError(f"worker {worker} failed case {g.index} ({g.case.label}): {result.message}")
            z = np.asarray(result.z_db, dtype=float)
            if not np.all(np.isfinite(z)) or z.size == 0:
                raise FarmError(f"worker {worker} returned z {z.tolist()} for case {g.index} ({g.case.label})")
            if self.z_labels and list(result.z_labels) != list(self.z_labels):
                raise FarmError(f"worker {worker} returned z for [{', '.join(result.z_labels)}]; the controller "
                                f"measures [{', '.join(self.z_labels)}] (case {g.index}, {g.case.label})")
            r.results[case_key(self.plant_key, self.model, g.case.u_rad)] = z
            self.results_by_worker[worker] = self.results_by_worker.get(worker, 0) + 1
            r.n_done += 1
            r.t_cases.append(time.perf_counter() - g.t_start)
            if r.progress is not None:
                n_par = max(1, len(self.clients))
                left = len(r.queue) + len(r.busy)
                r.progress(Progress(r.n_done, r.n_cases, f"{g.case.label} on {worker.rsplit('/', 1)[-1]}",
                                    r.t_cases[-1], time.perf_counter() - r.t0,
                                    left * float(np.median(r.t_cases)) / n_par))

    def _drop(self, worker):
        client = self.clients.pop(worker, None)
        self.dead.add(worker)
        if client is not None:
            client.destroy()


def main(argv=None) -> int:
    """Generate (or load) a database: through the workers, or --serial in this process."""
    from bvi_ros.runtime import ros_init, shutdown, stop_event

    from .config import load_config
    from .driver import build_plant, plant_key_of
    from .database import run_database
    argv = list(sys.argv if argv is None else argv)
    serial = "--serial" in argv
    if not serial:
        argv = ros_init(argv)
    ap = argparse.ArgumentParser(prog="bvi_atr_controller.farm_client", description=__doc__.splitlines()[0])
    ap.add_argument("--config", help="controller YAML (default: the package's config/controller.yaml)")
    ap.add_argument("--case", help="rotor case YAML")
    ap.add_argument("--plant", choices=("rotor", "synthetic"), default="rotor")
    ap.add_argument("--out", required=True, help="database path stem (.npz + .json)")
    ap.add_argument("--min-workers", type=int, default=1)
    ap.add_argument("--wait-workers-s", type=float, default=120.0)
    ap.add_argument("--case-timeout-s", type=float, default=1800.0,
                    help="a case not answered within this time is retried on another worker")
    ap.add_argument("--serial", action="store_true")
    ap.add_argument("--command-key", metavar="FILE", help="the run's key file: sign the requests and accept only "
                    "answers signed with it (bvi_ros.command_auth.ServiceAuth)")
    a = ap.parse_args(argv[1:])
    cfg = load_config(a.config)
    cases = cfg.design.cases()
    line = lambda p: print(p.line(), flush=True)
    t0 = time.perf_counter()
    if serial:
        evaluate, key, _ = build_plant(a.plant, cfg, a.case)
        db = run_database(evaluate, cases, line, plant_key=wire_key(key), model=cfg.model,
                          meta={"design": cfg.design.to_dict()})
    else:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        key = wire_key(plant_key_of(a.plant, cfg, a.case))
        node = rclpy.create_node("bvi_farm_client")
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        try:
            auth = None
            if a.command_key:
                from bvi_ros.command_auth import CommandAuthError, ServiceAuth, load_key_file
                try:
                    auth = ServiceAuth(load_key_file(a.command_key))
                except CommandAuthError as exc:
                    print(f"farm_client: --command-key: {exc}", file=sys.stderr)
                    return 2
            farm = Farm(node, lambda s: executor.spin_once(timeout_sec=s), key, cfg.model, a.min_workers,
                        a.wait_workers_s, a.case_timeout_s, stop=stop_event(), auth=auth,
                        u_labels=cfg.window.names(), z_labels=cfg.z_labels())
            db = farm.run(cases, line, meta={"design": cfg.design.to_dict()})
            print(f"farm: cases per worker {farm.results_by_worker}; feedback messages per worker "
                  f"{farm.feedback_by_worker}", flush=True)
        except (FarmError, DatabaseError) as exc:
            print(f"farm_client: {exc}", file=sys.stderr, flush=True)
            return 1
        finally:
            executor.remove_node(node)
            shutdown(node)
    path = db.save(a.out)
    print(f"database: {len(db)} cases, {time.perf_counter() - t0:.2f} s, saved {path}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
