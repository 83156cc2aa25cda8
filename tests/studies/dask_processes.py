"""A Dask cluster of separate processes on loopback: `dask scheduler` and `dask worker` each in
its own process (as on a real cluster), started and stopped by the caller."""

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

DASK = Path(sys.executable).with_name("dask")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class DaskProcesses:
    """One `dask scheduler` and `workers` `dask worker` processes (one thread, no nanny), each
    in its own session; stop() ends them (SIGTERM, then SIGKILL) and waits."""

    def __init__(self, workers: int, folder: Path):
        self.address = f"tcp://127.0.0.1:{free_port()}"
        env = {**os.environ, "DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED": "False"}
        env.pop("PYTHONPATH", None)
        self.log = folder / "dask.log"
        log = open(self.log, "w")
        port = self.address.rsplit(":", 1)[1]
        self.processes = [subprocess.Popen(
            [str(DASK), "scheduler", "--host", "127.0.0.1", "--port", port, "--no-dashboard"],
            stdout=log, stderr=log, env=env, start_new_session=True)]
        self.processes += [subprocess.Popen(
            [str(DASK), "worker", self.address, "--nthreads", "1", "--no-nanny", "--no-dashboard",
             "--host", "127.0.0.1", "--local-directory", str(folder / f"worker{k}")],
            stdout=log, stderr=log, env=env, start_new_session=True) for k in range(workers)]
        log.close()
        self.workers = workers

    def wait(self, timeout: float = 60.0) -> None:
        """Until every worker has joined the scheduler."""
        from distributed import Client

        deadline = time.monotonic() + timeout
        while True:
            try:
                with Client(self.address, timeout="5s") as client:
                    client.wait_for_workers(self.workers, timeout=max(1.0, deadline - time.monotonic()))
                    return
            except (OSError, TimeoutError):
                if time.monotonic() > deadline or any(p.poll() is not None for p in self.processes):
                    self.stop()
                    raise RuntimeError(f"the Dask processes did not start: {self.log.read_text()[-2000:]}") from None
                time.sleep(0.2)

    def stop(self) -> None:
        for process in reversed(self.processes):
            if process.poll() is None:
                os.killpg(process.pid, signal.SIGTERM)
        for process in self.processes:
            try:
                process.wait(15)
            except subprocess.TimeoutExpired:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait(5)
