"""The study's figures (PNG), captioned with the paper's figure numbers. Each function returns
[(file name, caption)]; axes carry units; hub frame x aft, y advancing side."""
import numpy as np

DPI = 100
WINDOW_DEG = (260.0, 320.0)


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _save(fig, out, name):
    fig.tight_layout()
    fig.savefig(out / name, dpi=DPI)
    _plt().close(fig)
    return name


def _window_deg(x):
    return WINDOW_DEG[0] + (WINDOW_DEG[1] - WINDOW_DEG[0]) * np.asarray(x)


def fig_hf(out, a, fig_no: str, name: str, title: str):
    """Cn M^2 >= 7/rev at 0.87 R over the revolution (Fig 3), uncontrolled (and controlled if any)."""
    plt = _plt()
    res = a["res"]
    fig, ax = plt.subplots(figsize=(7, 3.6))
    ax.plot(res["psi_deg"], res["uncontrolled"]["cn_m2_hf"], label="uncontrolled")
    if a["final_control_step"]:
        ax.plot(res["psi_deg"], res["controlled"]["cn_m2_hf"], label=f"controlled (step {a['final_control_step']})")
    ax.axvspan(*WINDOW_DEG, color="0.9", label="window [260, 320] deg")
    ax.set(xlabel="blade azimuth psi (deg)", ylabel="Cn M^2, content >= 7/rev (-)", xlim=(0, 360),
           title=f"{title}: Cn M^2 >= 7/rev at r = 0.87 R")
    ax.legend(fontsize=8)
    return [(_save(fig, out, name), f"Fig. {fig_no} equivalent: {title}, time history of the Cn M^2 content >= 7/rev "
                                    "at r/R = 0.87 (grey: the retreating-side control window).")]


def fig_window(out, a, fig_no: str, name: str, title: str):
    """Hann-windowed signal in [260, 320] deg and its window spectrum (Figs 4, 5, 9)."""
    plt = _plt()
    res = a["res"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.8))
    tags = ["uncontrolled"] + (["controlled"] if a["final_control_step"] else [])
    for i, tag in enumerate(tags):
        d = res[tag]
        a1.plot(_window_deg(d["window_x"]), d["window_signal"], label=tag)
        off = 0.0 if len(tags) == 1 else (-0.2 if i == 0 else 0.2)
        a2.bar(np.asarray(d["window_harmonics"]) + off, d["window_amplitude"], width=0.4 if len(tags) > 1 else 0.6,
               label=tag)
    a1.set(xlabel="blade azimuth psi (deg)", ylabel="Hann-windowed Cn M^2 >= 7/rev (-)", title="(a) windowed signal")
    a2.set(xlabel="harmonic of the 60 deg window period (6/rev each)", ylabel="amplitude of Cn M^2 (-)",
           title="(b) window spectrum", xticks=range(0, 11))
    a1.legend(fontsize=8)
    a2.legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    dom = a["uncontrolled"]["dominant_window_harmonics"]
    return [(_save(fig, out, name), f"Fig. {fig_no} equivalent: {title}: (a) Hann-windowed Cn M^2 >= 7/rev at "
                                    f"0.87 R in [260, 320] deg, (b) its window spectrum; dominant uncontrolled window "
                                    f"harmonics {dom} (paper: 4 and 5, i.e. 24/rev and 30/rev).")]


def fig_tip_torsion(out, a, fig_no: str, name: str, title: str):
    plt = _plt()
    res = a["res"]
    fig, ax = plt.subplots(figsize=(7, 3.6))
    ax.plot(res["psi_deg"], res["tip_torsion_difference_deg"])
    ax.axvspan(*WINDOW_DEG, color="0.9")
    ax.set(xlabel="blade azimuth psi (deg)", ylabel="tip torsion, controlled - uncontrolled (deg)", xlim=(0, 360),
           title=f"{title}: peak-to-peak {a['tip_torsion_difference_p2p_deg']:.3f} deg")
    return [(_save(fig, out, name), f"Fig. {fig_no} equivalent: {title}, difference between controlled and "
                                    f"uncontrolled blade tip torsion (peak-to-peak "
                                    f"{a['tip_torsion_difference_p2p_deg']:.3f} deg).")]


def _map_axes(ax, fig, x, y, val, label, title, cmap, vmin, vmax, radius_m):
    im = ax.pcolormesh(x, y, val, shading="auto", cmap=cmap, vmin=vmin, vmax=vmax)
    t = np.linspace(0, 2 * np.pi, 120)
    ax.plot(radius_m * np.cos(t), radius_m * np.sin(t), "k--", lw=0.8)
    fig.colorbar(im, ax=ax, label=label)
    ax.set(xlabel="x (m, aft)", ylabel="y (m, advancing side)", title=title, aspect="equal")


