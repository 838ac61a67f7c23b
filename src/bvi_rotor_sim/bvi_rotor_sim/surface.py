"""Blade surface pressure over one periodic revolution (the SurfacePressure wire type)."""
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np


@dataclass
class SurfacePressureData:
    """Blade 1 panels in hub axes at every azimuth step; field names are the message's."""

    azimuth_rad: np.ndarray  # (N_psi,)
    n_chordwise: int  # panels around the section (upper + lower)
    n_spanwise: int
    panel_centroid_m: np.ndarray  # (N_psi, N_p, 3)
    panel_normal: np.ndarray  # (N_psi, N_p, 3) unit, outward
    panel_area_m2: np.ndarray  # (N_p,)
    pressure_pa: np.ndarray  # (N_psi, N_p) gauge

    @property
    def n_azimuth(self) -> int:
        return int(self.azimuth_rad.size)

    @property
    def n_panels(self) -> int:
        return int(self.panel_area_m2.size)

    def save_npz(self, path) -> None:
        np.savez(Path(path), **{f.name: np.asarray(getattr(self, f.name)) for f in fields(self)})

    @classmethod
    def load_npz(cls, path) -> "SurfacePressureData":
        with np.load(Path(path)) as data:
            missing = [f.name for f in fields(cls) if f.name not in data]
            if missing:
                raise ValueError(f"{path}: missing SurfacePressure field(s) {missing}")
            values = {f.name: data[f.name] for f in fields(cls)}
        values["n_chordwise"] = int(values["n_chordwise"])
        values["n_spanwise"] = int(values["n_spanwise"])
        return cls(**values)
