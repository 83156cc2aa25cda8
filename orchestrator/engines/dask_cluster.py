"""An evaluation engine on Dask distributed: a local cluster or an existing one.

Default: a local cluster started and stopped by the engine, one worker process
per core (processes=True, threads_per_worker=1), listening on 127.0.0.1 only,
no dashboard; on Linux its workers are forks of one server process that has
imported distributed and trajmatch once (orchestrator.engines.worker_server).
With `scheduler="tcp://HOST:PORT"` the same work runs on an existing cluster,
whose workers need the same trajmatch environment (fmpy, numpy, scipy: the
FMU's slave runs in the worker's interpreter, docs/interop.md) but no shared
filesystem.

What a worker gets: the FMU's bytes and the parsed Scenario (a picklable frozen
dataclass tree), plus the bytes of any aero database file a component names,
in a worker plugin. The scheduler keeps the plugin and hands it to every worker
that joins later, a restarted one included, so the bytes travel once per worker
and no task carries them. Each worker process extracts the FMU once and keeps
one CaseEvaluator (its own instances, reset between runs) per (FMU sha256,
scenario sha256), built on its first task and closed when the plugin goes.

Cases travel in chunks sized to about TARGET_TASK_S of flights each
(orchestrator.engines.base.ChunkSizer), so the scheduler's per-task cost is
shared, and come back lean (no residual vectors) when the caller asks: a study's
rows need only the scores. Tasks are pure (a case's result depends
only on the case and the package), so Dask may run one again elsewhere: a
task whose worker died is rescheduled by the scheduler, one that raised is
retried `retries` times; a case that still has no result comes back as a
CaseResult with status "error" and the reason (never dropped).
"""

import hashlib
import itertools
import logging
import os
import pickle
import shutil
import tempfile
import threading
import time
import uuid
from dataclasses import dataclass, replace
from pathlib import Path

import dask
import distributed.utils
from distributed import Client, LocalCluster, as_completed, get_worker
from distributed.diagnostics.plugin import WorkerPlugin

from ..config.scenario import Scenario
from ..errors import RunError
from ..matching.cases import Case, CaseEvaluator, CaseResult
from ..matching.experiments import case_evaluator
from ..runtime.interrupt import ignore_interrupts, signals_blocked
from . import worker_server
from .base import ChunkSizer, Engine, count_of, lean, window_for

# The local cluster's own housekeeping, quieter: on 2 cores every per cent of a
# core it takes is a per cent of the run. The workers' statistical profiler
# walks the busy thread's Python stack every 10 ms (this FMU is pure Python);
# event-loop health ticks, psutil system and memory monitors and work stealing
# (idle here: cases are independent and queued at the scheduler) poll less.
# Measured idle: 3.5 % of a core in the command's process and 1.8 % per worker
# by default, 0.8 % and 0.4 % with these.
#
# MALLOC_TRIM_THRESHOLD_ (Dask's default 65536, which the nanny sets in the worker's
# environment before it starts, and in the command's own) is left unset: setting it, to
# any value, turns off glibc's dynamic mmap threshold, so every array over 128 kB (a
# flight's record, preallocated for 4,096 rows) is mapped afresh and unmapped when freed.
# Measured on the example: ~185 minor page faults and 0.40 ms of system time per case in
# a worker, against ~12 and 0.03 ms in a thread of the command; 20-30 % more CPU per case
# (docs/scale.md, "Measured"). Unset, a worker allocates as the command's process does.
LOCAL_CLUSTER_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "500ms",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.scheduler.work-stealing": False,
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
}


@dataclass(frozen=True)
class WorkPackage:
    """Everything a worker needs to build its evaluator, as bytes and plain data."""

    fmu_bytes: bytes
    fmu_sha256: str
    scenario: Scenario
    scenario_sha256: str        # of the pickled Scenario: the vehicle files' values included
    files: dict                 # aero database (and atmosphere table) path text -> bytes

    @classmethod
    def build(cls, scenario: Scenario, fmu_path) -> "WorkPackage":
        data = Path(fmu_path).read_bytes()
        files = {}
        for component in scenario.components.values():
            text = component.parameters.get("aero_database")
            if text and Path(text).is_file():
                files[text] = Path(text).read_bytes()
        atmosphere = scenario.environment.get("atmosphere")
        if atmosphere and Path(atmosphere).is_file():
            files[atmosphere] = Path(atmosphere).read_bytes()
        return cls(data, hashlib.sha256(data).hexdigest(), scenario,
                   hashlib.sha256(pickle.dumps(scenario)).hexdigest(), files)

    @property
    def key(self) -> tuple[str, str]:
        return self.fmu_sha256, self.scenario_sha256


# -- the worker side ----------------------------------------------------------
# One registry per worker process: evaluators keyed by (FMU sha256, scenario
# sha256), shared by plugins of the same package, closed with the last of them.
# (Per-process state on purpose: it is the "one set of instances per process".)

