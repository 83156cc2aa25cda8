"""The method's step 1: similarity parameters and the rule-of-thumb initial guess.

Subscript 1 = candidate (lightweight), 2 = reference (full weight),
I_cm = I - m x_cm^2. The ratios (docs/method.md, Eqs. 12-19) are
evaluated along the reference trajectory with the physics core's own load
model (rv6dof.loads), so they use exactly the FMU's aerodynamics:

    (12) x_cm1 = x_cm2                      (13) Ixx1 / I_cm1 = Ixx2 / I_cm2
    (14-16) F_A / m equal on each axis      (17) M_Ax / Ixx equal
    (18) (M_Ay + x_cm F_Az) / I_cm equal    (19) (M_Az - x_cm F_Ay) / I_cm equal

Initial guess: mass at its upper bound; transverse inertia at its upper bound
(at that mass); centre of mass as far aft as keeps the static margin at the
lowest altitude of the window >= the configured minimum; Ixx from the matched
inertia ratio (Eq. 13); each clipped to its bounds.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rv6dof.assembly import ATMOSPHERE_FILE, flight_model, load_tables, with_defaults
from rv6dof.loads import air_data_and_loads
from rv6dof.model import FlightModel
from rv6dof.vehicle import MassProperties

from ..config.parameters import DESIGN_PARAMETERS
from ..config.scenario import Scenario
from ..fmi.master import Trajectory
from ..paths import ATMOSPHERE_TABLE, DEFAULT_AERO_DATABASE
from .design_space import DesignSpace
from .evaluation import Evaluator

MATCH_TOLERANCE = 0.05
"""A ratio within 5 % of 1 (or a difference within 0.05 m of 0) counts as matched."""


@dataclass(frozen=True)
class Ratio:
    """One similarity condition: candidate side over reference side along the trajectory."""

    equation: str
    description: str
    median: float
    low: float
    high: float
    target: float = 1.0   # the value that means "matched" (0 for a difference)

    @property
    def matched(self) -> bool:
        return (abs(self.low - self.target) <= MATCH_TOLERANCE
                and abs(self.high - self.target) <= MATCH_TOLERANCE)


@dataclass(frozen=True)
class Rule:
    """The value a rule of thumb gave one design parameter (SI), and why ("fixed ..." when not free)."""

    parameter: str
    value: float
    reason: str


@dataclass(frozen=True)
class SimilarityGuess:
    """The rules of thumb's design (SI), each rule, the similarity ratios it reaches along the
    reference, and what the x_cm rule read: x_cp at the reference's last sample (m from o), that
    sample's altitude (m) and the vehicle's length (m)."""

    design: dict
    rules: tuple[Rule, ...]
    ratios: tuple[Ratio, ...]
    x_cp_low: float
    low_altitude_m: float
    vehicle_length: float

    @property
    def unmatched(self) -> tuple[Ratio, ...]:
        return tuple(r for r in self.ratios if not r.matched)


def load_model(resources: Path, parameters: dict) -> FlightModel:
    """The physics core's model for a component, from the FMU's own resources
    (the core's one assembly: the FMU's defaults and tables)."""
    values = with_defaults(parameters)
    if not (resources / ATMOSPHERE_FILE).is_file():
        # the native FMU packs text versions of the same tables: read their sources
        resources = ATMOSPHERE_TABLE.parent
        values["aero_database"] = values["aero_database"] or str(DEFAULT_AERO_DATABASE)
    atmosphere, aero = load_tables(resources, values["aero_database"], values["atmosphere"])
    return flight_model(values, atmosphere, aero)


def loads_along(target: Trajectory, model: FlightModel) -> np.ndarray:
    """(n, 6) aerodynamic loads (F_Ax, F_Ay, F_Az, M_Ax, M_Ay, M_Az) about o on the target's states."""
    return np.array([air_data_and_loads(-s[2], s[5], s[6], s[7], s[8], s[9], s[10], 0.0, model)[:6]
                     for s in target.states])


def _ratio(equation, description, series, target=1.0) -> Ratio:
    series = np.asarray(series, dtype=float)
    finite = series[np.isfinite(series)]
    if finite.size == 0:
        return Ratio(equation, description, float("nan"), float("nan"), float("nan"), target)
    return Ratio(equation, description, float(np.median(finite)), float(finite.min()),
                 float(finite.max()), target)


