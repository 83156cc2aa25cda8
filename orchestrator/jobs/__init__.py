"""The work behind the CLI's commands: computing and file output, no printing.

Each job returns a summary dict; the CLI turns it into text. Progress goes
through callbacks. Every job takes every scenario: it flies the scenario as a
list of experiments (Scenario.as_experiments: the short form is a list of one).
"""

from .common import SINGLE_EXPERIMENT, Listeners, RunRequest, named_start_problem, scenario_fmu
from .identify import identify_job, rank_flights_job
from .optimize import optimize_job
from .simulate import similarity_job, simulate_job
from .ssp import experiment_scenario, export_ssp_job

__all__ = ["SINGLE_EXPERIMENT", "Listeners", "RunRequest", "experiment_scenario", "export_ssp_job", "identify_job",
           "named_start_problem", "optimize_job", "rank_flights_job", "scenario_fmu", "similarity_job",
           "simulate_job"]
