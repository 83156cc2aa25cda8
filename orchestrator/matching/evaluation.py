"""Evaluation of one candidate design: fly it beside the recorded target, score it.

`Evaluator` owns one FmuSession (target and candidate instances) for a whole
run. The target is flown once and replayed: its final time (first grid point
at or below the window's lower altitude) fixes the candidate's number of
steps, so J is a smooth function of the design.
"""

import math
from dataclasses import dataclass, field

import numpy as np

from rv6dof.frames import STATE_NAMES

from ..config.connections import algebraic_order
from ..config.scenario import Scenario
from ..errors import RunError
from ..fmi.master import FmuSession, Trajectory
from ..fmi.system import SystemFlight, SystemMaster
from .scoring import TargetScorer

TARGET_CHANNELS = STATE_NAMES + ("altitude", "speed", "alpha_total", "x_cp", "static_margin",
                                 "knudsen", "F_Ax", "F_Ay", "F_Az", "qbar", "mach")
CANDIDATE_CHANNELS = STATE_NAMES
SYSTEM_CHANNELS = ("speed", "altitude", "thrust_applied", "propellant_remaining", "axial_specific_force",
                   "mass", "F_Ax_aero")
"""The candidate's propulsion outputs recorded in a system run (those its FMU has)."""


@dataclass(frozen=True)
class Evaluation:
    """Score of one design. ok False: the FMU rejected it or it left the model's domain."""

    design: dict = field(hash=False)
    ok: bool
    J: float
    J_channels: tuple[float, ...]
    epsilon: float
    epsilon_channels: tuple[float, ...]
    message: str = ""
    residual: np.ndarray | None = field(default=None, hash=False, compare=False, repr=False)
    """r(theta), the weighted residual vector (orchestrator.matching.residual); None: failed."""
    residual_channels: np.ndarray | None = field(default=None, hash=False, compare=False, repr=False)
    """The channel (STATE_NAMES index) of each element of `residual`."""
    plain_residual: np.ndarray | None = field(default=None, hash=False, compare=False, repr=False)
    """Under a robust loss (orchestrator.matching.loss): the residual before it, r, of which
    `residual` is r' = phi(r); None: `residual` is plain."""
    residual_slope: np.ndarray | None = field(default=None, hash=False, compare=False, repr=False)
    """Under a robust loss: dr'/dr of each element at this design (loss.residual_slope)."""

    @property
    def differenced(self) -> np.ndarray | None:
        """What a finite difference of this residual is taken on: the plain residual (smooth as
        the outputs are), carried to r' by `chained`."""
        return self.residual if self.plain_residual is None else self.plain_residual

    def chained(self, columns: np.ndarray) -> np.ndarray:
        """Difference quotients of `differenced` (rows: its elements) at this design as those of
        `residual`: dr'/dr times each row (the chain rule; the columns themselves for a plain residual)."""
        return columns if self.residual_slope is None else self.residual_slope[:, None] * columns

    @classmethod
    def failed(cls, design: dict, message: str) -> "Evaluation":
        """A design that could not be scored: every number nan, the reason kept."""
        nan = math.nan
        return cls(dict(design), False, nan, (nan,) * len(STATE_NAMES), nan, (nan,) * len(STATE_NAMES),
                   message)