def similarity_ratios(candidate: MassProperties, reference: MassProperties,
                      loads: np.ndarray) -> tuple[Ratio, ...]:
    """The ratios of Eqs. 12-19 for a candidate, candidate side over reference side."""
    f_x, f_y, f_z, m_x, m_y, m_z = loads.T
    c, r = candidate, reference

    def rotational(moment, force, sign):
        with np.errstate(divide="ignore", invalid="ignore"):
            numerator = (moment + sign * c.x_cm * force) / c.I_cm
            denominator = (moment + sign * r.x_cm * force) / r.I_cm
            significant = np.abs(denominator) > 1e-3 * np.max(np.abs(denominator))
            return np.where(significant, numerator / denominator, np.nan)

    unit = np.ones(len(loads))
    return (
        _ratio("12", "x_cm1 - x_cm2 (m): centre of mass", unit * (c.x_cm - r.x_cm), target=0.0),
        _ratio("13", "(Ixx/I_cm)1 / (Ixx/I_cm)2: matched coning", unit * c.inertia_ratio / r.inertia_ratio),
        _ratio("14-16", "(F_A/m)1 / (F_A/m)2: ballistic coefficient (needs thrust)", unit * r.m / c.m),
        _ratio("17", "(M_Ax/Ixx)1 / (M_Ax/Ixx)2: roll torque", unit * r.Ixx / c.Ixx),
        _ratio("18", "(M_Ay + x_cm F_Az)/I_cm: pitch", rotational(m_y, f_z, 1.0)),
        _ratio("19", "(M_Az - x_cm F_Ay)/I_cm: yaw", rotational(m_z, f_y, -1.0)),
    )


def similarity_guess(scenario: Scenario, space: DesignSpace, target: Trajectory,
                     resources: Path) -> SimilarityGuess:
    """Apply the rules of thumb in order: m, I, x_cm, Ixx (each clipped to its bounds)."""
    reference_parameters = scenario.fmu_parameters(scenario.objective.reference)
    reference = MassProperties(*(reference_parameters[k] for k in DESIGN_PARAMETERS))
    fixed = scenario.design(scenario.objective.candidate)
    # The motor's free parameters (propellant mass, station) keep the candidate's own values:
    # the rules of thumb settle the dry design around them.
    fixed.update({k: scenario.free_value(k) for k in space.free if k not in fixed})
    aero = load_model(resources, reference_parameters).aero
    assert aero is not None             # load_model always loads a database
    vehicle_length = aero.vehicle_length
    x_cp_low = float(target.channel("x_cp")[-1])
    low_altitude = float(target.channel("altitude")[-1])
    rules = []
    design = dict(fixed)

    def settle(name, value, reason):
        if name in space.free:
            value = space.clip(name, value, design)
            design[name] = value
            rules.append(Rule(name, value, reason))
        else:
            rules.append(Rule(name, design[name], "fixed (not a free parameter)"))

    settle("m", space.upper(["m"], design) if "m" in space.free else design["m"],
           "maximise the mass (upper bound)")
    settle("I", space.upper(["I"], design) if "I" in space.free else design["I"],
           "maximise the transverse inertia (upper bound at this mass)")
    settle("x_cm", x_cp_low + scenario.min_static_margin * vehicle_length,
           f"aft-most centre of mass with static margin >= {scenario.min_static_margin:g} at "
           f"{low_altitude / 0.3048:,.0f} ft (x_cp there {x_cp_low:+.4f} m from o)")
    settle("Ixx", reference.inertia_ratio * MassProperties.from_design({**design, "Ixx": 1.0}).I_cm,
           f"match the inertia ratio Ixx/I_cm = {reference.inertia_ratio:.4f} (Eq. 13)")
    candidate = MassProperties.from_design(design)
    loads = loads_along(target, load_model(resources, reference_parameters))
    return SimilarityGuess(design, tuple(rules), similarity_ratios(candidate, reference, loads),
                           x_cp_low, low_altitude, vehicle_length)


def guess_for(scenario: Scenario, evaluator: Evaluator, space: DesignSpace) -> SimilarityGuess:
    """The similarity guess along the evaluator's recorded target, with its FMU's own resources."""
    return similarity_guess(scenario, space, evaluator.target, Path(evaluator.session.unzipped) / "resources")
