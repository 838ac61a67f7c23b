"""Panel influence coefficients and the Morino solver: sphere."""
import numpy as np
import pytest

from bvi_rotor_sim.bem.morino import MorinoSolver
from bvi_rotor_sim.bem.panels import PanelSet, grid_quads, quad_influence
from bvi_rotor_sim.bem.pressure import bernoulli_pressure, surface_gradient


def test_quad_influence_against_quadrature():
    xy = np.array([[0, 0], [1.0, 0.1], [1.1, 0.8], [-0.1, 0.7]])
    g, w = np.polynomial.legendre.leggauss(120)
    u, wu = (g + 1) / 2, w / 2
    uu, vv = np.meshgrid(u, u, indexing="ij")
    ww = np.outer(wu, wu)
    p = ((1 - uu)[..., None] * (1 - vv)[..., None] * xy[0] + uu[..., None] * (1 - vv)[..., None] * xy[1]
         + uu[..., None] * vv[..., None] * xy[2] + (1 - uu)[..., None] * vv[..., None] * xy[3])
    du = (1 - vv)[..., None] * (xy[1] - xy[0]) + vv[..., None] * (xy[2] - xy[3])
    dv = (1 - uu)[..., None] * (xy[3] - xy[0]) + uu[..., None] * (xy[2] - xy[1])
    jac = du[..., 0] * dv[..., 1] - du[..., 1] * dv[..., 0]
    for x, y, z in [(0.5, 0.4, 0.3), (0.5, 0.4, -0.05), (2.0, 1.0, 0.5), (-0.5, 0.3, 0.0)]:
        r = np.sqrt((p[..., 0] - x) ** 2 + (p[..., 1] - y) ** 2 + z * z)
        src, omega = quad_influence(x, y, z, xy)
        assert src == pytest.approx((ww * jac / r).sum(), rel=1e-9)
        assert omega == pytest.approx((ww * jac * z / r ** 3).sum(), rel=1e-9, abs=1e-12)


def sphere_nodes(radius, n_lon, n_lat):
    lon = np.linspace(0.0, 2 * np.pi, n_lon + 1)
    th = np.linspace(np.pi, 0.0, n_lat + 1)  # south -> north: dN/dlon x dN/dlat is outward
    lo, tt = np.meshgrid(lon, th, indexing="ij")
    return radius * np.stack([np.sin(tt) * np.cos(lo), np.sin(tt) * np.sin(lo), np.cos(tt)], axis=-1)


def test_sphere_cp_mid_latitudes():
    """Translating sphere, Morino (sources from v_n, doublets solved): Cp = 1 - 9/4 sin^2."""
    n_lon, n_lat, radius, speed = 40, 24, 1.0, 3.0
    pan = PanelSet(grid_quads(sphere_nodes(radius, n_lon, n_lat)))
    assert np.all((pan.normal * pan.centroid).sum(1) > 0)  # outward
    b, c = pan.influence(pan.centroid, self_index=np.arange(pan.n))
    v_body = np.array([-speed, 0.0, 0.0])  # body moves in still air: free stream +x
    sigma = pan.normal @ v_body
    phi = MorinoSolver(b, c).solve(sigma)
    shape = (n_lon, n_lat)
    cen, nrm = pan.centroid.reshape(*shape, 3), pan.normal.reshape(*shape, 3)
    grad = surface_gradient(cen, nrm, phi.reshape(shape), periodic0=True)
    v_air = grad + sigma.reshape(shape)[..., None] * nrm
    p = bernoulli_pressure(1.0, 0.0, v_air, v_body)
    cp = p / (0.5 * speed ** 2)
    sin2 = 1.0 - (cen[..., 0] / np.linalg.norm(cen, axis=-1)) ** 2
    exact = 1.0 - 2.25 * sin2
    lat = np.degrees(np.arcsin(cen[..., 2] / np.linalg.norm(cen, axis=-1)))
    mid = np.abs(lat) <= 60.0
    err = np.abs(cp - exact)[mid]
    assert err.max() <= 0.02, f"max |dCp| = {err.max():.4f} at mid-latitudes"
