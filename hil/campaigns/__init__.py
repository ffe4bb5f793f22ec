"""Campaigns of many runs: the file that says them, each run's identity and store, their
execution on Dask, their tables."""
