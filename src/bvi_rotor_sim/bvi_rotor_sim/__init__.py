"""Aeroelastic rotor simulator with free-wake BEM aerodynamics."""

# Modules that take part in no solution (provenance.package_sources: what the baseline cache key hashes).
OUTSIDE_RESULTS = ("node.py", "driver.py", "fanplot.py")
