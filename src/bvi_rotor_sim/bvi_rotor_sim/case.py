"""Rotor case definition: YAML file -> validated RotorCase (SI inside).

A RotorCase holds one frozen section per top-level key of the case file (`case.rotor.radius_m` is
the file's `rotor: radius_m:`), so a key has one name in the file, in Python and in error messages.
Each field declares its kind and allowed range once (`_key`); loading, `replace` and the cache key
(`case_values`) all read those declarations.
"""
import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

CONFIG_DIR = Path(__file__).resolve().parent.parent / "config"
DEFAULT_CASE = CONFIG_DIR / "hart2_default.yaml"
COARSE_CASE = CONFIG_DIR / "hart2_coarse.yaml"
MAX_TIP_MACH = 0.9
INF = float("inf")
GUST_MODELS = ("indicial", "quasi_steady")
CORE_MODELS = ("vatistas", "rankine")


class CaseError(ValueError):
    """A case file value is missing, of the wrong type or out of its allowed range."""


def _key(kind, lo=None, hi=None, default=dataclasses.MISSING, choices=None):
    """A case-file key: kind (float, int, bool, str, floatlist2, floatlist3), inclusive bounds, allowed
    strings; without a default the key is required in the file."""
    return dataclasses.field(default=default, metadata={"kind": kind, "lo": lo, "hi": hi, "choices": choices})


@dataclass(frozen=True, kw_only=True)
class RotorSection:
    radius_m: float = _key("float", 0.1, 20.0)
    n_blades: int = _key("int", 1, 12)
    chord_m: float = _key("float", 1e-3, 2.0)
    twist_deg: float = _key("float", -30.0, 30.0)
    twist_reference_r_over_r: float = _key("float", 0.0, 1.0)
    root_cutout_m: float = _key("float", 0.0, INF)
    clamp_radius_m: float = _key("float", 0.0, INF)
    precone_deg: float = _key("float", -10.0, 10.0)
    omega_rad_s: float = _key("float", 1e-3, INF)


@dataclass(frozen=True, kw_only=True)
class FlightSection:
    advance_ratio: float = _key("float", 0.0, 0.5)
    descent_angle_deg: float = _key("float", -90.0, 90.0)
    shaft_tilt_deg: float = _key("float", -30.0, 30.0)


@dataclass(frozen=True, kw_only=True)
class AirSection:
    density_kg_m3: float = _key("float", 1e-3, 10.0)
    speed_of_sound_m_s: float = _key("float", 100.0, 1000.0)


@dataclass(frozen=True, kw_only=True)
class TrimSection:
    enabled: bool = _key("bool")
    thrust_n: float = _key("float", 0.0, INF)
    initial_controls_deg: tuple = _key("floatlist3", -30.0, 30.0)
    max_iterations: int = _key("int", 1, 200)
    thrust_tolerance_n: float = _key("float", 1e-9, INF)
    moment_tolerance_nm: float = _key("float", 1e-9, INF)


@dataclass(frozen=True, kw_only=True)
class AirfoilSection:
    name: str = _key("str")
    lift_slope_per_rad: float = _key("float", 1.0, 8.0)
    zero_lift_angle_deg: float = _key("float", -10.0, 10.0)
    cm0: float = _key("float", -0.2, 0.2)
    cd0: float = _key("float", 0.0, 0.2)


@dataclass(frozen=True, kw_only=True)
class SectionProperties:
    """The blade section, uniform along the flexible span (file key `section`)."""
    mass_kg_m: float = _key("float", 1e-6, INF)
    torsional_inertia_kg_m: float = _key("float", 1e-12, INF)
    flap_stiffness_n_m2: float = _key("float", 1e-6, INF)
    lag_stiffness_n_m2: float = _key("float", 1e-6, INF)
    torsion_stiffness_n_m2: float = _key("float", 1e-6, INF)
    elastic_axis_chord: float = _key("float", 0.0, 1.0)
    cg_offset_chord: float = _key("float", -0.5, 0.5)
    structural_damping_ratio: float = _key("float", 0.0, 0.5)


@dataclass(frozen=True, kw_only=True)
class StructureSection:
    n_flap_modes: int = _key("int", 1, 8)
    n_lag_modes: int = _key("int", 1, 8)
    n_torsion_modes: int = _key("int", 1, 8)
    n_quadrature: int = _key("int", 8, 200)


