"""BPF harmonic spectrum, SPL (dB re 20 uPa), BVISPL (BPF 6-40), OASPL, controller outputs z (paper Sec. 3-4)."""
import warnings

import numpy as np

P_REF_PA = 20e-6
BVISPL_HARMONICS = (6, 40)  # paper Sec. 4.2: "between the 6th and the 40th blade passage frequency"
CONTROLLER_HARMONICS = (6, 17)  # first, last: paper Sec. 3.1, BPF harmonics 6-17 at the controller mic
_TINY_PA2 = 1e-30  # floor on mean-square pressure so silent observers give finite (very low) dB


def harmonic_mean_square(pressure_pa):
    """Mean-square pressure of each harmonic k = 0..N/2 of one period of samples (Parseval:
    the sum over k >= 1 equals the variance of the signal)."""
    p = np.atleast_2d(np.asarray(pressure_pa, dtype=float))
    n = p.shape[-1]
    coef = np.fft.rfft(p, axis=-1) / n
    ms = 2.0 * np.abs(coef) ** 2
    ms[..., 0] *= 0.5
    if n % 2 == 0:
        ms[..., -1] *= 0.5  # the Nyquist bin is not doubled
    return ms


def to_db(mean_square_pa2):
    return 10.0 * np.log10(np.maximum(mean_square_pa2, _TINY_PA2) / P_REF_PA ** 2)


def bpf_spectrum(pressure_pa, n_blades):
    """SPL of each BPF harmonic of one revolution of samples (N_m, N_s).

    Returns (harmonics (N_h,) = 1..floor(N_s / (2 N_b)), spl_db (N_m, N_h)) dB re 20 uPa.
    Rotor harmonics that are not BPF multiples (zero for identical blades) are not reported.
    """
    p = np.atleast_2d(np.asarray(pressure_pa, dtype=float))
    n_b = int(n_blades)
    n_s = p.shape[-1]
    if n_b < 1 or n_s < 2 * n_b:
        raise ValueError(f"bpf_spectrum: n_blades={n_b} and N_s={n_s}: need N_s >= 2 n_blades")
    ms = harmonic_mean_square(p)
    harmonics = np.arange(1, (n_s // 2) // n_b + 1)
    return harmonics, to_db(ms[:, harmonics * n_b])


def bpf_harmonics(signals, n_blades, omega=None):
    """bpf_spectrum of a PressureSignals' total pressure (docs/INTERFACES.md name; omega unused)."""
    return bpf_spectrum(signals.total_pa, n_blades)


def band_db(spl_db, harmonics, first, last, warn=True):
    """Energy sum of the BPF harmonics first..last (dB); warns if the spectrum stops before last."""
    spl = np.atleast_2d(np.asarray(spl_db, dtype=float))
    h = np.asarray(harmonics)
    if warn and h.max() < last:
        warnings.warn(f"band {first}-{last}: spectrum only reaches BPF harmonic {h.max()}",
                      RuntimeWarning, stacklevel=3)
    sel = (h >= first) & (h <= last)
    if not np.any(sel):
        raise ValueError(f"band {first}-{last}: no BPF harmonic in {h.min()}..{h.max()}")
    return 10.0 * np.log10(np.sum(10.0 ** (spl[:, sel] / 10.0), axis=1))


def bvispl_db(spl_db, harmonics, first=BVISPL_HARMONICS[0], last=BVISPL_HARMONICS[1]):
    """BVISPL: energy sum of BPF harmonics 6-40 (N_m,)."""
    return band_db(spl_db, harmonics, first, last)


def oaspl_db(spl_db, harmonics):
    """OASPL: energy sum of all BPF harmonics given (N_m,); equals the signal variance (Parseval)."""
    return band_db(spl_db, harmonics, 1, int(np.max(harmonics)), warn=False)


def controller_outputs(spl_db_row, harmonics, z_harmonics=CONTROLLER_HARMONICS):
    """The controller's output vector z: SPL (dB) of the BPF harmonics z_harmonics = (first, last) at one
    microphone (default 6-17: 12 values). The one definition of z, for the live loop and the database."""
    spl = np.asarray(spl_db_row, dtype=float).ravel()
    h = list(np.asarray(harmonics).ravel())
    if spl.size != len(h):
        raise ValueError(f"controller_outputs: {spl.size} SPL values for {len(h)} harmonics")
    want = range(int(z_harmonics[0]), int(z_harmonics[1]) + 1)
    missing = [k for k in want if k not in h]
    if missing:
        raise ValueError(f"controller_outputs: BPF harmonics {missing} missing (have {h[0]}..{h[-1]})")
    return np.array([spl[h.index(k)] for k in want])


def stacked_outputs(spl_db, harmonics, z_harmonics=CONTROLLER_HARMONICS):
    """z of several microphones: controller_outputs of each row of spl_db ((N_h,) or (N_m, N_h)), concatenated
    in row order (a controller that weighs several microphones)."""
    rows = np.atleast_2d(np.asarray(spl_db, dtype=float))
    return np.concatenate([controller_outputs(row, harmonics, z_harmonics) for row in rows])
