"""bvi_acoustics node: /rotor/surface_pressure, /rotor/blade_state (+ latched /rotor/info) ->
/acoustics/mic_signals and /acoustics/bpf_harmonics for every revolution, /acoustics/noise_map every k.

Every revolution is answered once: a /rotor/blade_state revolution from the surface it names
(BladeState.surface_revolution, the solution in force), a /rotor/surface_pressure revolution from its own
surface. An unchanged surface reuses the last microphone result (no recomputation), so a paced rotor's
revolutions cost the publication only; a new surface on the line of the last two evaluated in full (a command
settling through the reduced model) is answered from their signals (evaluate.segment_levels). The noise map is computed in its own process (bvi_ros.background;
it compiles at start-up, then maps at nice 5, below the microphones), so a map never delays the
microphones; while one is computing, the next due map waits for it; a map due on an unchanged surface is
the last one again; at shutdown the map in flight is finished and published (map_flush_s).

    python -m bvi_acoustics.node --ros-args --params-file src/bvi_acoustics/config/bvi_acoustics.params.yaml
A thin adapter over bvi_acoustics.evaluate (microphone_levels, plane_levels), the pipeline the
controller's identification plant uses too.
"""
import functools
import hashlib
import os
import sys
import time

import numpy as np

from bvi_acoustics import f1a, observers
from bvi_acoustics.evaluate import microphone_levels, plane_levels, segment_coordinate, segment_levels
from bvi_acoustics.source import AcousticSource
from bvi_ros.wire import fill, message_class, stamp, topic_qos
from bvi_ros.runtime import declare, interruptible, node_main
from bvi_ros.background import BackgroundProcess
from bvi_ros.diagnostics import DiagnosticsPublisher, TimingStats, source_age_s
from bvi_ros.readers import reader_names, readers_missing

HARMONICS_TOPIC = "/acoustics/bpf_harmonics"

PARAMETERS = [
    ("observers_file", "", "observer YAML (microphones, planes); empty = the package's config/observers.yaml", None),
    ("plane", "", "noise-map plane name in the observer file; empty = its default_plane", None),
    ("noise_map_every", 10, "publish /acoustics/noise_map when k revolutions have passed since the last map",
     (1, 100000)),
    ("noise_map_on_new_command", True, "also map the first revolution of every new control step", None),
    ("map_n_x", 0, "override the plane's n_x (0 = the file's)", (0, 401)),
    ("map_n_y", 0, "override the plane's n_y (0 = the file's)", (0, 401)),
    ("upsample", 0, "source-time samples per azimuth step for F1A (0 = the core's default)", (0, 64)),
    ("n_samples", 0, "reception samples per revolution (0 = n_tau); a multiple of n_blades", (0, 65536)),
    ("map_flush_s", 10.0, "at shutdown, wait at most this long for the noise map in flight and publish it (below the "
     "launcher's 20 s between SIGINT and SIGTERM)", (0.0, 600.0)),
    # Choice: on. A command settling through the reduced model sends a new surface every revolution, each on the
    # line of its first two (fields blended linearly): interpolating their signals costs under a millisecond
    # where F1A costs 60 ms (300 ms beside a free-wake check), and differs from it by under 0.01 dB in z
    # (evaluate.SEGMENT_TOLERANCE); a surface off that line is evaluated in full.
    ("interpolate_segments", True, "a new surface on the line of the last two evaluated in full (a settling "
     "command's) from their signals; false: every new surface through F1A", None),
    ("harmonics_deadline_s", 0.0, "deadline QoS offered on /acoustics/bpf_harmonics (a longer gap between two "
     "revolutions' harmonics is a missed deadline, counted on /diagnostics); 0 = none", (0.0, 3600.0)),
    # Choice: the revolutions that come meanwhile wait in the node's queue: a recorder whose harmonics reader
    # was matched after the first answers (DDS matches each writer-reader pair on its own) lost them for good
    ("wait_for_subscribers", 0, "before answering the first revolution, wait for this many matched "
     "/acoustics/bpf_harmonics subscribers (e.g. the recorder and the launcher's monitor)", (0, 1000)),
    # Choice: by name as well as by count: other processes read the harmonics too (a second launch's controller and
    # monitor, the study's watcher), and any of them can make up the count before the recorder is matched
    ("wait_for_reader_nodes", "", "... and until these nodes (comma-separated names, e.g. bvi_recorder) subscribe "
     "to /acoustics/bpf_harmonics", None),
    ("wait_for_subscribers_s", 30.0, "at most this long (s) from the first revolution received", (0.0, 3600.0)),
]


