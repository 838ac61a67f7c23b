"""The node adapters are faithful: what the nodes publish equals the cores called directly.

Rotor node (coarse case, uniform inflow) -> /rotor/blade_state vs solve_rotor; surface stand-in
(bvi_acoustics.synthetic blade) -> acoustics node -> /acoustics/bpf_harmonics, mic_signals and
noise_map vs f1a.compute_pressure + spectra on the same surface. The same code on the same inputs,
but numba compiles it afresh in each process and its fastmath reductions may sum in another order:
pressures (Pa) agree to 1e-9 of the signal's peak, levels (dB, a logarithm that passes through 0)
to 1e-6 dB absolute. A relative tolerance on dB would fail near 0 dB for round-off alone.
"""
import sys

import numpy as np
import pytest

from tests.conftest import requires_ros
from tests.ros.helpers import ROOT, start, stop, wait_for_bag_counts, wait_for_graph, wait_for_line

pytestmark = [requires_ros, pytest.mark.ros]
COARSE = ROOT / "src/bvi_rotor_sim/config/hart2_coarse.yaml"
DB_ATOL = 1e-6   # dB, absolute: levels are logarithms and pass through 0 dB
PA_RTOL = 1e-9   # of the signal's peak: reductions summed in another order differ by round-off of the peak


@pytest.fixture(scope="module")
def bag(tmp_path_factory, request):
    import os
    tmp = tmp_path_factory.mktemp("adapters")
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
    env.setdefault("ROS_DOMAIN_ID", "42")
    env.setdefault("FASTDDS_BUILTIN_TRANSPORTS", "UDPv4")
    bag = tmp / "bag"
    procs = [start([sys.executable, "-m", "bvi_cli.recorder", "--out", str(bag)], env, tmp / "rec.log")]
    assert wait_for_line(tmp / "rec.log", "recorder: writing", 30)
    procs.append(start([sys.executable, str(ROOT / "tests/ros/surface_stand_in.py"), "--subscribers", "2"], env,
                       tmp / "stand.log"))
    procs.append(start([sys.executable, "-m", "bvi_acoustics.node", "--ros-args", "-p", "map_n_x:=5",
                        "-p", "map_n_y:=4"], env, tmp / "acoustics.log"))
    assert wait_for_line(tmp / "acoustics.log", "waiting for /rotor/info", 60), (tmp / "acoustics.log").read_text()
    try:
        # the stand-in's surface pressure reaches the recorder and the acoustics node, and the acoustics
        # outputs reach the recorder, from revolution 0 on: their endpoints are discovered before the rotor
        # starts
        ok, probe = wait_for_graph(env, {"/rotor/surface_pressure": (1, 2), "/rotor/blade_state": (0, 3),
                                         "/acoustics/bpf_harmonics": (1, 1), "/acoustics/mic_signals": (1, 1),
                                         "/acoustics/noise_map": (1, 1)}, 60)
        assert ok, probe
        # the stand-in's writer has matched the recorder and the acoustics node (a probe seeing them is not that)
        assert wait_for_line(tmp / "stand.log", "matched 2 subscribers", 60), (tmp / "stand.log").read_text()
        rotor = start([sys.executable, "-m", "bvi_rotor_sim.node", "--ros-args", "-p", f"case_file:={COARSE}",
                       "-p", "inflow:=uniform", "-p", "max_revolutions:=3", "-p", "revolution_period_s:=1.0",
                       "-p", "wait_for_subscribers:=3"],
                      env, tmp / "rotor.log")
        procs.append(rotor)
        rotor.wait(timeout=300)
        assert rotor.returncode == 0, (tmp / "rotor.log").read_text()
        # revolutions 0..2 and the acoustics of each (noise map: the first revolution) in closed chunks of the bag
        ok, counts = wait_for_bag_counts(bag, {"/rotor/info": 1, "/rotor/blade_state": 3,
                                               "/rotor/surface_pressure": 3, "/acoustics/bpf_harmonics": 3,
                                               "/acoustics/mic_signals": 3, "/acoustics/noise_map": 1}, 120)
    finally:
        for p in reversed(procs):
            stop(p)
    assert ok, f"recorded {counts}\n" + (tmp / "acoustics.log").read_text()[-3000:]
    return bag


