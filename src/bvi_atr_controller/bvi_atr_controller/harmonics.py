"""Control variables u: Hann-windowed harmonics of the torsional Lagrangian coordinates (paper Sec. 3.1, 4.1).

u (rad) holds the cosine and sine components, of harmonics k of the window period, of the first
n_coordinates torsional coordinates; the twist increment of coordinate m is
    dq_m(psi) = w(x) * sum_k (u_{m,kC} cos(2 pi k x) + u_{m,kS} sin(2 pi k x)),  x = (psi - psi_start) / width
inside the window and 0 outside, w(x) = sin^2(pi x) the Hann window. Default layout (the paper's Table 2):
[phiI_4C, phiI_4S, phiII_4C, phiII_4S, phiI_5C, phiI_5S, phiII_5C, phiII_5S].
Several windows (ControlLayout, e.g. the retreating and the advancing side) concatenate their u in list
order, each entry named "<window label>.<name>"; their increments add.
"""
from dataclasses import dataclass

import numpy as np
from bvi_rotor_sim.postprocess import high_pass_per_rev  # one home of the per-rev high-pass

_ROMAN = ("I", "II", "III", "IV", "V", "VI")


class HarmonicsError(ValueError):
    """Bad window specification or signal shape."""


@dataclass(frozen=True)
class WindowSpec:
    """Azimuth window and the harmonics of its period that make up u."""

    start_deg: float = 260.0
    end_deg: float = 320.0
    harmonics: tuple = (4, 5)
    n_coordinates: int = 2

    def __post_init__(self):
        width = (self.end_deg - self.start_deg) % 360.0
        if not 0.0 < width < 360.0:
            raise HarmonicsError(f"window start_deg={self.start_deg}, end_deg={self.end_deg}: width must be in (0, 360) deg")
        if len(self.harmonics) == 0 or any(int(k) != k or k < 1 for k in self.harmonics):
            raise HarmonicsError(f"window harmonics={self.harmonics}: need positive integers")
        if not 1 <= self.n_coordinates <= len(_ROMAN):
            raise HarmonicsError(f"n_coordinates={self.n_coordinates}: allowed 1..{len(_ROMAN)}")

    @property
    def width_rad(self) -> float:
        return np.deg2rad((self.end_deg - self.start_deg) % 360.0)

    @property
    def start_rad(self) -> float:
        return np.deg2rad(self.start_deg % 360.0)

    @property
    def n_controls(self) -> int:
        return 2 * len(self.harmonics) * self.n_coordinates

    def layout(self):
        """(coordinate index, harmonic k, 'C' or 'S') for each entry of u, in the paper's Table 2 order."""
        return [(m, int(k), cs) for k in self.harmonics for m in range(self.n_coordinates) for cs in ("C", "S")]

    def names(self):
        return [f"phi{_ROMAN[m]}_{k}{cs}" for m, k, cs in self.layout()]

    @classmethod
    def from_dict(cls, d: dict) -> "WindowSpec":
        return cls(float(d.get("start_deg", 260.0)), float(d.get("end_deg", 320.0)),
                   tuple(int(k) for k in d.get("harmonics", (4, 5))), int(d.get("n_coordinates", 2)))


@dataclass(frozen=True)
class ControlLayout:
    """u of one or more non-overlapping windows, concatenated in list order; every window commands the same
    torsional coordinates (the inverse prescribes n_coordinates of them)."""

    windows: tuple  # WindowSpec
    labels: tuple  # one per window, e.g. ("retreating", "advancing")

    def __post_init__(self):
        if not self.windows or len(self.labels) != len(self.windows):
            raise HarmonicsError(f"{len(self.windows)} windows with {len(self.labels)} labels: need one label each")
        if len(set(self.labels)) != len(self.labels) or not all(isinstance(l, str) and l for l in self.labels):
            raise HarmonicsError(f"window labels {list(self.labels)}: need distinct non-empty names")
        if len({w.n_coordinates for w in self.windows}) != 1:
            raise HarmonicsError("windows n_coordinates " + str([w.n_coordinates for w in self.windows])
                                 + ": every window commands the same torsional coordinates")
        for i, a in enumerate(self.windows):  # overlapping windows would make two inputs act on the same azimuths
            for b in self.windows[i + 1:]:
                if _overlap(a, b):
                    raise HarmonicsError(f"windows [{a.start_deg}, {a.end_deg}] and [{b.start_deg}, {b.end_deg}] deg "
                                         "overlap: each azimuth belongs to one window at most")

    @classmethod
    def of(cls, spec) -> "ControlLayout":
        """A layout from a WindowSpec (one window, labelled by its side) or a layout (itself)."""
        return spec if isinstance(spec, ControlLayout) else cls((spec,), ("window",))

    @property
    def n_coordinates(self) -> int:
        return self.windows[0].n_coordinates

    @property
    def n_controls(self) -> int:
        return sum(w.n_controls for w in self.windows)

    def names(self):
        """One window: its names (the paper's); several: "<label>.<name>"."""
        if len(self.windows) == 1:
            return self.windows[0].names()
        return [f"{l}.{n}" for w, l in zip(self.windows, self.labels) for n in w.names()]

    def fine_azimuths_rad(self, n_per_window: int = 241):
        """n_per_window uniform azimuths over each window, in list order (the twist limit's samples)."""
        return np.concatenate([w.start_rad + np.linspace(0.0, w.width_rad, n_per_window) for w in self.windows])


