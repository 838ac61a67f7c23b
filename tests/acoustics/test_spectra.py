"""Spectra: Parseval, SPL of a pure tone, BVISPL/OASPL band sums, controller outputs."""
import numpy as np
import pytest

from bvi_acoustics.spectra import (P_REF_PA, bpf_spectrum, bvispl_db, controller_outputs, harmonic_mean_square,
                                   oaspl_db)


def _bpf_periodic_signal(n_s=720, n_b=4, seed=0):
    rng = np.random.default_rng(seed)
    one = rng.normal(size=(3, n_s // n_b))
    return np.tile(one, (1, n_b)) + 5.0  # period T / N_b, with a mean that must not count


def test_parseval_signal_energy_equals_sum_of_harmonics():
    p = _bpf_periodic_signal()
    ms = harmonic_mean_square(p)
    assert np.allclose(ms[:, 1:].sum(axis=1), p.var(axis=1), rtol=1e-12)
    h, spl = bpf_spectrum(p, 4)
    assert h[0] == 1 and h[-1] == 90
    assert np.allclose(oaspl_db(spl, h), 10 * np.log10(p.var(axis=1) / P_REF_PA ** 2), atol=1e-9)


def test_pure_tone_spl_and_band_sums():
    n_s, n_b = 720, 4
    t = np.arange(n_s) / n_s
    amp = np.array([1.0, 2.0])
    p = amp[:, None] * np.cos(2 * np.pi * 6 * n_b * t + 0.3) + 0.5 * np.sin(2 * np.pi * 2 * n_b * t)
    h, spl = bpf_spectrum(p, n_b)
    assert np.allclose(spl[:, 5], 20 * np.log10(amp / np.sqrt(2) / P_REF_PA))
    assert np.allclose(bvispl_db(spl, h), spl[:, 5], atol=1e-6)  # only BPF 6 inside 6-40
    both = 10 * np.log10((amp ** 2 / 2 + 0.125) / P_REF_PA ** 2)
    assert np.allclose(oaspl_db(spl, h), both, atol=1e-9)


def test_bvispl_warns_when_spectrum_stops_before_40():
    p = _bpf_periodic_signal(n_s=180)
    h, spl = bpf_spectrum(p, 4)
    assert h[-1] == 22
    with pytest.warns(RuntimeWarning, match="22"):
        bvispl_db(spl, h)


def test_controller_outputs_are_bpf_6_to_17():
    h = np.arange(1, 46)
    spl = 100.0 + h
    z = controller_outputs(spl, h)
    assert z.shape == (12,) and np.array_equal(z, 100.0 + np.arange(6, 18))
    with pytest.raises(ValueError, match="missing"):
        controller_outputs(spl[:10], h[:10])