def _messages(bag, topic):
    from bvi_ros.wire import arrays
    from bvi_cli.recorder import read_bag
    return [arrays(m) for t, _, m in read_bag(bag, {topic})]


def test_blade_state_equals_solve_rotor(bag):
    from bvi_rotor_sim.case import load_case
    from bvi_rotor_sim.inflow import UniformInflow
    from bvi_rotor_sim.solver import solve_rotor
    msgs = _messages(bag, "/rotor/blade_state")
    assert [m["revolution"] for m in msgs] == [0, 1, 2]
    case = load_case(COARSE)
    sol = solve_rotor(case, model="torsion_only", inflow=UniformInflow(case))
    m = msgs[0]
    assert m["model"] == "torsion_only" and m["control_step"] == 0
    for name in ("azimuth_rad", "radius_m", "cn_m2", "torsion_rad", "flap_m", "lag_m", "torsion_modal", "hub_loads",
                 "trim_controls_rad"):
        np.testing.assert_allclose(m[name], np.asarray(getattr(sol, name)), rtol=1e-9, atol=1e-12, err_msg=name)
    assert m["thrust_n"] == pytest.approx(sol.thrust_n, rel=1e-9)
    info = _messages(bag, "/rotor/info")[0]
    assert info["n_blades"] == case.rotor.n_blades and info["omega_rad_s"] == case.rotor.omega_rad_s
    np.testing.assert_allclose(info["freestream_velocity_m_s"], case.freestream_velocity_m_s)
    period = 2 * np.pi / case.rotor.omega_rad_s
    assert [m["stamp_s"] for m in msgs] == pytest.approx([0.0, period, 2 * period], abs=1e-8)


def test_acoustics_outputs_equal_the_core(bag):
    from bvi_acoustics import f1a, observers, spectra
    from bvi_acoustics.source import AcousticSource
    surf = _messages(bag, "/rotor/surface_pressure")[0]
    info = _messages(bag, "/rotor/info")[0]
    src = AcousticSource.from_arrays(**surf, n_blades=info["n_blades"], omega_rad_s=info["omega_rad_s"],
                                     freestream_velocity_m_s=info["freestream_velocity_m_s"],
                                     speed_of_sound_m_s=info["speed_of_sound_m_s"],
                                     density_kg_m3=info["density_kg_m3"])
    mics = observers.load_microphones()
    sig = f1a.compute_pressure(src, mics.position_m)
    harmonics, spl = spectra.bpf_harmonics(sig, src.n_blades)
    h = [m for m in _messages(bag, "/acoustics/bpf_harmonics") if m["revolution"] == surf["revolution"]][0]
    assert h["names"] == mics.names and h["names"][0] == "controller_mic"
    np.testing.assert_array_equal(h["harmonics"], harmonics)
    np.testing.assert_allclose(h["spl_db"], spl, rtol=0, atol=DB_ATOL)
    np.testing.assert_allclose(h["bvispl_db"], spectra.bvispl_db(spl, harmonics), rtol=0, atol=DB_ATOL)
    np.testing.assert_allclose(h["oaspl_db"], spectra.oaspl_db(spl, harmonics), rtol=0, atol=DB_ATOL)
    s = [m for m in _messages(bag, "/acoustics/mic_signals") if m["revolution"] == surf["revolution"]][0]
    for name in ("loading_pa", "thickness_pa"):
        ref = getattr(sig, name)
        np.testing.assert_allclose(s[name], ref, rtol=0, atol=PA_RTOL * np.abs(ref).max(), err_msg=name)
    np.testing.assert_allclose(s["position_m"], mics.position_m)
    nm = _messages(bag, "/acoustics/noise_map")[0]
    plane = observers.load_plane(freestream_velocity_m_s=info["freestream_velocity_m_s"])
    plane.x_m, plane.y_m = np.linspace(plane.x_m[0], plane.x_m[-1], 5), np.linspace(plane.y_m[0], plane.y_m[-1], 4)
    np.testing.assert_allclose(nm["x_m"], plane.x_m)
    psig = f1a.compute_pressure(src, plane.points_m())
    ph, pspl = spectra.bpf_harmonics(psig, src.n_blades)
    np.testing.assert_allclose(nm["oaspl_db"], spectra.oaspl_db(pspl, ph).reshape(4, 5), rtol=0, atol=DB_ATOL)


