"""The scenario's `robustness:` section: the dispersions and the Monte Carlo settings.

    robustness:
      samples: 200                 # default of --samples
      seed: 0                      # default of --seed
      dispersions:                 # each entry states its distribution
        x_cm: {distribution: uniform, half_width: 0.20, relative: true}
        speed_m_s: {distribution: normal, sigma: 10.0}
        C_A_scale: {distribution: normal, sigma: 0.03, applies_to: candidate}
      second_design: {x_cm: -0.20, Ixx: -0.05, I: -0.05}

A sample's value is nominal + spread * u, with u ~ U(-1, 1) (uniform,
spread = half_width) or u ~ N(0, 1) (normal, spread = sigma); spread is in the
key's unit (deg for *_deg, ft for altitude_ft, SI otherwise) or, with
relative: true, a fraction of |nominal|. Keys, and whom they apply to:
  design m, x_cm, Ixx, I                   candidate (the design flown)
  initial state (the initial_state keys)   both vehicles: they start together
  environment density_scale, g0            both (default) or candidate
  aero C_A_scale, C_N_scale, C_m_scale     candidate (default) or both; nominal 1
second_design: relative moves of the nominal design (the method's check: centre
of mass moved 20 %, inertias about 5 %).

Parsed with the rest of the scenario (orchestrator.config.scenario); the draws
are orchestrator.studies.sampling's.
"""

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..errors import InputError, shown
from ..limits import MAX_SAMPLES, MAX_SEED, flag, option_problems
from .parameters import DESIGN_PARAMETERS, FT
from .reader import Reader

if TYPE_CHECKING:
    from .scenario import Scenario

# key -> (kind, what it sets, factor from the key's unit to SI, allowed applies_to)
KEYS = {
    "m": ("design", "m", 1.0, ("candidate",)),
    "x_cm": ("design", "x_cm", 1.0, ("candidate",)),
    "Ixx": ("design", "Ixx", 1.0, ("candidate",)),
    "I": ("design", "I", 1.0, ("candidate",)),
    "altitude_ft": ("initial_state", "altitude_m", FT, ("both",)),
    "speed_m_s": ("initial_state", "speed", 1.0, ("both",)),
    "flight_path_angle_deg": ("initial_state", "flight_path_angle", math.pi / 180, ("both",)),
    "angle_of_attack_deg": ("initial_state", "angle_of_attack", math.pi / 180, ("both",)),
    "psi_deg": ("initial_state", "psi", math.pi / 180, ("both",)),
    "p_bar_rad_s": ("initial_state", "p_bar", 1.0, ("both",)),
    "q_rad_s": ("initial_state", "q", 1.0, ("both",)),
    "r_rad_s": ("initial_state", "r", 1.0, ("both",)),
    "density_scale": ("environment", "density_scale", 1.0, ("both", "candidate")),
    "g0": ("environment", "g0", 1.0, ("both", "candidate")),
    "C_A_scale": ("aero", "C_A_scale", 1.0, ("candidate", "both")),
    "C_N_scale": ("aero", "C_N_scale", 1.0, ("candidate", "both")),
    "C_m_scale": ("aero", "C_m_scale", 1.0, ("candidate", "both")),
}
DEFAULT_SECOND_DESIGN = {"x_cm": -0.20, "Ixx": -0.05, "I": -0.05}


@dataclass(frozen=True)
class Dispersion:
    key: str
    distribution: str       # uniform | normal
    spread: float           # half width or sigma: in the key's unit, or a fraction if relative
    relative: bool
    applies_to: str         # candidate | both

    @property
    def kind(self) -> str:
        return KEYS[self.key][0]

    @property
    def sets(self) -> str:
        return KEYS[self.key][1]

    @property
    def to_si(self) -> float:
        return KEYS[self.key][2]

    @property
    def position(self) -> int:
        return list(KEYS).index(self.key)

    @property
    def fmu_parameter(self) -> str | None:
        """The FMU parameter it sets (environment, aero), or None (design, initial state)."""
        return self.sets if self.kind in ("environment", "aero") else None


@dataclass(frozen=True)
class Robustness:
    dispersions: tuple[Dispersion, ...]     # in KEYS order
    samples: int
    seed: int
    second_design: dict                     # design key -> relative move


def parse_robustness(read: Reader, data: dict) -> Robustness | None:
    """The scenario's `robustness:` section (None when absent); problems go to `read` with key paths."""
    if data.get("robustness") is None:
        return None
    section = read.section(data, "robustness", "robustness")
    read.unknown(section, {"samples", "seed", "dispersions", "second_design"}, "robustness")
    samples = read.integer(section, "samples", "robustness.samples", 100, ge=1, le=MAX_SAMPLES)
    seed = read.integer(section, "seed", "robustness.seed", 0, ge=0, le=MAX_SEED)
    entries = read.section(section, "dispersions", "robustness.dispersions", required=bool(section))
    read.unknown(entries, KEYS, "robustness.dispersions")
    dispersions = [_dispersion(read, key, entries[key]) for key in KEYS if key in entries]
    if section.get("dispersions") == {}:
        read.problem("robustness.dispersions", "needs at least one entry")
    moves = section.get("second_design", DEFAULT_SECOND_DESIGN)
    second = {}
    if not isinstance(moves, dict):
        read.problem("robustness.second_design", f"{shown(moves)} must be a mapping of relative moves")
    else:
        read.unknown(moves, DESIGN_PARAMETERS, "robustness.second_design")
        second = {k: read.number(moves, k, f"robustness.second_design.{k}", gt=-1)
                  for k in DESIGN_PARAMETERS if k in moves}
    return Robustness(tuple(d for d in dispersions if d is not None), samples, seed, second)


def _dispersion(read: Reader, key: str, spec) -> Dispersion | None:
    where = f"robustness.dispersions.{key}"
    if not isinstance(spec, dict):
        read.problem(where, f"{shown(spec)} must be a mapping (distribution, half_width or sigma, ...)")
        return None
    read.unknown(spec, {"distribution", "half_width", "sigma", "relative", "applies_to"}, where)
    distribution = read.string(spec, "distribution", f"{where}.distribution",
                               choices=("uniform", "normal"))
    width = {"uniform": "half_width", "normal": "sigma"}.get(distribution)
    if width is None:
        return None
    other = "sigma" if width == "half_width" else "half_width"
    if other in spec:
        read.problem(f"{where}.{other}", f"not used by a {distribution} distribution (use {width})")
    spread = read.number(spec, width, f"{where}.{width}", ge=0)
    allowed = KEYS[key][3]
    applies_to = read.string(spec, "applies_to", f"{where}.applies_to", allowed[0], choices=allowed)
    return Dispersion(key, distribution, spread,
                      read.boolean(spec, "relative", f"{where}.relative", False), applies_to)


def check_robust(scenario: "Scenario", robust: int | None, k: float, check: int | None) -> None:
    """InputError (exit 2) for --robust or --robust-check outside 1 ... MAX_ROBUST_SAMPLES, --robust-k
    not finite or outside 0 ... MAX_ROBUST_K (orchestrator.limits), or no robustness block."""
    problems = option_problems({"robust_k": k, "robust": robust, "robust_check": check}, flag)
    if problems:
        raise InputError("command line", problems)
    if robust is None:
        return
    if scenario.robustness is None:
        raise InputError(scenario.source.name, [f"robustness: missing: --robust {robust} draws its cases "
                                                "from the scenario's robustness: dispersions"])
    scenario.robustness_section()       # what the robust design cannot disperse
