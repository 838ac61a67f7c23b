"""Rotor case definition: YAML file -> validated RotorCase (SI inside)."""
import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

CONFIG_DIR = Path(__file__).resolve().parent.parent / "config"
DEFAULT_CASE = CONFIG_DIR / "hart2_default.yaml"
COARSE_CASE = CONFIG_DIR / "hart2_coarse.yaml"
MAX_TIP_MACH = 0.9


class CaseError(ValueError):
    """A case file value is missing, of the wrong type or out of its allowed range."""


INF = float("inf")
# (yaml path, field, kind, lower, upper); bounds inclusive; kind: float, int, bool, str, floatlist2, floatlist3
_SPEC = [
    ("case_name", "name", "str", None, None),
    ("rotor.radius_m", "radius_m", "float", 0.1, 20.0),
    ("rotor.n_blades", "n_blades", "int", 1, 12),
    ("rotor.chord_m", "chord_m", "float", 1e-3, 2.0),
    ("rotor.twist_deg", "twist_deg", "float", -30.0, 30.0),
    ("rotor.twist_reference_r_over_r", "twist_reference", "float", 0.0, 1.0),
    ("rotor.root_cutout_m", "root_cutout_m", "float", 0.0, INF),
    ("rotor.clamp_radius_m", "clamp_radius_m", "float", 0.0, INF),
    ("rotor.precone_deg", "precone_deg", "float", -10.0, 10.0),
    ("rotor.omega_rad_s", "omega_rad_s", "float", 1e-3, INF),
    ("flight.advance_ratio", "advance_ratio", "float", 0.0, 0.5),
    ("flight.descent_angle_deg", "descent_angle_deg", "float", -90.0, 90.0),
    ("flight.shaft_tilt_deg", "shaft_tilt_deg", "float", -30.0, 30.0),
    ("air.density_kg_m3", "density_kg_m3", "float", 1e-3, 10.0),
    ("air.speed_of_sound_m_s", "speed_of_sound_m_s", "float", 100.0, 1000.0),
    ("trim.enabled", "trim_enabled", "bool", None, None),
    ("trim.thrust_n", "thrust_target_n", "float", 0.0, INF),
    ("trim.initial_controls_deg", "initial_controls_deg", "floatlist3", -30.0, 30.0),
    ("trim.max_iterations", "trim_max_iterations", "int", 1, 200),
    ("trim.thrust_tolerance_n", "trim_thrust_tolerance_n", "float", 1e-9, INF),
    ("trim.moment_tolerance_nm", "trim_moment_tolerance_nm", "float", 1e-9, INF),
    ("airfoil.name", "airfoil_name", "str", None, None),
    ("airfoil.lift_slope_per_rad", "lift_slope_per_rad", "float", 1.0, 8.0),
    ("airfoil.zero_lift_angle_deg", "zero_lift_angle_deg", "float", -10.0, 10.0),
    ("airfoil.cm0", "cm0", "float", -0.2, 0.2),
    ("airfoil.cd0", "cd0", "float", 0.0, 0.2),
    ("section.mass_kg_m", "mass_kg_m", "float", 1e-6, INF),
    ("section.torsional_inertia_kg_m", "torsional_inertia_kg_m", "float", 1e-12, INF),
    ("section.flap_stiffness_n_m2", "flap_stiffness_n_m2", "float", 1e-6, INF),
    ("section.lag_stiffness_n_m2", "lag_stiffness_n_m2", "float", 1e-6, INF),
    ("section.torsion_stiffness_n_m2", "torsion_stiffness_n_m2", "float", 1e-6, INF),
    ("section.elastic_axis_chord", "elastic_axis_chord", "float", 0.0, 1.0),
    ("section.cg_offset_chord", "cg_offset_chord", "float", -0.5, 0.5),
    ("section.structural_damping_ratio", "structural_damping_ratio", "float", 0.0, 0.5),
    ("structure.n_flap_modes", "n_flap_modes", "int", 1, 8),
    ("structure.n_lag_modes", "n_lag_modes", "int", 1, 8),
    ("structure.n_torsion_modes", "n_torsion_modes", "int", 1, 8),
    ("structure.n_quadrature", "n_quadrature", "int", 8, 200),
    ("discretisation.n_azimuth", "n_azimuth", "int", 8, 1440),
    ("discretisation.n_radial", "n_radial", "int", 4, 400),
    ("actuators.radius_m", "actuator_radius_m", "floatlist2", 0.0, INF),
    ("solver.periodic_tolerance", "periodic_tolerance", "float", 1e-14, 1e-6),
    ("solver.max_newton_iterations", "max_newton_iterations", "int", 1, 500),
    ("solver.inflow_tolerance", "inflow_tolerance", "float", 1e-12, 1e-1),
    ("solver.max_inflow_iterations", "max_inflow_iterations", "int", 1, 500),
    ("bem.n_chordwise_per_surface", "bem_n_chordwise", "int", 2, 200),
    ("bem.n_spanwise", "bem_n_spanwise", "int", 2, 400),
    ("bem.n_wake_spirals", "bem_n_wake_spirals", "float", 0.1, 20.0),
    ("bem.vortex_core_radius_m", "bem_vortex_core_radius_m", "float", 1e-6, INF),
    ("bem.coupling_tolerance", "bem_coupling_tolerance", "float", 1e-6, 0.2),
    ("bem.wake_iterations_per_pass", "bem_wake_iterations_per_pass", "int", 1, 100),
]
# Optional keys: (yaml path, field, kind, lower, upper, default when the file has no such key).
_OPTIONAL = [
    # Higher-harmonic root pitch (HHC) added to the trim controls: theta_HHC = A cos(n psi - phase), the
    # convention of the HART II test (3/rev, 0.8 deg; phase 300 deg "minimum noise", 180 deg "minimum
    # vibration"). Choice: A = 0 by default, the uncontrolled baseline.
    ("hhc.harmonic", "hhc_harmonic", "int", 1, 20, 3),
    ("hhc.amplitude_deg", "hhc_amplitude_deg", "float", 0.0, 5.0, 0.0),
    ("hhc.phase_deg", "hhc_phase_deg", "float", 0.0, 360.0, 0.0),
    # The rotor's own actuation envelope (envelope.py), checked by the rotor node on every command whatever
    # the controller's limits say. Choice: 400 N m peak per actuator, a third above the controller's
    # safety.max_torque_nm (300), so a working controller is never refused; the change from one command to
    # the next 800 N m (= twice the peak: no limit beyond the peak unless a case file sets one).
    ("envelope.max_torque_nm", "envelope_max_torque_nm", "float", 1e-3, 1e6, 400.0),
    ("envelope.max_torque_change_nm", "envelope_max_torque_change_nm", "float", 1e-3, 2e6, 800.0),
    # Checked on the solution of each command (envelope.solution_violation): the tip twist change from the
    # uncontrolled revolution (3 deg: a command at the controller's limits changes it by at most 2.0 deg
    # peak-to-peak, BENCHMARKS.md), the periodicity residual of a solve that did not settle (1e-3; converged
    # solutions reach 1e-10 and below) and the wall time of the solve (1800 s: a command at the limits takes
    # 75-90 s on 2 cores, the 50 N m 24/rev stress case 305 s).
    ("envelope.max_twist_change_deg", "envelope_max_twist_change_deg", "float", 1e-3, 90.0, 3.0),
    ("envelope.max_solve_residual", "envelope_max_solve_residual", "float", 1e-12, 1.0, 1e-3),
    ("envelope.max_solve_wall_s", "envelope_max_solve_wall_s", "float", 1.0, 1e6, 1800.0),
    # How the wake-induced velocity enters the sectional loads (AeroelasticBlade.set_inflow): 'indicial'
    # (circulatory only, Wagner-lagged, chordwise-averaged gust from the free wake) or 'quasi_steady' (the
    # paper's Greenberg with C = 1 and apparent mass on the induced velocity). Choice: 'indicial', because
    # a gust is no motion of the section: quasi-steady + apparent mass rises with frequency where the gust
    # response falls (Sears), and overstated the 30-60/rev BVI loads 3-5x (docs/AIRLOADS.md).
    # PAPER_AIRLOADS gives the paper's model back.
    ("aero.gust_model", "gust_model", "str", None, None, "indicial"),
    # Free-wake gust (bem/free_wake.py, with gust_model 'indicial'): wake of this age (deg) and older is the
    # gust; younger wake, the blade's own attached near wake, is the lifting-line correction at mid-strip
    # quarter chord. Choice: half the 4-blade spacing, so that every other blade's vortex is a gust.
    ("bem.gust_min_age_deg", "bem_gust_min_age_deg", "float", 0.0, 360.0, 45.0),
    # Chordwise points of the gust average (thin-airfoil lift weighting (1 - cos theta) at Chebyshev
    # midpoints). Choice: 4, the vortex core (0.1 c) and the miss distances (0.25-1 c) span the chord.
    ("bem.gust_chordwise_points", "bem_gust_chordwise_points", "int", 1, 32, 4),
    # Sub-steps per azimuth step over which the gust at the sections is averaged (a box filter of one step:
    # content above the step's Nyquist limit is attenuated before sampling, not folded back). Choice: 8.
    ("bem.inflow_substeps", "bem_inflow_substeps", "int", 1, 64, 8),
    # The same for the older wake in the BEM boundary condition (the surface pressure of the acoustics).
    # Choice: 4 (about 4x the wake part of a BEM sweep; the section loads use 8).
    ("bem.bc_substeps", "bem_bc_substeps", "int", 1, 64, 4),
    # Vortex core at blade points (bem/settings.py): 'vatistas' (n = 2, smooth) or 'rankine' (the paper's).
    # Choice: Vatistas, growing with age from bem.vortex_core_radius_m (Bhagwat & Leishman, Squire's
    # parameter a1 = 6.5e-5).
    ("bem.core_model", "bem_core_model", "str", None, None, "vatistas"),
    ("bem.core_growth", "bem_core_growth", "bool", None, None, True),
    # Roll-up of the trailed wake at blade points into one tip vortex from this age (deg; < 0: off). Choice:
    # off. Measured (coarse case, 30 deg): the blades meet the full-strength vortex at the centroid of markers
    # that did not roll up themselves (their self-convection is unchanged), the coupling stops converging
    # (30 passes) and the >= 10/rev peak-to-peak grows to 0.61 / 0.20; without it 6 passes, 0.031 / 0.029.
    ("bem.rollup_age_deg", "bem_rollup_age_deg", "float", -1.0, 360.0, -1.0),
    # Wake convergence against the core: markers' RMS change per iteration (first revolution of age) at most
    # this fraction of bem.vortex_core_radius_m. Choice: 0.2, the miss distances then settle to a fifth of
    # the core that shapes the BVI pulse (5e-3 R alone is 0.83 of a 0.1 c core here); 0: off.
    ("bem.wake_tolerance_core_fraction", "bem_wake_tolerance_core_fraction", "float", 0.0, 10.0, 0.2),
]
# The BVI airload model of docs/AIRLOADS.md (the default) and the paper's model, as RotorCase fields:
# case.replace(**PAPER_AIRLOADS), or the same keys in a case file (aero.gust_model: quasi_steady,
# bem.core_model: rankine, bem.core_growth: false, bem.wake_tolerance_core_fraction: 0).
GUST_AIRLOADS = dict(gust_model="indicial", bem_core_model="vatistas", bem_core_growth=True,
                     bem_wake_tolerance_core_fraction=0.2)