def _overlap(a: WindowSpec, b: WindowSpec) -> bool:
    """Whether two azimuth windows share more than an end point: one starts inside the other's open interval."""
    width_deg = lambda w: (w.end_deg - w.start_deg) % 360.0  # noqa: E731
    tol = 1e-9
    return ((b.start_deg - a.start_deg) % 360.0 < width_deg(a) - tol
            or (a.start_deg - b.start_deg) % 360.0 < width_deg(b) - tol)


def window_coordinate(psi_rad, spec: WindowSpec):
    """x = (psi - start)/width wrapped to [0, 1) from the window start, and the inside mask (x <= 1)."""
    x = np.mod(np.asarray(psi_rad, dtype=float) - spec.start_rad, 2.0 * np.pi) / spec.width_rad
    return x, x <= 1.0 + 1e-12


def hann_window(psi_rad, spec: WindowSpec = WindowSpec()):
    """Hann window w = sin^2(pi x) inside the azimuth window, 0 outside."""
    x, inside = window_coordinate(psi_rad, spec)
    return np.where(inside, np.sin(np.pi * x) ** 2, 0.0)


def basis(psi_rad, spec: WindowSpec = WindowSpec(), derivative: int = 0):
    """B (N_psi, n_controls): d^derivative/dpsi^derivative of the increment carried by a unit u_j (analytic)."""
    if derivative not in (0, 1, 2):
        raise HarmonicsError(f"derivative={derivative}: allowed 0, 1, 2")
    if isinstance(spec, ControlLayout):  # the windows' columns side by side
        return np.hstack([basis(psi_rad, w, derivative) for w in spec.windows])
    x, inside = window_coordinate(psi_rad, spec)
    a = 1.0 / spec.width_rad  # dx/dpsi
    # w = (1 - cos 2 pi x)/2 and its x-derivatives
    c1, s1 = np.cos(2 * np.pi * x), np.sin(2 * np.pi * x)
    w = [(1.0 - c1) / 2.0, np.pi * s1, 2.0 * np.pi ** 2 * c1]
    out = np.zeros((x.size, spec.n_controls))
    for j, (_, k, cs) in enumerate(spec.layout()):
        om = 2.0 * np.pi * k
        ck, sk = np.cos(om * x), np.sin(om * x)
        g = [ck, -om * sk, -om ** 2 * ck] if cs == "C" else [sk, om * ck, -om ** 2 * sk]
        if derivative == 0:
            v = w[0] * g[0]
        elif derivative == 1:
            v = (w[1] * g[0] + w[0] * g[1]) * a
        else:
            v = (w[2] * g[0] + 2.0 * w[1] * g[1] + w[0] * g[2]) * a * a
        out[:, j] = np.where(inside, v, 0.0)
    return out


def coordinate_matrix(spec: WindowSpec = WindowSpec()):
    """S (n_coordinates, n_controls): S[m, j] = 1 where u_j belongs to coordinate m."""
    if isinstance(spec, ControlLayout):
        return np.hstack([coordinate_matrix(w) for w in spec.windows])
    s = np.zeros((spec.n_coordinates, spec.n_controls))
    for j, (m, _, _) in enumerate(spec.layout()):
        s[m, j] = 1.0
    return s