@dataclass(frozen=True, kw_only=True)
class DiscretisationSection:
    n_azimuth: int = _key("int", 8, 1440)
    n_radial: int = _key("int", 4, 400)


@dataclass(frozen=True, kw_only=True)
class ActuatorsSection:
    radius_m: tuple = _key("floatlist2", 0.0, INF)


@dataclass(frozen=True, kw_only=True)
class SolverSection:
    periodic_tolerance: float = _key("float", 1e-14, 1e-6)
    max_newton_iterations: int = _key("int", 1, 500)
    inflow_tolerance: float = _key("float", 1e-12, 1e-1)
    max_inflow_iterations: int = _key("int", 1, 500)


@dataclass(frozen=True, kw_only=True)
class BemSection:
    """The free-wake BEM's keys; `bem.free_wake.settings_from_case` builds BemSettings from this section."""
    n_chordwise_per_surface: int = _key("int", 2, 200)
    n_spanwise: int = _key("int", 2, 400)
    n_wake_spirals: float = _key("float", 0.1, 20.0)
    vortex_core_radius_m: float = _key("float", 1e-6, INF)
    # Replaces solver.inflow_tolerance when the inflow is the free-wake BEM.
    coupling_tolerance: float = _key("float", 1e-6, 0.2)
    # Wake relaxations per coupling pass from an existing wake.
    wake_iterations_per_pass: int = _key("int", 1, 100)
    # Free-wake gust (bem/free_wake.py, with aero.gust_model 'indicial'): wake of this age (deg) and older is
    # the gust; younger wake, the blade's own attached near wake, is the lifting-line correction at mid-strip
    # quarter chord. Choice: half the 4-blade spacing, so that every other blade's vortex is a gust.
    gust_min_age_deg: float = _key("float", 0.0, 360.0, 45.0)
    # Chordwise points of the gust average (thin-airfoil lift weighting (1 - cos theta) at Chebyshev
    # midpoints). Choice: 4, the vortex core (0.1 c) and the miss distances (0.25-1 c) span the chord.
    gust_chordwise_points: int = _key("int", 1, 32, 4)
    # Sub-steps per azimuth step over which the gust at the sections is averaged (a box filter of one step:
    # content above the step's Nyquist limit is attenuated before sampling, not folded back). Choice: 8.
    inflow_substeps: int = _key("int", 1, 64, 8)
    # The same for the older wake in the BEM boundary condition (the surface pressure of the acoustics).
    # Choice: 4 (about 4x the wake part of a BEM sweep; the section loads use 8).
    bc_substeps: int = _key("int", 1, 64, 4)
    # Vortex core at blade points (bem/settings.py): 'vatistas' (n = 2, smooth) or 'rankine' (the paper's).
    # Choice: Vatistas, growing with age from vortex_core_radius_m (Bhagwat & Leishman, Squire's parameter
    # a1 = 6.5e-5).
    core_model: str = _key("str", default="vatistas", choices=CORE_MODELS)
    core_growth: bool = _key("bool", default=True)
    # Roll-up of the trailed wake outboard of the peak loading into one tip vortex from this wake age (deg;
    # < 0: off, the paper's sheet), for the blade points and the markers' own convection alike (wake.roll_up;
    # 30 deg is the age by which free-vortex wake methods take the tip vortex as formed, Leishman, Principles
    # of Helicopter Aerodynamics, 2nd ed., Ch. 10). Choice: off unless the case file sets it; hart2_default.yaml
    # sets 30 (its BVI events then lie where HART II has them, docs/AIRLOADS.md). hart2_coarse.yaml keeps the
    # sheet: its own wake does not converge rolled up (30 passes, inflow change cycling 0.2-0.4, measured
    # 2026-12-18), and the quick demo and CI run on it.
    rollup_age_deg: float = _key("float", -1.0, 360.0, -1.0)
    # Wake convergence against the core: markers' RMS change per iteration (first revolution of age) at most
    # this fraction of vortex_core_radius_m. Choice: 0.2, the miss distances then settle to a fifth of the
    # core that shapes the BVI pulse (5e-3 R alone is 0.83 of a 0.1 c core here); 0: off.
    wake_tolerance_core_fraction: float = _key("float", 0.0, 10.0, 0.2)
    # ... measured over the first revolution's markers over the disc (within one chord outside the tip circle,
    # where blades meet them: 'disc') or over all of them ('first_revolution'). Choice: 'disc': downstream of the
    # disc the strongest tip vortices drift ~2e-3 R per iteration without settling and no blade meets them
    # (bem/settings.py, docs/AIRLOADS.md).
    wake_tolerance_core_region: str = _key("str", default="disc", choices=("disc", "first_revolution"))


