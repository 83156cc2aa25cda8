"""The `trajmatch` command line: argparse, progress bars, printing, exit codes."""

from ..runtime.blas import one_blas_thread, one_blas_thread_process
from . import app
from .app import build_parser

__all__ = ["build_parser", "main"]


def main(argv=None) -> int:
    """`trajmatch` (app.main), its work on one BLAS thread (orchestrator.runtime.blas). The console
    command (argv None) owns its process: the variables, set before numpy loads, hold it and
    every worker it starts. Called with argv from Python, one_blas_thread holds the work and
    leaves the caller's process as it was."""
    if argv is None:
        one_blas_thread_process()
        return app.main()
    with one_blas_thread():
        return app.main(argv)
