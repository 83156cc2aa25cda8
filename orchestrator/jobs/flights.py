"""The flights a run shows and the files made of them: the short form's flights beside its target
(Flights), each experiment's flights (fit_flights), the motor's, and the figures, CSVs and report.html.
"""

from dataclasses import dataclass

import numpy as np

from rv6dof.frames import STATE_NAMES

from ..config.scenario import Scenario
from ..fmi.master import Trajectory
from ..io.output_folder import OutputFolder
from ..io.trajectories import write_trajectories_csv
from ..matching.evaluation import Evaluator
from ..matching.residuals import shares_by_name
from ..report.drawing import Drawing, Figures
from ..report.experiment_outputs import write_experiment_outputs
from ..report.figure import figure_title
from ..report.html import write_run_report
from ..report.plots import (
    CHANNEL_FILE,
    FLIGHT_FILE,
    HISTORY_FILE,
    MOTOR_FILE,
    history_figure,
    history_points,
    motor_figure,
)
from ..studies.thrust import ThrustStudy, motor_component, thrust_study

MOTOR_LABELS = {"target": "target a_ref", "thrust": "with thrust", "no thrust": "motor off",
                "thrust applied": "thrust applied", "command": "thrust law command"}


def run_title(scenario: Scenario, out: OutputFolder) -> str:
    return figure_title(scenario.name, out.path)


@dataclass(frozen=True)
class Flights:
    """Designs flown once beside the target: their scores and flights."""

    times: np.ndarray   # the target's grid
    scores: dict        # design's name -> Evaluation
    flown: dict         # "target" and each design's name -> Trajectory of every output (in_output_order)

    def write(self, out: OutputFolder, scenario: Scenario, labels: dict[str, str], scored: str,
              figures: Figures) -> None:
        """The run's trajectories, residuals and figures (report.experiment_outputs; shares of J
        and epsilon: the `scored` design's) for `scenario`'s one experiment (a list of one)."""
        (name,) = [e.name for e in scenario.experiments]
        write_experiment_outputs(out, scenario, {name: self.flown}, {name: self.scores[scored]}, scored, labels,
                                 figures)


def in_output_order(trajectory: Trajectory | None, outputs: tuple[str, ...]) -> Trajectory:
    """The trajectory's columns in the FMU's order of its outputs (`outputs`), as fmpy records
    them; None (never flown): no rows of the states."""
    if trajectory is None:
        return Trajectory(STATE_NAMES, np.zeros(0), np.zeros((0, len(STATE_NAMES))))
    rank = {name: i for i, name in enumerate(outputs)}
    names = tuple(sorted(trajectory.names, key=lambda name: rank.get(name, len(rank))))
    if names == trajectory.names:
        return trajectory
    return Trajectory(names, trajectory.times, trajectory.values[:, [trajectory.names.index(n) for n in names]])


def fly(evaluator: Evaluator, designs: dict[str, dict], scored: str,
        flown: dict | None = None) -> tuple[Flights, ThrustStudy | None]:
    """Fly each design once beside the target (or take flown[name] = (Evaluation, Trajectory));
    with a motor, the `scored` design with it and with its mode off (run "no_thrust"), and the
    thrust study of the two."""
    flown = dict(flown or {})
    study = None
    if motor_component(evaluator.scenario) is not None:
        study = thrust_study(evaluator, designs[scored])
        flown[scored] = (study.evaluation, study.trajectory(study.flight))
    outputs = evaluator.session.outputs
    scores, trajectories = {}, {"target": in_output_order(evaluator.target, outputs)}
    for name, design in designs.items():
        if name in flown and flown[name][0].design == design:
            scores[name], trajectory = flown[name]
        else:
            scores[name], trajectory = evaluator.evaluate_flown(design)
        trajectories[name] = in_output_order(trajectory, outputs)
    if study is not None:
        trajectories["no_thrust"] = study.trajectory(study.off_flight)
    return Flights(evaluator.target.times, scores, trajectories), study


def motor_summary(study: ThrustStudy | None) -> dict:
    """result.json's motor and thrust_comparison sections (none without a motor)."""
    return {} if study is None else {"motor": study.summary, "thrust_comparison": study.comparison}


def draw_motor(out: OutputFolder, study: ThrustStudy | None, times, title: str, figures: Figures) -> None:
    """The motor's figure (none without a motor)."""
    if study is not None:
        figures.draw(motor_figure, out.file(MOTOR_FILE), times, study.series, MOTOR_LABELS, title)


def write_sensitivity(out: OutputFolder, times, sensitivity) -> None:
    """sensitivity_trajectories.csv: every flight of the central differences."""
    write_trajectories_csv(out.file("sensitivity_trajectories.csv"), times, sensitivity.trajectories,
                           comments=(f"central differences, step {sensitivity.step:g} "
                                     "of each bound range: <parameter>+ / <parameter>-",))


def write_report_page(out: OutputFolder, scenario: Scenario, command: str, summary: dict, designs: dict,
                      scores: dict, scored: str, facts=()) -> None:
    """report.html beside result.json: its numbers, the figures inlined."""
    weights = scenario.objective.weights
    write_run_report(out.staging, command=command, summary=summary, designs=designs, scores=scores,
                     scored=scored, weights=weights, shares=shares_by_name(summary["J_channels"], weights),
                     scenario=scenario.name, run=out.path.name, facts=facts,
                     figure_names=(CHANNEL_FILE, FLIGHT_FILE, HISTORY_FILE, MOTOR_FILE))


EXPERIMENT_LABELS = {"measured": "measured", "optimum": "fit", "candidate": "candidate",
                     "target": "reference component"}


def write_experiment_files(out: OutputFolder, scenario: Scenario, command: str, summary: dict, flown: dict,
                              evaluations: dict, run: str, drawing: Drawing | None = None, history=None) -> None:
    """Every experiment's trajectories, residuals and figure, J's history (a fit's: `history`,
    the solver's), then report.html (orchestrator.report.experiment_outputs)."""
    from ..report.experiment_outputs import write_experiment_outputs, write_experiment_report

    with Figures(drawing) as figures:
        write_experiment_outputs(out, scenario, flown, evaluations, run, EXPERIMENT_LABELS, figures)
        if history:
            figures.draw(history_figure, out.file(HISTORY_FILE), history_points(history), scenario.objective.weights,
                         run_title(scenario, out))
    write_experiment_report(out, scenario, command, summary,
                            ((HISTORY_FILE, "J at each iteration of the solver"),) if history else ())


def fit_flights(scenario: Scenario, evaluator, design: dict, run: str = "optimum") -> dict:
    """experiment -> {"target" (a component reference's recorded flight) or "measured" (a file's
    samples: its times, each channel in SI, nan where a cell is missing), "optimum": the
    candidate at `design`}: Trajectories. The optimum is flown once more per experiment, here:
    the fit's engine keeps the scores of its flights, not their trajectories."""
    evaluator.use_nominal()
    flown = {}
    for e in scenario.experiments:
        one = evaluator.evaluators[e.name]
        outputs = one.session.outputs
        if e.from_file:
            reference = e.reference
            runs = {"measured": Trajectory(tuple(c.output for c in reference.channels), reference.times,
                                           reference.values)}
        else:
            runs = {"target": in_output_order(one.target, outputs)}
        values = scenario.fmu_design(design, e.name)     # as the engine's case flies it
        flies = bool(np.isfinite(list(values.values())).all())  # else never flown (as Evaluator's rule)
        runs[run] = in_output_order(one.fly(values)[0] if flies else None, outputs)
        flown[e.name] = runs
    return flown