# Choice: the mapper compiles at the node's priority (its first map is then ready about when the first surface
# is), and maps at nice 5, below the microphones, which the controller waits on
MAPPER_NICE = 5
# Choice: 8 distinct surfaces, above the 5 a paced rotor sends over one command's reduced-model settling
KEEP_SURFACES = 8  # microphone results kept by surface revolution (a revolution names a recent surface)
TAKE_AT_ONCE = 1000  # messages taken from the readers per pass, at most (all that are there, in practice)
KEEP_WAITING_REVOLUTIONS = 200  # blade-state revolutions waiting for their surface, at most (oldest dropped)


class PlaneMapper:
    """The noise map of a surface on one plane, in the mapper process: kinematics, then F1A on the grid."""

    def __init__(self, plane, upsample, n_samples, nice_after_warm_up: int = MAPPER_NICE):
        self.plane, self.upsample, self.n_samples = plane, upsample, n_samples
        self._warm_up()
        os.nice(nice_after_warm_up)

    def _warm_up(self):
        """Compile (or load from numba's cache) the F1A kernels on a tiny source and a 2 x 2 grid, while the
        rotor is still solving: the first real map then costs its computation only (numba compiles per
        argument type, not per size)."""
        from dataclasses import replace
        from bvi_acoustics.synthetic import synthetic_source
        tiny = replace(self.plane, x_m=self.plane.x_m[:2], y_m=self.plane.y_m[:2])
        source = synthetic_source(n_azimuth=16, n_chordwise=4, n_spanwise=2)
        kin = f1a.source_kinematics(source, self.upsample)
        plane_levels(source, tiny, kinematics=kin, upsample=self.upsample, n_samples=None)

    def levels(self, source):
        kin = f1a.source_kinematics(source, self.upsample)
        return plane_levels(source, self.plane, kinematics=kin, upsample=self.upsample, n_samples=self.n_samples)[0]


def _digest(msg) -> str:
    h = hashlib.blake2b(digest_size=16)
    for name in ("pressure_pa", "panel_centroid_m", "panel_normal", "panel_area_m2", "azimuth_rad"):
        h.update(memoryview(getattr(msg, name)).cast("B"))
    return h.hexdigest()


