"""Robustness sweeps: sweep files, work units, executors (local, Dask), runs table, summary."""
