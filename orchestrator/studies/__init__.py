"""Study runs: performance surfaces and Monte Carlo robustness, streamed point by point."""
