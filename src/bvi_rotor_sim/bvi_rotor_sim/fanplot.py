"""Fan plot: rotating natural frequencies of the blade against rotor speed (data + PNG)."""
import numpy as np

from .structure import natural_modes


def fan_plot_data(case, omega_fraction=None, n_modes=8) -> dict:
    """{'omega_rad_s': (K,), 'mode_name': [...], 'frequency_hz': (K, M)} for the lowest modes at
    nominal speed, each tracked by name (flap/lag/torsion k) over the speed range."""
    frac = np.linspace(0.0, 1.25, 26) if omega_fraction is None else np.asarray(omega_fraction, dtype=float)
    omegas = np.maximum(frac * case.rotor.omega_rad_s, 1e-6)
    names = [m.name for m in natural_modes(case)[:n_modes]]
    freq = np.full((omegas.size, len(names)), np.nan)
    for i, om in enumerate(omegas):
        found = {m.name: m.frequency_hz for m in natural_modes(case, omega_rad_s=om)}
        freq[i] = [found.get(n, np.nan) for n in names]
    return {"omega_rad_s": omegas, "mode_name": names, "frequency_hz": freq}


def save_fan_plot(case, png_path, data=None, npz_path=None) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = fan_plot_data(case) if data is None else data
    if npz_path is not None:
        np.savez(npz_path, omega_rad_s=data["omega_rad_s"], frequency_hz=data["frequency_hz"],
                 mode_name=np.array(data["mode_name"]))
    om = data["omega_rad_s"]
    fig, ax = plt.subplots(figsize=(7, 5))
    for k in range(1, 9):
        ax.plot(om, k * om / (2 * np.pi), color="0.8", lw=0.8)
        ax.text(om[-1], k * om[-1] / (2 * np.pi), f"{k}/rev", fontsize=7, color="0.5")
    for j, name in enumerate(data["mode_name"]):
        ax.plot(om, data["frequency_hz"][:, j], lw=1.8, label=name)
    ax.axvline(case.rotor.omega_rad_s, color="k", ls="--", lw=0.8)
    ax.set_xlabel("rotor speed [rad/s]")
    ax.set_ylabel("rotating natural frequency [Hz]")
    ax.set_ylim(0, np.nanmax(data["frequency_hz"]) * 1.05)
    ax.set_title(f"Fan plot, {case.name} (nominal {case.rotor.omega_rad_s} rad/s)")
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(png_path, dpi=120)
    plt.close(fig)
    return data