@dataclass(frozen=True, kw_only=True)
class HhcSection:
    """Higher-harmonic root pitch (HHC) added to the trim controls: theta_HHC = A cos(n psi - phase), the
    convention of the HART II test (3/rev, 0.8 deg; phase 300 deg "minimum noise", 180 deg "minimum
    vibration"). Choice: A = 0 by default, the uncontrolled baseline."""
    harmonic: int = _key("int", 1, 20, 3)
    amplitude_deg: float = _key("float", 0.0, 5.0, 0.0)
    phase_deg: float = _key("float", 0.0, 360.0, 0.0)

    def pitch_rad(self, psi_rad, omega_rad_s):
        """(theta, dtheta/dt, d2theta/dt2) of the HHC root pitch A cos(n psi - phase) at azimuths psi_rad."""
        a, n = np.deg2rad(self.amplitude_deg), self.harmonic
        arg = n * np.asarray(psi_rad) - np.deg2rad(self.phase_deg)
        w = n * omega_rad_s
        return a * np.cos(arg), -a * w * np.sin(arg), -a * w * w * np.cos(arg)


@dataclass(frozen=True, kw_only=True)
class EnvelopeSection:
    """The rotor's own actuation envelope (envelope.py), checked by the rotor node on every command whatever
    the controller's limits say."""
    # Choice: 400 N m peak per actuator, a third above the controller's safety.max_torque_nm (300), so a
    # working controller is never refused; the change from one command to the next 800 N m (= twice the
    # peak: no limit beyond the peak unless a case file sets one).
    max_torque_nm: float = _key("float", 1e-3, 1e6, 400.0)
    max_torque_change_nm: float = _key("float", 1e-3, 2e6, 800.0)
    # Checked on the solution of each command (envelope.solution_violation): the tip twist change from the
    # uncontrolled revolution (3 deg: a command at the controller's limits changes it by at most 2.0 deg
    # peak-to-peak, BENCHMARKS.md), the periodicity residual of a solve that did not settle (1e-3; converged
    # solutions reach 1e-10 and below) and the wall time of the solve (1800 s: a command at the limits takes
    # 75-90 s on 2 cores, the 50 N m 24/rev stress case 305 s).
    max_twist_change_deg: float = _key("float", 1e-3, 90.0, 3.0)
    max_solve_residual: float = _key("float", 1e-12, 1.0, 1e-3)
    max_solve_wall_s: float = _key("float", 1.0, 1e6, 1800.0)


@dataclass(frozen=True, kw_only=True)
class AeroSection:
    # How the wake-induced velocity enters the sectional loads (AeroelasticBlade.set_inflow): 'indicial'
    # (circulatory only, Wagner-lagged, chordwise-averaged gust from the free wake) or 'quasi_steady' (the
    # paper's Greenberg with C = 1 and apparent mass on the induced velocity). Choice: 'indicial', because
    # a gust is no motion of the section: quasi-steady + apparent mass rises with frequency where the gust
    # response falls (Sears), and overstated the 30-60/rev BVI loads 3-5x (docs/AIRLOADS.md).
    # PAPER_AIRLOADS gives the paper's model back.
    gust_model: str = _key("str", default="indicial", choices=GUST_MODELS)


