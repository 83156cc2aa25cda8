"""Streamed studies (docs/scale.md): statistics that hold a bounded tally, samples made as the
engine takes them, and --resume rebuilding the tally from the folder alone."""

import math
import time

import numpy as np
import pytest

from orchestrator.engines import EngineChoice
from orchestrator.engines.base import FIRST_CHUNK, MAX_CHUNK, TARGET_TASK_S, ChunkSizer
from orchestrator.io.run_folder import RunFolder, read_points
from orchestrator.progress import Callback, PointProgress, Tracker, duration_text
from orchestrator.studies import robustness as robustness_module
from orchestrator.studies.points import RunCounts
from orchestrator.studies.robustness import Tally, columns, robustness_job
from orchestrator.studies.statistics import RESERVOIR, StreamedStatistics, sample_keys, statistics

DESIGN = {"m": 14.996, "x_cm": 0.03, "Ixx": 0.7, "I": 6.2}
SERIAL = EngineChoice("serial")


def streamed(values, block: int) -> StreamedStatistics:
    stats = StreamedStatistics()
    for start in range(0, values.size, block):
        stats.add(values[start:start + block], sample_keys(np.arange(start, min(start + block, values.size))))
    return stats


def test_moments_and_quantiles_equal_numpys_while_the_reservoir_holds_every_value():
    values = np.random.default_rng(3).lognormal(10.0, 1.0, 5_000)
    values[::97] = np.nan                                       # failed samples are skipped
    finite = values[np.isfinite(values)]
    one = statistics(values)                                    # one block: numpy's own arithmetic
    assert one["n"] == finite.size and one["mean"] == finite.mean() and one["std"] == finite.std()
    for q in (5, 50, 95):
        assert one[f"p{q:02d}"] == np.percentile(finite, q)
    merged = streamed(values, 333).summary()                    # Welford / Chan, 16 blocks
    assert merged["mean"] == pytest.approx(finite.mean(), rel=1e-13)
    assert merged["std"] == pytest.approx(finite.std(), rel=1e-12)
    assert {k: merged[k] for k in ("n", "min", "max", "p05", "p50", "p95")} == \
           {k: one[k] for k in ("n", "min", "max", "p05", "p50", "p95")}
    assert "quantile_rank_error" not in merged


def test_beyond_the_reservoir_quantiles_stay_within_their_stated_error():
    n = 20 * RESERVOIR
    values = np.random.default_rng(5).standard_normal(n)
    stats = streamed(values, 4096)
    summary = stats.summary()
    assert stats.values.size == RESERVOIR and summary["n"] == n
    for q in (5, 50, 95):
        rank = np.mean(values <= summary[f"p{q:02d}"])           # the estimate's true rank
        error = summary["quantile_rank_error"][f"p{q:02d}"]
        assert error == pytest.approx(math.sqrt(q / 100 * (1 - q / 100) / RESERVOIR))
        assert abs(rank - q / 100) < 4 * error                  # 4 sigma: fails 1 in 16,000
    assert int(stats.histogram.counts.sum()) + stats.histogram.not_positive == n


def test_the_reservoir_does_not_depend_on_the_order_the_samples_arrive():
    values = np.random.default_rng(7).standard_normal(3 * RESERVOIR)
    order = np.random.default_rng(8).permutation(values.size)
    a = streamed(values, 1000)
    b = StreamedStatistics()
    for chunk in np.array_split(order, 17):
        b.add(values[chunk], sample_keys(chunk))
    assert np.array_equal(np.sort(a.values), np.sort(b.values))
    assert a.summary()["p50"] == b.summary()["p50"]


def test_chunks_grow_to_the_target_and_spread_the_tail():
    sizer = ChunkSizer(workers=2, count=1000)
    assert sizer.next() == FIRST_CHUNK
    sizer.sent(2)
    sizer.observe(2, 0.008)                                     # 4 ms a case
    assert sizer.next() == min(round(TARGET_TASK_S / 0.004), math.ceil(998 / 4))
    sizer = ChunkSizer(workers=64)
    sizer.observe(10, 1e-6)
    assert sizer.next() == MAX_CHUNK
    assert ChunkSizer(workers=2, count=1000, fixed=3).next() == 3


def test_the_first_row_comes_before_more_than_a_block_of_samples_is_made(scenario, tmp_path, monkeypatch):
    """A million samples: the engine takes them as it goes (before, plan_points made every case
    and row first: ~80 s and ~6 GB). Stopped at the first row."""
    made = []
    real = robustness_module.Sampler.sample
    monkeypatch.setattr(robustness_module.Sampler, "sample", lambda *a, **k: made.append(1) or real(*a, **k))

    def stop(_key, _result, _counts):
        raise KeyboardInterrupt

    started = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        robustness_job(scenario, scenario.robustness_section(), DESIGN, tmp_path / "big", samples=10**6,
                       seed=1, engine=SERIAL, on_point=stop)
    assert len(made) <= robustness_module.SAMPLE_BLOCK
    assert time.perf_counter() - started < 20
    assert len(read_points(tmp_path / "big")) == 1


