"""Observers fixed to the hub: named microphones (controller mic first) and horizontal planes."""
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

DEFAULT_CONFIG = Path(__file__).resolve().parent.parent / "config" / "observers.yaml"
CONTROLLER_MIC = "controller_mic"


class ObserverError(ValueError):
    """Bad observer definition; the message names file, key, value and what is allowed."""


@dataclass
class Microphones:
    names: list
    position_m: np.ndarray  # (N_m, 3) hub axes


@dataclass
class ObserverPlane:
    """Rectangular grid; point (iy, ix) at origin + x e_x + y e_y + plane_z e_z (hub axes)."""

    name: str
    plane_z_m: float
    x_m: np.ndarray  # (N_x,)
    y_m: np.ndarray  # (N_y,)
    frame: str  # "wind" or "hub"
    axes: np.ndarray  # (3, 3) rows e_x, e_y, e_z in hub axes

    @property
    def shape(self):
        return (self.y_m.size, self.x_m.size)

    def points_m(self) -> np.ndarray:
        """(N_y * N_x, 3) hub-axis positions, row-major (N_y, N_x)."""
        xx, yy = np.meshgrid(self.x_m, self.y_m)
        local = np.stack([xx.ravel(), yy.ravel(), np.full(xx.size, self.plane_z_m)], axis=1)
        return local @ self.axes


def _load(path, depth: int = 0):
    """(path, mapping) of an observer file; `extends: FILE` (relative to it) starts from FILE's microphones
    and planes, this file's microphones appended and its planes added or replacing FILE's."""
    path = Path(path) if path is not None else DEFAULT_CONFIG
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise ObserverError(f"{path}: cannot read observer file ({exc})") from exc
    except (UnicodeDecodeError, yaml.YAMLError) as exc:
        raise ObserverError(f"{path}: not a readable YAML observer file ({type(exc).__name__})") from None
    if not isinstance(data, dict):
        raise ObserverError(f"{path}: expected a mapping with 'microphones' and 'planes'")
    base = data.pop("extends", None)
    if base is not None:
        if not isinstance(base, str) or not base:
            raise ObserverError(f"{path}: extends={base!r}: need the path of another observer file")
        if depth >= 4:
            raise ObserverError(f"{path}: extends={base!r}: more than 4 files deep (a cycle?)")
        _, parent = _load(path.parent / base, depth + 1)
        mics = (parent.get("microphones") or []) + (data.get("microphones") or [])
        planes = {**(parent.get("planes") or {}), **(data.get("planes") or {})}
        data = {**parent, **data, "microphones": mics, "planes": planes}
    return path, data


def wind_axes(freestream_velocity_m_s) -> np.ndarray:
    """Rows e_x, e_y, e_z of wind-tunnel axes in hub axes: e_x along the freestream projected on
    the hub x-z plane (aft), e_y = hub y, e_z up; hub axes when there is no x-z freestream."""
    u = np.asarray(freestream_velocity_m_s, dtype=float).ravel()
    ux, uz = u[0], u[2]
    norm = np.hypot(ux, uz)
    if norm < 1e-9 or ux <= 0:
        return np.eye(3)
    ex = np.array([ux, 0.0, uz]) / norm
    ez = np.array([-uz, 0.0, ux]) / norm
    return np.stack([ex, [0.0, 1.0, 0.0], ez])


def load_microphones(path=None, overrides=None) -> Microphones:
    """Microphones from the YAML file; overrides: {name: [x, y, z]} replaces or adds positions."""
    path, data = _load(path)
    mics = data.get("microphones")
    if not isinstance(mics, list) or not mics:
        raise ObserverError(f"{path}: 'microphones' must be a non-empty list")
    names, pos = [], []
    for i, mic in enumerate(mics):
        p = np.asarray(mic.get("position_m", []), dtype=float) if isinstance(mic, dict) else np.array([])
        if p.shape != (3,) or not np.all(np.isfinite(p)) or "name" not in mic:
            raise ObserverError(f"{path}: microphones[{i}] needs 'name' and finite 'position_m: [x, y, z]'")
        names.append(str(mic["name"]))
        pos.append(p)
    for name, p in (overrides or {}).items():
        p = np.asarray(p, dtype=float)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ObserverError(f"microphone override {name}: position must be 3 finite numbers, got {p}")
        if name in names:
            pos[names.index(name)] = p
        else:
            names.append(name)
            pos.append(p)
    if names[0] != CONTROLLER_MIC:
        raise ObserverError(f"{path}: the first microphone must be '{CONTROLLER_MIC}', got '{names[0]}'")
    return Microphones(names, np.array(pos))


def load_plane(name=None, path=None, freestream_velocity_m_s=(0.0, 0.0, 0.0)) -> ObserverPlane:
    """A named plane from the YAML file (default: 'default_plane', the paper's 2.3 m plane)."""
    path, data = _load(path)
    planes = data.get("planes") or {}
    name = name or data.get("default_plane", "paper")
    if name not in planes:
        raise ObserverError(f"{path}: plane '{name}' not found; available: {sorted(planes)}")
    spec = planes[name]
    try:
        x0, x1 = (float(v) for v in spec["x_range_m"])
        y0, y1 = (float(v) for v in spec["y_range_m"])
        n_x, n_y = int(spec["n_x"]), int(spec["n_y"])
        z = float(spec["plane_z_m"])
    except (KeyError, TypeError, ValueError) as exc:
        raise ObserverError(f"{path}: plane '{name}' needs plane_z_m, x_range_m, y_range_m, n_x, n_y "
                            f"({exc})") from exc
    if n_x < 2 or n_y < 2 or not (x1 > x0 and y1 > y0):
        raise ObserverError(f"{path}: plane '{name}': need n_x, n_y >= 2 and increasing ranges")
    frame = spec.get("frame", "wind")
    if frame not in ("wind", "hub"):
        raise ObserverError(f"{path}: plane '{name}': frame '{frame}' not in ('wind', 'hub')")
    axes = wind_axes(freestream_velocity_m_s) if frame == "wind" else np.eye(3)
    return ObserverPlane(name, z, np.linspace(x0, x1, n_x), np.linspace(y0, y1, n_y), frame, axes)


def plane_names(path=None):
    _, data = _load(path)
    return sorted((data.get("planes") or {}).keys())
