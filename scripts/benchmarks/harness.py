"""The benchmarks' one timing loop and one report (not a test).

A suite hands `Bench.compare` the cases it compares, as functions; the harness runs them
in turns, `repeats` rounds, each round in another order (A B C, B C A, C A B, ...), so a
shared machine's load falls on every case alike, and reports each case's best and median
with its ratio to the baseline measured in the same run. A case returns None (the
harness times the call: wall and this process's CPU) or the seconds it timed itself (the
part that counts: the stepping loop, the compute phase; a command: its wall and CPU,
command_cpu). Figures that are not times
(counts, errors, J) are `Bench.value`s; equalities the suite checks (bit for bit) are
`Bench.check`s, and a failed one makes the run's exit status 1.

Every row goes to one table on stdout and, with --json, to a file with the machine's
state: its cores and the 1-minute load average before and after (a load near the cores
says the machine was shared: the ratios still compare, the seconds do not).
"""

import json
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "models" / "scenarios" / "example.yaml"
TRAJMATCH = Path(sys.executable).with_name("trajmatch")


@dataclass
class Row:
    """One figure of a suite: a timing (best, median of its samples), a value or a check."""

    suite: str
    name: str
    value: float | None
    unit: str = "s"
    median: float | None = None
    cpu: float | None = None
    ratio: float | None = None
    baseline: str = ""
    samples: int = 0
    note: str = ""
    ok: bool | None = None


@dataclass
class Timing:
    """The samples of one case (seconds), wall and CPU (None: the case timed itself)."""

    wall: list[float] = field(default_factory=list)
    cpu: list[float] = field(default_factory=list)

    @property
    def best(self) -> float:
        return min(self.wall)

    @property
    def median(self) -> float:
        return statistics.median(self.wall)


def load() -> float | None:
    """The 1-minute load average (None where the system has none)."""
    try:
        return os.getloadavg()[0]
    except (OSError, AttributeError):
        return None


Case = Callable[[], "float | tuple[float, float] | None"]
"""A case: None (timed by the harness), its own seconds, or its own (seconds, CPU seconds)."""


def timed(function: Case) -> tuple[float, float | None]:
    """(seconds, CPU seconds) of one call; what it returns if it timed itself."""
    began, began_cpu = time.perf_counter(), time.process_time()
    own = function()
    if isinstance(own, tuple):
        return float(own[0]), float(own[1])
    if own is not None:
        return float(own), None
    return time.perf_counter() - began, time.process_time() - began_cpu


