"""Ffowcs Williams-Hawkings Formulation 1A acoustics and BPF spectra."""
