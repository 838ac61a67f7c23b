"""Hub loads: rotating blade root loads of all blades summed in the hub frame, and their N_b/rev amplitude."""
import numpy as np


def sum_blades(blade1_loads_hub: np.ndarray, n_blades: int) -> np.ndarray:
    """(N_psi, 6) loads of blade 1 in hub axes -> all blades: blade k at step i equals blade 1 at
    step i + k N_psi / N_b (identical blades, periodic response)."""
    n = blade1_loads_hub.shape[0]
    shift = n // n_blades
    return sum(np.roll(blade1_loads_hub, -k * shift, axis=0) for k in range(n_blades))


def harmonic_amplitude(signal: np.ndarray, harmonic: int) -> np.ndarray:
    """Amplitude of the given per-rev harmonic of a periodic signal sampled on the azimuth grid (axis 0)."""
    c = np.fft.rfft(signal, axis=0) / signal.shape[0]
    return 2.0 * np.abs(c[harmonic])
