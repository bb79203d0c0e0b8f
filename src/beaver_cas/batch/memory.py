"""The memory of a batch: its estimate, the limit it is held to, and the layout of the kept arrays.

A batch holds every kept signal of every run in memory. Before it starts, and again as each
chunk arrives, its peak memory is estimated (runs × output times × kept signals × 8 bytes, times
`MEMORY_OVERHEAD`) and a batch that would take more than ``max_memory`` (by default
`memory_limit`, a share of the memory available) is refused with a `ParameterError` naming what
to change.
"""

from __future__ import annotations

import math
import mmap
from typing import TYPE_CHECKING, Any

import numpy as np

from .._checks import require_finite
from ..errors import ParameterError

if TYPE_CHECKING:
    from .records import _Chunk

MEMORY_FRACTION = 0.5
"""Share of the memory available when a batch starts that its estimated peak may take by default (`memory_limit`)."""
MEMORY_OVERHEAD = 3.0
"""Growth of the peak memory of a batch over the arrays it keeps (runs × output times × (8 bytes ×
kept signals + 1)). Measured (``python bench/bench_batch.py memory`` and the audit of issue 20) for
turbulent runs, every signal kept: written in place by the integration (dt = max_step, one input
set: the default) 2.1 × at 48 runs of 20 s, 1.8 × at 100 runs of 60 s, 1.5 × at 300; copied as they
are assembled (other batches) up to 3.0 × at 48 runs, 2.3 × at 100 and 1.7 × at 300 (every chunk's
signals stay alive until the batch is assembled). Not covered: about 0.3 GB of working memory that does
not grow with the runs (the compiled maps' buffers; 4.4 × the kept arrays of 20 runs of 60 s)."""
_MAPPED_BYTES = 2**20
"""Size from which a chunk's kept signals get a memory map of their own (`_kept`)."""


def memory_limit() -> float:
    """The default ``max_memory`` of a batch [bytes]: `MEMORY_FRACTION` of the memory this process may still take.

    That is the machine's available memory (``psutil.virtual_memory().available``), or less when
    the process has an address-space limit (``ulimit -v``, ``prlimit --as``) closer than that.
    """
    import psutil

    free = float(psutil.virtual_memory().available)
    try:
        import resource
    except ImportError:  # not on Unix
        resource = None  # type: ignore[assignment]
    if resource is not None:
        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
        if soft != resource.RLIM_INFINITY:
            free = min(free, float(soft - psutil.Process().memory_info().vms))
    return MEMORY_FRACTION * max(free, 0.0)


def _size(n: float) -> str:
    """Bytes for a message: '1.2 GB', '35 MB'."""
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n / 1e3:.3g} kB"


class _MemoryGuard:
    """Refuses a batch whose estimated peak memory is above the limit: before it starts, from the
    expected output times and signals, and again from the exact size of every chunk that arrives."""

    def __init__(self, runs: int, max_memory: Any, seeds: Any, hint: str) -> None:
        self.runs, self.seeds, self.hint = runs, seeds, hint
        self.given = max_memory is not None
        self.limit = require_finite("max_memory", max_memory, positive=True) if self.given else memory_limit()

    def expect(self, times: int, signals: int) -> None:
        """Refuse if ``runs`` runs of ``times`` output times and ``signals`` kept signals would not fit."""
        kept = float(self.runs) * times * (8.0 * signals + 1.0)
        need = MEMORY_OVERHEAD * kept
        if need <= self.limit:
            return
        fit = int(self.limit / (need / self.runs))
        limit = "max_memory" if self.given else f"{MEMORY_FRACTION:.0%} of the memory available (max_memory=...)"
        raise ParameterError(
            "seeds",
            self.seeds,
            f"seeds: a batch of {self.runs} runs × {times} output times × {signals} signals needs about "
            f"{_size(need)} of memory ({MEMORY_OVERHEAD:g} × the {_size(kept)} it keeps), more than the limit of "
            f"{_size(self.limit)}, {limit}; {self.hint} or fewer runs per batch (at most {fit})",
        )

    def __call__(self, chunk: _Chunk) -> None:
        """Check the estimate again with the size of the runs of ``chunk``."""
        for rec in chunk.records:
            if rec.t.size:
                self.expect(rec.t.size, len(rec.values))


def _kept(runs: list[dict[str, np.ndarray]]) -> list[dict[str, np.ndarray]]:
    """Copies of the signals of ``runs`` (name -> values), in one block of memory, as views by run and name.

    The copies let the runs themselves be freed. A block of `_MAPPED_BYTES` or more is an
    anonymous memory map of its own, given back to the system as soon as no view of it is left
    (malloc keeps freed arrays for itself), so a batch assembled chunk by chunk holds its kept
    arrays about once.
    """
    shape = (len(runs), max(map(len, runs), default=0), max((v.size for r in runs for v in r.values()), default=0))
    size = 8 * math.prod(shape)
    block = np.frombuffer(mmap.mmap(-1, size), dtype=float).reshape(shape) if size >= _MAPPED_BYTES else np.empty(shape)
    out = []
    for j, run in enumerate(runs):
        views = {}
        for i, (name, values) in enumerate(run.items()):
            views[name] = block[j, i, : values.size]
            views[name][:] = values
        out.append(views)
    return out
