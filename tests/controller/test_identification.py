"""Database design/generation/storage and the least-squares polynomial gradient on synthetic plants."""
import numpy as np
import pytest
from scipy.optimize import minimize

from bvi_atr_controller.database import Database, DatabaseDesign, DatabaseError, case_key, run_database
from bvi_atr_controller.identification import IdentificationError, fit_gradient, identify
from bvi_atr_controller.multicyclic import Controller, cost
from bvi_atr_controller.safety import SafetyLimits


class QuadraticPlant:
    """Separable quadratic z_i = z0_i + sum_j (a_ij u_j + b_ij u_j^2) (dB, rad), analytic gradient."""

    def __init__(self, seed=0):
        rng = np.random.default_rng(seed)
        self.z0 = 5.0 + 3.0 * rng.random(12)
        self.a = 500.0 * rng.standard_normal((12, 8))
        self.b = 1.0e4 * rng.standard_normal((12, 8))
        self.calls = 0

    def __call__(self, u):
        self.calls += 1
        return self.z0 + self.a @ u + self.b @ u ** 2

    def gradient(self, u):
        return self.a + 2.0 * self.b * u[None, :]


def test_design_counts_and_labels():
    d = DatabaseDesign(amplitudes_rad=(1e-3, 2e-3, 3e-3), n_combined=4)
    cases = d.cases()
    assert len(cases) == 1 + 8 * 3 * 2 + 4
    assert cases[0].label == "baseline" and np.all(cases[0].u_rad == 0)
    singles = [c for c in cases[1:-4]]
    assert all(np.count_nonzero(c.u_rad) == 1 for c in singles)
    assert all(np.count_nonzero(c.u_rad) == 8 for c in cases[-4:])
    assert sorted({c.u_rad[c.u_rad != 0][0] for c in singles}) == [-3e-3, -2e-3, -1e-3, 1e-3, 2e-3, 3e-3]
    assert len({case_key("p", "torsion_only", c.u_rad) for c in cases}) == len(cases)


def test_quadratic_plant_gradient_within_one_percent_and_loop_converges():
    plant = QuadraticPlant()
    db = run_database(plant, DatabaseDesign(), plant_key="quad", model="synthetic")
    model = identify(db, degree=2)
    assert np.nanmin(model.r2) > 0.999999 and model.combined_rms_db < 1e-9
    rng = np.random.default_rng(7)
    for _ in range(5):
        u = np.deg2rad(0.3) * rng.uniform(-1, 1, 8)
        t_true = plant.gradient(u)
        assert np.abs(model.gradient(u) - t_true).max() <= 0.01 * np.abs(t_true).max()
        assert np.allclose(model.gradient(u), t_true, rtol=0.01, atol=1e-6 * np.abs(t_true).max())
    # closed loop with the identified local gradient: the fixed point of Eq. (6) is a stationary point of J
    wz, wu = np.eye(12), 2e4 * np.eye(8)
    c = Controller(model, wz, wu, limits=SafetyLimits(max_twist_rad=np.inf), du_tol_rad=1e-8, dj_tol_rel=1e-9)
    for n in range(100):
        r = c.step(plant(c.u))
        if r.converged:
            break
    assert r.converged and n < 60
    j = lambda u: cost(plant(u), u, wz, wu)
    best = minimize(j, r.u_rad, method="BFGS", options={"gtol": 1e-10})
    assert np.allclose(r.u_rad, best.x, atol=1e-7)
    assert j(r.u_rad) <= j(np.zeros(8))


def test_noise_estimate_from_the_fit_residuals():
    """noise_db: the pairwise fits' residual RMS per degree of freedom. A noise-free quadratic plant: ~0; the
    same plant with N(0, 0.5 dB) on every output of every case: 0.5 dB within the estimate's spread (8 inputs x
    2 dof per output, the baseline shared by the 8 fits: RMS over the outputs 0.42-0.59 dB over 20 seeds)."""
    plant = QuadraticPlant(2)
    design = DatabaseDesign()
    clean = identify(run_database(plant, design, plant_key="quad", model="synthetic"))
    assert np.all(clean.noise_db < 1e-9)
    rng = np.random.default_rng(3)
    noisy = identify(run_database(lambda u: plant(u) + 0.5 * rng.standard_normal(12), design, plant_key="quad",
                                  model="synthetic"))
    assert noisy.noise_db.shape == (12,)
    assert 0.38 < float(np.sqrt(np.mean(noisy.noise_db ** 2))) < 0.62
    assert np.all((noisy.noise_db > 0.15) & (noisy.noise_db < 1.0))


