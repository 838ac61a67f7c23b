"""Ffowcs Williams-Hawkings Formulation 1A acoustics and BPF spectra (paper Sec. 2.3, Eq. 4-5; Sec. 3-4).

Core (no ROS): source.AcousticSource (SurfacePressure + RotorInfo fields) -> f1a.compute_pressure
(thickness and loading at observers fixed to the hub, air moving at freestream_velocity_m_s) ->
spectra (BPF SPL, BVISPL 6-40, OASPL, controller z = BPF 6-17) -> maps; evaluate.evaluate does it
all in one call; driver.main is the standalone driver (python3 bvi.py acoustics).

Choices: retarded time in closed form (observer at rest in the hub, uniform stream); blade 1 only is
radiated and the N_b blades are summed as exact time shifts p(t) = sum_k p_1(t + k T / N_b);
source data Fourier-interpolated to default_upsample x N_psi samples per revolution with spectral
time derivatives; cubic Lagrange interpolation of each panel's contribution in reception time.
"""

# Modules that take part in no level the pipeline computes (bvi_rotor_sim.provenance.package_sources).
OUTSIDE_RESULTS = ("node.py", "driver.py", "plots.py")
