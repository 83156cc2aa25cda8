"""Cases: one candidate flight under stated conditions, scored against the target.

A `Case` is what the long commands (surface, robustness) send to an engine: a
candidate design, the candidate's own extra FMU parameters, and conditions
shared by both vehicles (a dispersed initial state, environment or aero scale
factors). Both vehicles start from the same state (docs/method.md, "The problem"), so a
case whose shared conditions differ from the scenario's flies its own target.

`CaseEvaluator` is an `orchestrator.matching.evaluation.Evaluator` that can re-record its
target under such conditions on the same FMU instances (no new instantiation:
fmpy and pythonfmu degrade over many fresh instances, see docs/interop.md,
"What the host needs"); the nominal target is kept and restored without flying again.
`evaluate_case` is the one function every engine calls (orchestrator.engines).
"""

import dataclasses
from collections import OrderedDict
from dataclasses import dataclass, field

from rv6dof.frames import STATE_NAMES

from ..config.scenario import Scenario
from ..errors import RunError
from .evaluation import TARGET_CHANNELS, Evaluation, Evaluator

STATUSES = ("ok", "failed", "error")
"""ok: scored; failed: the simulation failed (the reason is kept, the point is a
result); error: the engine lost the point (a worker error), computed again on resume."""


@dataclass(frozen=True)
class Case:
    """One candidate flight.

    design: m, x_cm, Ixx, I (SI). candidate: further FMU parameters of the
    candidate only. start: InitialState fields (SI: altitude_m, speed, rad,
    rad/s) that replace the scenario's, for both vehicles. shared: FMU
    parameters of both vehicles (e.g. density_scale, C_A_scale).
    """

    design: dict = field(hash=False)
    candidate: dict = field(default_factory=dict, hash=False)
    start: dict = field(default_factory=dict, hash=False)
    shared: dict = field(default_factory=dict, hash=False)
    experiment: str = ""        # with experiments: the experiment flown (orchestrator.matching.experiments)

    def conditions(self) -> tuple:
        """What fixes the target's flight: empty for the scenario's own conditions."""
        return tuple(sorted(self.start.items())) + tuple(sorted(self.shared.items()))

    def scenario_for(self, scenario: Scenario) -> Scenario:
        """The scenario flown under this case's shared conditions."""
        if not self.conditions():
            return scenario
        return dataclasses.replace(
            scenario, initial_state=dataclasses.replace(scenario.initial_state, **self.start),
            environment={**scenario.environment, **self.shared})


@dataclass(frozen=True)
class CaseResult:
    evaluation: Evaluation
    status: str     # one of STATUSES

    @classmethod
    def of(cls, evaluation: Evaluation) -> "CaseResult":
        return cls(evaluation, "ok" if evaluation.ok else "failed")

    @classmethod
    def failure(cls, design: dict, message: str, status: str = "failed") -> "CaseResult":
        return cls(Evaluation.failed(design, message), status)


TARGETS_KEPT = 64
"""Targets flown under other conditions that an evaluator keeps (the last used): a robust
design's N samples have the same conditions for every design and iteration (common random
numbers), so each is flown once per evaluator, not once per case."""


class CaseEvaluator(Evaluator):
    """An Evaluator whose target follows each case's shared conditions.

    The targets of the last TARGETS_KEPT conditions are kept: a target is a deterministic
    function of its conditions (the same instance reset and flown again gives the same
    numbers), so a case whose conditions come back is scored against the kept flight.
    """

    def __init__(self, scenario: Scenario, fmu_path=None):
        super().__init__(scenario, fmu_path)
        self.nominal = scenario
        self._nominal_target = (self.target, self.n_steps, self.target_states)
        self._conditions: tuple = ()
        self._kept: OrderedDict[tuple, tuple] = OrderedDict()
        self.targets_flown = 0

    def evaluate_case(self, case: Case) -> CaseResult:
        """Fly the target under the case's conditions (when they changed), then the candidate."""
        try:
            self._record_target(case)
        except RunError as error:
            return CaseResult.failure(case.design, f"target under this case's conditions: {error}")
        return CaseResult.of(self.evaluate(case.design, case.candidate or None))

    def _record_target(self, case: Case) -> None:
        conditions = case.conditions()
        if conditions == self._conditions:
            return
        self._restore()
        if conditions:
            kept = self._kept.get(conditions)
            if kept is None:
                self.scenario = case.scenario_for(self.nominal)
                try:
                    target = self._fly_target(self._case_target_channels())
                except RunError:
                    self._restore()
                    raise
                self.targets_flown += 1
                kept = self._kept[conditions] = (self.scenario, target, target.states)
                if len(self._kept) > TARGETS_KEPT:
                    self._kept.popitem(last=False)
            else:
                self._kept.move_to_end(conditions)
            self.scenario, self.target, self.target_states = kept
            self.n_steps = len(self.target.times) - 1
            self._conditions = conditions

    def _case_target_channels(self) -> tuple[str, ...]:
        """What a case's target is flown for: the states scored, the altitude of the stop rule
        and the reference's outputs that connections read (the nominal target records every
        channel the reports draw; the states do not depend on which outputs are read)."""
        connected = self.target_channels()[len(TARGET_CHANNELS):]
        return tuple(dict.fromkeys(STATE_NAMES + ("altitude",) + connected))

    def use_nominal(self) -> None:
        """Score against the scenario's own target again (as evaluate() expects); nothing to do
        when no case's conditions are in force."""
        if self._conditions:
            self._restore()

    def _restore(self) -> None:
        self.scenario = self.nominal
        self.target, self.n_steps, self.target_states = self._nominal_target
        self._conditions = ()
