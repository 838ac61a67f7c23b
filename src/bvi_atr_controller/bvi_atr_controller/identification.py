"""Gradient matrix T from least-squares polynomials fitted to the open-loop database (paper Sec. 3.3 ii-iii).

Pairwise (the paper's procedure): z_i ~ b_ij + sum_{d=1..deg} a_ijd u_j^d fitted on the baseline and the
cases where u_j alone is non-zero; T_ij(u) = sum_d d a_ijd u_j^(d-1), analytic at u_{n-1}. Combined cases
check the superposition z(u) ~ z0 + sum_j (p_ij(u_j) - p_ij(0)) (reported as combined_rms_db).
"""
from dataclasses import dataclass

import numpy as np


class IdentificationError(ValueError):
    """Database too small or degenerate for the requested fit."""


@dataclass
class PolynomialGradient:
    coef: np.ndarray  # (n_z, n_u, degree): a_ijd for d = 1..degree
    intercept: np.ndarray  # (n_z, n_u): b_ij
    z0_db: np.ndarray  # (n_z,) mean baseline output
    r2: np.ndarray  # (n_z, n_u) coefficient of determination per pair (NaN where z_i does not vary with u_j)
    n_points: np.ndarray  # (n_u,) cases used per input
    combined_rms_db: float  # rms error of the superposition prediction on the combined cases (NaN if none)
    # (n_z,) the measurement noise of each output estimated from the pairwise fits: residual RMS over all of them,
    # per degree of freedom left (NaN if no fit has any); None: unknown
    noise_db: np.ndarray = None

    @property
    def degree(self) -> int:
        return self.coef.shape[2]

    def gradient(self, u_rad):
        """T (n_z, n_u), T_ij = dp_ij/du_j at u_j."""
        u = np.asarray(u_rad, dtype=float).reshape(-1)
        d = np.arange(1, self.degree + 1)
        dp = d * u[:, None] ** (d - 1)  # (n_u, degree)
        return np.einsum("ijd,jd->ij", self.coef, dp)

    def predict(self, u_rad):
        """Superposition z0 + sum_j (p_ij(u_j) - p_ij(0))."""
        u = np.asarray(u_rad, dtype=float).reshape(-1)
        p = u[:, None] ** np.arange(1, self.degree + 1)
        return self.z0_db + np.einsum("ijd,jd->i", self.coef, p)


def _r2(y, yhat):
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    if ss_tot <= 1e-24 * max(1.0, float(np.sum(y ** 2))):
        return np.nan
    return 1.0 - float(np.sum((y - yhat) ** 2)) / ss_tot


def fit_gradient(u_rad, z_db, degree: int = 2, zero_tol_rad: float = 0.0) -> PolynomialGradient:
    """Pairwise least-squares polynomials of each z_i in each u_j from database arrays (N, n_u), (N, n_z)."""
    u = np.asarray(u_rad, dtype=float)
    z = np.asarray(z_db, dtype=float)
    if u.ndim != 2 or z.ndim != 2 or u.shape[0] != z.shape[0]:
        raise IdentificationError(f"database arrays u_rad {u.shape}, z_db {z.shape}: need (N, n_u), (N, n_z)")
    if not 1 <= int(degree) <= 6:
        raise IdentificationError(f"identification.degree={degree}: allowed 1..6")
    n, n_u = u.shape
    n_z = z.shape[1]
    nonzero = np.abs(u) > zero_tol_rad  # |u_j| at or below this counts as zero (exact designs: 0)
    base = ~nonzero.any(axis=1)
    if not base.any():
        raise IdentificationError("database has no baseline case (u = 0)")
    coef = np.zeros((n_z, n_u, degree))
    icpt = np.zeros((n_z, n_u))
    r2 = np.full((n_z, n_u), np.nan)
    npts = np.zeros(n_u, dtype=int)
    ss_res, dof = np.zeros(n_z), 0
    for j in range(n_u):
        rows = base | (nonzero[:, j] & (nonzero.sum(axis=1) == 1))
        x = u[rows, j]
        if np.unique(x).size < degree + 1:
            raise IdentificationError(f"input {j}: {np.unique(x).size} distinct values in the database "
                                      f"(baseline included), a degree-{degree} fit needs {degree + 1}")
        v = x[:, None] ** np.arange(degree + 1)
        sol = np.linalg.lstsq(v, z[rows], rcond=None)[0]  # (degree+1, n_z)
        icpt[:, j], coef[:, j, :] = sol[0], sol[1:].T
        fit = v @ sol
        ss_res += np.sum((z[rows] - fit) ** 2, axis=0)
        dof += int(rows.sum()) - (degree + 1)
        for i in range(n_z):
            r2[i, j] = _r2(z[rows, i], fit[:, i])
        npts[j] = int(rows.sum())
    noise = np.sqrt(ss_res / dof) if dof > 0 else np.full(n_z, np.nan)
    model = PolynomialGradient(coef, icpt, z[base].mean(axis=0), r2, npts, np.nan, noise)
    comb = nonzero.sum(axis=1) > 1
    if comb.any():
        pred = np.array([model.predict(uc) for uc in u[comb]])
        model.combined_rms_db = float(np.sqrt(np.mean((pred - z[comb]) ** 2)))
    return model


def identify(database, degree: int = 2) -> PolynomialGradient:
    """fit_gradient on a Database."""
    return fit_gradient(database.u_rad, database.z_db, degree)
