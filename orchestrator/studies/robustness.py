"""Monte Carlo robustness of a design, and the method's "second design" check.

Samples are drawn from the scenario's `robustness:` dispersions
(orchestrator.config.robustness; the draws: orchestrator.studies.sampling)
around a nominal design (--result's optimum, or the candidate vehicle's own
values). A sample whose initial state, environment or aero scales apply to
both vehicles is scored against a target flown from the same dispersed
conditions (orchestrator.matching.cases). Two more points: the nominal design
itself and the second design (the nominal moved by second_design, e.g. centre
of mass 20 %, inertias 5 %: docs/method.md, "Dispersions and robustness"), both against the
nominal target.

Statistics over the samples: J and SMM epsilon (overall and per channel), and
the probability that epsilon stays at or under objective.epsilon_tolerance. A
failed sample counts as not under the tolerance; the number failed is stated.
The probability's 95 % interval is Wilson's score interval.
"""

import math
import time

import numpy as np

from rv6dof.frames import STATE_NAMES

from ..builds.prepare import prepare_fmu
from ..config.parameters import DESIGN_PARAMETERS
from ..config.robustness import KEYS, Robustness
from ..config.scenario import Scenario
from ..engines import DEFAULT_ENGINE, EngineChoice
from ..errors import InputError
from ..fmi.model_description import variable_names
from ..io.atomic import write_atomic
from ..io.run_folder import RunFolder
from ..io.serialise import write_json
from ..limits import flag, option_problems
from ..matching.cases import Case
from .points import SCORE_COLUMNS, RunCounts, identity, number, run_info, run_points
from .sampling import degenerate, nominal_si, sample, second_design, variates_of
from .statistics import probability_under, statistics


def columns(robustness: Robustness) -> list[str]:
    extra = [d.key for d in robustness.dispersions if d.kind != "design"]
    return ["key", "kind", "index", *DESIGN_PARAMETERS, *extra, *SCORE_COLUMNS]


def check_fmu_parameters(robustness: Robustness, fmu, source: str = "robustness") -> None:
    """Every FMU parameter the dispersions set must exist in the FMU (InputError otherwise)."""
    names = variable_names(fmu)
    problems = [f"robustness.dispersions.{d.key}: the FMU {fmu} has no parameter {d.fmu_parameter!r}"
                for d in robustness.dispersions if d.fmu_parameter and d.fmu_parameter not in names]
    if problems:
        raise InputError(source, problems)


def plan_points(robustness: Robustness, scenario: Scenario, design: dict, samples: int, seed: int) -> list:
    """(key, Case, row) for the nominal design, the second design and every sample."""
    nominal_values = {d.key: nominal_si(d, scenario, design) / d.to_si
                      for d in robustness.dispersions if d.kind != "design"}
    second = second_design(robustness, design)
    points = [("nominal", Case(design=dict(design)),
               {"key": "nominal", "kind": "nominal", "index": -1, **design, **nominal_values}),
              ("second", Case(design=second),
               {"key": "second", "kind": "second_design", "index": -1, **second, **nominal_values})]
    drawn = variates_of(robustness, range(samples), seed)
    for i in range(samples):
        s = sample(robustness, scenario, design, i, seed, drawn[i])
        values = {k: v for k, v in s.values.items() if KEYS[k][0] != "design"}
        points.append((f"sample/{i}", s.case,
                       {"key": f"sample/{i}", "kind": "sample", "index": i, **s.case.design, **values}))
    return points


def robustness_job(scenario: Scenario, robustness: Robustness, design: dict, outdir, *,
                   samples: int | None = None, seed: int | None = None,
                   engine: EngineChoice = DEFAULT_ENGINE, resume: bool = False, force: bool = False,
                   on_start=None, on_point=None, drawing=None) -> dict:
    """Fly what OUTDIR lacks of the Monte Carlo; then write robustness.json, a summary CSV, plots
    (drawn by `drawing`'s workers, orchestrator.report.drawing; None: here)."""
    started = time.perf_counter()
    samples = robustness.samples if samples is None else samples
    seed = robustness.seed if seed is None else seed
    problems = option_problems({"samples": samples, "seed": seed}, flag)
    if problems:
        raise InputError("command line", problems)
    fmu = prepare_fmu(scenario.fmu, scenario.source.name)
    check_fmu_parameters(robustness, fmu, scenario.source.name)
    parameters = {"command": "robustness", **identity(scenario, fmu), "design": design,
                  "samples": samples, "seed": seed,
                  "dispersions": [vars(d) for d in robustness.dispersions],
                  "second_design": robustness.second_design}
    folder = RunFolder(outdir, parameters, columns(robustness), resume=resume, force=force,
                       inputs=scenario.inputs,
                       info={"scenario": str(scenario.source), "fmu": str(fmu)})
    points = plan_points(robustness, scenario, design, samples, seed)
    with folder:                      # the folder stays locked until its outputs are written
        counts = run_points(folder, engine, scenario, fmu, points, on_start, on_point)
        summary = summarise(scenario, robustness, design, folder.done, samples, counts)
        summary.update({"seed": seed, "notes": degenerate(robustness, scenario, design),
                        "wall_time_s": time.perf_counter() - started, **run_info(scenario, folder, engine)})
        write_robustness_outputs(folder, scenario, folder.done, samples, summary, drawing)
    return summary


def _scores(row: dict | None) -> dict:
    if row is None:
        return {"status": "missing"}
    return {"status": row["status"], "message": row["message"], "J": number(row["J"]),
            "epsilon": number(row["epsilon"]),
            "epsilon_channels": {n: number(row[f"epsilon_{n}"]) for n in STATE_NAMES},
            "design": {k: number(row[k]) for k in DESIGN_PARAMETERS}}


