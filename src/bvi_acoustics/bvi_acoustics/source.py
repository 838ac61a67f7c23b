"""Acoustic source: blade 1's surface panels over one periodic revolution (SurfacePressure + RotorInfo)."""
import json
import threading
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.fft
import numba
from numba import njit, prange

SOURCE_FIELDS = ("azimuth_rad", "n_chordwise", "n_spanwise", "panel_centroid_m", "panel_normal",
                 "panel_area_m2", "pressure_pa")
ROTOR_INFO_FIELDS = ("n_blades", "omega_rad_s", "freestream_velocity_m_s", "speed_of_sound_m_s",
                     "density_kg_m3")


class SourceError(ValueError):
    """Bad acoustic source input; the message names the field, the value and what is allowed."""


def periodic_resample(values, n_out, derivative=0):
    """Fourier interpolation of samples periodic along axis 0 onto n_out >= N_in points (optionally
    the d^k/d(phase) derivative, phase in [0, 2 pi)); band-limited: no content above N_in/2."""
    values = np.asarray(values, dtype=float)
    n_in = values.shape[0]
    if n_out < n_in:
        raise SourceError(f"periodic_resample: n_out={n_out} must be >= the {n_in} input samples")
    coef = np.fft.rfft(values, axis=0)
    k = np.arange(coef.shape[0], dtype=float)
    if n_in % 2 == 0:
        if derivative % 2 == 1:
            coef[-1] = 0.0  # odd derivative of the Nyquist cosine vanishes on the grid: drop it
        elif n_out > n_in:
            coef[-1] *= 0.5  # split the Nyquist bin between +-N/2 so the interpolant stays real
    if derivative:
        coef = coef * ((1j * k) ** derivative).reshape((-1,) + (1,) * (values.ndim - 1))
    out = np.zeros((n_out // 2 + 1,) + values.shape[1:], dtype=complex)
    out[:coef.shape[0]] = coef
    return np.fft.irfft(out, n=n_out, axis=0) * (n_out / n_in)


# channels of SourceKinematics.data (N_p, N_CHANNELS, J)
CH_POS, CH_MACH, CH_MACH_DOT, CH_Q, CH_Q_DOT, CH_LOAD, CH_LOAD_DOT = 0, 3, 6, 9, 10, 11, 14
N_CHANNELS = 17


@dataclass
class SourceKinematics:
    """F1A source samples of N_p points at uniform emission times tau_j = tau0 + j dtau.

    data (N_p, 17, J), air (undisturbed-medium) frame quantities: position (hub axes, 3),
    Mach vector M = (v_hub - U)/c (3), dM/dtau (3), q = rho0 v_n dS (1), dq/dtau (1),
    L = p n dS (3), dL/dtau (3).
    """

    data: np.ndarray
    dtau_s: float
    tau0_s: float = 0.0

    @classmethod
    def from_fields(cls, position_m, mach, mach_dot_1_s, q_kg_s, q_dot_kg_s2, load_n, load_dot_n_s,
                    dtau_s, tau0_s=0.0):
        """From per-field arrays (N_p, J, 3) / (N_p, J)."""
        vec = lambda a: np.moveaxis(np.asarray(a, dtype=float), -1, 1)  # (N_p, 3, J)
        sca = lambda a: np.asarray(a, dtype=float)[:, None, :]
        data = np.concatenate([vec(position_m), vec(mach), vec(mach_dot_1_s), sca(q_kg_s),
                               sca(q_dot_kg_s2), vec(load_n), vec(load_dot_n_s)], axis=1)
        return cls(np.ascontiguousarray(data), float(dtau_s), float(tau0_s))

    @property
    def n_samples(self) -> int:
        return int(self.data.shape[2])

    @property
    def mach(self) -> np.ndarray:
        return np.moveaxis(self.data[:, CH_MACH:CH_MACH + 3], 1, -1)


@njit(parallel=True, cache=True, fastmath=True, error_model="numpy")
def _to_f1a_channels(d, area, u, c0, rho0):
    """In place: [y, y', y'', n, n', p, p'] (hub-frame time derivatives) -> F1A channels."""
    n_p, _, n_j = d.shape
    for i in prange(n_p):
        for j in range(n_j):
            vx, vy, vz = d[i, 3, j] - u[0], d[i, 4, j] - u[1], d[i, 5, j] - u[2]  # velocity in the air
            nx, ny, nz = d[i, 9, j], d[i, 10, j], d[i, 11, j]
            ndx, ndy, ndz = d[i, 12, j], d[i, 13, j], d[i, 14, j]
            ax, ay, az = d[i, 6, j], d[i, 7, j], d[i, 8, j]
            p, pd = d[i, 15, j], d[i, 16, j]
            ds = area[i]
            d[i, 3, j], d[i, 4, j], d[i, 5, j] = vx / c0, vy / c0, vz / c0
            d[i, 6, j], d[i, 7, j], d[i, 8, j] = ax / c0, ay / c0, az / c0
            d[i, 9, j] = rho0 * (vx * nx + vy * ny + vz * nz) * ds
            d[i, 10, j] = rho0 * (ax * nx + ay * ny + az * nz + vx * ndx + vy * ndy + vz * ndz) * ds
            d[i, 11, j], d[i, 12, j], d[i, 13, j] = p * nx * ds, p * ny * ds, p * nz * ds
            d[i, 14, j] = (pd * nx + p * ndx) * ds
            d[i, 15, j] = (pd * ny + p * ndy) * ds
            d[i, 16, j] = (pd * nz + p * ndz) * ds


@njit(parallel=True, cache=True, error_model="numpy")
def _fill_spectrum(spec, c_pos, c_nrm, c_p, omega, scale, nyq_factor, nyq):
    """spec[p, :, k] (N_p, 17, >= K) from the rfft coefficients (K, N_p, ...) of position, normal and
    pressure: [y, y', y'', n, n', p, p'] with d/dtau = i Omega k; irfft normalisation of the longer
    grid (scale); Nyquist bin split between +-N/2 (nyq_factor), its odd derivatives zero."""
    n_k, n_p = c_pos.shape[0], c_pos.shape[1]
    for p in prange(n_p):
        for k in range(n_k):
            f = scale * nyq_factor if (nyq and k == n_k - 1) else scale
            w = omega * k
            w_odd = 0.0 if (nyq and k == n_k - 1) else w
            for c in range(3):
                y = c_pos[k, p, c] * f
                n = c_nrm[k, p, c] * f
                spec[p, c, k] = y
                spec[p, 3 + c, k] = complex(-w_odd * y.imag, w_odd * y.real)  # i w y
                spec[p, 6 + c, k] = -(w * w) * y
                spec[p, 9 + c, k] = n
                spec[p, 12 + c, k] = complex(-w_odd * n.imag, w_odd * n.real)
            q = c_p[k, p] * f
            spec[p, 15, k] = q
            spec[p, 16, k] = complex(-w_odd * q.imag, w_odd * q.real)


_WORKSPACE = threading.local()  # per thread: safe under multi-threaded ROS executors
ROUGH_GEOMETRY_FRACTION = 2.5e-4  # of the largest panel radius (0.5 mm at R = 2 m)


def _check_smooth(pos_coef, n_psi, centroid_m):
    """Warn when panel positions carry harmonics above N_psi/4 per rev (e.g. kinematics resampled
    linearly between azimuth grids): their spectral derivatives give spurious thickness noise."""
    hi = pos_coef[n_psi // 4 + 1:]  # (K_hi, N_p, 3)
    amp_m = np.sqrt(np.max(np.sum(np.abs(2.0 * hi / n_psi) ** 2, axis=(0, 2)))) if hi.size else 0.0
    ref_m = np.max(np.linalg.norm(centroid_m[0], axis=-1))
    if amp_m > ROUGH_GEOMETRY_FRACTION * ref_m:
        warnings.warn(f"panel_centroid_m: position content above {n_psi // 4}/rev is {amp_m * 1e3:.2f} mm "
                      f"(> {ROUGH_GEOMETRY_FRACTION:g} x {ref_m:.3g} m): non-smooth kinematics in the input? "
                      f"thickness noise will be wrong", RuntimeWarning, stacklevel=3)


def _spectrum_workspace(shape, n_k):
    """Reused zero-padded spectrum buffer (no page faults per revolution): callers write bins < n_k
    only, irfft does not modify its input, so bins >= n_k stay zero."""
    key = (shape, n_k)
    if getattr(_WORKSPACE, "key", None) != key:
        _WORKSPACE.buf, _WORKSPACE.key = np.zeros(shape, dtype=complex), key
    return _WORKSPACE.buf


@dataclass
class AcousticSource:
    """Blade 1's panels at every azimuth step (hub axes) plus what F1A needs from RotorInfo."""

    azimuth_rad: np.ndarray  # (N_psi,)
    n_chordwise: int
    n_spanwise: int
    panel_centroid_m: np.ndarray  # (N_psi, N_p, 3)
    panel_normal: np.ndarray  # (N_psi, N_p, 3)
    panel_area_m2: np.ndarray  # (N_p,)
    pressure_pa: np.ndarray  # (N_psi, N_p)
    n_blades: int
    omega_rad_s: float
    freestream_velocity_m_s: np.ndarray  # (3,) air relative to the hub
    speed_of_sound_m_s: float
    density_kg_m3: float

    @classmethod
    def from_arrays(cls, azimuth_rad, n_chordwise, n_spanwise, panel_centroid_m, panel_normal,
                    panel_area_m2, pressure_pa, n_blades, omega_rad_s, freestream_velocity_m_s,
                    speed_of_sound_m_s, density_kg_m3, **_ignored):
        """Build and validate from SurfacePressure/RotorInfo field names (flat or shaped arrays)."""
        psi = np.asarray(azimuth_rad, dtype=float).ravel()
        n_psi = psi.size
        n_b = int(n_blades)
        if n_psi < 4:
            raise SourceError(f"azimuth_rad: {n_psi} steps; need at least 4")
        if n_b < 1 or n_psi % n_b:
            raise SourceError(f"n_blades={n_b}: must be >= 1 and divide n_azimuth={n_psi}")
        step = np.diff(psi)
        if not np.allclose(step, 2 * np.pi / n_psi, rtol=1e-6, atol=1e-9):
            raise SourceError(f"azimuth_rad: steps must be uniform 2 pi / N_psi = {2 * np.pi / n_psi:.6g}"
                              f" rad over one revolution; got steps in [{step.min():.6g}, {step.max():.6g}]")
        area = np.asarray(panel_area_m2, dtype=float).ravel()
        n_p = area.size
        if int(n_chordwise) * int(n_spanwise) != n_p:
            raise SourceError(f"n_chordwise*n_spanwise={int(n_chordwise) * int(n_spanwise)} != "
                              f"panel_area_m2 size {n_p}")
        if not np.all(np.isfinite(area)) or np.any(area <= 0):
            raise SourceError("panel_area_m2: all areas must be finite and > 0")

        def shaped(name, arr, shape):
            arr = np.asarray(arr, dtype=float)
            if arr.size != int(np.prod(shape)):
                raise SourceError(f"{name}: size {arr.size}, expected {shape} = {int(np.prod(shape))}")
            arr = arr.reshape(shape)
            if not np.all(np.isfinite(arr)):
                raise SourceError(f"{name}: contains non-finite values")
            return arr

        centroid = shaped("panel_centroid_m", panel_centroid_m, (n_psi, n_p, 3))
        normal = shaped("panel_normal", panel_normal, (n_psi, n_p, 3))
        norm = np.linalg.norm(normal, axis=2)
        if np.max(np.abs(norm - 1.0)) > 1e-3:
            raise SourceError(f"panel_normal: must be unit vectors; |n| in [{norm.min():.4g}, {norm.max():.4g}]")
        pressure = shaped("pressure_pa", pressure_pa, (n_psi, n_p))
        u = shaped("freestream_velocity_m_s", freestream_velocity_m_s, (3,))
        omega = float(omega_rad_s)
        c0 = float(speed_of_sound_m_s)
        rho0 = float(density_kg_m3)
        if not (omega > 0 and np.isfinite(omega)):
            raise SourceError(f"omega_rad_s={omega}: must be > 0 (counter-clockwise rotor speed)")
        if not (c0 > 0 and np.isfinite(c0)):
            raise SourceError(f"speed_of_sound_m_s={c0}: must be > 0")
        if not (rho0 > 0 and np.isfinite(rho0)):
            raise SourceError(f"density_kg_m3={rho0}: must be > 0")
        if np.linalg.norm(u) >= c0:
            raise SourceError(f"freestream_velocity_m_s: |U|={np.linalg.norm(u):.4g} m/s must be below "
                              f"the speed of sound {c0:.4g} m/s")
        return cls(psi, int(n_chordwise), int(n_spanwise), centroid, normal, area, pressure, n_b,
                   omega, u, c0, rho0)

    @classmethod
    def from_npz(cls, surface_npz, rotor_info_json):
        """Read a driver folder's surface_pressure.npz and rotor_info.json (message field names)."""
        surface_npz, rotor_info_json = Path(surface_npz), Path(rotor_info_json)
        with np.load(surface_npz) as data:
            missing = [f for f in SOURCE_FIELDS if f not in data]
            if missing:
                raise SourceError(f"{surface_npz}: missing SurfacePressure field(s) {missing}")
            fields = {f: data[f] for f in SOURCE_FIELDS}
        info = json.loads(rotor_info_json.read_text())
        missing = [f for f in ROTOR_INFO_FIELDS if f not in info]
        if missing:
            raise SourceError(f"{rotor_info_json}: missing RotorInfo field(s) {missing}")
        fields.update({f: info[f] for f in ROTOR_INFO_FIELDS})
        return cls.from_arrays(**fields)

    @classmethod
    def from_surface(cls, surface, n_blades, omega_rad_s, freestream_velocity_m_s, speed_of_sound_m_s,
                     density_kg_m3):
        """From a bvi_rotor_sim SurfacePressureData (or anything with the same attribute names)."""
        return cls.from_arrays(**{f: getattr(surface, f) for f in SOURCE_FIELDS}, n_blades=n_blades,
                               omega_rad_s=omega_rad_s, freestream_velocity_m_s=freestream_velocity_m_s,
                               speed_of_sound_m_s=speed_of_sound_m_s, density_kg_m3=density_kg_m3)

    @property
    def n_azimuth(self) -> int:
        return int(self.azimuth_rad.size)

    @property
    def n_panels(self) -> int:
        return int(self.panel_area_m2.size)

    @property
    def period_s(self) -> float:
        return 2 * np.pi / self.omega_rad_s

    @property
    def bpf_hz(self) -> float:
        return self.n_blades * self.omega_rad_s / (2 * np.pi)

    def kinematics(self, n_tau) -> SourceKinematics:
        """Blade 1's F1A source samples at n_tau uniform emission times over one revolution.

        Periodic Fourier interpolation of the N_psi samples (band-limited: no content added above
        N_psi/2 per rev); time derivatives spectrally (d/dtau = Omega d/dpsi), products formed
        on the fine grid.
        """
        n_tau = int(n_tau)
        n_psi = self.n_azimuth
        if n_tau < n_psi or n_tau % self.n_blades:
            raise SourceError(f"n_tau={n_tau}: must be >= n_azimuth={n_psi} and a multiple of "
                              f"n_blades={self.n_blades}")
        workers = numba.get_num_threads()
        rfft = lambda a: scipy.fft.rfft(a, axis=0, workers=workers)  # (K, N_p, ...): no transpose copy
        c_pos, c_nrm, c_p = rfft(self.panel_centroid_m), rfft(self.panel_normal), rfft(self.pressure_pa)
        _check_smooth(c_pos, n_psi, self.panel_centroid_m)
        n_k = c_pos.shape[0]
        nyq = n_psi % 2 == 0
        spec = _spectrum_workspace((self.n_panels, N_CHANNELS, n_tau // 2 + 1), n_k)
        _fill_spectrum(spec, c_pos, c_nrm, c_p, self.omega_rad_s, n_tau / n_psi,
                       0.5 if (nyq and n_tau > n_psi) else 1.0, nyq)
        data = scipy.fft.irfft(spec, n=n_tau, axis=-1, overwrite_x=False, workers=workers)
        _to_f1a_channels(data, self.panel_area_m2, np.asarray(self.freestream_velocity_m_s, dtype=float),
                         self.speed_of_sound_m_s, self.density_kg_m3)
        return SourceKinematics(data, dtau_s=self.period_s / n_tau)