PAPER_AIRLOADS = dict(gust_model="quasi_steady", bem_core_model="rankine", bem_core_growth=False,
                      bem_wake_tolerance_core_fraction=0.0)
GUST_MODELS = ("indicial", "quasi_steady")


@dataclass(frozen=True)
class RotorCase:
    name: str
    radius_m: float
    n_blades: int
    chord_m: float
    twist_deg: float
    twist_reference: float
    root_cutout_m: float
    clamp_radius_m: float
    precone_deg: float
    omega_rad_s: float
    advance_ratio: float
    descent_angle_deg: float
    shaft_tilt_deg: float
    density_kg_m3: float
    speed_of_sound_m_s: float
    trim_enabled: bool
    thrust_target_n: float
    initial_controls_deg: tuple
    trim_max_iterations: int
    trim_thrust_tolerance_n: float
    trim_moment_tolerance_nm: float
    airfoil_name: str
    lift_slope_per_rad: float
    zero_lift_angle_deg: float
    cm0: float
    cd0: float
    mass_kg_m: float
    torsional_inertia_kg_m: float
    flap_stiffness_n_m2: float
    lag_stiffness_n_m2: float
    torsion_stiffness_n_m2: float
    elastic_axis_chord: float
    cg_offset_chord: float
    structural_damping_ratio: float
    n_flap_modes: int
    n_lag_modes: int
    n_torsion_modes: int
    n_quadrature: int
    n_azimuth: int
    n_radial: int
    actuator_radius_m: tuple
    periodic_tolerance: float
    max_newton_iterations: int
    inflow_tolerance: float
    max_inflow_iterations: int
    bem_n_chordwise: int
    bem_n_spanwise: int
    bem_n_wake_spirals: float
    bem_vortex_core_radius_m: float
    bem_coupling_tolerance: float  # replaces inflow_tolerance when the inflow is the free-wake BEM
    bem_wake_iterations_per_pass: int  # wake relaxations per coupling pass from an existing wake
    hhc_harmonic: int = 3
    hhc_amplitude_deg: float = 0.0
    hhc_phase_deg: float = 0.0
    envelope_max_torque_nm: float = 400.0
    envelope_max_torque_change_nm: float = 800.0
    envelope_max_twist_change_deg: float = 3.0
    envelope_max_solve_residual: float = 1e-3
    envelope_max_solve_wall_s: float = 1800.0
    gust_model: str = "indicial"
    bem_gust_min_age_deg: float = 45.0
    bem_gust_chordwise_points: int = 4
    bem_inflow_substeps: int = 8
    bem_bc_substeps: int = 4
    bem_core_model: str = "vatistas"
    bem_core_growth: bool = True
    bem_rollup_age_deg: float = -1.0
    bem_wake_tolerance_core_fraction: float = 0.2
    source: str = "<memory>"

    def replace(self, **changes) -> "RotorCase":
        """A copy with some fields changed, validated again."""
        new = dataclasses.replace(self, **changes)
        _check_consistency(new, new.source)
        return new

    @property
    def precone_rad(self) -> float:
        return np.deg2rad(self.precone_deg)

    @property
    def shaft_tilt_rad(self) -> float:
        return np.deg2rad(self.shaft_tilt_deg)

    @property
    def tip_speed_m_s(self) -> float:
        return self.omega_rad_s * self.radius_m

    @property
    def tip_mach(self) -> float:
        """Hover tip Mach number."""
        return self.tip_speed_m_s / self.speed_of_sound_m_s

    @property
    def advancing_tip_mach(self) -> float:
        return self.tip_mach * (1.0 + self.advance_ratio)

    @property
    def flight_speed_m_s(self) -> float:
        # mu = V cos(alpha_s) / (Omega R): the advance ratio is the in-plane component (shaft axes).
        return self.advance_ratio * self.tip_speed_m_s / np.cos(self.shaft_tilt_rad)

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
        return np.pi * self.radius_m ** 2

    @property
    def solidity(self) -> float:
        return self.n_blades * self.chord_m / (np.pi * self.radius_m)

    def hhc_pitch_rad(self, psi_rad, omega_rad_s):
        """(theta, dtheta/dt, d2theta/dt2) of the HHC root pitch A cos(n psi - phase) at azimuths psi_rad."""
        a, n = np.deg2rad(self.hhc_amplitude_deg), self.hhc_harmonic
        arg = n * np.asarray(psi_rad) - np.deg2rad(self.hhc_phase_deg)
        w = n * omega_rad_s
        return a * np.cos(arg), -a * w * np.sin(arg), -a * w * w * np.cos(arg)

    @property
    def initial_controls_rad(self) -> np.ndarray:
        return np.deg2rad(np.asarray(self.initial_controls_deg, dtype=float))


