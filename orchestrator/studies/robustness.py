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

At scale (docs/scale.md): samples are made as the engine takes them (sample i is a
function of (seed, i), orchestrator.studies.sampling), rows go to the run folder as
they arrive, and the statistics are streamed (orchestrator.studies.statistics): the
driver holds one byte per sample (which are done) and a bounded tally,
never the rows. --resume rebuilds the tally from the folder a row at a time.
"""

import itertools
import json
import math
import operator
import os
import time
from pathlib import Path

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
from .sampling import Sampler, degenerate, nominal_si, second_design, variates_of
from .statistics import StreamedStatistics, probability, sample_keys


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


TALLY_FILE = "tally.npz"
"""The streamed statistics as they stood at a point of the folder (Tally.save): written every
CHECKPOINT_S and at the end, so --resume of a million rows reads only those after it."""
TALLY_FORMAT = 1
CHECKPOINT_S = 30.0

SAMPLE_BLOCK = 1024
"""Samples drawn together (their variates in one vectorised call, orchestrator.studies.draws)."""


def nominal_points(robustness: Robustness, scenario: Scenario, design: dict) -> list:
    """(key, Case, row) of the nominal design and of the second design."""
    nominal_values = {d.key: nominal_si(d, scenario, design) / d.to_si
                      for d in robustness.dispersions if d.kind != "design"}
    second = second_design(robustness, design)
    return [("nominal", Case(design=dict(design)),
             {"key": "nominal", "kind": "nominal", "index": -1, **design, **nominal_values}),
            ("second", Case(design=second),
             {"key": "second", "kind": "second_design", "index": -1, **second, **nominal_values})]


def sample_points(robustness: Robustness, scenario: Scenario, design: dict, indices, seed: int):
    """(key, Case, row) of each sample of `indices` (ascending), made SAMPLE_BLOCK at a time
    as they are asked for: a generator, so nothing is made ahead of the engine."""
    indices = iter(indices)
    sampler = Sampler(robustness, scenario, design)
    while block := list(itertools.islice(indices, SAMPLE_BLOCK)):
        drawn = variates_of(robustness, block, seed)
        for i, u in zip(block, drawn, strict=True):
            s = sampler.sample(i, seed, u)
            values = {k: v for k, v in s.values.items() if KEYS[k][0] != "design"}
            yield (f"sample/{i}", s.case,
                   {"key": f"sample/{i}", "kind": "sample", "index": i, **s.case.design, **values})


def plan_points(robustness: Robustness, scenario: Scenario, design: dict, samples: int, seed: int) -> list:
    """(key, Case, row) for the nominal design, the second design and every sample (a list:
    for small runs and tests; robustness_job makes them lazily)."""
    return nominal_points(robustness, scenario, design) + list(
        sample_points(robustness, scenario, design, range(samples), seed))


class Tally:
    """What the summary needs of the rows, streamed: status counts, the first failures, the
    nominal and second rows, and the statistics of J, epsilon and epsilon per channel with
    the counts under the tolerance (orchestrator.studies.statistics). Memory: one byte per
    sample (done or not) and bounded buffers, never the rows."""

    BLOCK = 4096        # rows buffered before the statistics take them (vectorised)
    FAILURES = 50       # failures listed in the summary

    def __init__(self, samples: int, tolerance: float, columns: list[str]):
        self.samples, self.tolerance, self.columns = samples, tolerance, columns
        self._done = bytearray(samples)     # 1: sample i is done (a bytearray: fast to index)
        self.done = np.frombuffer(self._done, dtype=bool)
        self.status = {"ok": 0, "failed": 0, "error": 0}
        self.special: dict = {}             # "nominal", "second" -> row
        self.failures: list = []
        self.J, self.epsilon = StreamedStatistics(), StreamedStatistics()
        self.channels = {n: StreamedStatistics() for n in STATE_NAMES}
        self.under = {"epsilon": 0, **{n: 0 for n in STATE_NAMES}}
        at = {c: k for k, c in enumerate(columns)}
        self._key, self._status, self._message = at["key"], at["status"], at["message"]
        self._scores = operator.itemgetter(at["J"], at["epsilon"], *(at[f"epsilon_{n}"] for n in STATE_NAMES))
        self._buffer: list = []
        self._indices: list = []
        self.last_key: str | None = None

    def add(self, cells: list[str]) -> None:
        """One row: its cells as the run folder holds them (orchestrator.io.run_folder), fresh
        or read back on resume, so both tally the same text."""
        key, status = cells[self._key], cells[self._status]
        self.last_key = key
        if status != "ok" and len(self.failures) < self.FAILURES:
            self.failures.append({"key": key, "message": cells[self._message]})
        if not key.startswith("sample/"):
            self.special[key] = dict(zip(self.columns, cells, strict=True))
            return
        i = int(key[7:])
        if status == "error":
            self.status["error"] += 1
            return
        if not 0 <= i < self.samples or self._done[i]:
            return
        self._done[i] = 1
        if status == "ok":
            self.status["ok"] += 1
            self._indices.append(i)
            self._buffer.append(self._scores(cells))
            if len(self._buffer) >= self.BLOCK:
                self.flush()
        else:
            self.status[status] = self.status.get(status, 0) + 1

    def flush(self) -> None:
        if not self._buffer:
            return
        width = 2 + len(STATE_NAMES)
        try:                                            # numpy reads a block of text at once
            block = np.array(list(itertools.chain.from_iterable(self._buffer)), dtype=float).reshape(-1, width)
        except ValueError:                              # an empty cell: nan, as number() reads it
            block = np.array([[number(v) for v in scores] for scores in self._buffer])
        keys = sample_keys(np.array(self._indices, dtype=np.int64))
        self._buffer, self._indices = [], []
        self.J.add(block[:, 0], keys)
        self.epsilon.add(block[:, 1], keys)
        self.under["epsilon"] += int(np.sum(block[:, 1] <= self.tolerance))
        for k, name in enumerate(STATE_NAMES):
            self.channels[name].add(block[:, 2 + k], keys)
            self.under[name] += int(np.sum(block[:, 2 + k] <= self.tolerance))

    def _statistics(self) -> dict[str, StreamedStatistics]:
        return {"J": self.J, "epsilon": self.epsilon, **{f"epsilon_{n}": self.channels[n] for n in STATE_NAMES}}

    def save(self, path, position: tuple[int, int, int]) -> None:
        """The tally as it stands (flushed) at `position` of the folder (RunFolder.position), to
        `path` (TALLY_FILE), replaced atomically: --resume reads the rows after it only."""
        self.flush()
        arrays = {k: v for name, st in self._statistics().items() for k, v in st.state(f"{name}.").items()}
        last = self.last_key
        meta = {"format": TALLY_FORMAT, "samples": self.samples, "tolerance": self.tolerance,
                "columns": self.columns, "position": list(position), "last_key": last,
                "status": self.status, "under": self.under, "failures": self.failures, "special": self.special}
        temporary = Path(path).with_suffix(".tmp.npz")
        np.savez(temporary, meta=np.array(json.dumps(meta)), done=np.packbits(self.done), **arrays)
        os.replace(temporary, path)

    def load(self, path, folder) -> tuple[int, int, int] | None:
        """Restore a tally saved for this run if the folder still begins with what it counted
        (RunFolder.prefix_holds); its position, or None (then nothing is restored)."""
        try:
            with np.load(path, allow_pickle=False) as state:
                meta = json.loads(str(state["meta"]))
                position = tuple(meta["position"])
                if (meta["format"] != TALLY_FORMAT or meta["samples"] != self.samples
                        or meta["tolerance"] != self.tolerance or meta["columns"] != self.columns
                        or meta["last_key"] is None
                        or not RunFolder.prefix_holds(folder, position, meta["last_key"])):
                    return None
                self._done[:] = np.unpackbits(state["done"], count=self.samples).tobytes()
                for name, st in self._statistics().items():
                    st.restore(state, f"{name}.")
        except (OSError, ValueError, KeyError):
            return None
        self.status = {**meta["status"], "error": 0}   # the folder's errors are computed again
        self.under, self.failures, self.special = meta["under"], meta["failures"], meta["special"]
        self.last_key = meta["last_key"]
        return position

    def missing(self):
        """The indices of the samples not done, ascending (a generator)."""
        for start in range(0, self.samples, 1 << 16):
            yield from (start + np.flatnonzero(~self.done[start:start + (1 << 16)])).tolist()

    @property
    def scored(self) -> int:
        return self.status["ok"] + self.status["failed"]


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
    tally = Tally(samples, scenario.objective.epsilon_tolerance, columns(robustness))
    start = tally.load(Path(outdir) / TALLY_FILE, outdir) if resume else None
    folder = RunFolder(outdir, parameters, columns(robustness), resume=resume, force=force,
                       inputs=scenario.inputs, on_row=tally.add, start=start,
                       info={"scenario": str(scenario.source), "fmu": str(fmu)})
    already = int(tally.done.sum()) + len(tally.special)
    points = itertools.chain(
        (p for p in nominal_points(robustness, scenario, design) if p[0] not in tally.special),
        sample_points(robustness, scenario, design, tally.missing(), seed))
    counts = RunCounts(total=samples + 2, already=already)
    saved = [time.monotonic()]

    def on_row(cells: list[str]) -> None:
        tally.add(cells)
        if time.monotonic() - saved[0] >= CHECKPOINT_S:
            tally.save(folder.file(TALLY_FILE), folder.position())
            saved[0] = time.monotonic()

    with folder:                      # the folder stays locked until its outputs are written
        try:
            run_points(folder, engine, scenario, fmu, points, counts, on_start, on_point, on_row=on_row)
        finally:                      # interrupted too: a resume reads only the rows after this
            if tally.last_key is not None:
                tally.save(folder.file(TALLY_FILE), folder.position())
        summary = summarise(scenario, robustness, design, tally, counts)
        summary.update({"seed": seed, "notes": degenerate(robustness, scenario, design),
                        "wall_time_s": time.perf_counter() - started, **run_info(scenario, folder, engine)})
        write_robustness_outputs(folder, scenario, tally, summary, drawing)
    return summary


def _scores(row: dict | None) -> dict:
    if row is None:
        return {"status": "missing"}
    return {"status": row["status"], "message": row["message"], "J": number(row["J"]),
            "epsilon": number(row["epsilon"]),
            "epsilon_channels": {n: number(row[f"epsilon_{n}"]) for n in STATE_NAMES},
            "design": {k: number(row[k]) for k in DESIGN_PARAMETERS}}


def summarise(scenario: Scenario, robustness: Robustness, design: dict, tally: Tally,
              counts: RunCounts) -> dict:
    tolerance = scenario.objective.epsilon_tolerance
    weighted = [n for n, w in zip(STATE_NAMES, scenario.objective.weights, strict=False) if w > 0]
    scored = tally.scored
    nominal, second = _scores(tally.special.get("nominal")), _scores(tally.special.get("second"))
    errors = tally.status["error"]
    missing = tally.samples - scored - errors
    done = missing == 0 and errors == 0 and "missing" not in (nominal["status"], second["status"])
    per_channel = {name: {**tally.channels[name].summary(), "weighted": name in weighted,
                          **probability(tally.under[name], scored)} for name in STATE_NAMES}
    comparison = {}
    if nominal["status"] == "ok" and second["status"] == "ok":
        comparison = {"J_ratio": second["J"] / nominal["J"] if nominal["J"] else math.nan,
                      "epsilon_difference": second["epsilon"] - nominal["epsilon"]}
    return {
        "status": "complete" if done else "incomplete",
        "samples": tally.samples, "ok": tally.status["ok"], "failed": tally.status["failed"],
        "errors": errors, "missing": missing,
        "computed_now": counts.computed, "already_done": counts.already,
        "epsilon_tolerance": tolerance, "weighted_channels": weighted,
        "nominal": nominal, "second_design": {**second, "moves": robustness.second_design, **comparison},
        "J": tally.J.summary(),
        "epsilon": {**tally.epsilon.summary(), **probability(tally.under["epsilon"], scored)},
        "epsilon_channels": per_channel,
        "histograms": {"J": tally.J.histogram.to_dict(), "epsilon": tally.epsilon.histogram.to_dict(),
                       **{f"epsilon_{n}": tally.channels[n].histogram.to_dict() for n in weighted}},
        "dispersions": [{**vars(d), "kind": d.kind} for d in robustness.dispersions],
        "design": design,
        "failures": tally.failures,
    }


def write_robustness_outputs(folder: RunFolder, scenario: Scenario, tally: Tally, summary: dict,
                             drawing=None) -> None:
    from ..report.drawing import Figures
    from ..report.figure import figure_title
    from ..report.html import robustness_tables, write_study_report
    from ..report.study_plots import Binned, channel_histograms_figure, histogram_figure
    from ..report.units import j_unit

    def binned(stats: StreamedStatistics) -> Binned:
        counts, edges = stats.histogram.populated()
        return Binned(counts, edges, stats.n, tally.samples)

    tolerance = summary["epsilon_tolerance"]
    nominal, second = summary["nominal"], summary["second_design"]
    title = figure_title(scenario.name, folder.path)
    with Figures(drawing) as figures:   # the statistics and robustness.json while they are drawn
        figures.draw(histogram_figure, folder.file("J_histogram.png"), binned(tally.J),
                     f"J of each sample ({j_unit(scenario.objective.weights, short=True)}, log scale)",
                     log=True, marks={"nominal": nominal.get("J", math.nan),
                                      "second design": second.get("J", math.nan)}, title=title)
        figures.draw(histogram_figure, folder.file("epsilon_histogram.png"), binned(tally.epsilon),
                     "SMM epsilon of each sample (max over weighted channels, fraction, log scale)",
                     tolerance=tolerance, log=True,
                     marks={"nominal": nominal.get("epsilon", math.nan),
                            "second design": second.get("epsilon", math.nan)}, title=title)
        weighted = summary["weighted_channels"]
        figures.draw(
            channel_histograms_figure, folder.file("epsilon_channels_histogram.png"),
            {n: binned(tally.channels[n]) for n in weighted}, tolerance=tolerance,
            marks={n: {"nominal": nominal.get("epsilon_channels", {}).get(n, math.nan),
                       "second design": second.get("epsilon_channels", {}).get(n, math.nan)}
                   for n in weighted}, title=title)
        lines = ["quantity,n,mean,std,min,p05,p50,p95,max,probability_under_tolerance\n"]
        entries = [("J", summary["J"], None), ("epsilon", summary["epsilon"], summary["epsilon"])]
        entries += [(f"epsilon_{n}", s, s) for n, s in summary["epsilon_channels"].items()]
        for name, stats, under in entries:
            cells = [name, str(stats.get("n", 0))] + [repr(stats[k]) if k in stats else ""
                                                      for k in ("mean", "std", "min", "p05", "p50", "p95", "max")]
            cells.append(repr(under["probability"]) if under else "")
            lines.append(",".join(cells) + "\n")
        write_atomic(folder.file("statistics.csv"), "".join(lines))
        write_json(folder.file("robustness.json"), summary)
    write_study_report(folder.path, command="robustness", scenario=scenario.name, summary=summary,
                       tables=robustness_tables(summary),
                       figure_names=("J_histogram.png", "epsilon_histogram.png", "epsilon_channels_histogram.png"))