def fig_maps(out, a, fig_no: str, name: str, title: str, field: str = "bvispl_db"):
    """Uncontrolled (and controlled) maps on the plane 2.3 m below the hub (Figs 7, 11)."""
    plt = _plt()
    res = a["res"]
    maps = [("uncontrolled", res["map_uncontrolled"])]
    if "map_controlled" in res:
        maps.append(("controlled", res["map_controlled"]))
    vals = np.concatenate([m[field].ravel() for _, m in maps])
    fig, axes = plt.subplots(1, len(maps), figsize=(5.2 * len(maps), 3.8), squeeze=False)
    lab = "BVISPL" if field == "bvispl_db" else "OASPL"
    for ax, (tag, m) in zip(axes[0], maps):
        _map_axes(ax, fig, m["x_m"], m["y_m"], m[field], f"{lab} (dB re 20 uPa)", f"{lab} {tag}", "viridis",
                  vals.min(), vals.max(), res["radius_m"])
    z = float(maps[0][1]["plane_z_m"])
    return [(_save(fig, out, name), f"Fig. {fig_no}: {title}, {lab} on the plane z = {z:.2f} m (below the hub)"
                                    + (", (a) uncontrolled, (b) controlled" if len(maps) > 1 else "")
                                    + "; dashed: rotor disc.")]


def fig_difference(out, a, fig_no: str, name: str, title: str):
    """Controlled - uncontrolled BVISPL and OASPL (Figs 8, 12)."""
    plt = _plt()
    res = a["res"]
    m = res["map_controlled"]
    fig, axes = plt.subplots(1, 2, figsize=(10.4, 3.8))
    for ax, field, tag in zip(axes, ("bvispl_db", "oaspl_db"), ("(a) BVISPL", "(b) OASPL")):
        d = res["map_difference"][field]
        lim = max(float(np.max(np.abs(d))), 1e-3)
        _map_axes(ax, fig, m["x_m"], m["y_m"], d, "controlled - uncontrolled (dB)", f"{tag} difference", "RdBu_r",
                  -lim, lim, res["radius_m"])
    s = a["map_stats"]
    return [(_save(fig, out, name), f"Fig. {fig_no}: {title}, effect of the controller on (a) BVISPL (min "
                                    f"{s['bvispl_db']['min_db']:+.2f} / max {s['bvispl_db']['max_db']:+.2f} dB) "
                                    f"and (b) OASPL (min {s['oaspl_db']['min_db']:+.2f} / max "
                                    f"{s['oaspl_db']['max_db']:+.2f} dB).")]


def fig_mic(out, a, name: str, title: str):
    """Controller microphone BPF-harmonic SPL (z = harmonics 6-17)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 3.6))
    tags = ["uncontrolled"] + (["controlled"] if a["final_control_step"] and "mic_spl_db" in a["controlled"] else [])
    for i, tag in enumerate(tags):
        h = np.asarray(a[tag]["mic_harmonics"])
        off = 0.0 if len(tags) == 1 else (-0.2 if i == 0 else 0.2)
        ax.bar(h + off, a[tag]["mic_spl_db"], width=0.4 if len(tags) > 1 else 0.7, label=tag)
    ax.axvspan(5.5, 17.5, color="0.92", zorder=0, label="z: BPF harmonics 6-17")
    ax.set(xlabel="BPF harmonic (-)", ylabel="SPL (dB re 20 uPa)", title=f"{title}: controller microphone")
    ax.legend(fontsize=8)
    return [(_save(fig, out, name), f"{title}: SPL of the BPF harmonics at the controller microphone (rear of the "
                                    "left skid); the controller's outputs z are harmonics 6-17.")]


def fig_history(out, a, name: str, title: str):
    plt = _plt()
    res = a["res"]
    h = res["history"]
    if not h["cost"]:
        return []
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.6))
    a1.semilogy(h["control_step"], h["cost"], "o-")
    a1.set(xlabel="control step (-)", ylabel="J = z'Wz z + u'Wu u (dB^2)", title="cost")
    u = np.rad2deg(np.array(h["u_rad"]))
    for j in range(u.shape[1]):
        a2.plot(h["control_step"], u[:, j], "o-", ms=3, label=f"u{j + 1}")
    a2.set(xlabel="control step (-)", ylabel="u (deg)", title="control variables (Table order)")
    a2.legend(fontsize=6, ncol=4)
    fig.suptitle(title, fontsize=10)
    return [(_save(fig, out, name), f"{title}: convergence of the multicyclic loop (Eq. 6): cost J and the eight "
                                    "control variables per control step.")]
