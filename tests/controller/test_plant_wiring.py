"""plant.py composition with stand-ins for the rotor solve and the acoustics (the real ones: test_rotor_consistency)."""
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from bvi_atr_controller.harmonics import WindowSpec, fit_window_harmonics
from bvi_atr_controller.inverse import forward_response
from bvi_atr_controller.plant import RotorPlant
from bvi_atr_controller.synthetic import synthetic_torsion_operator


@dataclass(frozen=True)
class FakeCase:
    name: str = "fake"
    omega_rad_s: float = 109.12


def make_plant(case=FakeCase(), calls=None):
    op = synthetic_torsion_operator(n_psi=90)
    op.forcing[:, 0] = 1e-3 * (1 + np.cos(op.psi_rad))
    op.baseline_modal = forward_response(op, np.zeros((2, 90)))
    mix = np.random.default_rng(0).standard_normal((12, 8)) * 1e3

    def solve(case, model, torque_nm=None, initial=None):
        if calls is not None:
            calls.append(torque_nm)
        t = np.zeros((2, 90)) if torque_nm is None else torque_nm
        return SimpleNamespace(torsion_modal=forward_response(op, t), surface=None)

    def outputs(sol):  # z linear in the realised window harmonics of the torsion response
        u_real = fit_window_harmonics(op.psi_rad, sol.torsion_modal[:, :2] - op.baseline_modal[:, :2], WindowSpec())
        return 100.0 + mix @ u_real, 110.0, 115.0

    return RotorPlant(case, "torsion_only", mic_position_m=[0.8, -0.5, -1.2], solve=solve, inflow_fn=None,
                      operator_fn=lambda c, s: op, outputs_fn=outputs), mix


def test_plant_realises_u_through_inverse_and_solver():
    calls = []
    plant, mix = make_plant(calls=calls)
    u = np.deg2rad([0.1, -0.05, 0.02, 0.0, 0.08, 0.01, -0.03, 0.04])
    out = plant.evaluate(u)
    assert np.allclose(out.z_db, 100.0 + mix @ u, atol=1e-9)
    assert out.torque_nm.shape == (2, 90) and np.abs(out.torque_nm).max() > 0
    z0 = plant(np.zeros(8))
    assert np.allclose(z0, 100.0, atol=1e-9)
    n = len(calls)
    plant(np.zeros(8))  # baseline output cached
    assert len(calls) == n


def test_plant_key_covers_case_and_options():
    p1, _ = make_plant()
    p2, _ = make_plant(FakeCase(omega_rad_s=110.0))
    assert p1.key != p2.key and p1.key == make_plant()[0].key
    assert p1(np.zeros(8)).shape == (12,)


def test_acoustic_outputs_pick_bpf_6_to_17_at_the_mic():
    """acoustic_outputs on a synthetic BVI-like blade source equals bvi_acoustics' own controller_outputs."""
    from bvi_acoustics.f1a import compute_pressure
    from bvi_acoustics.spectra import bpf_harmonics, controller_outputs
    from bvi_acoustics.synthetic import synthetic_source

    from bvi_atr_controller.plant import acoustic_outputs
    src = synthetic_source(n_azimuth=144, n_chordwise=8, n_spanwise=6)  # source bandwidth 144 / 8 = 18 harmonics
    case = SimpleNamespace(rotor=SimpleNamespace(n_blades=src.n_blades, omega_rad_s=src.omega_rad_s),
                           freestream_velocity_m_s=src.freestream_velocity_m_s,
                           air=SimpleNamespace(speed_of_sound_m_s=src.speed_of_sound_m_s, density_kg_m3=src.density_kg_m3))
    mic = np.array([0.8, -0.5, -1.2])
    z, bvispl, oaspl = acoustic_outputs(case, SimpleNamespace(surface=src), mic)
    h, spl = bpf_harmonics(compute_pressure(src, mic[None, :]), src.n_blades)
    assert np.allclose(z, controller_outputs(spl[0], h), atol=1e-9)
    assert z.shape == (12,) and np.all(np.isfinite(z)) and oaspl > bvispl


