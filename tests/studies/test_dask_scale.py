"""Surface and Monte Carlo on a real local Dask cluster (loopback) against the serial loop.

Bit for bit: every CSV cell (repr of each float) of a Dask run equals the
serial in-process run's. Also: a worker killed mid-run, resume after an
interruption, the same samples whatever the number of workers, failures kept.
"""

import os
import pickle
import signal

import psutil
import pytest

from orchestrator.config.scenario import load_scenario
from orchestrator.engines import EngineChoice, make_engine
from orchestrator.engines.dask_cluster import DaskEngine
from orchestrator.engines.serial import SerialEngine
from orchestrator.errors import InputError
from orchestrator.io.run_folder import read_points
from orchestrator.matching.cases import Case, CaseEvaluator
from orchestrator.studies.robustness import robustness_job
from orchestrator.studies.surface import plan_surface, surface_job
from tests.conftest import ROOT

SAMPLES, SEED = 6, 5
DESIGN = {"m": 14.996, "x_cm": 0.03, "Ixx": 0.7, "I": 6.2}
SERIAL = EngineChoice("serial")


@pytest.fixture(scope="module")
def plan(scenario):
    return plan_surface(scenario, grid=(3, 3), cut_points=3)


@pytest.fixture(scope="module")
def dask_engine(cluster):
    return EngineChoice("dask", scheduler=cluster.scheduler_address)


@pytest.fixture(scope="module")
def serial_surface(scenario, plan, tmp_path_factory):
    out = tmp_path_factory.mktemp("serial") / "surface"
    surface_job(scenario, plan, out, engine=SERIAL)
    return read_points(out)


@pytest.fixture(scope="module")
def serial_robustness(scenario, tmp_path_factory):
    out = tmp_path_factory.mktemp("serial") / "robustness"
    robustness_job(scenario, scenario.robustness_section(), DESIGN, out, samples=SAMPLES, seed=SEED,
                   engine=SERIAL)
    return read_points(out)


def test_surface_on_dask_equals_serial_bit_for_bit(scenario, plan, dask_engine, serial_surface, tmp_path):
    summary = surface_job(scenario, plan, tmp_path / "s", engine=dask_engine)
    assert summary["status"] == "complete" and summary["ok"] == 15 == len(serial_surface)
    assert {p.kind for p in plan.points} == {"grid", "ratio", "I_max"}
    assert read_points(tmp_path / "s") == serial_surface
    for name in ("J_surface.png", "cut_ratio.png", "cut_I_max.png", "surface.json"):
        assert (tmp_path / "s" / name).stat().st_size > 0


def test_robustness_on_dask_equals_serial_bit_for_bit(scenario, dask_engine, serial_robustness, tmp_path):
    summary = robustness_job(scenario, scenario.robustness_section(), DESIGN, tmp_path / "r",
                             samples=SAMPLES, seed=SEED, engine=dask_engine)
    assert summary["status"] == "complete" and summary["ok"] == SAMPLES
    assert read_points(tmp_path / "r") == serial_robustness
    assert summary["second_design"]["status"] == "ok"
    assert 0.0 <= summary["epsilon"]["probability"] <= 1.0
    for name in ("J_histogram.png", "epsilon_histogram.png", "epsilon_channels_histogram.png",
                 "statistics.csv", "robustness.json"):
        assert (tmp_path / "r" / name).stat().st_size > 0


def test_dispersed_start_flies_its_own_target(serial_robustness):
    """Samples start elsewhere, so each is scored against a target from that start."""
    rows = [r for k, r in serial_robustness.items() if k.startswith("sample/")]
    assert len({r["speed_m_s"] for r in rows}) == SAMPLES
    assert all(r["status"] == "ok" for r in rows)


def listening_hosts() -> set[str]:
    """Hosts of the sockets this process and its children listen on."""
    me = psutil.Process()
    return {c.laddr.ip for p in [me, *me.children(recursive=True)]
            for c in p.net_connections(kind="inet") if c.status == psutil.CONN_LISTEN}


@pytest.mark.slow
def test_samples_are_the_same_with_one_worker(scenario, serial_robustness, tmp_path):
    hosts = []
    robustness_job(scenario, scenario.robustness_section(), DESIGN, tmp_path / "r1", samples=SAMPLES,
                   seed=SEED, engine=EngineChoice("dask", workers=1),
                   on_start=lambda engine, _counts: hosts.append((engine.workers, listening_hosts())))
    assert read_points(tmp_path / "r1") == serial_robustness
    assert hosts == [(1, {"127.0.0.1"})]        # the command's own cluster: loopback only


@pytest.mark.slow
def test_a_killed_worker_loses_no_point(scenario, plan, serial_surface, tmp_path):
    killed = []

    def kill_one(_key, _result, counts):
        if counts.computed == 2 and not killed:
            pid = sorted(engine.worker_pids().values())[0]
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

    def keep(e, _counts):
        nonlocal engine
        engine = e

    engine = None
    summary = surface_job(scenario, plan, tmp_path / "k", engine=EngineChoice("dask", workers=2),
                          on_start=keep, on_point=kill_one)
    assert killed
    with pytest.raises(ProcessLookupError):
        os.kill(killed[0], 0)
    assert summary["status"] == "complete" and summary["errors"] == 0
    assert read_points(tmp_path / "k") == serial_surface