class Bench:
    """One suite's run: its rows, printed as they come and as one table at the end."""

    def __init__(self, suite: str, repeats: int):
        if repeats < 1:
            raise SystemExit(f"--repeats {repeats}: must be >= 1")
        self.suite, self.repeats, self.rows = suite, repeats, []
        self.machine = {"cores": os.cpu_count(), "load_before": load(), "python": platform.python_version(),
                        "platform": platform.platform(), "started": time.strftime("%Y-%m-%d %H:%M:%S")}

    def compare(self, cases: dict[str, Case], *, baseline: str | None = None,
                repeats: int | None = None, unit: str = "s", scale: float = 1.0, per: float = 1.0,
                notes: dict[str, str] | None = None) -> dict[str, Timing]:
        """Run `cases` in turns, `repeats` rounds (default: the suite's), and add a row per
        case: best and median of value * scale / per (e.g. scale 1e6, per steps: us per
        step), and best / the baseline's best (the first case unless named)."""
        names = list(cases)
        baseline = names[0] if baseline is None else baseline
        timings = {name: Timing() for name in names}
        for k in range(repeats or self.repeats):
            for name in names[k % len(names):] + names[:k % len(names)]:
                wall, cpu = timed(cases[name])
                timings[name].wall.append(wall)
                if cpu is not None:
                    timings[name].cpu.append(cpu)
        for name, timing in timings.items():
            self._add(Row(self.suite, name, timing.best * scale / per, unit, timing.median * scale / per,
                          min(timing.cpu) * scale / per if timing.cpu else None,
                          timing.best / timings[baseline].best if len(names) > 1 else None,
                          baseline if len(names) > 1 else "", len(timing.wall), (notes or {}).get(name, "")))
        return timings

    def time(self, name: str, function: Case, **options) -> Timing:
        """One case alone (compare with one case): its row, its timing."""
        return self.compare({name: function}, **options)[name]

    def value(self, name: str, value: float | None, unit: str = "", note: str = "") -> None:
        self._add(Row(self.suite, name, value, unit, note=note))

    def ratio(self, name: str, over: float, under: float, note: str = "") -> None:
        """A ratio of two figures the suite measured in this run (over / under)."""
        self._add(Row(self.suite, name, over / under, "x", note=note))

    def check(self, name: str, ok: bool, note: str = "") -> None:
        self._add(Row(self.suite, name, None, "", note=note, ok=bool(ok)))

    def note(self, text: str) -> None:
        self._add(Row(self.suite, text, None, ""))

    def _add(self, row: Row) -> None:
        self.rows.append(row)
        print(f"  {_line(row)}", flush=True)

    def finish(self, json_path: Path | None = None) -> int:
        """Print the table (and write the JSON); 1 if a check failed, else 0."""
        self.machine["load_after"] = load()
        before, after = self.machine["load_before"], self.machine["load_after"]
        print(f"\n{self.suite}: {self.machine['cores']} cores, load {_num(before)} before, {_num(after)} after; "
              f"best of the samples, the ratios to the baseline from the same run")
        width = min(64, max((len(row.name) for row in self.rows), default=10))
        print(f"{'measure':{width}s} {'best':>11s} {'median':>11s} {'CPU':>11s} {'unit':6s} {'ratio':>7s}  note")
        for row in self.rows:
            print(_table_line(row, width))
        if json_path is not None:
            json_path.write_text(json.dumps({"suite": self.suite, "machine": self.machine,
                                             "rows": [asdict(r) for r in self.rows]}, indent=2) + "\n")
        return 1 if any(row.ok is False for row in self.rows) else 0


def _num(value: float | None) -> str:
    if value is None:
        return "-"
    return f"{value:.4g}" if abs(value) < 1e5 else f"{value:.4e}"


def _ratio(row: Row) -> str:
    return "" if row.ratio is None else f"{row.ratio:.2f}"


def _line(row: Row) -> str:
    if row.ok is not None:
        return f"{row.name}: {'ok' if row.ok else 'FAILED'} {row.note}".rstrip()
    if row.value is None:
        return row.name
    ratio = f" ({_ratio(row)}x {row.baseline})" if row.ratio is not None else ""
    return f"{row.name}: {_num(row.value)} {row.unit}{ratio} {row.note}".rstrip()


def _table_line(row: Row, width: int) -> str:
    if row.value is None and row.ok is None:
        return f"{row.name} {row.note}".rstrip()
    if row.ok is not None:
        return f"{row.name:{width}s} {'ok' if row.ok else 'FAILED':>11s} {'':11s} {'':11s} {'':6s} {'':>7s}  {row.note}"
    return (f"{row.name:{width}s} {_num(row.value):>11s} {_num(row.median):>11s} {_num(row.cpu):>11s} "
            f"{row.unit:6s} {_ratio(row):>7s}  {row.note}").rstrip()


def in_threads(work: Callable, items: list) -> float:
    """Wall seconds of work(item) run in one thread per item, all started together."""
    import threading

    threads = [threading.Thread(target=work, args=(item,)) for item in items]
    began = time.perf_counter()
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    return time.perf_counter() - began


def run_command(argv: list[str], env: dict | None = None, cwd: Path = ROOT) -> None:
    """Run a command to its end (output discarded; a failure stops the suite with its stderr)."""
    import subprocess

    done = subprocess.run(argv, cwd=cwd, env=env, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(argv)}: exit {done.returncode}\n{done.stderr[-2000:]}")


def command_cpu(argv: list[str], env: dict | None = None, cwd: Path = ROOT) -> tuple[float, float]:
    """(wall, CPU of the command and its children) of one run of a command."""
    import resource

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    began = time.perf_counter()
    run_command(argv, env, cwd)
    wall = time.perf_counter() - began
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