def test_resume_rebuilds_the_statistics_of_an_uninterrupted_run(scenario, tmp_path):
    robustness = scenario.robustness_section()
    whole = robustness_job(scenario, robustness, DESIGN, tmp_path / "whole", samples=12, seed=2, engine=SERIAL)

    def interrupt(_key, _result, counts):
        if counts.computed == 7:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        robustness_job(scenario, robustness, DESIGN, tmp_path / "part", samples=12, seed=2, engine=SERIAL,
                       on_point=interrupt)
    resumed = robustness_job(scenario, robustness, DESIGN, tmp_path / "part", samples=12, seed=2,
                             engine=SERIAL, resume=True)
    assert resumed["already_done"] == 7 and resumed["computed_now"] == 7
    assert (tmp_path / "part" / "tally.npz").is_file()
    assert read_points(tmp_path / "part") == read_points(tmp_path / "whole")
    for key in ("histograms", "nominal", "second_design", "status", "ok"):
        assert resumed[key] == whole[key], key
    # the resumed run merged two blocks (the 7 before the stop, from its tally.npz, and the rest):
    # Welford's merge of the same values agrees to rounding; every other figure exactly
    pairs = [(resumed["J"], whole["J"]), (resumed["epsilon"], whole["epsilon"])]
    pairs += [(resumed["epsilon_channels"][n], whole["epsilon_channels"][n]) for n in whole["epsilon_channels"]]
    for got, wanted in pairs:
        assert got.keys() == wanted.keys()
        for key, value in wanted.items():
            assert got[key] == (pytest.approx(value, rel=1e-14) if key in ("mean", "std") else value), key


def test_a_tally_from_the_folder_equals_the_live_one(scenario, tmp_path):
    """What --resume rebuilds (rows as text, a line at a time) equals what the run counted."""
    robustness = scenario.robustness_section()
    summary = robustness_job(scenario, robustness, DESIGN, tmp_path / "r", samples=9, seed=4, engine=SERIAL)
    tally = Tally(9, scenario.objective.epsilon_tolerance, columns(robustness))
    folder = RunFolder(tmp_path / "r", _parameters(tmp_path / "r"), columns(robustness), resume=True,
                       on_row=tally.add)
    tally.flush()
    assert folder.kept == 11 and int(tally.done.sum()) == 9
    assert tally.J.summary() == summary["J"] and tally.epsilon.summary()["mean"] == summary["epsilon"]["mean"]


def _parameters(path):
    import json

    return json.loads((path / "run.json").read_text())["parameters"]


def test_progress_at_scale_is_told_a_bounded_number_of_times():
    events = []
    progress = PointProgress(Tracker("robustness", None, Callback(events.append)))

    class Engine:
        def describe(self):
            return "test"

    class Result:
        status = "failed"

    counts = RunCounts(total=10**6)
    progress.on_start(Engine(), counts)
    for _ in range(20_000):
        counts.computed += 1
        counts.failed += 1
        progress.on_point("k", Result(), counts)
    told = [e for e in events if not e.step]
    assert 1 <= len(told) <= 25                                   # every 1,000 points or 0.2 s
    assert "20000 failed" in told[-1].detail or told[-1].done < 20_000
    assert " points/s, " in told[-1].detail and " left" in told[-1].detail
    assert [duration_text(s) for s in (5, 200, 7300)] == ["5 s", "3 min 20 s", "2 h 01 min"]


def test_resume_reads_only_the_rows_after_the_saved_tally(scenario, tmp_path):
    """tally.npz holds the statistics at a point of the folder: --resume reads the rows after
    it; a folder that no longer begins with what it counted is read whole instead."""
    robustness = scenario.robustness_section()
    out = tmp_path / "r"

    def interrupt(_key, _result, counts):
        if counts.computed == 5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        robustness_job(scenario, robustness, DESIGN, out, samples=10, seed=6, engine=SERIAL, on_point=interrupt)
    names = columns(robustness)
    with RunFolder(out, _parameters(out), names, resume=True) as folder:       # 2 more rows after the save
        for key in ("sample/8", "sample/9"):
            row = dict(read_points(out)["sample/0"], key=key)
            folder.append(row)
    read = []
    tally = Tally(10, scenario.objective.epsilon_tolerance, names)
    start = tally.load(out / "tally.npz", out)
    assert start is not None and start[2] == 5
    RunFolder(out, _parameters(out), names, resume=True, on_row=lambda cells: read.append(cells[0]) or tally.add(cells),
              start=start)
    assert read == ["sample/8", "sample/9"] and int(tally.done.sum()) == 3 + 2      # 3 samples + nominal, second
    (out / "index.txt").write_text((out / "index.txt").read_text().replace("sample/2\n", "sample/7\n"))
    assert Tally(10, scenario.objective.epsilon_tolerance, names).load(out / "tally.npz", out) is None