@dataclass(frozen=True, kw_only=True)
class RotorCase:
    name: str  # the file's case_name
    rotor: RotorSection
    flight: FlightSection
    air: AirSection
    trim: TrimSection
    airfoil: AirfoilSection
    section: SectionProperties
    structure: StructureSection
    discretisation: DiscretisationSection
    actuators: ActuatorsSection
    solver: SolverSection
    bem: BemSection
    hhc: HhcSection = HhcSection()
    envelope: EnvelopeSection = EnvelopeSection()
    aero: AeroSection = AeroSection()
    source: str = "<memory>"

    def replace(self, name=None, **sections) -> "RotorCase":
        """A copy with some keys changed, validated again: case.replace(trim={"enabled": False}, bem={...})."""
        changes = {} if name is None else {"name": name}
        for sec, values in sections.items():
            if sec not in SECTIONS:
                raise CaseError(f"{self.source}: unknown section '{sec}' (allowed: {sorted(SECTIONS)})")
            checked = {}
            for key, value in values.items():
                f = _section_fields(sec).get(key)
                if f is None:
                    raise CaseError(f"{self.source}: unknown key '{sec}.{key}' "
                                    f"(allowed: {sorted(_section_fields(sec))})")
                checked[key] = _check_value(value, f"{sec}.{key}", f.metadata, self.source)
            changes[sec] = dataclasses.replace(getattr(self, sec), **checked)
        new = dataclasses.replace(self, **changes)
        _check_consistency(new, new.source)
        return new

    @property
    def precone_rad(self) -> float:
        return np.deg2rad(self.rotor.precone_deg)

    @property
    def shaft_tilt_rad(self) -> float:
        return np.deg2rad(self.flight.shaft_tilt_deg)

    @property
    def tip_speed_m_s(self) -> float:
        return self.rotor.omega_rad_s * self.rotor.radius_m

    @property
    def tip_mach(self) -> float:
        """Hover tip Mach number."""
        return self.tip_speed_m_s / self.air.speed_of_sound_m_s

    @property
    def advancing_tip_mach(self) -> float:
        return self.tip_mach * (1.0 + self.flight.advance_ratio)

    @property
    def flight_speed_m_s(self) -> float:
        # mu = V cos(alpha_s) / (Omega R): the advance ratio is the in-plane component (shaft axes).
        return self.flight.advance_ratio * self.tip_speed_m_s / np.cos(self.shaft_tilt_rad)

    @property
    def freestream_velocity_m_s(self) -> np.ndarray:
        """Velocity of the air relative to the hub, hub axes (x aft, z up along the shaft).

        Choice: as in the HART II tunnel test the 6 deg descent is represented by the shaft
        tilt relative to the flight path, so the free stream is tilted by alpha_s only
        (backward tilt -> air enters the disk from below)."""
        a = self.shaft_tilt_rad
        return self.flight_speed_m_s * np.array([np.cos(a), 0.0, np.sin(a)])

    @property
    def disk_area_m2(self) -> float:
        return np.pi * self.rotor.radius_m ** 2

    @property
    def solidity(self) -> float:
        return self.rotor.n_blades * self.rotor.chord_m / (np.pi * self.rotor.radius_m)

    @property
    def initial_controls_rad(self) -> np.ndarray:
        return np.deg2rad(np.asarray(self.trim.initial_controls_deg, dtype=float))


# Section name (the file's top-level key) -> its class, in file order.
SECTIONS = {f.name: f.type for f in dataclasses.fields(RotorCase) if f.name not in ("name", "source")}

# The BVI airload model of docs/AIRLOADS.md (the default) and the paper's model, as sections:
# case.replace(**PAPER_AIRLOADS), or the same keys in a case file (aero.gust_model: quasi_steady,
# bem.core_model: rankine, bem.core_growth: false, bem.wake_tolerance_core_fraction: 0).
GUST_AIRLOADS = dict(aero=dict(gust_model="indicial"),
                     bem=dict(core_model="vatistas", core_growth=True, wake_tolerance_core_fraction=0.2,
                              rollup_age_deg=30.0))
PAPER_AIRLOADS = dict(aero=dict(gust_model="quasi_steady"),
                      bem=dict(core_model="rankine", core_growth=False, wake_tolerance_core_fraction=0.0,
                               rollup_age_deg=-1.0))


def _section_fields(sec):
    return {f.name: f for f in dataclasses.fields(SECTIONS[sec])}


def _check_value(value, path, spec, source):
    kind, lo, hi, choices = spec["kind"], spec["lo"], spec["hi"], spec["choices"]

    def bad(why):
        return CaseError(f"{source}: key '{path}' = {value!r}: {why}")

    if kind == "str":
        if not isinstance(value, str) or not value:
            raise bad("expected a non-empty string")
        if choices is not None and value not in choices:
            raise bad(f"allowed {list(choices)}")
        return value
    if kind == "bool":
        if not isinstance(value, bool):
            raise bad("expected true or false")
        return value
    if kind.startswith("floatlist"):
        n = int(kind[-1])
        if not isinstance(value, (list, tuple)) or len(value) != n:
            raise bad(f"expected a list of {n} numbers")
        return tuple(_check_value(v, path, dict(spec, kind="float"), source) for v in value)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise bad(f"expected a number in [{lo}, {hi}]")
    if kind == "int":
        if int(value) != value:
            raise bad("expected an integer")
        value = int(value)
    else:
        value = float(value)
    if not np.isfinite(value) or value < lo or value > hi:
        raise bad(f"out of the allowed range [{lo}, {hi}]")
    return value