def test_acoustic_outputs_warn_about_harmonics_above_the_source_bandwidth(monkeypatch):
    """72 azimuth steps carry BPF content up to 72 / (2 x 4) = 9: z = BPF 6-17 warns and names 10-17
    (once per process: the record of what was warned is emptied first)."""
    import pytest

    from bvi_acoustics import evaluate
    from bvi_acoustics.synthetic import synthetic_source
    monkeypatch.setattr(evaluate, "_WARNED", set())

    from bvi_atr_controller.plant import acoustic_outputs
    src = synthetic_source(n_azimuth=72, n_chordwise=8, n_spanwise=6)
    case = SimpleNamespace(rotor=SimpleNamespace(n_blades=src.n_blades, omega_rad_s=src.omega_rad_s),
                           freestream_velocity_m_s=src.freestream_velocity_m_s,
                           air=SimpleNamespace(speed_of_sound_m_s=src.speed_of_sound_m_s, density_kg_m3=src.density_kg_m3))
    mic = np.array([0.8, -0.5, -1.2])
    with pytest.warns(RuntimeWarning, match=r"harmonics \[10, 11, 12, 13, 14, 15, 16, 17\] lie above"):
        z, _, _ = acoustic_outputs(case, SimpleNamespace(surface=src), mic)
    assert z.shape == (12,) and np.all(np.isfinite(z))


class CountingInflow:
    """A stateful inflow stand-in: each solve advances its state, as a relaxing free wake does."""

    def __init__(self):
        self.passes = 0


def test_every_case_warm_starts_from_the_same_baseline_wake():
    seen = []

    def solve(case, model, torque_nm=None, initial=None, inflow=None):
        inflow.passes += 1  # the solve mutates the inflow it is given
        seen.append((torque_nm is None, inflow.passes, inflow))
        return SimpleNamespace(torsion_modal=np.zeros((90, 2)), surface=None, passes=inflow.passes)

    op = synthetic_torsion_operator(n_psi=90)
    op.baseline_modal = forward_response(op, np.zeros((2, 90)))
    plant = RotorPlant(FakeCase(), "torsion_only", mic_position_m=[0.8, -0.5, -1.2], solve=solve,
                       inflow_fn=lambda case: CountingInflow(), operator_fn=lambda c, s: op,
                       outputs_fn=lambda sol: (np.full(12, 100.0 + sol.passes), 110.0, 115.0))
    u = np.deg2rad([0.1, 0, 0, 0, 0, 0, 0, 0])
    z_first = plant(u)
    z_again = plant(u)  # after another case: must not see the state the first case left behind
    np.testing.assert_array_equal(z_first, z_again)
    assert seen[0][:2] == (True, 1)  # baseline: a fresh inflow, one pass
    assert [s[1] for s in seen[1:]] == [2, 2]  # each case: a copy of the converged baseline wake, one more pass
    assert seen[1][2] is not seen[2][2] and seen[0][2] not in (seen[1][2], seen[2][2])  # distinct objects


def test_database_digest_covers_the_plant_chain_not_the_control_law():
    from bvi_atr_controller.database import plant_chain_files
    names = {(f.parent.name, f.name) for f in plant_chain_files()}
    for must in [("bvi_atr_controller", "plant.py"), ("bvi_atr_controller", "inverse.py"),
                 ("bvi_atr_controller", "harmonics.py"), ("bvi_rotor_sim", "solver.py"), ("bvi_acoustics", "f1a.py")]:
        assert must in names, must
    for left_out in [("bvi_atr_controller", "multicyclic.py"), ("bvi_atr_controller", "safety.py"),
                     ("bvi_atr_controller", "config.py"), ("bvi_rotor_sim", "node.py"), ("bvi_acoustics", "plots.py")]:
        assert left_out not in names, left_out