def test_rotor_node_idles_after_publishing_a_solution_enough_times(tmp_path):
    """idle_after_revolutions = 1, idle_period_s = 3: revolution 0 goes out at once, revolutions 1..3
    each idle_period_s after the one before (the pause that bounds the bag while the controller
    identifies); with no idling they would follow at once (revolution_period_s = 0). The spacing is
    measured on the node's own clock: the DDS source timestamp it puts on each message it writes."""
    import os
    from bvi_rotor_sim.case import load_case
    idle_s = 3.0
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
    env.setdefault("ROS_DOMAIN_ID", "42")
    env.setdefault("FASTDDS_BUILTIN_TRANSPORTS", "UDPv4")
    log = tmp_path / "listener.log"
    listener = start([sys.executable, "-m", "tests.ros.helpers", "listen", "/rotor/blade_state"], env, log)
    rotor = None
    try:
        assert wait_for_line(log, "listening on /rotor/blade_state", 60), log.read_text()
        rotor = start([sys.executable, "-m", "bvi_rotor_sim.node", "--ros-args", "-p", f"case_file:={COARSE}",
                       "-p", "inflow:=uniform", "-p", "max_revolutions:=4", "-p", "revolution_period_s:=0.0",
                       "-p", "idle_after_revolutions:=1", "-p", f"idle_period_s:={idle_s}",
                       "-p", "wait_for_subscribers:=1"], env, tmp_path / "rotor.log")
        rotor.wait(timeout=300)
        assert rotor.returncode == 0, (tmp_path / "rotor.log").read_text()
        assert wait_for_line(log, "/rotor/blade_state 3 ", 60), log.read_text()  # the last revolution arrived
    finally:
        stop(listener)
        if rotor is not None:
            stop(rotor)
    msgs = [line.split() for line in log.read_text().splitlines() if line.startswith("/rotor/blade_state ")]
    assert [int(m[1]) for m in msgs] == [0, 1, 2, 3], msgs
    assert {int(m[2]) for m in msgs} == {0}  # one solution throughout: no command
    period = 2 * np.pi / load_case(COARSE).rotor.omega_rad_s
    assert [float(m[3]) for m in msgs] == pytest.approx([0.0, period, 2 * period, 3 * period], abs=1e-8)
    written_s = np.array([int(m[4]) for m in msgs]) * 1e-9
    # the node sleeps idle_s (monotonic clock) between writes; 10 ms covers the system clock's slew
    assert np.diff(written_s).min() >= idle_s - 0.01, np.diff(written_s)


