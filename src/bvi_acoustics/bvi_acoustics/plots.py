"""PNG plots: level maps in the style of the paper's Figs 7, 8, 11, 12, microphone signals and spectra."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _disc_outline(radius_m, axes):
    psi = np.linspace(0, 2 * np.pi, 181)
    ring = radius_m * np.stack([np.cos(psi), np.sin(psi), np.zeros_like(psi)], 1)
    return ring @ axes[0], ring @ axes[1]


def plot_map(nmap, field, path, radius_m=None, axes=None, title=None):
    """Filled contours of nmap.<field> ('bvispl_db' or 'oaspl_db'), axes in m, disc outline, colour bar."""
    levels_db = getattr(nmap, field)
    fig, ax = plt.subplots(figsize=(7.0, 5.0))
    diff = nmap.is_difference
    if diff:
        lim = max(0.5, float(np.nanmax(np.abs(levels_db))))
        cs = ax.contourf(nmap.x_m, nmap.y_m, levels_db, levels=np.linspace(-lim, lim, 21), cmap="RdBu_r")
    else:
        cs = ax.contourf(nmap.x_m, nmap.y_m, levels_db, levels=20, cmap="jet")
    ax.contour(nmap.x_m, nmap.y_m, levels_db, levels=cs.levels[::2], colors="k", linewidths=0.3)
    if radius_m:
        xd, yd = _disc_outline(radius_m, np.eye(3) if axes is None else axes)
        ax.plot(xd, yd, "k--", lw=1.0, label="rotor disc")
    cb = fig.colorbar(cs, ax=ax)
    name = "BVISPL" if field == "bvispl_db" else "OASPL"
    cb.set_label(("\u0394" if diff else "") + name + " (dB" + ("" if diff else " re 20 \u00b5Pa") + ")")
    ax.set_xlabel("x (m), aft \u2192 (flight direction \u2190)")
    ax.set_ylabel("y (m), advancing side \u2191")
    ax.set_aspect("equal")
    ax.set_title(title or f"{name}{' difference' if diff else ''}, plane z = {nmap.plane_z_m:g} m ({nmap.frame} axes)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_signals(t_s, thickness_pa, loading_pa, name, path):
    fig, ax = plt.subplots(figsize=(7.0, 3.5))
    ax.plot(t_s * 1e3, thickness_pa, label="thickness")
    ax.plot(t_s * 1e3, loading_pa, label="loading")
    ax.plot(t_s * 1e3, thickness_pa + loading_pa, "k", lw=1.0, label="total")
    ax.set_xlabel("reception time (ms), one revolution")
    ax.set_ylabel("p' (Pa)")
    ax.set_title(name)
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_spectrum(harmonics, spl_db, name, path, max_resolved=None):
    fig, ax = plt.subplots(figsize=(7.0, 3.5))
    ax.bar(harmonics, spl_db, width=0.8)
    ax.axvspan(5.5, 17.5, color="tab:orange", alpha=0.15, label="controller z (BPF 6-17)")
    if max_resolved:
        ax.axvline(max_resolved + 0.5, color="r", lw=1.0, label="max resolved")
    ax.set_xlim(0, min(int(np.max(harmonics)), 50) + 1)
    ax.set_ylim(max(0.0, float(np.min(spl_db[:40]))) - 5, float(np.max(spl_db)) + 5)
    ax.set_xlabel("BPF harmonic")
    ax.set_ylabel("SPL (dB re 20 \u00b5Pa)")
    ax.set_title(name)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
