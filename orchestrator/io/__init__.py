"""Files on disk: atomic writes, output and run folders, JSON results, trajectory tables."""
