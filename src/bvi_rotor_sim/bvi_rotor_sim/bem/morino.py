"""Morino boundary integral equation on a body with a doublet wake (paper Eq. 3).

On the surface (E = 1/2, principal value):
    phi_i / 2 = sum_j B_ij sigma_j + sum_j' C_ij phi_j + sum_w C_iw dphi_w,   sigma = v_n - u_n,
with the Kutta condition dphi_w = phi(upper TE panel) - phi(lower TE panel) (Morino), the wake
normal oriented like the upper surface normal.
"""
import numpy as np
import scipy.linalg as sla


def system_matrix(c_body, c_wake=None, te_upper=None, te_lower=None):
    """A = I/2 - C_body - C_wake K, K the Kutta map from panel potentials to wake jumps."""
    n = c_body.shape[0]
    a = np.negative(c_body)
    a.flat[::n + 1] += 0.5  # the diagonal, without an n x n identity (150 MB at the default resolution)
    if c_wake is not None and c_wake.shape[1]:
        te_upper = np.asarray(te_upper)
        te_lower = np.asarray(te_lower)
        if not (te_upper.size == te_lower.size == c_wake.shape[1]):
            raise ValueError("system_matrix: one upper and one lower TE panel per wake panel needed")
        np.subtract.at(a, (slice(None), te_upper), c_wake)
        np.add.at(a, (slice(None), te_lower), c_wake)
    return a


class MorinoSolver:
    """LU-factored Morino system for a fixed body and near-wake geometry."""

    def __init__(self, b_body, c_body, c_wake=None, te_upper=None, te_lower=None, dtype=np.float64):
        """dtype: of the stored source matrix and LU factors (float32: half the memory and LU time; the solve's
        relative error is then ~ cond(A) * 6e-8)."""
        self.b = np.asarray(b_body, dtype=dtype)
        self.te_upper = None if te_upper is None else np.asarray(te_upper)
        self.te_lower = None if te_lower is None else np.asarray(te_lower)
        a = system_matrix(c_body, c_wake, te_upper, te_lower)
        self.lu = sla.lu_factor(a if a.dtype == dtype else a.astype(dtype, order="F"),
                                overwrite_a=True, check_finite=False)

    def factors(self) -> dict:
        """The arrays that define the factored system (from_factors builds a solver over them again)."""
        lu, piv = self.lu
        return dict(b=self.b, lu=lu, piv=piv, te_upper=self.te_upper, te_lower=self.te_lower)

    @classmethod
    def from_factors(cls, b, lu, piv, te_upper=None, te_lower=None):
        """A solver over stored factors, e.g. read-only memory-mapped arrays: nothing is factored again.
        lu must be Fortran-contiguous (as lu_factor gives it) or LAPACK copies it at every solve."""
        new = cls.__new__(cls)
        new.b, new.lu, new.te_upper, new.te_lower = b, (lu, piv), te_upper, te_lower
        return new

    def solve(self, sigma, rhs_extra=None):
        """Panel potentials phi for source strengths sigma (+ an optional known right-hand side)."""
        rhs = self.b @ np.asarray(sigma, dtype=self.b.dtype)
        if rhs_extra is not None:
            rhs = rhs + rhs_extra
        rhs = rhs.astype(self.lu[0].dtype, copy=False)  # else LAPACK's getrs runs on an upcast copy of the factors
        return sla.lu_solve(self.lu, rhs, check_finite=False).astype(np.float64, copy=False)

    def wake_jump(self, phi):
        return phi[..., self.te_upper] - phi[..., self.te_lower]