class Evaluator:
    """Target recorded once; candidates flown on demand. Use as a context manager."""

    def __init__(self, scenario: Scenario, fmu_path=None):
        self.scenario = scenario
        self.system: SystemMaster | None = None
        self._scorer: TargetScorer | None = None
        self._sessions: list[FmuSession] = []
        extra = self._system_vehicles(scenario)
        self.session = FmuSession(fmu_path or scenario.fmu, ("target", "candidate", *extra))
        try:
            if scenario.connections:
                self.system = self._make_system(scenario, extra)
            self.target = self._fly_target()
        except BaseException:
            self.close()  # a failed start leaves no instance or extracted FMU behind
            raise
        self.n_steps = len(self.target.times) - 1
        self.target_states = self.target.states

    @staticmethod
    def _system_vehicles(scenario: Scenario) -> tuple[str, ...]:
        """Vehicle components besides the reference and the candidate that a connection names."""
        named = {n for c in scenario.connections for n in (c.source, c.destination)}
        roles = (scenario.objective.reference, scenario.objective.candidate)
        return tuple(n for n, c in scenario.components.items()
                     if c.is_vehicle and n in named and n not in roles)

    def _make_system(self, scenario: Scenario, extra: tuple[str, ...]) -> SystemMaster:
        """The connected components: vehicles from self.session, each fmu: FMU its own session."""
        s = scenario
        dynamic = {s.objective.candidate: self.session.instances["candidate"],
                   **{name: self.session.instances[name] for name in extra}}
        algebraic_names = [n for n, c in s.components.items() if not c.is_vehicle]
        by_fmu: dict = {}
        for name in algebraic_names:
            by_fmu.setdefault(s.components[name].fmu, []).append(name)
        algebraic = {}
        for path, names in by_fmu.items():
            session = FmuSession(path, tuple(names))
            self._sessions.append(session)
            algebraic.update(session.instances)
        order = algebraic_order(s.connections, algebraic_names)
        return SystemMaster(dynamic, {n: algebraic[n] for n in order}, order, s.connections,
                            recorded=s.objective.reference)

    def target_channels(self) -> tuple[str, ...]:
        """TARGET_CHANNELS and every output of the reference a connection reads."""
        extra = [c.output for c in self.scenario.connections if c.source == self.scenario.objective.reference]
        return TARGET_CHANNELS + tuple(dict.fromkeys(n for n in extra if n not in TARGET_CHANNELS))

    def _fly_target(self, channels: tuple[str, ...] | None = None) -> Trajectory:
        """The reference's flight to the stop altitude; channels: those recorded (default
        target_channels())."""
        s = self.scenario
        reference = s.objective.reference
        if s.experiment.stop_component != reference:
            raise RunError(f"{s.source.name}: experiment.stop.component must be the "
                           f"objective's reference ({reference!r})")
        outcome = self.session.instances["target"].run(
            s.fmu_parameters(reference), channels or self.target_channels(), s.experiment.step,
            stop_below=s.experiment.stop_altitude_m,
            max_steps=int(round(s.experiment.max_time / s.experiment.step)))
        if not outcome.ok:
            raise RunError(f"the reference component {reference!r} failed: {outcome.message}")
        final_altitude = outcome.trajectory.channel("altitude")[-1]
        if final_altitude > s.experiment.stop_altitude_m:
            raise RunError(f"the reference did not reach {s.experiment.stop_altitude_m:.0f} m "
                           f"within experiment.max_time_s = {s.experiment.max_time} s "
                           f"(altitude {final_altitude:.0f} m)")
        return outcome.trajectory

    def fly(self, design: dict, overrides: dict | None = None) -> tuple[Trajectory, bool, str]:
        """The candidate's trajectory for a design (a partial one if it failed).

        overrides: further FMU parameters of the candidate (e.g. density_scale).
        """
        s = self.scenario
        if self.system is not None:
            flight = self.fly_system(design, overrides)
            flown = flight.trajectories[s.objective.candidate]
            return Trajectory(STATE_NAMES, flown.times, flown.states), flight.ok, flight.message
        parameters = {**s.fmu_parameters(s.objective.candidate, design), **(overrides or {})}
        outcome = self.session.instances["candidate"].run(
            parameters, CANDIDATE_CHANNELS, s.experiment.step, n_steps=self.n_steps)
        return outcome.trajectory, outcome.ok, outcome.message

    def fly_system(self, design: dict, overrides: dict | None = None,
                   components: dict[str, dict] | None = None) -> SystemFlight:
        """The connected system with the candidate at `design`: every live component's outputs
        (the candidate's states and propulsion outputs, each fmu: component's outputs).

        components: further parameters of other components, e.g. {"motor": {"mode": "off"}}.
        """
        s, system = self.scenario, self.system
        if system is None:
            raise RunError(f"{s.source.name}: no connections: (not a system of FMUs)")
        candidate = s.objective.candidate
        parameters = {name: {**s.fmu_parameters(name), **(components or {}).get(name, {})}
                      for name in {**system.dynamic, **system.algebraic}}
        parameters[candidate] = {**s.fmu_parameters(candidate, design), **(overrides or {})}
        variables = self.session.variables
        outputs = {name: STATE_NAMES + tuple(n for n in SYSTEM_CHANNELS if n in variables)
                   for name in system.dynamic}
        for name, instance in system.algebraic.items():
            outputs[name] = instance.session.outputs
        return system.run(parameters, outputs, s.experiment.step, self.n_steps, self.target)

    def evaluate(self, design: dict, overrides: dict | None = None) -> Evaluation:
        """Score a design (m, x_cm, Ixx, I) against the recorded target."""
        return self.evaluate_flown(design, overrides)[0]

    def evaluate_flown(self, design: dict, overrides: dict | None = None
                       ) -> tuple[Evaluation, Trajectory | None]:
        """The score and the flown (possibly partial) trajectory; None if never flown."""
        design = {k: float(v) for k, v in design.items()}
        if not all(math.isfinite(v) for v in design.values()):
            return Evaluation.failed(design, f"non-finite design {design}"), None
        trajectory, ok, message = self.fly(design, overrides)
        return self._scored(design, trajectory.values, ok, message), trajectory

    def evaluate_system(self, design: dict, components: dict[str, dict] | None = None
                        ) -> tuple[Evaluation, SystemFlight]:
        """The score of a design flown in the system, and the whole flight (every component's
        outputs); components: further parameters of other components (fly_system)."""
        design = {k: float(v) for k, v in design.items()}
        flight = self.fly_system(design, components=components)
        states = flight.trajectories[self.scenario.objective.candidate].states
        return self._scored(design, states, flight.ok, flight.message), flight

    def _scored(self, design: dict, states, ok: bool, message: str) -> Evaluation:
        if not ok:
            return Evaluation.failed(design, message)
        weights = self.scenario.objective.weights
        scorer = self._scorer
        if scorer is None or not scorer.serves(self.target_states, weights):
            scorer = self._scorer = TargetScorer(self.target.times, self.target_states, weights, scorer)
        residual, j, j_channels, eps, eps_channels = scorer.score(states)
        return Evaluation(design, True, j, tuple(j_channels), eps, tuple(eps_channels), "", residual,
                          scorer.residual_channels)

    def close(self) -> None:
        self.session.close()
        for session in self._sessions:
            session.close()

    def __enter__(self):
        return self

    def __exit__(self, *_exc):
        self.close()
