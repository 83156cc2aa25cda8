"""Evaluation of one candidate design: fly it beside the recorded target, score it.

`Evaluator` owns one FmuSession (target and candidate instances) for a whole
run. The target is flown once and replayed: its final time (first grid point
at or below the window's lower altitude) fixes the candidate's number of
steps, so J is a smooth function of the design.
"""

import math
from dataclasses import dataclass, field

from rv6dof.frames import STATE_NAMES

from ..config.scenario import Scenario
from ..errors import RunError
from ..fmi.master import FmuSession, Trajectory
from .metrics import smm_epsilon, tracking_error

TARGET_CHANNELS = STATE_NAMES + ("altitude", "speed", "alpha_total", "x_cp", "static_margin",
                                 "knudsen", "F_Ax", "F_Ay", "F_Az", "qbar", "mach")
CANDIDATE_CHANNELS = STATE_NAMES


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
        self.session = FmuSession(fmu_path or scenario.fmu, ("target", "candidate"))
        self.target = self._fly_target()
        self.n_steps = len(self.target.times) - 1
        self.target_states = self.target.states

    def _fly_target(self) -> Trajectory:
        s = self.scenario
        reference = s.objective.reference
        if s.experiment.stop_component != reference:
            raise RunError(f"{s.source.name}: experiment.stop.component must be the "
                           f"objective's reference ({reference!r})")
        outcome = self.session.instances["target"].run(
            s.fmu_parameters(reference), TARGET_CHANNELS, s.experiment.step,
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
        parameters = {**s.fmu_parameters(s.objective.candidate, design), **(overrides or {})}
        outcome = self.session.instances["candidate"].run(
            parameters, CANDIDATE_CHANNELS, s.experiment.step, n_steps=self.n_steps)
        return outcome.trajectory, outcome.ok, outcome.message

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
        if not ok:
            return Evaluation.failed(design, message), trajectory
        weights = self.scenario.objective.weights
        j, j_channels = tracking_error(self.target.times, self.target_states, trajectory.values, weights)
        eps, eps_channels = smm_epsilon(self.target_states, trajectory.values, weights)
        return Evaluation(design, True, j, tuple(j_channels), eps, tuple(eps_channels)), trajectory

    def close(self) -> None:
        self.session.close()

    def __enter__(self):
        return self

    def __exit__(self, *_exc):
        self.close()
