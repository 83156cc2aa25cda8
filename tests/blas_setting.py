"""Imported first by tests/conftest.py, before numpy: the test process computes on one BLAS
thread, as the console command does (orchestrator.blas.one_blas_thread_process)."""

from orchestrator.blas import one_blas_thread_process

one_blas_thread_process()