def test_resume_computes_only_the_missing_points(scenario, plan, dask_engine, serial_surface, tmp_path):
    out = tmp_path / "resume"

    def interrupt(_key, _result, counts):
        if counts.computed == 6:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        surface_job(scenario, plan, out, engine=SERIAL, on_point=interrupt)
    assert len(read_points(out)) == 6
    with open(out / "points.csv", "a") as handle:      # a row cut short by the interruption
        handle.write("grid/2/2,grid,2,2,14.9")
    started = []
    summary = surface_job(scenario, plan, out, engine=dask_engine, resume=True,
                          on_start=lambda engine, counts: started.append(counts.already))
    assert started == [6] and summary["computed_now"] == 9 and summary["status"] == "complete"
    assert read_points(out) == serial_surface
    again = surface_job(scenario, plan, out, engine=dask_engine, resume=True,
                        on_start=lambda *_: started.append("engine started"))
    assert again["computed_now"] == 0 and started == [6]
    with pytest.raises(InputError, match="parameters differ"):
        surface_job(scenario, plan_surface(scenario, grid=(4, 3), cut_points=3), out,
                    engine=dask_engine, resume=True)


def test_failures_are_recorded_with_their_reason(scenario, cluster):
    good = Case(design=DESIGN)
    rejected = Case(design={**DESIGN, "Ixx": -1.0})
    broken = Case(design=DESIGN, start={"no_such_field": 1.0})     # raises on the worker
    cases = [("good", good), ("rejected", rejected), ("broken", broken)]
    with DaskEngine(scenario, scenario.fmu, scheduler=cluster.scheduler_address, retries=1) as engine:
        results = dict(engine.stream(cases))
    with make_engine("serial", scenario, scenario.fmu) as serial:
        expected = serial.evaluator.evaluate_case(rejected)
    assert results["good"].status == "ok"
    assert results["rejected"].status == "failed"
    assert "parameter Ixx = -1.0 must be >= 1e-12 kg.m2" in results["rejected"].evaluation.message
    assert results["rejected"].evaluation.message == expected.evaluation.message
    assert results["broken"].status == "error" and "no_such_field" in results["broken"].evaluation.message


def test_failed_points_stay_in_the_surface(scenario, dask_engine, tmp_path):
    plan = plan_surface(scenario, grid=(2, 2), fix={"m": -1.0}, cut_points=0)
    summary = surface_job(scenario, plan, tmp_path / "f", engine=dask_engine)
    rows = read_points(tmp_path / "f")
    assert summary["failed"] == 4 and len(rows) == 4
    assert all(r["status"] == "failed" and "parameter m = -1.0" in r["message"] for r in rows.values())
    assert (tmp_path / "f" / "J_surface.png").is_file()


def test_map_matches_the_optimisers_serial_engine(scenario, cluster):
    designs = [DESIGN, {**DESIGN, "Ixx": 0.6}, {**DESIGN, "I": 5.9}]
    with DaskEngine(scenario, scenario.fmu, scheduler=cluster.scheduler_address) as engine:
        assert engine.workers == 2
        parallel = engine.map(designs)
    with CaseEvaluator(scenario, scenario.fmu) as evaluator:
        serial = SerialEngine(evaluator).map(designs)
    assert [repr(e) for e in parallel] == [repr(e) for e in serial]


def test_each_stream_gets_its_own_cases_results(scenario, cluster):
    """Consecutive streams (an optimiser's evaluations, a robust design's samples) on one
    engine: each yields its own cases' numbers. Before, every stream named its tasks from 0
    again, and a task whose name the cluster still held came back with that earlier task's
    result (another batch's cases, or fewer of them)."""
    rounds = [[{**DESIGN, "I": 5.6 + 0.05 * (r + k)} for k in range(2)] for r in range(6)]
    with CaseEvaluator(scenario, scenario.fmu) as evaluator:
        expected = [SerialEngine(evaluator).map(designs) for designs in rounds]
    with DaskEngine(scenario, scenario.fmu, scheduler=cluster.scheduler_address) as engine:
        for designs, wanted in zip(rounds, expected, strict=True):
            got = dict(engine.stream([(k, Case(design=d)) for k, d in enumerate(designs)], batch=1))
            assert sorted(got) == [0, 1]
            assert [repr(got[k].evaluation) for k in (0, 1)] == [repr(e) for e in wanted]


def test_the_scenario_travels_by_pickle(scenario):
    assert pickle.loads(pickle.dumps(scenario)) == scenario


def test_an_aero_database_file_travels_with_the_work(scenario_file, cluster, tmp_path):
    """A component's aero database is sent as bytes; the worker flies its own copy."""
    database = ROOT / "models" / "aero" / "example_sphere_cone.json"
    text = scenario_file.read_text().replace(
        "    vehicle: " + str(ROOT / "models" / "vehicles" / "lightweight.yaml"),
        "    vehicle: " + str(ROOT / "models" / "vehicles" / "lightweight.yaml")
        + f"\n    parameters: {{aero_database: {database}}}")
    path = tmp_path / "with_database.yaml"
    path.write_text(text)
    scenario = load_scenario(path)
    assert scenario.candidate.parameters["aero_database"] == str(database)
    case = [("one", Case(design=DESIGN))]
    with DaskEngine(scenario, scenario.fmu, scheduler=cluster.scheduler_address) as engine:
        remote = dict(engine.stream(case))["one"]
        used = engine.client.run(_databases_in_use)
    with make_engine("serial", scenario, scenario.fmu) as serial:
        local = dict(serial.stream(case))["one"]
    assert remote.status == "ok" and repr(remote) == repr(local)
    in_use = [p for paths in used.values() for p in paths]
    assert in_use and all(p != str(database) and p.endswith(database.name) for p in in_use)


def _databases_in_use() -> list[str]:
    from orchestrator.engines.dask_cluster import _EVALUATORS

    return [e.evaluator.scenario.candidate.parameters["aero_database"]
            for e in _EVALUATORS.values() if e.evaluator is not None]
