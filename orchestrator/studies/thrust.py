"""Thrust augmentation's outputs (docs/method.md, "Three-FMU system"; docs/examples.md, "Thrust-augmented example").

For a scenario whose candidate's `thrust` input is fed by an fmu: component (the motor,
build/ThrustLaw.fmu), a design is flown twice in the system: as it is, and with the motor's
mode "off" (the same vehicle and propellant load, no thrust). From the two flights:
 - the motor's figures (propellant mass and station, total impulse, peak thrust, burn
   time, propellant left) and its time series (thrust, propellant, axial specific force
   against the target's a_ref);
 - "no thrust vs thrust": J, epsilon and the speed channel's SMM epsilon per window: the
   old window (the top of the scenario's window down to 245,000 ft: the worked example's
   bottom) and the whole window;
 - the lowest altitude down to which the speed stays matched, |dV|/V <= 1e-3 at every
   grid point above it.
"""

from dataclasses import dataclass

import numpy as np

from rv6dof.frames import STATE_NAMES

from ..config.parameters import FT
from ..config.scenario import Scenario
from ..fmi.master import Trajectory
from ..fmi.system import SystemFlight
from ..matching.evaluation import Evaluation, Evaluator
from ..matching.metrics import smm_epsilon, tracking_error
from ..matching.residuals import by_channel

OLD_WINDOW_BOTTOM_FT = 245000.0
"""The worked example's window bottom (example.yaml): the old window of the comparison."""
SPEED_MATCHED = 1e-3
"""|dV|/V at which the speed counts as matched (the whole window's goal)."""
MOTOR_OFF = {"mode": "off"}
"""The motor's parameters for the no-thrust flight (ThrustLaw.fmu: thrust 0 in mode off)."""


def motor_component(scenario: Scenario) -> str | None:
    """The fmu: component whose output feeds the candidate's `thrust` input; None: no motor."""
    for c in scenario.connections:
        if (c.destination == scenario.objective.candidate and c.input == "thrust"
                and not scenario.components[c.source].is_vehicle):
            return c.source
    return None


@dataclass(frozen=True)
class ThrustStudy:
    """A design flown with its motor and with the motor's mode off."""

    motor: str                          # the motor's component name
    candidate: str                      # the candidate's component name
    evaluation: Evaluation              # with thrust: the design's own score
    flight: SystemFlight
    off_evaluation: Evaluation          # mode off
    off_flight: SystemFlight
    summary: dict                       # result.json's "motor" section
    comparison: dict                    # result.json's "thrust_comparison" section
    series: dict                        # time series for the plots: name -> {run: array}

    def trajectory(self, flight: SystemFlight) -> Trajectory:
        """The candidate's states (STATE_NAMES) of one of the two flights."""
        flown = flight.trajectories[self.candidate]
        return Trajectory(STATE_NAMES, flown.times, flown.states)


def thrust_study(evaluator: Evaluator, design: dict) -> ThrustStudy:
    """Fly `design` with the scenario's motor and with its mode off (two flights)."""
    scenario = evaluator.scenario
    motor = motor_component(scenario)
    if motor is None:
        raise ValueError(f"{scenario.source.name}: no component feeds the candidate's thrust")
    evaluation, flight = evaluator.evaluate_system(design)
    off_evaluation, off_flight = evaluator.evaluate_system(design, {motor: MOTOR_OFF})
    candidate = scenario.objective.candidate
    on, off = flight.trajectories[candidate], off_flight.trajectories[candidate]
    loaded = scenario.fmu_parameters(candidate, design)
    summary = {"component": motor, **motor_figures(on, scenario.experiment.step, loaded)}
    comparison = compare(evaluator, {"thrust": (evaluation, on), "no thrust": (off_evaluation, off)})
    a_ref = evaluator.target.channel("axial_specific_force")
    series = {"thrust": {"thrust applied": on.channel("thrust_applied"),
                         "command": flight.trajectories[motor].channel("thrust")},
              "propellant": {"thrust": on.channel("propellant_remaining")},
              "axial_specific_force": {"target": a_ref, "thrust": on.channel("axial_specific_force"),
                                       "no thrust": off.channel("axial_specific_force")}}
    return ThrustStudy(motor, candidate, evaluation, flight, off_evaluation, off_flight, summary, comparison, series)


