"""Imported first by tests/conftest.py, before numpy: the test process computes on one BLAS
thread, as the console command does (orchestrator.runtime.blas.one_blas_thread_process)."""

from orchestrator.runtime.blas import one_blas_thread_process

one_blas_thread_process()