@pytest.mark.parametrize("every", [0, 3])
def test_acoustics_answers_every_revolution_from_the_surface_in_force(tmp_path, every):
    """A surface only on the first revolution of the solution (as the BEM rotor sends it at most every
    surface_every): the acoustics still publishes harmonics and signals for every revolution, once each, from
    that surface (BladeState.surface_revolution names it), all equal to the first; the noise map is computed
once and published again for the unchanged surface."""
    import os
    from bvi_cli.recorder import read_bag
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
    env.setdefault("ROS_DOMAIN_ID", "42")
    env.setdefault("FASTDDS_BUILTIN_TRANSPORTS", "UDPv4")
    bag = tmp_path / "bag"
    procs = [start([sys.executable, "-m", "bvi_cli.recorder", "--out", str(bag)], env, tmp_path / "rec.log")]
    try:
        assert wait_for_line(tmp_path / "rec.log", "recorder: writing", 30)
        procs.append(start([sys.executable, str(ROOT / "tests/ros/surface_stand_in.py"), "first-only", str(every),
                            "--subscribers", "2"],
                           env, tmp_path / "stand.log"))
        # the recorder's harmonics reader on the graph is not yet matched to the acoustics' writer: the node waits
        # for it as the launcher has it do (harmonics of revolutions 0-3 were lost in 1 of ~10 runs without)
        procs.append(start([sys.executable, "-m", "bvi_acoustics.node", "--ros-args", "-p", "map_n_x:=5",
                            "-p", "map_n_y:=4", "-p", "noise_map_every:=2", "-p", "wait_for_subscribers:=1",
                            "-p", "wait_for_reader_nodes:=bvi_recorder"], env, tmp_path / "acoustics.log"))
        assert wait_for_line(tmp_path / "acoustics.log", "waiting for /rotor/info", 60)
        ok, probe = wait_for_graph(env, {"/rotor/surface_pressure": (1, 2), "/rotor/blade_state": (0, 3),
                                         "/acoustics/bpf_harmonics": (1, 1)}, 60)
        assert ok, probe
        assert wait_for_line(tmp_path / "stand.log", "matched 2 subscribers", 60), (tmp_path / "stand.log").read_text()
        rotor = start([sys.executable, "-m", "bvi_rotor_sim.node", "--ros-args", "-p", f"case_file:={COARSE}",
                       "-p", "inflow:=uniform", "-p", "max_revolutions:=16", "-p", "revolution_period_s:=0.2",
                       "-p", "wait_for_subscribers:=3"], env, tmp_path / "rotor.log")
        procs.append(rotor)
        rotor.wait(timeout=300)
        assert rotor.returncode == 0, (tmp_path / "rotor.log").read_text()
        ok, counts = wait_for_bag_counts(bag, {"/rotor/blade_state": 16, "/acoustics/bpf_harmonics": 16,
                                               "/acoustics/mic_signals": 16, "/acoustics/noise_map": 5}, 120)
    finally:
        for p in reversed(procs):
            stop(p)
    assert ok, f"recorded {counts}\n" + (tmp_path / "acoustics.log").read_text()[-3000:]
    assert counts["/rotor/surface_pressure"] == (6 if every else 1), counts  # revolutions 0 (3, 6, 9, 12, 15)
    states = [m for _, _, m in read_bag(bag, {"/rotor/blade_state"})]
    assert {m.surface_revolution for m in states} == {0}
    harm = [m for _, _, m in read_bag(bag, {"/acoustics/bpf_harmonics"})]
    assert sorted(m.revolution for m in harm) == list(range(16))  # every revolution, each once
    for m in harm[1:]:
        np.testing.assert_array_equal(m.spl_db, harm[0].spl_db)
    # a map every 2 revolutions, computed once: the surface did not change
    maps = [m for _, _, m in read_bag(bag, {"/acoustics/noise_map"})]
    if every == 0:  # revolutions answered in order: a map every 2nd
        assert sorted(m.revolution for m in maps) == list(range(0, 16, 2))
    else:  # the revolutions queued behind the first surface arrive after later surfaces: due from the last mapped
        assert len(maps) >= 5 and len({m.revolution for m in maps}) == len(maps)
    for m in maps[1:]:
        np.testing.assert_array_equal(m.bvispl_db, maps[0].bvispl_db)
    assert (tmp_path / "acoustics.log").read_text().count("noise map of revolution") == 1
    period = 2 * np.pi / 109.12
    assert sorted(m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in harm) == \
        pytest.approx([k * period for k in range(16)], abs=1e-8)  # each revolution's own simulated time