def _get(data, path, source):
    node = data
    for part in path.split("."):
        if not isinstance(node, dict) or part not in node:
            raise CaseError(f"{source}: missing key '{path}'")
        node = node[part]
    return node


def _check_value(value, path, kind, lo, hi, source):
    def bad(why):
        return CaseError(f"{source}: key '{path}' = {value!r}: {why}")

    if kind == "str":
        if not isinstance(value, str) or not value:
            raise bad("expected a non-empty string")
        return value
    if kind == "bool":
        if not isinstance(value, bool):
            raise bad("expected true or false")
        return value
    if kind.startswith("floatlist"):
        n = int(kind[-1])
        if not isinstance(value, (list, tuple)) or len(value) != n:
            raise bad(f"expected a list of {n} numbers")
        return tuple(_check_value(v, path, "float", lo, hi, source) for v in value)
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

    if case.advancing_tip_mach > MAX_TIP_MACH:
        bad("rotor.omega_rad_s", case.omega_rad_s,
            f"advancing tip Mach {case.advancing_tip_mach:.3f} exceeds {MAX_TIP_MACH} "
            "(quasi-steady compressible theory invalid); allowed omega_rad_s <= "
            f"{MAX_TIP_MACH * case.speed_of_sound_m_s / (case.radius_m * (1 + case.advance_ratio)):.2f}")
    if not case.clamp_radius_m < case.root_cutout_m < case.radius_m:
        bad("rotor.root_cutout_m", case.root_cutout_m,
            f"must lie in (clamp_radius_m = {case.clamp_radius_m}, radius_m = {case.radius_m})")
    for k, r in enumerate(case.actuator_radius_m):
        if not case.root_cutout_m <= r <= case.radius_m:
            bad(f"actuators.radius_m[{k}]", r,
                f"must lie in [root_cutout_m = {case.root_cutout_m}, radius_m = {case.radius_m}]")
    if case.n_azimuth % case.n_blades:
        bad("discretisation.n_azimuth", case.n_azimuth,
            f"must be a multiple of n_blades = {case.n_blades}")
    if case.n_azimuth % 2:
        bad("discretisation.n_azimuth", case.n_azimuth, "must be even")
    if case.gust_model not in GUST_MODELS:
        bad("aero.gust_model", case.gust_model, f"allowed {list(GUST_MODELS)}")
    if case.bem_core_model not in ("vatistas", "rankine"):
        bad("bem.core_model", case.bem_core_model, "allowed ['vatistas', 'rankine']")
    if case.torsional_inertia_kg_m <= case.mass_kg_m * (case.cg_offset_chord * case.chord_m) ** 2:
        bad("section.torsional_inertia_kg_m", case.torsional_inertia_kg_m,
            "must exceed mass_kg_m * (cg offset)^2 (positive inertia about the centre of gravity)")


def case_from_dict(data: dict, source: str = "<dict>") -> RotorCase:
    if not isinstance(data, dict):
        raise CaseError(f"{source}: expected a mapping at the top level")
    known = {p for p, *_ in _SPEC} | {p for p, *_ in _OPTIONAL}
    _reject_unknown(data, "", known, source)
    values = {}
    for path, field, kind, lo, hi in _SPEC:
        values[field] = _check_value(_get(data, path, source), path, kind, lo, hi, source)
    for path, field, kind, lo, hi, default in _OPTIONAL:
        try:
            raw = _get(data, path, source)
        except CaseError:
            raw = default
        values[field] = _check_value(raw, path, kind, lo, hi, source)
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
    """Every field of a case except its source path, JSON-ready (tuples as lists): the part of a cache key
    that covers the case."""
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(case).items() if k != "source"}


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