def sample_arrays(rows: dict, samples: int) -> dict:
    """J, epsilon and epsilon per channel of samples 0..samples-1 (nan unless status ok)."""
    J, eps = np.full(samples, np.nan), np.full(samples, np.nan)
    channels = np.full((samples, len(STATE_NAMES)), np.nan)
    status = []
    for i in range(samples):
        row = rows.get(f"sample/{i}")
        status.append(row["status"] if row else "missing")
        if row and row["status"] == "ok":
            J[i], eps[i] = number(row["J"]), number(row["epsilon"])
            channels[i] = [number(row[f"epsilon_{n}"]) for n in STATE_NAMES]
    return {"J": J, "epsilon": eps, "channels": channels, "status": status}


def summarise(scenario: Scenario, robustness: Robustness, design: dict, rows: dict, samples: int,
              counts: RunCounts) -> dict:
    tolerance = scenario.objective.epsilon_tolerance
    weighted = [n for n, w in zip(STATE_NAMES, scenario.objective.weights, strict=False) if w > 0]
    arrays = sample_arrays(rows, samples)
    status = arrays["status"]
    scored = sum(s in ("ok", "failed") for s in status)
    nominal, second = _scores(rows.get("nominal")), _scores(rows.get("second"))
    done = all(s in ("ok", "failed") for s in status) and "missing" not in (nominal["status"],
                                                                           second["status"])
    per_channel = {}
    for k, name in enumerate(STATE_NAMES):
        per_channel[name] = {**statistics(arrays["channels"][:, k]), "weighted": name in weighted,
                             **probability_under(arrays["channels"][:, k], tolerance, scored)}
    comparison = {}
    if nominal["status"] == "ok" and second["status"] == "ok":
        comparison = {"J_ratio": second["J"] / nominal["J"] if nominal["J"] else math.nan,
                      "epsilon_difference": second["epsilon"] - nominal["epsilon"]}
    return {
        "status": "complete" if done else "incomplete",
        "samples": samples, "ok": status.count("ok"), "failed": status.count("failed"),
        "errors": status.count("error"), "missing": status.count("missing"),
        "computed_now": counts.computed, "already_done": counts.already,
        "epsilon_tolerance": tolerance, "weighted_channels": weighted,
        "nominal": nominal, "second_design": {**second, "moves": robustness.second_design, **comparison},
        "J": statistics(arrays["J"]),
        "epsilon": {**statistics(arrays["epsilon"]),
                    **probability_under(arrays["epsilon"], tolerance, scored)},
        "epsilon_channels": per_channel,
        "dispersions": [{**vars(d), "kind": d.kind} for d in robustness.dispersions],
        "design": design,
        "failures": [{"key": k, "message": r["message"]} for k, r in rows.items()
                     if r["status"] != "ok"][:50],
    }


def write_robustness_outputs(folder: RunFolder, scenario: Scenario, rows: dict, samples: int,
                             summary: dict, drawing=None) -> None:
    from ..report.drawing import Figures
    from ..report.figure import figure_title
    from ..report.html import robustness_tables, write_study_report
    from ..report.study_plots import channel_histograms_figure, histogram_figure
    from ..report.units import j_unit

    arrays = sample_arrays(rows, samples)
    tolerance = summary["epsilon_tolerance"]
    nominal, second = summary["nominal"], summary["second_design"]
    title = figure_title(scenario.name, folder.path)
    with Figures(drawing) as figures:   # the statistics and robustness.json while they are drawn
        figures.draw(histogram_figure, folder.file("J_histogram.png"), arrays["J"],
                     f"J of each sample ({j_unit(scenario.objective.weights, short=True)}, log scale)",
                     log=True, marks={"nominal": nominal.get("J", math.nan),
                                      "second design": second.get("J", math.nan)}, title=title)
        figures.draw(histogram_figure, folder.file("epsilon_histogram.png"), arrays["epsilon"],
                     "SMM epsilon of each sample (max over weighted channels, fraction)", tolerance=tolerance,
                     marks={"nominal": nominal.get("epsilon", math.nan),
                            "second design": second.get("epsilon", math.nan)}, title=title)
        weighted = summary["weighted_channels"]
        figures.draw(
            channel_histograms_figure, folder.file("epsilon_channels_histogram.png"),
            {n: arrays["channels"][:, STATE_NAMES.index(n)] for n in weighted}, tolerance=tolerance,
            marks={n: {"nominal": nominal.get("epsilon_channels", {}).get(n, math.nan),
                       "second design": second.get("epsilon_channels", {}).get(n, math.nan)}
                   for n in weighted}, title=title)
        lines = ["quantity,n,mean,std,min,p05,p50,p95,max,probability_under_tolerance\n"]
        entries = [("J", summary["J"], None), ("epsilon", summary["epsilon"], summary["epsilon"])]
        entries += [(f"epsilon_{n}", s, s) for n, s in summary["epsilon_channels"].items()]
        for name, stats, probability in entries:
            cells = [name, str(stats.get("n", 0))] + [repr(stats[k]) if k in stats else ""
                                                      for k in ("mean", "std", "min", "p05", "p50", "p95", "max")]
            cells.append(repr(probability["probability"]) if probability else "")
            lines.append(",".join(cells) + "\n")
        write_atomic(folder.file("statistics.csv"), "".join(lines))
        write_json(folder.file("robustness.json"), summary)
    write_study_report(folder.path, command="robustness", scenario=scenario.name, summary=summary,
                       tables=robustness_tables(summary),
                       figure_names=("J_histogram.png", "epsilon_histogram.png", "epsilon_channels_histogram.png"))
