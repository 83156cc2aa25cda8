"""simulate and similarity: one design flown against every experiment's reference."""




from ..config.parameters import FREE_PARAMETERS
from ..config.scenario import Scenario
from ..io.output_folder import OutputFolder
from ..io.results import write_result
from ..matching.design_space import DesignSpace
from ..matching.evaluation import Evaluator
from ..matching.residuals import by_channel
from ..matching.similarity import guess_for
from ..matching.status import RunStatus
from ..report.drawing import Drawing, Figures
from . import flights as shown
from .common import experiment_scores, fit_references, fmu_record, one_component, scenario_fmu, versions
from .scores import fit_quality_record, outlier_record


def similarity_job(scenario: Scenario) -> dict:
    fmu = scenario_fmu(scenario)
    with Evaluator(scenario, fmu) as evaluator:
        space = DesignSpace.for_scenario(scenario)
        guess = guess_for(scenario, evaluator, space)
        evaluation = evaluator.evaluate(guess.design)
    return {"guess": guess, "evaluation": evaluation, "reference": scenario.design(scenario.objective.reference)}


def simulate_job(scenario: Scenario, design: dict, out: OutputFolder | None, drawing: Drawing | None = None,
                 on_flown=None) -> dict:
    """simulate, one job for every scenario: the design flown in every experiment of the scenario
    as a list of experiments (the short form a list of one) against its reference (a component
    flown beside it, or a file's samples), scored as a fit scores it; with one component
    reference also its motor-off flight (with a motor) and the short form's figures. result.json,
    trajectories, residuals, figures (drawn by `drawing`'s workers; None: in this process) and
    report.html when `out` (None: nothing written). on_flown(trajectories): what was flown,
    experiment -> {"target" or "measured", "candidate" (and "no_thrust")}: Trajectory."""
    from ..matching.cases import Case
    from ..matching.experiments import case_evaluator, stack

    problem = scenario.as_experiments()
    fmu = scenario_fmu(scenario)
    beside, study = None, None
    with case_evaluator(problem, fmu) as evaluator:
        one = one_component(problem, evaluator)
        if one is not None:
            beside, study = shown.fly(one, {"candidate": design}, "candidate")
            per = {problem.experiments[0].name: beside.scores["candidate"]}
            flown = {problem.experiments[0].name: beside.flown}
        else:
            per = {e.name: evaluator.evaluate_case(Case(design=problem.experiment_design(design, e.name),
                                                        experiment=e.name)).evaluation
                   for e in problem.experiments}
            flown = shown.fit_flights(problem, evaluator, design, "candidate")
    if on_flown:
        on_flown(flown)
    total = stack(design, [(e, per[e.name]) for e in problem.experiments])
    summary = {"status": RunStatus.OK if total.ok else RunStatus.FAILED, "message": total.message, "design": design,
               "ok": total.ok, "J": total.J, "epsilon": total.epsilon,
               "J_channels": by_channel(total.J_channels), "epsilon_channels": by_channel(total.epsilon_channels),
               "parameters": {k: design[k] for k in design if k in problem.optimization.free or k in FREE_PARAMETERS},
               "reference": fit_references(problem), "experiments": experiment_scores(problem, per),
               "fit_quality": fit_quality_record(problem, per, 0) if total.ok else None,
               **outlier_record(problem, flown, per, "candidate"),
               **fmu_record(fmu), "config_sha256": scenario.sha256, "config": str(scenario.source),
               "versions": versions()}
    if beside is not None:
        summary.update(reference=scenario.design(scenario.objective.reference), **shown.motor_summary(study))
    if out is None:
        return summary
    write_result(out.staging, summary)       # first: small, and the numbers whatever the files after it do
    if beside is None:
        shown.write_experiment_files(out, problem, "simulate", summary, flown, per, "candidate", drawing)
        return summary
    with Figures(drawing) as figures:
        beside.write(out, problem, {"target": "target (reference)", "candidate": "candidate",
                                     "no_thrust": "candidate, motor off"}, "candidate", figures)
        shown.draw_motor(out, study, beside.times, shown.run_title(scenario, out), figures)
    shown.write_report_page(out, scenario, "simulate", summary,
                            {"full weight": summary["reference"], "candidate": design},
                            {"full weight": (0.0, 0.0), "candidate": (summary["J"], summary["epsilon"])}, "candidate")
    return summary