@dataclass
class _Entry:
    evaluator: CaseEvaluator | None
    users: int
    lock: threading.Lock
    folder: Path


_REGISTRY_LOCK = threading.Lock()
_EVALUATORS: dict[tuple[str, str], _Entry] = {}


class PackagePlugin(WorkerPlugin):
    """Carries a WorkPackage to each worker; the evaluator itself is built on first use."""

    def __init__(self, package: WorkPackage):
        self.package = package

    def setup(self, worker) -> None:
        base = Path(getattr(worker, "local_directory", None) or tempfile.gettempdir())
        with _REGISTRY_LOCK:
            entry = _EVALUATORS.get(self.package.key)
            if entry is None:
                folder = Path(tempfile.mkdtemp(prefix="trajmatch-", dir=base))
                entry = _EVALUATORS[self.package.key] = _Entry(None, 0, threading.Lock(), folder)
            entry.users += 1

    def teardown(self, worker) -> None:
        with _REGISTRY_LOCK:
            entry = _EVALUATORS.get(self.package.key)
            if entry is None:
                return
            entry.users -= 1
            if entry.users > 0:
                return
            del _EVALUATORS[self.package.key]
        with entry.lock:
            if entry.evaluator is not None:
                entry.evaluator.close()
        shutil.rmtree(entry.folder, ignore_errors=True)

    def call(self, function):
        """function(evaluator) under the package's lock (fmpy is not thread-safe: a
        worker with more threads than one evaluates one case at a time)."""
        entry = _EVALUATORS[self.package.key]
        with entry.lock:
            return function(self._evaluator(entry))

    def evaluate(self, cases: list[Case], lean_results: bool = False) -> tuple[float, list[CaseResult]]:
        """(seconds, the cases' results in order); a case that raises becomes an "error" result."""
        entry = _EVALUATORS[self.package.key]
        results = []
        with entry.lock:
            started = time.perf_counter()
            for case in cases:
                try:
                    result = self._evaluator(entry).evaluate_case(case)
                    results.append(lean(result) if lean_results else result)
                except Exception as error:
                    results.append(CaseResult.failure(
                        case.design, f"worker error: {type(error).__name__}: {error}", status="error"))
                    if entry.evaluator is not None:     # its instances may be mid-run: rebuild
                        entry.evaluator.close()
                        entry.evaluator = None
            return time.perf_counter() - started, results

    def _evaluator(self, entry: _Entry) -> CaseEvaluator:
        if entry.evaluator is None:
            entry.evaluator = _build_evaluator(self.package, entry.folder)
        return entry.evaluator


def _build_evaluator(package: WorkPackage, folder: Path) -> CaseEvaluator:
    fmu = folder / f"{package.fmu_sha256[:16]}.fmu"
    fmu.write_bytes(package.fmu_bytes)
    scenario = package.scenario
    if package.files:
        local = {}
        for i, (text, data) in enumerate(sorted(package.files.items())):
            path = folder / f"aero_{i}_{Path(text).name}"
            path.write_bytes(data)
            local[text] = str(path)
        components = {name: replace(c, parameters={
            **c.parameters, **({"aero_database": local[c.parameters["aero_database"]]}
                               if c.parameters.get("aero_database") in local else {})})
            for name, c in scenario.components.items()}
        environment = scenario.environment
        if environment.get("atmosphere") in local:
            environment = {**environment, "atmosphere": local[environment["atmosphere"]]}
        scenario = replace(scenario, components=components, environment=environment)
    return case_evaluator(scenario, fmu)


def dask_setup(_worker) -> None:
    """Preload of the local cluster's worker processes: Ctrl-C is the command's to handle.

    The terminal sends SIGINT to the whole process group; the command then stops
    the cluster itself (as a process pool's workers do).
    """
    if threading.current_thread() is threading.main_thread():
        ignore_interrupts()


def _plugin(name: str) -> PackagePlugin:
    plugin = get_worker().plugins.get(name)
    if not isinstance(plugin, PackagePlugin):
        raise RunError(f"worker has no trajmatch package {name!r} (was the run closed?)")
    return plugin


def run_cases(package_name: str, cases: list[Case], lean_results: bool = False) -> tuple[float, list[CaseResult]]:
    """Task: evaluate a chunk of cases, in order, on this worker process's evaluator; (the
    seconds it took, the results), lean ones (no residual vectors) with lean_results.

    A case that raises (a bug, not a failed flight) becomes an "error" result
    without costing the batch's other cases; the evaluator, whose instances
    may be left mid-run, is then rebuilt for the next case.
    """
    return _plugin(package_name).evaluate(cases, lean_results)


