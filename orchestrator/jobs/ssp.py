"""export-ssp: the matching experiment as an SSP 1.0 archive."""

import math
from dataclasses import replace
from pathlib import Path

from ..config.experiments import FileReference
from ..config.scenario import Scenario
from ..matching.evaluation import Evaluator
from .common import scenario_fmu


def experiment_scenario(scenario: Scenario, name: str) -> Scenario:
    """One experiment of a scenario with experiments as a scenario of its own: its start,
    environment and reference (a component: Scenario.for_experiment; a file: no reference
    component, and experiment.max_time_s the file's last used sample)."""
    experiment = scenario.experiment_named(name)
    if not experiment.from_file:
        return scenario.for_experiment(name)
    reference = experiment.reference
    assert isinstance(reference, FileReference)
    last = float(reference.times[reference.mask().any(axis=1)][-1])
    step = scenario.experiment.step
    flown = max(1, math.ceil(last / step - 1e-9)) * step        # the grid the fit flies it on
    return replace(scenario, initial_state=experiment.initial_state, environment=dict(experiment.environment),
                   objective=replace(scenario.objective, reference=""),
                   experiment=replace(scenario.experiment, max_time=flown), experiments=())


def export_ssp_job(scenario: Scenario, design: dict, path: Path) -> dict:
    """The matching experiment as an SSP 1.0 archive: reference and candidate as two
    components of the FMU, their parameters, and the experiment (stop: the reference's
    final time on the grid). Without a reference component (an experiment of a file
    reference: experiment_scenario) the candidate alone, to the file's last sample."""
    from ..fmi.ssp import write_ssp  # the XML writer only for this command

    fmu = scenario_fmu(scenario)
    candidate = {scenario.objective.candidate: scenario.fmu_parameters(scenario.objective.candidate, design)}
    if not scenario.objective.reference:
        stop_time = scenario.experiment.max_time
        components = candidate
    else:
        with Evaluator(scenario, fmu) as evaluator:
            stop_time = float(evaluator.target.times[-1])
        components = {scenario.objective.reference: scenario.fmu_parameters(scenario.objective.reference),
                      **candidate}
    others = {name: c for name, c in scenario.components.items() if name not in components
              and any(name in (k.source, k.destination) for k in scenario.connections)}
    components.update({name: scenario.fmu_parameters(name) for name in others})
    parameter_set = write_ssp(path, fmu, components, start_time=0.0, stop_time=stop_time,
                              step_size=scenario.experiment.step,
                              component_fmus={n: c.fmu for n, c in others.items() if c.fmu is not None},
                              connections=_ssp_connections(scenario))
    return {"path": Path(path), "parameter_set": parameter_set, "stop_time": stop_time,
            "step_size": scenario.experiment.step, "components": list(components)}


def _ssp_connections(scenario: Scenario) -> list[tuple[str, str, str, str]]:
    """The connections in the master's order: those into the algebraic (fmu:) components in
    their topological order first, then the rest (a host transferring one by one follows it)."""
    from ..config.connections import algebraic_order

    order = algebraic_order(scenario.connections,
                            [n for n, c in scenario.components.items() if not c.is_vehicle])
    rank = {name: i for i, name in enumerate(order)}
    ordered = sorted(scenario.connections, key=lambda c: rank.get(c.destination, len(rank)))
    return [(c.source, c.output, c.destination, c.input) for c in ordered]