def test_degree_one_fit_is_the_least_squares_secant():
    """Degree 1 on a quadratic plant: slope = a_ij exactly (symmetric +- amplitudes cancel b_ij)."""
    plant = QuadraticPlant(1)
    db = run_database(plant, DatabaseDesign(n_combined=0), plant_key="quad", model="synthetic")
    m1 = identify(db, degree=1)
    assert np.allclose(m1.gradient(np.full(8, 0.01)), plant.a, rtol=1e-9)
    assert np.all(m1.r2[~np.isnan(m1.r2)] < 1.0)


def test_fit_rejects_too_few_points():
    d = DatabaseDesign(amplitudes_rad=(1e-3,), n_combined=0)
    db = run_database(QuadraticPlant(), d, plant_key="q", model="s")
    identify(db, degree=2)  # 0, +a, -a: enough for degree 2
    with pytest.raises(IdentificationError, match="degree-3 fit needs 4"):
        identify(db, degree=3)
    with pytest.raises(IdentificationError, match="no baseline"):
        fit_gradient(db.u_rad[1:], db.z_db[1:], 1)


def test_save_load_reuse_and_missing_case(tmp_path):
    plant = QuadraticPlant()
    design = DatabaseDesign()
    seen = []
    db = run_database(plant, design, progress=seen.append, plant_key="quad", model="synthetic")
    assert [p.n_done for p in seen] == list(range(1, len(design.cases()) + 1))
    assert seen[-1].remaining_s == 0.0 and "case 37 of 37" in seen[-1].line()
    path = db.save(tmp_path / "db" / "quad")
    back = Database.load(path)
    assert np.array_equal(back.z_db, db.z_db) and back.keys == db.keys and back.labels == db.labels
    back.require(design.cases())
    assert np.array_equal(back.lookup(design.cases()[5].u_rad), db.z_db[5])
    # reuse: nothing re-evaluated
    n_calls = plant.calls
    again = run_database(plant, design, plant_key="quad", model="synthetic", existing=back)
    assert plant.calls == n_calls and np.array_equal(again.z_db, db.z_db)
    # a larger design on the same database: missing cases named
    bigger = DatabaseDesign(amplitudes_rad=(np.deg2rad(0.1), np.deg2rad(0.2), np.deg2rad(0.4)))
    with pytest.raises(DatabaseError, match=r"16 of 53 design cases missing: \[.u0=\+0.4000deg."):
        back.require(bigger.cases())
    with pytest.raises(DatabaseError, match="has no case"):
        back.lookup(np.full(8, 1e-3))
    with pytest.raises(DatabaseError, match="not found"):
        Database.load(tmp_path / "nothing")
    # another plant key does not reuse: keys include every input
    other = run_database(plant, design, plant_key="quad-v2", model="synthetic", existing=back)
    assert plant.calls == n_calls + len(design.cases()) and other.keys != db.keys


def test_tampered_file_detected(tmp_path):
    db = run_database(QuadraticPlant(), DatabaseDesign(n_combined=0), plant_key="q", model="s")
    path = db.save(tmp_path / "q")
    data = dict(np.load(path))
    data["u_rad"][3, 0] += 1e-9
    np.savez(path, **data)
    with pytest.raises(DatabaseError, match="does not match its u_rad"):
        Database.load(path)


def test_farmed_results_assemble_to_the_serial_database():
    plant = QuadraticPlant()
    cases = DatabaseDesign().cases()
    serial = run_database(plant, cases, plant_key="quad", model="synthetic")
    order = np.random.default_rng(0).permutation(len(cases))  # results arrive in any order
    results = {case_key("quad", "synthetic", cases[i].u_rad): plant(cases[i].u_rad) for i in order}
    farmed = Database.assemble(cases, results, "quad", "synthetic")
    assert np.array_equal(farmed.z_db, serial.z_db) and farmed.keys == serial.keys
    del results[serial.keys[4]]
    with pytest.raises(DatabaseError, match="1 of 37 cases have no result"):
        Database.assemble(cases, results, "quad", "synthetic")


def test_failed_or_nonfinite_case_is_named():
    def bad(u):
        return np.full(12, np.nan) if u[2] < 0 else np.zeros(12)
    with pytest.raises(DatabaseError, match=r"case 10 \(u2=-0.1000deg.*non-finite"):
        run_database(bad, DatabaseDesign(), plant_key="b", model="s")
