"""The rotor simulator's BEM surface pressure (coarse, prescribed wake, hover) as input: the
SurfacePressureData path, panel layout assumptions (compact strips) and the physics signs."""
import numpy as np
import pytest

from bvi_acoustics.evaluate import evaluate
from bvi_acoustics.f1a import compute_pressure
from bvi_acoustics.source import AcousticSource
from bvi_acoustics.spectra import bpf_spectrum


@pytest.mark.slow
def test_bem_surface_pressure_radiates_consistently():
    from bvi_rotor_sim.bem.free_wake import FreeWakeInflow
    from bvi_rotor_sim.bem.rigid import rigid_kinematics
    from bvi_rotor_sim.bem.settings import BemRotor, BemSettings

    rotor = BemRotor(4, 2.0, 0.121, 0.44, 109.12, (0.0, 0.0, 0.0), 1.2055, 341.7)
    fw = FreeWakeInflow(rotor, BemSettings.coarse(free_wake=False, max_iterations=8),
                        psi_rad=2 * np.pi * np.arange(72) / 72, r_m=np.linspace(0.5, 1.95, 12), thrust_n=3300.0)
    # kinematics on the BEM grid (72 steps): a coarser grid is resampled linearly by the BEM, which
    # cuts the circle between steps and makes spurious thickness noise (see the smoothness warning)
    kin = rigid_kinematics(rotor, 72, collective_rad=np.radians(6.0), twist_rad=np.radians(-8.0),
                           precone_rad=np.radians(2.5), thrust_n=3300.0)
    fw.update(kin)
    sp = fw.surface_pressure(kin)
    src = AcousticSource.from_surface(sp, 4, rotor.omega_rad_s, [0.0, 0.0, 0.0], 341.7, 1.2055)
    force = -(src.pressure_pa[..., None] * src.panel_normal * src.panel_area_m2[None, :, None]).sum(1)
    assert force[:, 2].mean() > 0  # the BEM blade lifts
    res = evaluate(src)
    assert res.max_resolved_harmonic >= 40
    # below a lifting rotor the loading dominates; the steady near field is a positive pressure
    sig = res.signals
    assert np.ptp(sig.loading_pa[0]) > 3 * np.ptp(sig.thickness_pa[0])
    assert sig.loading_pa[0].mean() > 0
    # in-plane: the thickness pulse is negative
    far = compute_pressure(src, np.array([[-6.0, 0.0, 0.0]]))
    assert far.thickness_pa[0].min() < -2 * far.thickness_pa[0].max()
    # compact strips (BEM layout: chord-major, lower TE -> LE -> upper TE) agree at low harmonics
    obs = np.array([[0.0, 0.0, -2.3], [2.0, 1.0, -2.3]])
    a = compute_pressure(src, obs)
    b = compute_pressure(src, obs, loading="compact")
    _, spl_a = bpf_spectrum(a.loading_pa, 4)
    _, spl_b = bpf_spectrum(b.loading_pa, 4)
    assert np.all(np.abs(spl_a[:, :3] - spl_b[:, :3]) < 0.5), spl_a[:, :3] - spl_b[:, :3]
