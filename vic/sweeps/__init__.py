"""Parameter sweeps: many runs of a scenario, on Dask, with tables and maps of the results
(docs/sweeps.md). spec reads the file, engine runs the points (each one through point),
results and figures write what they measured."""