def _check_consistency(case, source):
    def bad(key, value, why):
        raise CaseError(f"{source}: key '{key}' = {value!r}: {why}")

    rotor = case.rotor
    if case.advancing_tip_mach > MAX_TIP_MACH:
        bad("rotor.omega_rad_s", rotor.omega_rad_s,
            f"advancing tip Mach {case.advancing_tip_mach:.3f} exceeds {MAX_TIP_MACH} "
            "(quasi-steady compressible theory invalid); allowed omega_rad_s <= "
            f"{MAX_TIP_MACH * case.air.speed_of_sound_m_s / (rotor.radius_m * (1 + case.flight.advance_ratio)):.2f}")
    if not rotor.clamp_radius_m < rotor.root_cutout_m < rotor.radius_m:
        bad("rotor.root_cutout_m", rotor.root_cutout_m,
            f"must lie in (clamp_radius_m = {rotor.clamp_radius_m}, radius_m = {rotor.radius_m})")
    for k, r in enumerate(case.actuators.radius_m):
        if not rotor.root_cutout_m <= r <= rotor.radius_m:
            bad(f"actuators.radius_m[{k}]", r,
                f"must lie in [root_cutout_m = {rotor.root_cutout_m}, radius_m = {rotor.radius_m}]")
    n_azimuth = case.discretisation.n_azimuth
    if n_azimuth % rotor.n_blades:
        bad("discretisation.n_azimuth", n_azimuth, f"must be a multiple of n_blades = {rotor.n_blades}")
    if n_azimuth % 2:
        bad("discretisation.n_azimuth", n_azimuth, "must be even")
    sec = case.section
    if sec.torsional_inertia_kg_m <= sec.mass_kg_m * (sec.cg_offset_chord * rotor.chord_m) ** 2:
        bad("section.torsional_inertia_kg_m", sec.torsional_inertia_kg_m,
            "must exceed mass_kg_m * (cg offset)^2 (positive inertia about the centre of gravity)")


def case_from_dict(data: dict, source: str = "<dict>") -> RotorCase:
    if not isinstance(data, dict):
        raise CaseError(f"{source}: expected a mapping at the top level")
    known = {"case_name"} | {f"{sec}.{k}" for sec in SECTIONS for k in _section_fields(sec)}
    _reject_unknown(data, "", known, source)
    if "case_name" not in data:
        raise CaseError(f"{source}: missing key 'case_name'")
    values = {"name": _check_value(data["case_name"], "case_name", _key("str").metadata, source)}
    for sec in SECTIONS:
        given = data.get(sec, {})
        kw = {}
        for key, f in _section_fields(sec).items():
            path = f"{sec}.{key}"
            if key in given:
                kw[key] = _check_value(given[key], path, f.metadata, source)
            elif f.default is dataclasses.MISSING:
                raise CaseError(f"{source}: missing key '{path}'")
        values[sec] = SECTIONS[sec](**kw)
    case = RotorCase(**values, source=str(source))
    _check_consistency(case, source)
    return case


def _reject_unknown(node, prefix, known, source):
    for key, value in node.items():
        path = f"{prefix}{key}"
        if isinstance(value, dict):
            _reject_unknown(value, path + ".", known, source)
        elif path not in known:
            raise CaseError(f"{source}: unknown key '{path}' (allowed: {sorted(known)})")


def case_values(case) -> dict:
    """Every key of a case except its source path, nested as in the file, JSON-ready (tuples as lists):
    the part of a cache key that covers the case."""
    def plain(v):
        return {k: plain(x) for k, x in v.items()} if isinstance(v, dict) else list(v) if isinstance(v, tuple) else v
    return {k: plain(v) for k, v in dataclasses.asdict(case).items() if k != "source"}


def load_case(path=None) -> RotorCase:
    """Load and validate a case file (default: config/hart2_default.yaml)."""
    path = Path(path) if path is not None else DEFAULT_CASE
    if not path.is_file():
        raise CaseError(f"{path}: case file not found")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise CaseError(f"{path}: not valid YAML: {' '.join(str(exc).split())}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise CaseError(f"{path}: not a readable YAML text file ({type(exc).__name__})") from None
    return case_from_dict(data, str(path))