def motor_figures(candidate: Trajectory, step: float, loaded: dict) -> dict:
    """The motor's figures of one flight. thrust_applied at t_k is the thrust held over
    [t_k-1, t_k] (0 from the step in which the propellant runs out), so the total impulse is
    h sum_k thrust_applied(t_k) and the burn time the last t_k with thrust_applied > 0."""
    thrust = candidate.channel("thrust_applied")
    burning = np.flatnonzero(thrust > 0)
    return {"propellant_mass_kg": float(loaded["propellant_mass"]),
            "propellant_station_m": float(loaded["propellant_station"]),
            "specific_impulse_s": float(loaded["specific_impulse"]),
            "total_impulse_N_s": float(step * thrust[1:].sum()),
            "peak_thrust_N": float(thrust.max()),
            "burn_time_s": float(candidate.times[burning[-1]]) if burning.size else 0.0,
            "propellant_left_kg": float(candidate.channel("propellant_remaining")[-1])}


def compare(evaluator: Evaluator, flights: dict[str, tuple[Evaluation, Trajectory]]) -> dict:
    """Per flight and window: J, epsilon (and per channel), the speed channel's epsilon; and
    the lowest altitude with the speed matched."""
    target = evaluator.target
    altitude = target.channel("altitude")
    old = int(np.argmax(altitude <= OLD_WINDOW_BOTTOM_FT * FT)) + 1
    windows = {"old": (old, f"{altitude[0] / FT:,.0f} -> {altitude[old - 1] / FT:,.0f} ft"),
               "whole": (len(altitude), f"{altitude[0] / FT:,.0f} -> {altitude[-1] / FT:,.0f} ft")}
    result: dict = {"windows": {k: {"label": label, "points": end} for k, (end, label) in windows.items()},
                    "speed_matched_tolerance": SPEED_MATCHED, "flights": {}}
    for name, (evaluation, flown) in flights.items():
        entry: dict = {"ok": evaluation.ok, "message": evaluation.message}
        if evaluation.ok:
            entry.update({k: window_scores(evaluator, flown.states, end) for k, (end, _) in windows.items()})
            entry["speed_matched_to"] = speed_matched_to(target, flown.states)
        result["flights"][name] = entry
    return result


def window_scores(evaluator: Evaluator, states: np.ndarray, end: int) -> dict:
    """J, epsilon (overall and per channel) and the speed channel's SMM epsilon on rows [0, end)."""
    target = evaluator.target
    weights = evaluator.scenario.objective.weights
    reference = evaluator.target_states[:end]
    j, j_channels = tracking_error(target.times[:end], reference, states[:end], weights)
    eps, eps_channels = smm_epsilon(reference, states[:end], weights)
    v_target, v = _speed(reference), _speed(states[:end])
    return {"J": j, "J_channels": by_channel(j_channels), "epsilon": eps,
            "epsilon_channels": by_channel(eps_channels),
            "speed_epsilon": float(np.max(np.abs(v - v_target)) / np.max(np.abs(v_target)))}


def speed_matched_to(target: Trajectory, states: np.ndarray) -> dict:
    """The lowest target altitude (and its time) down to which |dV|/V <= SPEED_MATCHED at every
    grid point; whole_window: matched to the window's bottom."""
    v_target = _speed(target.states)
    error = np.abs(_speed(states) - v_target) / v_target
    beyond = np.flatnonzero(error > SPEED_MATCHED)
    last = int(beyond[0]) - 1 if beyond.size else len(error) - 1
    return {"altitude_ft": float(target.channel("altitude")[max(last, 0)] / FT),
            "time_s": float(target.times[max(last, 0)]), "whole_window": not beyond.size,
            "max_relative_error": float(error.max())}


def _speed(states: np.ndarray) -> np.ndarray:
    """|(u, v, w)|: the speed of the states (m/s)."""
    return np.linalg.norm(states[:, 5:8], axis=1)
