"""Batches of simulations and trims, in this process or on a Dask cluster, as labelled results.

A simulation batch is the product of its axes: every aircraft variant × every operating point ×
every input set × every seed, the seed varying fastest. Run k is exactly
``simulate(point, t_final, inputs, seed=seed, model=BeaverModel(aircraft), ...)``, whatever the
chunking or the process that computed it. A run that stops early or whose operating point cannot
be trimmed is a row of the result with its status and reason: nothing is dropped.

The package, by job:

- `runs`: the batch functions `simulate_batch`, `approach_batch` and `trim_sweep`, their
  arguments, the job sent to every process and the chunk functions;
- `dispatch`: chunks run here or as tasks of a Dask cluster, the worker timeout, the progress;
- `memory`: the estimate of a batch's peak memory and the limit it is held to (`memory_limit`);
- `records`: what a chunk computes (the status of a run, its record);
- `results`: `BatchResult` (runs on one time axis, quantiles, envelopes, crossings, conversions),
  `BatchRun` and `Envelope`;
- `files`: the batch file (Parquet), its checked load and its atomic write.
"""

from __future__ import annotations

from .dispatch import WORKER_TIMEOUT
from .memory import MEMORY_FRACTION, MEMORY_OVERHEAD, memory_limit
from .records import STATUSES
from .results import BatchResult, BatchRun, Envelope
from .runs import CONDITIONS_PER_TASK, RUNS_PER_TASK, approach_batch, simulate_batch, trim_sweep

__all__ = [
    "CONDITIONS_PER_TASK",
    "MEMORY_FRACTION",
    "MEMORY_OVERHEAD",
    "RUNS_PER_TASK",
    "STATUSES",
    "WORKER_TIMEOUT",
    "BatchResult",
    "BatchRun",
    "Envelope",
    "approach_batch",
    "memory_limit",
    "simulate_batch",
    "trim_sweep",
]
