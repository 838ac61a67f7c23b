"""The reduced-order response (bvi_atr_controller.reduced): the per-input quadratic fit recovers fields
that are exactly of its form and measures what they are not (a cross term), the torsion Floquet
multiplier matches a damped oscillator's analytic decay, the settling law's bounds, and the case files."""
import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from bvi_atr_controller.database import DatabaseDesign
from bvi_atr_controller.reduced import ReducedModelError, ReducedResponse, Settling, blend, load_case_fields, \
    save_case_fields, torsion_floquet_multiplier, with_fields


def _fields(u, a, b, cross=0.0):
    f0 = {"cn_m2": np.linspace(0.05, 0.1, 12).reshape(3, 4), "thrust_n": np.array(3300.0)}
    out = {}
    for k, v in f0.items():
        out[k] = v + np.tensordot(u, a[k], axes=1) + np.tensordot(u * u, b[k], axes=1) + cross * u[0] * u[1]
    return out


def _coefficients(rng, n_u=8):
    return ({"cn_m2": rng.normal(size=(n_u, 3, 4)), "thrust_n": rng.normal(size=n_u) * 1e3},
            {"cn_m2": rng.normal(size=(n_u, 3, 4)) * 10, "thrust_n": rng.normal(size=n_u) * 1e4})


def test_the_fit_recovers_quadratic_superposed_fields_and_predicts_held_out_cases():
    a, b = _coefficients(np.random.default_rng(1))
    cases = [(c.u_rad, _fields(c.u_rad, a, b)) for c in DatabaseDesign().cases()]
    single = [c for c in cases if np.count_nonzero(c[0]) <= 1]
    combined = [c for c in cases if np.count_nonzero(c[0]) > 1]
    model = ReducedResponse.fit(single)
    for u, f in combined:
        pred = model.predict(u)
        for k in f:
            np.testing.assert_allclose(pred[k], f[k], rtol=1e-9, atol=1e-12)
    assert max(max(row.values()) for row in model.errors(combined)) < 1e-9


def test_a_cross_term_is_what_the_held_out_error_measures():
    """Fields with a u0 u1 term: the single-input fit cannot see it, and the combined cases' error is that
    term's share of their change (computed here independently)."""
    a, b = _coefficients(np.random.default_rng(2))
    cross = 5e4
    cases = [(c.u_rad, _fields(c.u_rad, a, b, cross)) for c in DatabaseDesign().cases()]
    model = ReducedResponse.fit([c for c in cases if np.count_nonzero(c[0]) <= 1])
    for u, f in [c for c in cases if np.count_nonzero(c[0]) > 1]:
        err = model.errors([(u, f)])[0]["cn_m2"]
        change = f["cn_m2"] - model.base["cn_m2"]
        want = abs(cross * u[0] * u[1]) / np.sqrt(np.mean(change ** 2))
        assert err == pytest.approx(want, rel=1e-6)
        assert err > 1e-3


def test_an_input_without_two_amplitudes_is_refused():
    a, b = _coefficients(np.random.default_rng(3))
    cases = [(c.u_rad, _fields(c.u_rad, a, b)) for c in DatabaseDesign().cases()
             if not (c.u_rad[5] < 0 or (c.u_rad[5] > 0 and abs(c.u_rad[5]) < np.deg2rad(0.15)))]
    with pytest.raises(ReducedModelError, match="input 5: 1 single-input case"):
        ReducedResponse.fit(cases)


def test_the_torsion_floquet_multiplier_of_a_damped_oscillator():
    """Constant M, C, K (one mode): the transient decays as exp(-zeta omega_n T) per revolution."""
    omega_rev, n_psi = 2 * np.pi * 17.36, 180
    wn, zeta = 3.8 * omega_rev, 0.05
    op = SimpleNamespace(mass=np.ones((n_psi, 1, 1)), damping=np.full((n_psi, 1, 1), 2 * zeta * wn),
                         stiffness=np.full((n_psi, 1, 1), wn ** 2), omega_rad_s=omega_rev)
    want = np.exp(-zeta * wn * 2 * np.pi / omega_rev)
    assert torsion_floquet_multiplier(op) == pytest.approx(want, rel=1e-9)


def test_settling_bounds():
    s = Settling(0.3, 1.0)
    values = [s.settled(n) for n in range(12)]
    assert values[0] == 0.0
    assert all(b > a for a, b in zip(values, values[1:]))  # strictly approaching 1
    assert values[1] == pytest.approx(0.7 * (1 - np.exp(-1)))
    assert 0.99 < values[-1] < 1.0
    n99 = s.revolutions_to(0.99)
    assert s.settled(n99) >= 0.99 > s.settled(n99 - 1)
    with pytest.raises(ReducedModelError, match="stable blade"):
        Settling(1.02).revolutions_to()
    prev, target = {"x": np.zeros(3)}, {"x": np.ones(3)}
    np.testing.assert_allclose(blend(prev, target, s.settled(1))["x"], values[1])


@dataclasses.dataclass
class _Surface:
    pressure_pa: np.ndarray
    panel_centroid_m: np.ndarray
    panel_normal: np.ndarray


@dataclasses.dataclass
class _Solution:
    cn_m2: np.ndarray
    thrust_n: float
    surface: object = None
    revolution: int = 0


def test_case_fields_roundtrip_and_with_fields(tmp_path):
    normal = np.tile([0.0, 0.0, 1.0], (2, 3, 1))
    sol = _Solution(np.arange(6.0).reshape(2, 3), 3300.0,
                    _Surface(np.ones((2, 3)), np.zeros((2, 3, 3)), normal))
    path = save_case_fields(tmp_path / "f" / "case.npz", [0.1, 0.0], sol)
    [(u, fields)] = load_case_fields([path])
    np.testing.assert_array_equal(u, [0.1, 0.0])
    assert set(fields) == {"cn_m2", "thrust_n", "surface.pressure_pa", "surface.panel_centroid_m", "surface.panel_normal"}
    fields["surface.panel_normal"] = 2.0 * fields["surface.panel_normal"]
    fields["thrust_n"] = np.array(3400.0)
    new = with_fields(sol, fields, revolution=7)
    assert new.thrust_n == 3400.0 and isinstance(new.thrust_n, float) and new.revolution == 7
    np.testing.assert_allclose(new.surface.panel_normal, normal)  # renormalised
    assert sol.thrust_n == 3300.0  # the original is untouched
    with pytest.raises(ReducedModelError, match="no fields saved"):
        load_case_fields([tmp_path / "missing.npz"])


def test_missed_share_is_the_rms_miss_over_the_rms_change():
    """The one formula of the model's error (the node's check and ReducedResponse.errors): half of a change
    predicted is 0.5 missed, a change overshot by 2x is 1.0, no change is NaN. Mutations: the prediction's
    distance to the base in the numerator, the change's mean instead of its RMS."""
    from bvi_atr_controller.reduced import missed_share
    base = np.array([[1.0, 2.0], [3.0, 4.0]])
    actual = base + np.array([[1.0, -1.0], [1.0, -1.0]])
    assert missed_share(base + 0.5 * (actual - base), actual, base) == pytest.approx(0.5)
    assert missed_share(base + 2.0 * (actual - base), actual, base) == pytest.approx(1.0)
    assert missed_share(actual, actual, base) == 0.0
    assert np.isnan(missed_share(base + 1.0, base, base))
