"""Batches of runs and their files: a batch file's rows, sweeps and Monte Carlo (batch_file), run
identity and folders (runs), provenance, one run or a chunk of runs (execute), the serial and dask
executors (executors, dask_batch), interrupts, and results.parquet (results_table).
"""
