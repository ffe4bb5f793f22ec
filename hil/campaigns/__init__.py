"""Campaigns of many runs: the file that says them (grids, random draws), each run's
identity and store, their execution on Dask, their tables and figures; the shipped
campaigns behind ``hil reproduce`` and ``hil campaign jitter``; gain tuning with Optuna
(``hil tune``) on the same executor."""
