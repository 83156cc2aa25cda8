"""identify and rank-flights: what the data determine at a design."""

import math
from contextlib import ExitStack

import numpy as np

from ..config.scenario import Scenario
from ..engines import make_engine
from ..errors import InputError
from ..io.output_folder import OutputFolder
from ..matching.design_space import DesignSpace
from ..matching.status import RunStatus
from ..report.html import identifiability_tables, write_study_report
from .common import fit_references, fmu_record, one_component, scenario_fmu, similarity_guess, versions
from .flights import write_sensitivity
from .scores import fit_diagnostics


def identify_job(scenario: Scenario, design: dict, out: OutputFolder | None = None,
                 should_stop=None) -> dict:
    """identify, one job for every scenario (as a list of experiments): at `design` the
    Cramer-Rao bounds of every experiment alone and of all together, and the correlations, by
    the fit's own rule (orchestrator.studies.fit.information: central differences, 2 n + 1
    designs flown in every experiment); with one component reference also its identifiability
    report (sensitivities, flat directions: studies.identification), whose flights the bounds
    reuse. status "complete", "failed" (a flight of the differences failed: message), or
    "interrupted" when should_stop() is true once they are flown (the report is whole: its
    flights are few and not split), so identifiability.json and the exit code agree."""
    from ..matching.experiments import ExperimentSet, case_evaluator
    from ..report.experiment_outputs import identify_tables
    from ..studies.fit import InformationUnavailable, information, remember_report
    from ..studies.identification import design_factors, identify, report_summary

    problem = scenario.as_experiments()
    fmu = scenario_fmu(scenario)
    space = DesignSpace.for_scenario(problem)
    values = {k: design.get(k, problem.free_value(k)) for k in space.free}
    centre = {**space.fixed, **design, **values}
    status, message, cramer_rao, single = RunStatus.COMPLETE, "", {}, {}
    with ExitStack() as stack:
        evaluator = stack.enter_context(case_evaluator(problem, fmu))
        engine = stack.enter_context(make_engine("serial", problem, fmu, evaluator=evaluator))
        experiments = ExperimentSet(engine, problem)
        one = one_component(problem, evaluator)
        if one is not None:
            report = identify(one, space, centre, design_factors(scenario, one, design))
            remember_report(experiments, report.sensitivity)
            single = {"identifiability": report_summary(report, None, similarity_guess(problem, evaluator)),
                      "weighting": {"normalise": scenario.objective.weighting.normalise,
                                    "cost": scenario.objective.weighting.cost},
                      "reference": scenario.design(scenario.objective.reference)}
            if out is not None:
                write_sensitivity(out, one.target.times, report.sensitivity)
        try:
            info = information(problem, experiments, space, centre)
            assert info.fisher is not None
            eigenvalues = np.linalg.eigvalsh(info.fisher)
            cramer_rao = {"bounds": info.crlb, "correlation": info.correlation, "noise": info.noise,
                          "trajectories": info.flights, "eigenvalues": eigenvalues.tolist(),
                          "condition_number": float(eigenvalues[-1] / eigenvalues[0]) if eigenvalues[0] > 0
                          else math.inf, **fit_diagnostics(info)}
        except (InformationUnavailable, np.linalg.LinAlgError) as error:
            status, message = RunStatus.FAILED, f"no Cramer-Rao bounds: {error}"
            cramer_rao = {"unavailable": message}
    summary = {"status": status, "message": message, "design": design, "parameters": values,
               "reference": fit_references(problem), "cramer_rao": cramer_rao, **single, **fmu_record(fmu),
               "config_sha256": scenario.sha256, "config": str(scenario.source), "versions": versions()}
    return _identified(scenario, summary, out, should_stop, identifiability_tables if single else identify_tables)


def _identified(scenario: Scenario, summary: dict, out: OutputFolder | None, should_stop, tables) -> dict:
    """identify's ending, either kind: interrupted if a stop arrived meanwhile (the report was
    completed first), then identifiability.json and report.html (tables(summary)) when `out`."""
    if should_stop is not None and should_stop():
        summary.update(status=RunStatus.INTERRUPTED, message="a stop signal arrived; the report was completed first")
    if out is not None:
        out.write_json("identifiability.json", summary)
        write_study_report(out.staging, command="identify", scenario=scenario.name, summary=summary,
                           tables=tables(summary), figure_names=(), run=out.path.name)
    return summary


def rank_flights_job(scenario: Scenario, design: dict, out: OutputFolder | None = None, should_stop=None) -> dict:
    """The scenario's flight_design: candidate flights ranked at `design` by how much each would shrink
    the chosen parameters' Cramer-Rao bounds (orchestrator.studies.flight_design); status "complete",
    "failed" (the scenario's own bounds could not be computed: message) or "interrupted" as identify_job;
    flight_design.json and report.html when `out`."""
    from ..matching.experiments import case_evaluator
    from ..report.text import flight_ranking_rows
    from ..studies.fit import InformationUnavailable
    from ..studies.flight_design import rank_flights, with_candidates

    if scenario.flight_design is None:
        raise InputError(scenario.source.name, ["flight_design: missing (the candidate flights to rank: "
                                                "docs/matching.md, \"Experiment design\")"])
    fmu = scenario_fmu(scenario)
    everything = with_candidates(scenario)
    status, message, ranking = RunStatus.COMPLETE, "", {}
    with ExitStack() as stack:
        evaluator = stack.enter_context(case_evaluator(everything, fmu))
        engine = stack.enter_context(make_engine("serial", everything, fmu, evaluator=evaluator))
        try:
            ranking = rank_flights(scenario, engine, design)
        except (InformationUnavailable, np.linalg.LinAlgError) as error:
            status, message = RunStatus.FAILED, f"no ranking: the scenario's own bounds: {error}"
    summary = {"status": status, "message": message, **ranking, "reference": fit_references(scenario.as_experiments()),
               **fmu_record(fmu), "config_sha256": scenario.sha256, "config": str(scenario.source),
               "versions": versions()}
    if should_stop is not None and should_stop():
        summary.update(status=RunStatus.INTERRUPTED, message="a stop signal arrived; the ranking was completed first")
    if out is not None:
        out.write_json("flight_design.json", summary)
        header, rows = flight_ranking_rows(summary) if ranking else ([], [])
        tables = [{"id": "flights", "caption": f"Candidate flights, {summary.get('criterion', '')}-optimal: "
                   "the chosen parameters' Cramer-Rao bounds with each added", "header": header, "rows": rows}]
        write_study_report(out.staging, command="rank-flights", scenario=scenario.name,
                           summary={**summary, "notes": [message] if message else []},
                           tables=tables if ranking else [], figure_names=(), run=out.path.name)
    return summary
