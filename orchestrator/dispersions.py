"""The scenario's `robustness:` section: dispersions, and the Monte Carlo samples they draw.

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

Reproducible whatever the engine: the variate of dispersion d in sample i comes
from its own stream SeedSequence(seed, spawn_key=(i, position of d in KEYS)),
so it depends on (seed, i, d) only, and adding a dispersion leaves the others'
draws as they were.
"""

import math
from dataclasses import dataclass

import numpy as np

from .cases import Case
from .config import DESIGN_PARAMETERS, FT, Scenario
from .config_reader import Reader, load_yaml
from .errors import InputError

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


def load_robustness(scenario: Scenario) -> Robustness:
    """Parse the scenario file's `robustness:` section; every problem at once, with key paths."""
    path = scenario.source
    if _sha(path) != scenario.sha256:
        raise InputError(path, ["changed since it was loaded; run again"])
    data = load_yaml(path)
    read = Reader(path)
    section = read.section(data, "robustness", "robustness")
    read.unknown(section, {"samples", "seed", "dispersions", "second_design"}, "robustness")
    samples = read.integer(section, "samples", "robustness.samples", 100, ge=1)
    seed = read.integer(section, "seed", "robustness.seed", 0, ge=0)
    entries = read.section(section, "dispersions", "robustness.dispersions", required=bool(section))
    read.unknown(entries, KEYS, "robustness.dispersions")
    dispersions = [_dispersion(read, key, entries[key]) for key in KEYS if key in entries]
    if section.get("dispersions") == {}:
        read.problem("robustness.dispersions", "needs at least one entry")
    moves = section.get("second_design", DEFAULT_SECOND_DESIGN)
    second = {}
    if not isinstance(moves, dict):
        read.problem("robustness.second_design", f"{moves!r} must be a mapping of relative moves")
    else:
        read.unknown(moves, DESIGN_PARAMETERS, "robustness.second_design")
        second = {k: read.number(moves, k, f"robustness.second_design.{k}", gt=-1)
                  for k in DESIGN_PARAMETERS if k in moves}
    read.raise_if_any()
    return Robustness(tuple(d for d in dispersions if d is not None), samples, seed, second)


def _sha(path) -> str:
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


def _dispersion(read: Reader, key: str, spec) -> Dispersion | None:
    where = f"robustness.dispersions.{key}"
    if not isinstance(spec, dict):
        read.problem(where, f"{spec!r} must be a mapping (distribution, half_width or sigma, ...)")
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


@dataclass(frozen=True)
class Sample:
    index: int
    case: Case
    values: dict        # dispersion key -> the value drawn, in the key's unit


def nominal_si(dispersion: Dispersion, scenario: Scenario, design: dict) -> float:
    kind, sets = dispersion.kind, dispersion.sets
    if kind == "design":
        return float(design[sets])
    if kind == "initial_state":
        return float(getattr(scenario.initial_state, sets))
    if kind == "environment":
        return float(scenario.environment[sets])
    return 1.0


def variates(robustness: Robustness, index: int, seed: int) -> np.ndarray:
    """One standard variate per dispersion for sample `index`: U(-1, 1) or N(0, 1)."""
    values = []
    for d in robustness.dispersions:
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index, d.position)))
        values.append(rng.uniform(-1.0, 1.0) if d.distribution == "uniform" else rng.standard_normal())
    return np.array(values)


def sample(robustness: Robustness, scenario: Scenario, design: dict, index: int, seed: int) -> Sample:
    """Sample `index` of the Monte Carlo: the dispersed case and the values drawn."""
    design = dict(design)
    start, shared, candidate, values = {}, {}, {}, {}
    for d, u in zip(robustness.dispersions, variates(robustness, index, seed)):
        nominal = nominal_si(d, scenario, design)
        spread = d.spread * (abs(nominal) if d.relative else d.to_si)
        value = nominal + spread * float(u)
        values[d.key] = value / d.to_si
        if d.kind == "design":
            design[d.sets] = value
        elif d.kind == "initial_state":
            start[d.sets] = value
        elif d.applies_to == "both":
            shared[d.sets] = value
        else:
            candidate[d.sets] = value
    return Sample(index, Case(design=design, candidate=candidate, start=start, shared=shared), values)


def second_design(robustness: Robustness, design: dict) -> dict:
    """The nominal design with each second_design move applied: x (1 + move)."""
    return {k: float(v) * (1.0 + robustness.second_design.get(k, 0.0)) for k, v in design.items()}


def degenerate(robustness: Robustness, scenario: Scenario, design: dict) -> list[str]:
    """Relative dispersions or moves with a zero nominal value: they change nothing."""
    notes = [f"robustness.dispersions.{d.key}: relative spread of a zero nominal value: no dispersion"
             for d in robustness.dispersions if d.relative and nominal_si(d, scenario, design) == 0.0]
    notes += [f"robustness.second_design.{k}: relative move of a zero nominal value: unchanged"
              for k, move in robustness.second_design.items() if move != 0 and design.get(k) == 0.0]
    return notes