class AcousticsNode:
    def __init__(self, args):
        import rclpy
        self.node = rclpy.create_node("bvi_acoustics")
        self.p = declare(self.node, PARAMETERS)
        try:
            self.mics = observers.load_microphones(self.p["observers_file"] or None)
            observers.load_plane(self.p["plane"] or None, self.p["observers_file"] or None)
        except observers.ObserverError as exc:
            from bvi_ros.runtime import ParameterError
            raise ParameterError(f"parameter 'observers_file'/'plane': {exc}") from None
        self.info = None
        self.plane = None
        self._last = None  # (digest, (source, kinematics, mic)) to reuse an identical surface
        self._anchors = []  # (source, mic) of the last two surfaces evaluated in full (interpolate_segments)
        self.interpolated = 0  # new surfaces answered by interpolation on a segment
        self._by_surface = {}  # surface revolution -> (source, kinematics, mic), the last KEEP_SURFACES
        self._answered = set()  # revolutions already published (bounded: the newest ones)
        self._last_map_step = self._last_map_rev = None
        self.mapper = None  # BackgroundProcess of PlaneMapper, once /rotor/info gave the plane
        self._map_wanted = None  # (revolution, control_step, t_sim, source) of the next map due
        self._map_job = None
        self._last_map = None  # (source, NoiseMap) of the last map computed: an unchanged surface reuses it
        self._map_waiters = []  # (revolution, control_step, t_sim) due on the surface of the map in flight
        self._dropped = 0  # blade-state revolutions dropped unanswered (their surface never came)
        T = lambda n: message_class(f"bvi_msgs/msg/{n}")
        # Choice: a writer history of KEEP_WAITING_REVOLUTIONS (the contract's 10 is a reader's): the revolutions
        # answered at once after a stall reach a reliable reader, instead of overwriting each other unacked
        signals_qos = topic_qos("/acoustics/mic_signals")
        signals_qos.depth = KEEP_WAITING_REVOLUTIONS
        self.pub_signals = self.node.create_publisher(T("MicrophoneSignals"), "/acoustics/mic_signals", signals_qos)
        from rclpy.event_handler import PublisherEventCallbacks
        self.offered_deadline_misses = 0
        harm_qos = topic_qos(HARMONICS_TOPIC, deadline_s=self.p["harmonics_deadline_s"])
        harm_qos.depth = KEEP_WAITING_REVOLUTIONS
        self.pub_harm = self.node.create_publisher(T("BpfHarmonics"), HARMONICS_TOPIC, harm_qos,
                                                   event_callbacks=PublisherEventCallbacks(deadline=self._on_deadline))
        self.pub_map = self.node.create_publisher(T("NoiseMap"), "/acoustics/noise_map",
                                                  topic_qos("/acoustics/noise_map"))
        self.node.create_subscription(T("RotorInfo"), "/rotor/info", self._on_info, topic_qos("/rotor/info"))
        self.sub_surface = self.node.create_subscription(T("SurfacePressure"), "/rotor/surface_pressure",
                                                         self._on_surface, topic_qos("/rotor/surface_pressure"))
        # Choice: a reader history of KEEP_WAITING_REVOLUTIONS (the contract's 10 is the writer's): after a stall
        # (the first surface's compilation, seconds) the revolutions that came meanwhile are answered, not dropped
        state_qos = topic_qos("/rotor/blade_state")
        state_qos.depth = KEEP_WAITING_REVOLUTIONS
        self.sub_state = self.node.create_subscription(T("BladeState"), "/rotor/blade_state", self._on_state, state_qos)
        self.pending = []  # (surface message, DDS source timestamp ns)
        self._received = 0  # messages the callbacks took
        self.pending_states = []  # (revolution, control_step, surface_revolution, stamp, DDS source timestamp ns)
        self._readers_ok = False  # once True, the node answers without waiting again
        self._readers_since = None  # monotonic time the first revolution came while the readers were awaited
        # /diagnostics: compute per new surface, and wall latency from the rotor's publication of a revolution
        # (its blade state or surface) to the publication of its harmonics; ticks are answered revolutions
        self.timing = TimingStats()
        self.diagnostics = DiagnosticsPublisher(self.node, self.timing, extra=lambda: {
            "harmonics_deadline_misses": float(self.offered_deadline_misses),
            "surfaces_interpolated": float(self.interpolated)})
        self.node.get_logger().info(f"microphones {self.mics.names}; waiting for /rotor/info")

    def _on_deadline(self, info):
        self.offered_deadline_misses = info.total_count

    def _on_info(self, msg):
        self.info = msg
        plane = observers.load_plane(self.p["plane"] or None, self.p["observers_file"] or None,
                                     freestream_velocity_m_s=np.asarray(msg.freestream_velocity_m_s))
        if self.p["map_n_x"] or self.p["map_n_y"]:
            nx = self.p["map_n_x"] or plane.x_m.size
            ny = self.p["map_n_y"] or plane.y_m.size
            plane.x_m = np.linspace(plane.x_m[0], plane.x_m[-1], nx)
            plane.y_m = np.linspace(plane.y_m[0], plane.y_m[-1], ny)
        self.plane = plane
        if self.mapper is None:  # started now, so that it compiles while the rotor solves its first revolution
            self.mapper = BackgroundProcess(functools.partial(PlaneMapper, self.plane, self.p["upsample"] or None,
                                                              self.p["n_samples"] or None), nice=0)

    def _on_surface(self, msg, info):
        self._received += 1
        self.pending.append((msg, info["source_timestamp"]))  # processed in run(), outside the callback, in order

    def _on_state(self, msg, info):
        self._received += 1
        self.pending_states.append((msg.revolution, msg.control_step, msg.surface_revolution, msg.header.stamp,
                                    info["source_timestamp"]))

    def _source(self, msg):
        info = self.info
        return AcousticSource.from_arrays(
            azimuth_rad=np.asarray(msg.azimuth_rad), n_chordwise=msg.n_chordwise, n_spanwise=msg.n_spanwise,
            panel_centroid_m=np.asarray(msg.panel_centroid_m), panel_normal=np.asarray(msg.panel_normal),
            panel_area_m2=np.asarray(msg.panel_area_m2), pressure_pa=np.asarray(msg.pressure_pa),
            n_blades=info.n_blades, omega_rad_s=info.omega_rad_s,
            freestream_velocity_m_s=np.asarray(info.freestream_velocity_m_s),
            speed_of_sound_m_s=info.speed_of_sound_m_s, density_kg_m3=info.density_kg_m3)

    def _kinematics(self, source):
        """Source kinematics once per surface revolution, shared by the microphones and the plane."""
        return f1a.source_kinematics(source, self.p["upsample"] or None)

    def _options(self, kinematics) -> dict:
        return dict(kinematics=kinematics, upsample=self.p["upsample"] or None, n_samples=self.p["n_samples"] or None)

    def _result(self, msg):
        """(source, kinematics, mic) of a surface message: computed, or reused for an identical surface."""
        digest = _digest(msg)
        if self._last is not None and self._last[0] == digest:
            return self._last[1], False
        source = self._source(msg)
        mic = self._on_segment(source)
        if mic is not None:
            self._last = (digest, (source, None, mic))
            return self._last[1], True
        kinematics = self._kinematics(source)
        # z is the controller's: it reads the spectrum and picks its own harmonics (outputs.bpf_harmonics)
        mic = microphone_levels(source, self.mics, z_harmonics=None, **self._options(kinematics))
        # Choice: F1A results only. A line that starts at the interpolated surface in force (one F1A a command)
        # carries its error (to 0.01 dB) into the next commands: the quick demo's loop then ended at -1.22 dB
        # instead of -2.24 dB: its accept / undo decisions near convergence are that fine.
        self._anchors = (self._anchors + [(source, mic)])[-2:]
        self._last = (digest, (source, kinematics, mic))
        return self._last[1], True

    def _on_segment(self, source):
        """The microphone result of a source on the line of the last two evaluated in full, or None."""
        if not self.p["interpolate_segments"] or len(self._anchors) < 2:
            return None
        (a, mic_a), (b, mic_b) = self._anchors
        c = segment_coordinate(a, b, source)
        if c is None:
            return None
        self.interpolated += 1
        return segment_levels(mic_a, mic_b, c, source.n_blades)

    def process(self, msg, source_ns=None):
        """A surface revolution: its microphone result, kept for the revolutions that name it; published
        unless that revolution was answered already."""
        t0 = time.perf_counter()
        result, computed = self._result(msg)
        self._by_surface[msg.revolution] = result
        # keep every revolution of the last KEEP_SURFACES distinct surfaces (a repeat shares its result object),
        # so a queued blade state finds the surface of its solution however many repeats came after it
        recent = []
        for rev in sorted(self._by_surface, reverse=True):
            if not any(self._by_surface[rev] is r for r in recent):
                recent.append(self._by_surface[rev])
        keep = recent[:KEEP_SURFACES]
        for rev in sorted(self._by_surface)[:-4 * KEEP_WAITING_REVOLUTIONS]:  # a bound on the repeats kept
            del self._by_surface[rev]
        for rev in [k for k, r in self._by_surface.items() if not any(r is x for x in keep)]:
            del self._by_surface[rev]
        if computed:
            self.timing.compute(time.perf_counter() - t0)
        t_sim = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        self._answer(msg.revolution, msg.control_step, t_sim, result, source_ns)

    def process_state(self, revolution, control_step, surface_revolution, stamp_msg, source_ns=None) -> bool:
        """A blade-state revolution, from the surface of its solution; False while none has come. Any surface
        between the one it names (its solution's first) and itself is of the same solution: a new solution
        names its own first revolution, so the newest of those is taken (the named one may be gone from the
        kept surfaces, or never seen by a late subscriber)."""
        same = [k for k in self._by_surface if surface_revolution <= k <= revolution]
        if not same:
            return False
        result = self._by_surface[max(same)]
        self._answer(revolution, control_step, stamp_msg.sec + 1e-9 * stamp_msg.nanosec, result, source_ns)
        return True

    def _answer(self, revolution, control_step, t_sim, result, source_ns):
        if revolution in self._answered:
            return
        self._answered.add(revolution)
        if len(self._answered) > 4 * KEEP_WAITING_REVOLUTIONS:
            self._answered = {r for r in self._answered if r > revolution - KEEP_WAITING_REVOLUTIONS}
        source, kinematics, mic = result
        signals, bvi, oa = mic.signals, mic.bvispl_db, mic.oaspl_db
        T = lambda n: message_class(f"bvi_msgs/msg/{n}")
        common = dict(revolution=revolution, control_step=control_step, names=self.mics.names)
        self.pub_signals.publish(stamp(fill(T("MicrophoneSignals")(), signals, position_m=self.mics.position_m,
                                            n_samples=signals.t_s.size, **common), t_sim))
        self.pub_harm.publish(stamp(fill(T("BpfHarmonics")(), harmonics=mic.harmonics, spl_db=mic.spl_db,
                                         bvispl_db=bvi, oaspl_db=oa, bpf_hz=source.bpf_hz,
                                         max_resolved_harmonic=signals.max_resolved_harmonic, **common), t_sim))
        self.timing.tick()
        if source_ns:
            self.timing.latency(source_age_s(source_ns))
        new_step = control_step != self._last_map_step
        due = self._last_map_rev is None or revolution >= self._last_map_rev + self.p["noise_map_every"]
        if due or (self.p["noise_map_on_new_command"] and new_step):
            self._last_map_step, self._last_map_rev = control_step, revolution
            if self._last_map is not None and self._last_map[0] is source:  # unchanged surface: the same map
                self.pub_map.publish(stamp(fill(message_class("bvi_msgs/msg/NoiseMap")(), self._last_map[1],
                                                revolution=revolution, control_step=control_step), t_sim))
            elif self._map_job is not None and self._map_job[3] is source:  # that map is on its way: its copy
                self._map_waiters.append((revolution, control_step, t_sim))
            else:
                self._map_wanted = (revolution, control_step, t_sim, source)
        if revolution % 20 == 0 or new_step:
            self.node.get_logger().info(f"revolution {revolution} (control step {control_step}): BVISPL "
                                        f"{bvi[0]:.2f} dB, OASPL {oa[0]:.2f} dB at {self.mics.names[0]}")

    def _map(self):
        """Start the wanted map when the mapper is free; publish a finished one."""
        if self.mapper is None:
            return
        if self._map_job is not None:
            out = self.mapper.poll()
            if out is None:
                return
            revolution, control_step, t_sim, source = self._map_job
            self._map_job = None
            if not out.ok:
                self.node.get_logger().error(f"noise map of revolution {revolution}: {out.error}")
            else:
                self._last_map = (source, out.value)
                for rev, step, t in [(revolution, control_step, t_sim)] + self._map_waiters:
                    self.pub_map.publish(stamp(fill(message_class("bvi_msgs/msg/NoiseMap")(), out.value,
                                                    revolution=rev, control_step=step), t))
                self.node.get_logger().info(f"noise map of revolution {revolution} (control step {control_step}): "
                                            f"{out.wall_s:.2f} s")
            self._map_waiters = []
        if self._map_wanted is not None and self._map_job is None:
            revolution, control_step, t_sim, source = self._map_wanted
            self._map_wanted = None
            self._map_job = (revolution, control_step, t_sim, source)
            self.mapper.submit(revolution, "levels", source)

    def _flush_map(self):
        """At shutdown: the map in flight (or the one due) is computed and published within map_flush_s, and
        acknowledged by its reliable readers (the recorder stops after the nodes), so that a run's last
        surface has its map in the bag."""
        import rclpy
        if self.mapper is None or (self._map_job is None and self._map_wanted is None) or not rclpy.ok():
            return
        end = time.monotonic() + self.p["map_flush_s"]
        while (self._map_job is not None or self._map_wanted is not None) and time.monotonic() < end:
            self._map()
            time.sleep(0.02)
        if self._map_job is not None or self._map_wanted is not None:
            self.node.get_logger().warning(f"noise map not finished within map_flush_s {self.p['map_flush_s']} s "
                                           "at shutdown: not published")
        from rclpy.duration import Duration
        self.pub_map.wait_for_all_acked(Duration(seconds=2.0))

    def _drain(self, stop):
        """Every revolution that arrived, in revolution order (a surface before the blade state of its own
        revolution); a blade state whose surface has not come waits, and the ones after it wait with it."""
        items = [(m.revolution, 0, (m, ns)) for m, ns in self.pending] + \
                [(item[0], 1, item) for item in self.pending_states]
        self.pending = []
        waiting = []
        for _, kind, item in sorted(items, key=lambda x: (x[0], x[1])):
            if kind == 0:
                if stop.is_set():
                    continue
                with interruptible():
                    self.process(*item)
            elif waiting or not self.process_state(*item):
                waiting.append(item)
        if len(waiting) > KEEP_WAITING_REVOLUTIONS:  # their surfaces are not coming (a rotor without surface)
            if not self._dropped:
                self.node.get_logger().warning(f"revolution {waiting[0][0]}: its surface (revolution {waiting[0][2]}) "
                                               "has not come; revolutions without a surface are not answered")
            self._dropped += len(waiting) - KEEP_WAITING_REVOLUTIONS
            waiting = waiting[-KEEP_WAITING_REVOLUTIONS:]
        self.pending_states = waiting

    def _readers_ready(self) -> bool:
        """True once wait_for_subscribers readers are matched to the harmonics writer and the wait_for_reader_nodes
        are among its subscribers, or wait_for_subscribers_s after the first revolution came (then for good)."""
        if not self._readers_ok:
            now = time.monotonic()
            if self._readers_since is None:
                self._readers_since = now
            names = reader_names(self.p["wait_for_reader_nodes"])
            missing = readers_missing(self.node, self.pub_harm, HARMONICS_TOPIC, self.p["wait_for_subscribers"], names)
            if names and not missing:  # the named readers of the signals and the map too (each pair matches alone)
                missing = "; ".join(m for m in (
                    readers_missing(self.node, self.pub_signals, "/acoustics/mic_signals", 0, names),
                    readers_missing(self.node, self.pub_map, "/acoustics/noise_map", 0, names)) if m)
            self._readers_ok = not missing or now - self._readers_since > self.p["wait_for_subscribers_s"]
        return self._readers_ok

    def run(self, stop):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        executor = SingleThreadedExecutor()
        executor.add_node(self.node)
        try:
            try:
                while not stop.is_set() and rclpy.ok():
                    executor.spin_once(timeout_sec=0.01 if self._map_job else 0.05)
                    # every message already there, before the drain: one spin takes one, and a drain per message
                    # would let the readers overflow behind a burst of new surfaces
                    for _ in range(TAKE_AT_ONCE):
                        before = self._received
                        executor.spin_once(timeout_sec=0.0)
                        if self._received == before:
                            break
                    if (self.pending or self.pending_states) and self.info is not None and self._readers_ready():
                        self._drain(stop)
                    self._map()
            except KeyboardInterrupt:  # SIGINT during a surface's computation: that surface is not answered
                self.node.get_logger().info("stopped during a surface's computation")
            self._flush_map()
        finally:
            if self.mapper is not None:
                self.mapper.close()
            executor.remove_node(self.node)


def main(argv=None) -> int:
    return node_main(AcousticsNode, "bvi_acoustics", argv)


if __name__ == "__main__":
    sys.exit(main())
