"""The process around the work: one BLAS thread (blas), stop signals honoured between flights (interrupt)."""
