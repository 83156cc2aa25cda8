"""The scenario's `flight_design:`: candidate flights to rank by what each would add (docs/matching.md).

    flight_design:
      parameters: [m]            # whose Cramer-Rao bounds to shrink (default: every shared free one)
      criterion: A               # A: the sum of their variances; D: the log det of their covariance
      like: flight               # the experiment a new flight would repeat (reference, channels, sigmas,
                                 # sample times); default the first
      flights:                   # each over the top-level initial_state and environment
        - name: steep_spin
          initial_state: {flight_path_angle_deg: -40, p_bar_rad_s: 4}
      ranges:                    # and every combination of these: [low, high, count]
        flight_path_angle_deg: [-40, -20, 3]

Plain data, parsed once (orchestrator.studies.flight_design ranks them).
"""

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import shown
from .design import SEPARATOR, is_shared
from .reader import Reader

CRITERIA = ("A", "D")
MAX_CANDIDATE_FLIGHTS = 1000
"""Candidate flights of one flight_design: each costs 2 n + 1 trajectories (central differences)."""


@dataclass(frozen=True)
class CandidateFlight:
    name: str
    initial_state: Any          # orchestrator.config.scenario.InitialState
    environment: dict
    given: dict                 # the keys that differ from the top level, as written (for the report)


@dataclass(frozen=True)
class FlightDesign:
    parameters: tuple[str, ...]
    criterion: str
    like: str
    flights: tuple[CandidateFlight, ...]


def parse_flight_design(read: Reader, section, experiments: tuple, free: tuple, conditions) -> FlightDesign | None:
    """flight_design: (None when absent). conditions(where, state_over, environment_over) ->
    (InitialState, environment): the experiment rule over the top-level sections."""
    if section is None:
        return None
    if not isinstance(section, dict):
        read.problem("flight_design", f"{shown(section)} must be a mapping")
        return None
    read.unknown(section, {"parameters", "criterion", "like", "flights", "ranges"}, "flight_design")
    shared = tuple(p for p in free if is_shared(p))
    parameters = section.get("parameters", list(shared))
    if not isinstance(parameters, list) or not parameters or any(p not in shared for p in parameters):
        read.problem("flight_design.parameters", f"{shown(parameters)} must list shared free parameters "
                     f"({', '.join(shared) or 'none'})")
        parameters = list(shared)
    names = [e.name for e in experiments]
    like = read.string(section, "like", "flight_design.like", names[0] if names else "")
    if names and like not in names:
        read.problem("flight_design.like", f"{shown(like)} is not an experiment ({', '.join(names)})")
    flights = _listed(read, section.get("flights", []), conditions) + _ranged(read, section.get("ranges"), conditions)
    if not flights:
        read.problem("flight_design", "needs flights:, ranges: or both")
    if len(flights) > MAX_CANDIDATE_FLIGHTS:
        read.problem("flight_design", f"{len(flights):,} candidate flights, more than the limit of "
                     f"{MAX_CANDIDATE_FLIGHTS:,} (each costs 2 n + 1 trajectories)")
    taken = set(names)
    for flight in flights:
        if flight.name in taken:
            read.problem("flight_design.flights", f"{shown(flight.name)} is used twice (the names of the "
                         "experiments and the candidate flights are one list)")
        taken.add(flight.name)
    return FlightDesign(tuple(parameters), read.string(section, "criterion", "flight_design.criterion", "D",
                                                       choices=CRITERIA), like, tuple(flights))


def _listed(read: Reader, entries, conditions) -> list[CandidateFlight]:
    if not isinstance(entries, list):
        read.problem("flight_design.flights", f"{shown(entries)} must be a list of flights")
        return []
    flights = []
    for _, where, spec in read.mappings(entries, "flight_design.flights", {"name", "initial_state", "environment"}):
        name = read.string(spec, "name", f"{where}.name")
        if not name or SEPARATOR in name:
            read.problem(f"{where}.name", f"{shown(name)} must be a name without '{SEPARATOR}'")
        state_over = read.section(spec, "initial_state", f"{where}.initial_state", required=False)
        environment_over = read.section(spec, "environment", f"{where}.environment", required=False)
        state, environment = conditions(where, state_over, environment_over)
        flights.append(CandidateFlight(name, state, environment, {**state_over, **environment_over}))
    return flights


def _ranged(read: Reader, ranges, conditions) -> list[CandidateFlight]:
    """Every combination of the ranges' initial_state values, named key=value,..."""
    if ranges is None:
        return []
    if not isinstance(ranges, dict) or not ranges:
        read.problem("flight_design.ranges", f"{shown(ranges)} must map initial_state keys to [low, high, count]")
        return []
    axes = {}
    for key, spec in ranges.items():
        where = f"flight_design.ranges.{key}"
        if (not isinstance(spec, list) or len(spec) != 3 or not all(isinstance(v, (int, float)) and
                                                                   not isinstance(v, bool) for v in spec)
                or not float(spec[2]).is_integer() or spec[2] < 1):
            read.problem(where, f"{shown(spec)} must be [low, high, count] (count a whole number >= 1)")
            continue
        axes[key] = np.linspace(float(spec[0]), float(spec[1]), int(spec[2])).tolist()
    count = int(np.prod([len(v) for v in axes.values()])) if axes else 0
    if count > MAX_CANDIDATE_FLIGHTS:
        read.problem("flight_design.ranges", f"{count:,} combinations, more than the limit of "
                     f"{MAX_CANDIDATE_FLIGHTS:,} (each costs 2 n + 1 trajectories)")
        return []
    flights = []
    for values in itertools.product(*axes.values()):
        given = dict(zip(axes, values, strict=True))
        name = ",".join(f"{k}={v:g}" for k, v in given.items())
        state, environment = conditions(f"flight_design.ranges ({name})", given, {})
        flights.append(CandidateFlight(name, state, environment, given))
    return flights
