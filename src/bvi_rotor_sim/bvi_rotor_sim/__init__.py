"""Aeroelastic rotor simulator with free-wake BEM aerodynamics."""
