"""Steady rectangular wing, AR 8, NACA 0012: lift slope (Helmbold) and midspan Cp (2D panels)."""
import numpy as np
import pytest

from bvi_rotor_sim.bem.mesh import blade_nodes, cap_quads, section_coordinates
from bvi_rotor_sim.bem.morino import MorinoSolver
from bvi_rotor_sim.bem.panels import PanelSet, grid_quads
from bvi_rotor_sim.bem.pressure import bernoulli_pressure, surface_gradient
from tests.bem.panel2d import hess_smith

CHORD, AR, NC, NS = 1.0, 8.0, 15, 21


def _wing(alpha_rad):
    xz = section_coordinates("0012", NC)
    half = 0.5 * AR * CHORD
    y = -half * np.cos(np.linspace(0.0, np.pi, NS + 1))  # cosine: refined at both tips
    qc = np.stack([0.25 * CHORD + 0 * y, y, 0 * y], axis=1)
    nodes = blade_nodes(qc, np.array([1.0, 0, 0]), np.array([0, 0, 1.0]), CHORD, xz)
    n_c = nodes.shape[0] - 1
    body = grid_quads(nodes)
    caps = np.concatenate([cap_quads(nodes, at_tip=False), cap_quads(nodes, at_tip=True)])
    pan = PanelSet(np.concatenate([body, caps]))
    te = nodes[0]  # (NS+1, 3)
    vdir = np.array([np.cos(alpha_rad), 0.0, np.sin(alpha_rad)])
    wake_nodes = np.stack([te, te + 200.0 * CHORD * vdir])  # steady wake along the free stream
    wake = PanelSet(grid_quads(wake_nodes))
    b, c = pan.influence(pan.centroid, self_index=np.arange(pan.n))
    _, cw = wake.influence(pan.centroid, want_source=False)
    te_lower = np.arange(NS)  # chordwise row 0
    te_upper = (n_c - 1) * NS + np.arange(NS)
    v_body = -vdir  # unit speed
    sigma = pan.normal @ v_body
    phi = MorinoSolver(b, c, cw, te_upper, te_lower).solve(sigma)
    nb = n_c * NS
    shape = (n_c, NS)
    cen = pan.centroid[:nb].reshape(*shape, 3)
    nrm = pan.normal[:nb].reshape(*shape, 3)
    grad = surface_gradient(cen, nrm, phi[:nb].reshape(shape))
    v_air = grad + sigma[:nb].reshape(shape)[..., None] * nrm
    cp = bernoulli_pressure(1.0, 0.0, v_air, v_body) / 0.5
    lift_dir = np.array([-np.sin(alpha_rad), 0.0, np.cos(alpha_rad)])
    area = pan.area[:nb].reshape(shape)
    f_lift = -(cp * (nrm @ lift_dir) * area)
    cl = f_lift.sum() / (AR * CHORD ** 2)
    strip = NS // 2
    width = np.linalg.norm(nodes[0, strip + 1] - nodes[0, strip])
    cl_mid = f_lift[:, strip].sum() / (width * CHORD)
    _wing.gamma_mid = phi[te_upper[strip]] - phi[te_lower[strip]]
    return cl, cl_mid, cen[:, strip, 0] / CHORD, cp[:, strip]


@pytest.fixture(scope="module")
def wing4():
    return _wing(np.radians(4.0))


def test_lift_slope_helmbold(wing4):
    """Helmbold lifting-surface slope 2 pi AR / (2 + sqrt(AR^2 + 4)) = 4.906 / rad at AR 8.

    Measured: 4.877 (15+15 x 21 panels), 4.961 (40+40): the 12 % thick wing converges ~1 % above
    the thin-wing value (2D thickness adds 10 %; 3D far less).
    """
    cl, _, _, _ = wing4
    helmbold = 2 * np.pi * AR / (2 + np.sqrt(AR ** 2 + 4))
    slope = cl / np.radians(4.0)  # symmetric section: CL(0) = 0
    assert slope == pytest.approx(helmbold, rel=0.03)


def test_midspan_cp_against_2d(wing4):
    """Midspan Cp vs the 2D panel solution at the same sectional lift (effective incidence).

    Choice: 3D downwash lowers the section's incidence; the 2D reference is taken at the angle
    that gives the 3D midspan Cl. Tolerance: |dCp| <= 5 % of the 2D suction peak, on panels with
    x/c > 0.03 (at 15 cosine panels per side the two panels each side of the leading edge do not
    resolve the suction peak: measured |dCp| there 0.08).
    """
    _, cl_mid, x3, cp3 = wing4
    _, _, _, cl2_4 = hess_smith(section_coordinates("0012", 100), np.radians(4.0))
    alpha_eff = np.arcsin(np.sin(np.radians(4.0)) * cl_mid / cl2_4)
    x2, z2, cp2, _ = hess_smith(section_coordinates("0012", 100), alpha_eff)
    upper2, lower2 = z2 > 0, z2 < 0
    n = cp3.size // 2
    cp_ref = np.concatenate([
        np.interp(x3[:n], x2[lower2][::-1], cp2[lower2][::-1]),
        np.interp(x3[n:], x2[upper2], cp2[upper2])])
    err = np.abs(cp3 - cp_ref)[x3 > 0.03]
    assert err.max() <= 0.05 * np.abs(cp2).max(), f"max |dCp| {err.max():.3f}"
