"""The Monte Carlo on a cluster of separate processes: a real `dask scheduler` and two
`dask worker` processes on loopback, started and stopped here. Chunks of many flights (the
issue: one task per flight made Dask cost 1.5-3.8x the thread engine), lean results, and
the rows equal to the serial run's, bit for bit."""

import pytest

from orchestrator.engines import EngineChoice
from orchestrator.engines.dask_cluster import DaskEngine
from orchestrator.io.run_folder import read_points
from orchestrator.matching.cases import Case
from orchestrator.studies.robustness import plan_points, robustness_job
from tests.studies.dask_processes import DaskProcesses

DESIGN = {"m": 14.996, "x_cm": 0.03, "Ixx": 0.7, "I": 6.2}
SAMPLES, SEED = 60, 9


@pytest.fixture(scope="module")
def processes(tmp_path_factory):
    cluster = DaskProcesses(2, tmp_path_factory.mktemp("dask"))
    try:
        cluster.wait()
        yield cluster
    finally:
        cluster.stop()
    assert all(p.poll() is not None for p in cluster.processes)


def test_robustness_on_separate_dask_processes_equals_serial(scenario, processes, tmp_path):
    robustness = scenario.robustness_section()
    robustness_job(scenario, robustness, DESIGN, tmp_path / "serial", samples=SAMPLES, seed=SEED,
                   engine=EngineChoice("serial"))
    engines = []
    summary = robustness_job(scenario, robustness, DESIGN, tmp_path / "dask", samples=SAMPLES, seed=SEED,
                             engine=EngineChoice("dask", scheduler=processes.address),
                             on_start=lambda engine, _counts: engines.append(engine.describe()))
    assert engines == [f"dask ({processes.address}, 2 worker threads)"]
    assert summary["status"] == "complete" and summary["ok"] == SAMPLES
    assert read_points(tmp_path / "dask") == read_points(tmp_path / "serial")


def test_chunks_carry_many_flights_and_come_back_lean(scenario, processes):
    points = plan_points(scenario.robustness_section(), scenario, DESIGN, 200, SEED)
    items = ((key, case) for key, case, _row in points)         # a generator: sized by count
    sizes: list = []
    with DaskEngine(scenario, scenario.fmu, scheduler=processes.address) as engine:
        real = engine.client.submit

        def submit(function, name, cases, *args, **kwargs):
            sizes.append(len(cases))
            return real(function, name, cases, *args, **kwargs)

        engine.client.submit = submit
        results = dict(engine.stream(items, lean=True, count=len(points)))
        streamed = list(sizes)
        full = dict(engine.stream([("one", Case(design=DESIGN))]))
    assert len(results) == len(points) and sum(streamed) == len(points)
    assert max(streamed) >= 10 and len(streamed) < len(points) / 5          # not one task per flight
    assert all(r.evaluation.residual is None for r in results.values())
    assert full["one"].evaluation.residual is not None                # the optimiser's stream keeps it