def twist_increment(u_rad, psi_rad, spec: WindowSpec = WindowSpec(), derivative: int = 0):
    """Increment of the torsional coordinates (N_psi, n_coordinates) commanded by u (or its psi-derivative)."""
    u = check_u(u_rad, spec)
    return basis(psi_rad, spec, derivative) @ (coordinate_matrix(spec) * u).T


def check_u(u_rad, spec: WindowSpec = WindowSpec()):
    u = np.asarray(u_rad, dtype=float).reshape(-1)
    if u.size != spec.n_controls:
        raise HarmonicsError(f"u_rad has {u.size} values, expected {spec.n_controls} ({', '.join(spec.names())})")
    if not np.all(np.isfinite(u)):
        raise HarmonicsError(f"u_rad contains NaN/inf: {u.tolist()}")
    return u


def fit_window_harmonics(psi_rad, signal, spec: WindowSpec = WindowSpec()):
    """u that best reproduces a (N_psi, n_coordinates) increment on the window samples (least squares)."""
    sig = np.asarray(signal, dtype=float)
    psi = np.asarray(psi_rad, dtype=float)
    if sig.ndim == 1:
        sig = sig[:, None]
    if sig.shape != (psi.size, spec.n_coordinates):
        raise HarmonicsError(f"signal shape {sig.shape}, expected ({psi.size}, {spec.n_coordinates})")
    _, inside = window_coordinate(psi, spec)
    b = basis(psi, spec)[inside]
    u = np.zeros(spec.n_controls)
    for m in range(spec.n_coordinates):
        cols = coordinate_matrix(spec)[m] > 0
        u[cols] = np.linalg.lstsq(b[:, cols], sig[inside, m], rcond=None)[0]
    return u


def window_spectrum(psi_rad, signal, spec: WindowSpec = WindowSpec(), n_harmonics: int = 10):
    """Hann-windowed signal and its amplitude spectrum over the window period (paper's Figs 4-5).

    Returns (x, windowed, harmonics, amplitude): x in [0, 1] of the samples inside the window,
    windowed = w * signal there, amplitude_k = |2/width int w s exp(-i 2 pi k x) dpsi| (trapezoid).
    """
    psi = np.asarray(psi_rad, dtype=float)
    sig = np.asarray(signal, dtype=float)
    if sig.shape != psi.shape:
        raise HarmonicsError(f"signal shape {sig.shape} differs from psi_rad shape {psi.shape}")
    x, inside = window_coordinate(psi, spec)
    order = np.argsort(x[inside])
    xs, ws = x[inside][order], (hann_window(psi, spec) * sig)[inside][order]
    k = np.arange(n_harmonics + 1)
    ker = np.exp(-2j * np.pi * np.outer(k, xs))
    coef = 2.0 * np.trapezoid(ker * ws, xs, axis=1)
    coef[0] /= 2.0
    return xs, ws, k, np.abs(coef)


def cn_m2_window_spectrum(azimuth_rad, radius_m, cn_m2, station_m, spec: WindowSpec = WindowSpec(),
                          min_harmonic: int = 7, n_harmonics: int = 10):
    """Paper's Figs 3-5: Cn M^2 at one station (linear in r), its >= 7/rev content, Hann-windowed, window spectrum.

    azimuth_rad (N_psi,) uniform over one revolution, radius_m (N_r,), cn_m2 (N_psi, N_r) (BladeState fields).
    Returns dict(highpass (N_psi,), psi_window_deg, windowed, harmonics, amplitude).
    """
    r = np.asarray(radius_m, dtype=float)
    c = np.asarray(cn_m2, dtype=float)
    if c.shape != (np.size(azimuth_rad), r.size):
        raise HarmonicsError(f"cn_m2 shape {c.shape}, expected ({np.size(azimuth_rad)}, {r.size})")
    if not r[0] <= station_m <= r[-1]:
        raise HarmonicsError(f"station_m={station_m}: outside the radial stations [{r[0]}, {r[-1]}] m")
    sig = np.array([np.interp(station_m, r, row) for row in c])
    hp = high_pass_per_rev(sig, min_harmonic)
    x, win, k, amp = window_spectrum(azimuth_rad, hp, spec, n_harmonics)
    return {"highpass": hp, "psi_window_deg": spec.start_deg + x * np.rad2deg(spec.width_rad), "windowed": win,
            "harmonics": k, "amplitude": amp}