def probe(package_name: str) -> dict:
    """Task: build (or reuse) the evaluator; its target's length and the worker's pid."""
    return _plugin(package_name).call(lambda evaluator: {"n_steps": evaluator.n_steps,
                                                          "pid": os.getpid()})


# -- the client side ----------------------------------------------------------

class DaskEngine(Engine):
    """Cases on a Dask cluster, streamed back as they complete."""

    def __init__(self, scenario: Scenario, fmu_path, *, workers: int | None = None,
                 scheduler: str | None = None, retries: int = 2, window: int | None = None):
        self.cluster = None
        if scheduler:
            try:
                self.client = Client(scheduler, timeout="20s")
            except (OSError, TimeoutError) as error:
                raise RunError(f"cannot reach the Dask scheduler {scheduler}: {error}") from None
        else:
            with dask.config.set(LOCAL_CLUSTER_CONFIG):     # (get's dict is restored on leaving: a copy)
                pre_spawn = dict(dask.config.get("distributed.nanny.pre-spawn-environ"))
            method = worker_server.start_method(pre_spawn)
            if method == "forkserver":
                # Dask's own preload for a forkserver (distributed and its optional packages,
                # pandas among them) would be imported into this process first; ours is set
                distributed.utils._forkserver_preload_set = True
            with dask.config.set({**LOCAL_CLUSTER_CONFIG, "distributed.worker.multiprocessing-method": method}), \
                    signals_blocked():
                self.cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1,
                                            threads_per_worker=1, processes=True, host="127.0.0.1",
                                            dashboard_address=None, silence_logs=logging.ERROR,
                                            scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                                            preload=[__name__])
            try:
                self.client = Client(self.cluster)
            except BaseException:
                self.cluster.close()  # no cluster left running without a client
                raise
        self.scheduler = scheduler
        self.retries = retries
        self._tasks = itertools.count()     # task keys unique over the engine's life: a key used
        #                                     again would get a finished task's result from before
        try:
            self.package = WorkPackage.build(scenario, fmu_path)
            self.name = f"trajmatch-{self.package.fmu_sha256[:12]}-{uuid.uuid4().hex[:12]}"
            self.client.register_plugin(PackagePlugin(self.package), name=self.name)
            self.workers = max(1, sum(w["nthreads"] for w in
                                      self.client.scheduler_info(n_workers=-1)["workers"].values()))
            self.window = window or window_for(self.workers)
            self.client.submit(probe, self.name, pure=False).result()
        except BaseException:
            self.close()
            raise

    def describe(self) -> str:
        where = self.scheduler or "local cluster on 127.0.0.1"
        return f"dask ({where}, {self.workers} worker thread{'s' if self.workers != 1 else ''})"

    def worker_pids(self) -> dict:
        """Worker address -> process id."""
        return self.client.run(os.getpid)

    def stream(self, items, batch: int | None = None, *, lean: bool = False, count: int | None = None):
        """(key, Case) pairs in, (key, CaseResult) pairs out as they complete.

        Cases go to the workers in chunks (ChunkSizer: about TARGET_TASK_S of flights each;
        `batch`: that many), so the scheduler's cost is shared by many flights; at most
        `window` chunks are in flight, so a long run keeps little in the client's and the
        scheduler's memory. Stopping early cancels the rest.
        """
        sizer = ChunkSizer(self.workers, count if count is not None else count_of(items), batch)
        items = iter(items)
        pending: dict = {}
        finished = as_completed(loop=self.client.loop, with_results=True, raise_errors=False)

        def submit() -> bool:
            chunk = list(itertools.islice(items, sizer.next()))
            if not chunk:
                return False
            sizer.sent(len(chunk))
            future = self.client.submit(run_cases, self.name, [case for _key, case in chunk], lean,
                                        key=f"{self.name}-{next(self._tasks)}", retries=self.retries,
                                        pure=False)
            pending[future] = chunk
            finished.add(future)
            return True

        while len(pending) < self.window and submit():
            pass
        try:
            while pending:
                future, value = next(finished)
                chunk = pending.pop(future)
                if future.status == "error" or not isinstance(value, tuple):
                    value = (0.0, [CaseResult.failure(case.design, f"worker error after {self.retries} "
                                                      f"retries: {type(value).__name__}: {value}",
                                                      status="error") for _key, case in chunk])
                future.release()
                seconds, results = value
                if seconds:
                    sizer.observe(len(chunk), seconds)
                submit()
                for (key, _case), result in zip(chunk, results, strict=False):
                    yield key, result
        finally:
            if pending:
                self.client.cancel(list(pending))

    def close(self) -> None:
        client, cluster = getattr(self, "client", None), self.cluster
        if client is not None and self.cluster is None and getattr(self, "name", None):
            try:
                client.unregister_worker_plugin(self.name)
            except Exception:  # the cluster may already be gone; nothing left to free
                pass
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
