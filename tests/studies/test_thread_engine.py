"""The thread engine against the serial one: the same rows bit for bit; lost cases kept as
errors; a stream stopped early; `auto` picks threads only when flights can overlap."""

import dataclasses
import math
import threading

import pytest

from orchestrator.config.scenario import load_scenario
from orchestrator.engines import EngineChoice, make_engine
from orchestrator.engines.base import FIRST_CHUNK
from orchestrator.engines.factory import threads_pay
from orchestrator.engines.threads import ThreadEngine
from orchestrator.io.run_folder import read_points
from orchestrator.matching.cases import Case
from orchestrator.paths import THRUST_LAW_FMU
from orchestrator.studies.robustness import robustness_job
from orchestrator.studies.surface import plan_surface, surface_job
from tests.conftest import ROOT

DESIGN = {"m": 14.996, "x_cm": 0.03, "Ixx": 0.7, "I": 6.2}
THREADS = EngineChoice("threads", workers=2)


@pytest.fixture(autouse=True)
def _compiled_loop(loop_library):
    return loop_library


def test_surface_and_monte_carlo_on_threads_equal_serial_bit_for_bit(scenario, tmp_path):
    plan = plan_surface(scenario, grid=(4, 3), cut_points=3)
    robustness = scenario.robustness_section()
    for engine, name in ((EngineChoice("serial"), "serial"), (THREADS, "threads")):
        surface_job(scenario, plan, tmp_path / f"s-{name}", engine=engine)
        robustness_job(scenario, robustness, DESIGN, tmp_path / f"r-{name}", samples=8, seed=3, engine=engine)
    surface = read_points(tmp_path / "s-threads")
    assert len(surface) == 12 + 6 and all(row["status"] == "ok" for row in surface.values())
    assert surface == read_points(tmp_path / "s-serial")
    assert read_points(tmp_path / "r-threads") == read_points(tmp_path / "r-serial")


def test_no_evaluator_serves_two_threads_at_once_and_lost_cases_are_errors(scenario):
    cases = [(i, Case(design={**DESIGN, "Ixx": 0.6 + 0.01 * i})) for i in range(12)]
    cases.append(("rejected", Case(design={**DESIGN, "Ixx": -1.0})))
    broken = ("broken", Case(design=DESIGN, start={"no_such_field": 1.0}))     # raises in the case
    threads, overlaps = set(), []
    with ThreadEngine(scenario, scenario.fmu, workers=2) as engine:
        assert len(engine._evaluators) == 2
        assert engine._evaluators[0].session is not engine._evaluators[1].session
        for evaluator in engine._evaluators:
            busy = threading.Lock()

            def watched(case, _evaluate=evaluator.evaluate_case, _busy=busy):
                if not _busy.acquire(blocking=False):
                    overlaps.append(case)
                    return _evaluate(case)
                try:
                    threads.add(threading.get_ident())
                    return _evaluate(case)
                finally:
                    _busy.release()

            evaluator.evaluate_case = watched
        results = dict(engine.stream([*cases, broken]))
    with make_engine("serial", scenario, scenario.fmu) as serial:
        expected = dict(serial.stream(cases))
    assert not overlaps and threading.get_ident() not in threads
    assert [repr(results[k]) for k, _ in cases] == [repr(expected[k]) for k, _ in cases]
    assert results["broken"].status == "error" and "no_such_field" in results["broken"].evaluation.message
    assert results["rejected"].status == "failed"


def test_a_stream_stopped_early_leaves_the_engine_usable(scenario):
    cases = [(i, Case(design={**DESIGN, "I": 5.5 + 0.02 * i})) for i in range(40)]
    with ThreadEngine(scenario, scenario.fmu, workers=2, window=4) as engine:
        stream = engine.stream(cases)
        first = [next(stream) for _ in range(3)]
        stream.close()
        again = engine.map([DESIGN])
    assert [key for key, _ in first] == [0, 1, 2] and again[0].ok


def test_auto_picks_threads_only_when_every_fmu_is_compiled(scenario, fmu_path, native_fmu_path):
    assert threads_pay(scenario, native_fmu_path)
    assert not threads_pay(scenario, fmu_path)                    # the pythonfmu vehicle holds the GIL
    thrust = load_scenario(ROOT / "models" / "scenarios" / "thrust_augmented.yaml")
    assert threads_pay(thrust, native_fmu_path)                   # its thrust law is native (the default)
    motor = next(name for name, c in thrust.components.items() if c.fmu is not None)
    python_law = dataclasses.replace(thrust, components={
        **thrust.components, motor: dataclasses.replace(thrust.components[motor], fmu=THRUST_LAW_FMU)})
    assert not threads_pay(python_law, native_fmu_path)           # a pythonfmu thrust law holds the GIL
    with make_engine("auto", scenario, native_fmu_path, workers=2) as engine:
        assert isinstance(engine, ThreadEngine) and engine.workers == 2


def test_cases_in_batches_come_back_in_order_equal_to_serial(scenario):
    """A task of `batch` consecutive cases runs on one evaluator; the stream still yields every
    case once, in order, with serial's numbers (a last, shorter batch included)."""
    cases = [(i, Case(design={**DESIGN, "I": 5.6 + 0.03 * i})) for i in range(11)]
    seen: list[list[int]] = []
    with ThreadEngine(scenario, scenario.fmu, workers=2, window=2) as engine:
        real = engine._evaluate
        engine._evaluate = lambda batch, lean: seen.append([c.design["I"] for c in batch]) or real(batch, lean)
        results = list(engine.stream(cases, batch=4))
        default = list(engine.stream(cases * 8))         # 88 cases: chunks sized by ChunkSizer
    with make_engine("serial", scenario, scenario.fmu) as serial:
        expected = list(serial.stream(cases))
    assert [k for k, _ in results] == list(range(11))
    assert [repr(r) for _, r in results] == [repr(r) for _, r in expected]
    assert [len(b) for b in seen[:3]] == [4, 4, 3]
    sizes = [len(b) for b in seen[3:]]
    assert sum(sizes) == 88 and sizes[:2] == [FIRST_CHUNK] * 2      # nothing measured yet
    assert FIRST_CHUNK < sizes[2] <= math.ceil((88 - 2 * FIRST_CHUNK) / (2 * 2))   # <= half a thread's share left
    assert [repr(r) for _, r in default] == [repr(r) for _, r in expected] * 8
