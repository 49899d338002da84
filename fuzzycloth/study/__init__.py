"""Studies: sweeps of scenes over axes, run in worker processes or on Dask, stored in SQLite."""
