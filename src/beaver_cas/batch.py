"""Batches of simulations and trims, in this process or on a Dask cluster, as labelled results.

A simulation batch is the product of its axes: every aircraft variant × every operating point ×
every input set × every seed, the seed varying fastest. Run k is exactly
``simulate(point, t_final, inputs, seed=seed, model=BeaverModel(aircraft), ...)``: its grid is
that of its own input set, so its numbers do not depend on the other runs of the batch, on the
chunking or on the process that computed them (bit for bit on one platform).

Runs are computed in chunks of runs of one configuration (one aircraft, point and input set),
which go side by side through the simulator's compiled horizon (CasADi ``map`` on two threads).
With ``client=None`` the chunks run in this process; with a ``dask.distributed.Client`` each
chunk is a task on that cluster. A worker builds each model and compiled loop once and keeps it
(the compiled library is cached on disk by the hash of its source, `beaver_cas.codegen.cache_dir`).
Tasks are pure: a task lost with its worker is computed again elsewhere and every run is
gathered exactly once, in order.

An approach batch (`approach_batch`) is a Monte Carlo of `beaver_cas.autopilot.ils_approach`
over seeds, one approach after the other in each chunk, with the outcome of every approach (mode
capture times, deviations 60 m above the threshold) as columns of the run table.

A run that stops early (it left the model's domain, the integrator failed) or whose operating
point cannot be trimmed is a row of the result with its status and reason: nothing is dropped.

A batch holds every kept signal of every run in memory. Before it starts, and again as each
chunk arrives, its peak memory is estimated (runs × output times × kept signals × 8 bytes, times
`MEMORY_OVERHEAD`) and a batch that would take more than ``max_memory`` (by default
`memory_limit`, a share of the memory available) is refused with a `ParameterError` naming what
to change. On a cluster, a batch waits at most ``worker_timeout`` seconds for a worker to appear.
`BatchResult.to_parquet` writes atomically (a temporary file in the target's folder, renamed
over it), and `BatchResult.load` refuses a file whose metadata disagree with its data.
"""

from __future__ import annotations

import contextlib
import dataclasses
import itertools
import json
import math
import mmap
import os
import queue
import re
import secrets
import stat
import threading
import time
import uuid
import warnings
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, BinaryIO

import numpy as np
import pandas as pd
from rich.progress import Progress

from ._checks import require_finite, require_range, require_seed
from .aircraft import Aircraft
from .approach import ILS_FLAGS, ils_approach
from .conditions import Condition
from .errors import BatchFileError, ParameterError, ParameterTypeError, TrimError
from .model import BeaverModel, default_model
from .nav import ILS, ils_noise_model
from .engine import Plan, RunOptions
from .results import SimResult
from .timeresponse import TimeResponse
from .trim import TrimPoint
from .trim import trim as _trim_point
from .trim import trim_many
from .trimpoint import resolve_model
from .variables import U, X
from .wind import Dryden

if TYPE_CHECKING:
    import matplotlib.figure
    import xarray as xr
    from distributed import Client

RUNS_PER_TASK = 16
"""Runs per chunk by default (one task on a cluster; side by side through CasADi's threaded map)."""
CONDITIONS_PER_TASK = 500
"""Conditions per chunk of `trim_sweep` by default."""
STATUSES = ("ok", "stopped", "trim refused")
"""Status of a run: complete, stopped early (left the model's domain or the integrator failed; an
approach also when it ended before coming down to the threshold), or its operating point could not
be trimmed (no data)."""
_OK, _STOPPED, _REFUSED = STATUSES
_COORDINATES = ("aircraft", "aircraft_name", "point", "condition", "inputs", "seed")
"""Columns of a run table that label a run (the others are its outcome)."""
_APPROACH_FLAGS = tuple(ILS_FLAGS)
"""Labels of the approach autopilot's latched mode flags (0 armed, 1 coupled)."""
_PARQUET_KEY = b"beaver_cas.batch"
"""Key of the batch's metadata (runs, units, groups) in a Parquet file's schema metadata."""
_PARQUET_VERSION = 1
"""Layout version of `BatchResult.to_parquet`."""
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
"""A number inside a reason (replaced by '#' to count runs that failed the same way together)."""
MEMORY_FRACTION = 0.5
"""Share of the memory available when a batch starts that its estimated peak may take by default (`memory_limit`)."""
MEMORY_OVERHEAD = 1.5
"""Growth of the peak memory of a batch over the arrays it keeps (runs × output times × (8 bytes ×
kept signals + 1)). ``python bench/bench_batch.py memory`` measures it: 60 s turbulent runs at the
defaults grow the peak RSS by 1.15–1.3 × the kept arrays per run, by 1.5 × in all at 100 runs and
1.2 × at 300 (one chunk's whole runs are alive at once: about 130 MB at the defaults, whatever the
run count)."""
WORKER_TIMEOUT = 120.0
"""Seconds a batch on a Dask cluster waits while the cluster has no worker before it is refused."""
_POLL = 0.5
"""Seconds between looks at a cluster's workers while no chunk arrives."""
_ROW_GROUP_BYTES = 64 * 2**20
"""About the bytes of one row group of `BatchResult.to_parquet` (whole runs; at least one)."""
_MAPPED_BYTES = 2**20
"""Size from which a chunk's kept signals get a memory map of their own (`_kept`)."""
_APPROACH_TIMES = 18_000
"""Output times of an approach up to its end (0.01 s over about 180 s), for the estimate before it starts."""
_APPROACH_DT = 0.01
"""Output spacing of an approach [s]."""


# -- the job sent to every process -----------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class _Job:
    """Everything a process needs to compute any run of a batch (picklable)."""

    t_final: float
    options: RunOptions
    aircraft: tuple[Aircraft, ...]
    points: tuple[Any, ...]
    inputs: tuple[Mapping[str, Any] | None, ...]
    seeds: tuple[int | None, ...]
    signals: tuple[str, ...] | None
    local: tuple[BeaverModel, ...] | None = None

    def run(self, k: int) -> tuple[int, int, int, int | None]:
        """(aircraft, point, input set, seed) of run k (seed fastest)."""
        n_s, n_i, n_p = len(self.seeds), len(self.inputs), len(self.points)
        return k // (n_s * n_i * n_p), k // (n_s * n_i) % n_p, k // n_s % n_i, self.seeds[k % n_s]

    @property
    def size(self) -> int:
        return len(self.aircraft) * len(self.points) * len(self.inputs) * len(self.seeds)

    def model(self, a: int) -> BeaverModel:
        return self.local[a] if self.local is not None else _model_of(self.aircraft[a])

    def remote(self) -> _Job:
        """This job without the models of this process (a worker builds its own)."""
        return dataclasses.replace(self, local=None)


_MODELS: dict[str, BeaverModel] = {}
_MODELS_LOCK = threading.Lock()


def _model_of(aircraft: Aircraft) -> BeaverModel:
    """The model of ``aircraft``'s data, built once per process (keyed by every field, name and validity included)."""
    if aircraft == default_model().aircraft:
        return default_model()
    key = json.dumps(aircraft.to_dict(), sort_keys=True)
    with _MODELS_LOCK:
        if key not in _MODELS:
            _MODELS[key] = BeaverModel(aircraft)
        return _MODELS[key]


@dataclasses.dataclass(frozen=True)
class _Record:
    """One run as computed: output times, the kept signals, status, reason and outcome columns of the run table."""

    t: np.ndarray
    values: dict[str, np.ndarray]
    status: str
    reason: str
    metrics: dict[str, Any] = dataclasses.field(default_factory=dict)


@dataclasses.dataclass(frozen=True)
class _Chunk:
    """The records of a chunk of runs, with the units and the groups (x, u, y, nav, ...) of their signals."""

    records: list[_Record]
    units: dict[str, str]
    groups: dict[str, tuple[str, ...]]


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _simulate_chunk(job: _Job, runs: Sequence[int]) -> _Chunk:
    """Compute ``runs`` (all of one aircraft, point and input set) of ``job``."""
    a, p, i, _ = job.run(runs[0])
    model = job.model(a)
    point = job.points[p]
    if isinstance(point, Condition):
        try:
            point = _trim_point(point, model)
        except (TrimError, ValueError) as exc:
            refused = _Record(np.zeros(0), {}, _REFUSED, _one_line(exc))
            return _Chunk([refused] * len(runs), {}, {})
    seeds = [job.run(k)[3] for k in runs]
    plan = Plan.build(model, point, job.t_final, [job.inputs[i]] * len(runs), seeds, job.options)
    results = plan.run(range(len(runs)))
    units, groups = _names(results[0], job.signals)
    names = job.signals if job.signals is not None else tuple(units)
    kept = _kept([{name: res[name] for name in names} for res in results])
    records = [
        _Record(res.t, values, _STOPPED if res.stopped else _OK, res.stopped or "")
        for res, values in zip(results, kept)
    ]
    return _Chunk(records, units, groups)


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


def _names(res: SimResult, signals: tuple[str, ...] | None) -> tuple[dict[str, str], dict[str, tuple[str, ...]]]:
    """Units and groups of the signals kept from the runs like ``res``; only states need no evaluation."""
    model = default_model()
    states = tuple(model.state_names)
    if signals is not None and set(signals) <= set(states):
        return {n: model.signal(n).unit for n in signals}, {"x": states}
    units = res.units()
    groups = {"x": states, "u": tuple(model.input_names), "y": tuple(model.output_names), "nav": tuple(res.nav),
              "signals": tuple(res.signals), "states": tuple(res.states)}  # fmt: skip
    if signals is None:
        return units, groups
    unknown = [n for n in signals if n not in units]
    if unknown:
        raise ParameterError("signals", list(signals), f"signals: {', '.join(map(repr, unknown))} "
                             f"{'is' if len(unknown) == 1 else 'are'} not a signal of these runs; valid: "
                             f"{', '.join(units)}")  # fmt: skip
    return {n: units[n] for n in signals}, groups


# -- running chunks --------------------------------------------------------------------------------
def _chunks(job: _Job, chunk: int) -> list[list[int]]:
    """Consecutive runs of one configuration (aircraft, point, input set), at most ``chunk`` each."""
    out: list[list[int]] = []
    for _, group in itertools.groupby(range(job.size), key=lambda k: job.run(k)[:3]):
        runs = list(group)
        out += [runs[s : s + chunk] for s in range(0, len(runs), chunk)]
    return out


Progress_ = bool | Callable[[int, int], None] | None


def _execute(task: Callable[..., Any], args: list[tuple[Any, ...]], sizes: list[int], client: Client | None,
             progress: Progress_, what: str, check: Callable[[Any], None],
             worker_timeout: float | None) -> list[Any]:  # fmt: skip
    """``task(*a)`` for every ``a`` of ``args``, in order: here, or as tasks of ``client``'s cluster.

    ``progress``: a bar (True; None: when there is more than one task), nothing (False), or a
    callable given (runs done, runs in all) after each task. ``check`` sees every result as it
    arrives (and may refuse the batch); on a cluster, results are fetched as they complete.
    """
    total = sum(sizes)
    call = progress if callable(progress) else None
    show = call is None and (len(args) > 1 if progress is None else bool(progress))
    done = 0
    with Progress(transient=True, disable=not show) as bar:
        bar_task = bar.add_task(what, total=total)

        def advance(n: int) -> None:
            nonlocal done
            done += n
            bar.advance(bar_task, n)
            if call is not None:
                call(done, total)

        if client is None:
            results = []
            for a, n in zip(args, sizes):
                results.append(task(*a))
                check(results[-1])
                advance(n)
            return results
        return _gather(client, task, args, sizes, what, advance, check, worker_timeout)


def _gather(
    client: Client,
    task: Callable[..., Any],
    args: list[tuple[Any, ...]],
    sizes: list[int],
    what: str,
    advance: Callable[[int], None],
    check: Callable[[Any], None],
    worker_timeout: float | None,
) -> list[Any]:
    """The results of ``task(*a)`` as tasks of ``client``'s cluster, in order, each fetched (and its task
    released) as it completes; refused when the cluster has had no worker for ``worker_timeout`` seconds."""
    token = uuid.uuid4().hex[:12]
    futures: list[Any] = [
        client.submit(task, *a, key=f"beaver-{what}-{token}-{k}", pure=False) for k, a in enumerate(args)
    ]
    position = {f.key: k for k, f in enumerate(futures)}
    finished: queue.SimpleQueue[Any] = queue.SimpleQueue()
    for future in futures:
        future.add_done_callback(finished.put)
    results: list[Any] = [None] * len(futures)
    idle_since: float | None = None
    try:
        for _ in range(len(futures)):
            while True:
                try:
                    future = finished.get(timeout=_POLL)
                    break
                except queue.Empty:
                    idle_since = _no_worker_since(client, idle_since, worker_timeout)
            k = position[future.key]
            results[k] = future.result()
            futures[k] = future = None  # release the task's result on the cluster
            check(results[k])
            advance(sizes[k])
        return results
    finally:
        client.cancel([f for f in futures if f is not None])


def _no_worker_since(client: Client, since: float | None, worker_timeout: float | None) -> float | None:
    """When the cluster was first seen without a worker (None: it has one); refused after ``worker_timeout`` s."""
    if worker_timeout is None or client.scheduler_info()["workers"]:
        return None
    now = time.monotonic()
    since = now if since is None else since
    if now - since >= worker_timeout:
        address = getattr(client.scheduler, "address", None) or "?"
        raise ParameterError(
            "client",
            client,
            f"client: the Dask cluster at {address} has had no worker for {now - since:.3g} s (worker_timeout = "
            f"{worker_timeout:g} s); start workers (e.g. Client(n_workers=2) or `dask worker ADDRESS`) or give "
            "worker_timeout=None to wait for them",
        )
    return since


def _check_client(client: Any) -> Client | None:
    if client is None:
        return None
    from distributed import Client

    if not isinstance(client, Client):
        raise ParameterTypeError(
            "client", client, f"client = {client!r} must be a dask.distributed.Client or None (run in this process)"
        )
    return client


def _check_worker_timeout(worker_timeout: Any) -> float | None:
    return None if worker_timeout is None else require_range("worker_timeout", worker_timeout, 0.0, math.inf, "s")


def _check_chunk(chunk: Any) -> int:
    if isinstance(chunk, (bool, np.bool_)) or not isinstance(chunk, (int, np.integer)):
        raise ParameterTypeError("chunk", chunk, f"chunk = {chunk!r} must be an int >= 1")
    if chunk < 1:
        raise ParameterError("chunk", chunk, f"chunk = {chunk!r} must be an int >= 1")
    return int(chunk)


def _check_progress(progress: Any) -> Progress_:
    if progress is None or callable(progress):
        return progress
    if isinstance(progress, (bool, np.bool_)):
        return bool(progress)
    raise ParameterTypeError(
        "progress",
        progress,
        f"progress = {progress!r} must be True, False, None (a bar when there is more than one chunk) or a "
        "callable given (runs done, runs in all)",
    )


def _sequence(name: str, value: Any) -> list[Any]:
    """``value`` (a list, tuple, range or 1-D numpy array) as a non-empty list, else a `ParameterTypeError`."""
    if isinstance(value, np.ndarray):
        if value.ndim == 1 and value.size:
            return list(value)
    elif not isinstance(value, (str, bytes, Mapping)) and isinstance(value, Sequence) and len(value):
        return list(value)
    raise ParameterTypeError(
        name, value, f"{name} = {value!r} must be a non-empty list or 1-D array (one run per element)"
    )


def _signal_names(signals: Sequence[str] | None) -> tuple[str, ...] | None:
    """The ``signals`` argument as a tuple of names (None: keep every signal); a TypeError for a non-name."""
    if signals is None:
        return None
    names = tuple(_sequence("signals", signals))
    bad = [s for s in names if not isinstance(s, str)]
    if bad:
        raise ParameterTypeError("signals", list(names), f"signals = {list(names)!r}: {bad[0]!r} is not a signal name")
    return names


def _seed_list(seeds: Any, name: str) -> list[int]:
    """The seeds of a batch as Python ints >= 0 (a list, tuple, range or 1-D integer array)."""
    out = []
    for k, s in enumerate(_sequence("seeds", seeds)):
        seed = require_seed(s, name)
        if seed is None:
            raise ParameterError(
                "seeds",
                seeds,
                f"seeds[{k}] = None: every seed must be an int >= 0 (a run without a seed is not reproducible)",
            )
        out.append(seed)
    return out


# -- memory ----------------------------------------------------------------------------------------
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


# -- simulation batches ----------------------------------------------------------------------------
def simulate_batch(
    point: TrimPoint | tuple[np.ndarray, np.ndarray] | Condition | None,
    t_final: float,
    *,
    seeds: Sequence[int] | None = None,
    inputs: Sequence[Mapping[str, Any] | None] | None = None,
    points: Sequence[TrimPoint | tuple[np.ndarray, np.ndarray] | Condition] | None = None,
    aircraft: Sequence[Aircraft] | None = None,
    controllers: Sequence[Any] | None = None,
    dt: float = 0.01,
    wind: Any = None,
    turbulence: Any = None,
    xfix: Any = None,
    rtol: float = 1e-8,
    atol: float = 1e-8,
    model: BeaverModel | None = None,
    nav: Any = None,
    compiled: bool | None = None,
    limits: bool = True,
    method: str = "rk4",
    max_step: float = 0.01,
    ils_noise: bool | str = False,
    signals: Sequence[str] | None = None,
    client: Client | None = None,
    chunk: int = RUNS_PER_TASK,
    progress: Progress_ = None,
    max_memory: float | None = None,
    worker_timeout: float | None = WORKER_TIMEOUT,
) -> BatchResult:
    """Many simulations: one run per seed, input set, operating point and aircraft variant.

    The runs are the product of the axes given (aircraft × points × inputs × seeds, the seed
    varying fastest); an axis not given has one element (the point, no input, seed None, the
    model's aircraft). Run k equals ``simulate(point, t_final, inputs, seed=seed, ...)`` bit for bit.

    Parameters
    ----------
    point : TrimPoint, (x, u) or Condition, or None
        The operating point of every run (a Condition is trimmed for each aircraft); None when
        ``points`` is given.
    t_final : float
        End time [s].
    seeds : list, range or 1-D array of int >= 0, optional
        One run per seed (the seed of every noise: turbulence, ILS and sensor noise).
    inputs : list of dict, optional
        One run per input set (as `simulate`'s ``inputs``; None for none).
    points : list of TrimPoint, (x, u) or Condition, optional
        One run per operating point. A Condition that cannot be trimmed makes ``'trim refused'`` rows.
    aircraft : list of Aircraft, optional
        One run per aircraft variant (e.g. mass and inertia from `dataclasses.replace`); needs
        points given as Conditions or (x, u), since a TrimPoint belongs to one aircraft.
    signals : list of str, optional
        The signals to keep (states, inputs, outputs, nav signals, labels, block states); every
        one by default. Keeping only states skips evaluating the outputs (about twice the cost of
        the integration). Memory: runs × output times × signals × 8 bytes, times `MEMORY_OVERHEAD`
        at the peak.
    client : dask.distributed.Client, optional
        Run the chunks as tasks on this cluster; in this process when None.
    chunk : int
        Runs per chunk (one task); runs of one configuration only.
    progress : bool or callable, optional
        A progress bar (default: when there is more than one chunk), or a callable given
        (runs done, runs in all) after each chunk.
    max_memory : float, optional
        Largest estimated peak memory [bytes] of the batch in this process; by default
        `memory_limit` (`MEMORY_FRACTION` of the memory available). A larger batch is refused
        before it starts (or when its first chunk shows it larger than expected).
    worker_timeout : float or None
        Seconds to wait while ``client``'s cluster has no worker (an adaptive cluster may start
        some) before the batch is refused; None waits for ever.
    controllers, dt, wind, turbulence, xfix, rtol, atol, model, nav, compiled, limits, method, max_step, ils_noise
        As for `simulate`, the same for every run.

    Returns
    -------
    BatchResult
        One row per run, failed runs included, labelled by their seed, input set, point and aircraft.

    Raises
    ------
    ParameterError
        A value outside its range; ``seeds`` when the batch would take more than ``max_memory``;
        ``client`` when its cluster has had no worker for ``worker_timeout`` seconds.
    ParameterTypeError
        A value of a type that is not accepted (a bool or str where a number is meant).
    """
    client = _check_client(client)
    chunk = _check_chunk(chunk)
    progress = _check_progress(progress)
    worker_timeout = _check_worker_timeout(worker_timeout)
    signals = _signal_names(signals)
    t_final = require_finite("t_final", t_final, positive=True)
    options = RunOptions.of(dt=dt, max_step=max_step, wind=wind, turbulence=turbulence, xfix=xfix,
                            controllers=controllers, nav=nav, ils_noise=ils_noise, limits=limits, method=method,
                            rtol=rtol, atol=atol, compiled=compiled)
    if points is not None and point is not None:
        raise ParameterError(
            "points",
            points,
            "point and points are both given: give point for one operating point or points for several",
        )
    if points is not None:
        point_list = [_check_point(f"points[{k}]", pt) for k, pt in enumerate(_sequence("points", points))]
    elif point is None:
        raise ParameterTypeError(
            "point",
            point,
            "point = None: give the operating point (a TrimPoint, an (x, u) pair or a flight Condition), or "
            "points=[...] for several",
        )
    else:
        point_list = [_check_point("point", point)]
    if aircraft is not None:
        if model is not None:
            raise ParameterError(
                "aircraft",
                aircraft,
                "model and aircraft are both given: give model for one aircraft or aircraft for variants",
            )
        variants = _sequence("aircraft", aircraft)
        for k, ac in enumerate(variants):
            if not isinstance(ac, Aircraft):
                raise ParameterTypeError(f"aircraft[{k}]", ac, f"aircraft[{k}] = {ac!r} must be an Aircraft")
        local = tuple(_model_of(ac) for ac in variants)
    else:
        local = (resolve_model(model),)
        variants = [local[0].aircraft]
    seed_list: list[int | None] = [None] if seeds is None else list(_seed_list(seeds, "seed"))
    input_list = [None] if inputs is None else _sequence("inputs", inputs)
    for k, item in enumerate(input_list):
        if item is not None and not isinstance(item, Mapping):
            raise ParameterTypeError(
                f"inputs[{k}]",
                item,
                f"inputs[{k}] = {item!r} must be a mapping of signal name -> Signal or number, or None",
            )
    job = _Job(t_final, options, tuple(variants), tuple(point_list), tuple(input_list), tuple(seed_list), signals,
               local)  # fmt: skip
    guard = _MemoryGuard(job.size, max_memory, seeds, "keep fewer signals (signals=[...]), use a larger dt")
    m = local[0]
    guard.expect(
        math.floor(t_final / options.dt + 1e-9) + 1,
        len(signals) if signals is not None else len(m.state_names) + len(m.input_names) + len(m.output_names),
    )
    if client is not None:
        _dry_plan(job)
    groups = _chunks(job, chunk)
    remote = job if client is None else job.remote()
    results = _execute(_simulate_chunk, [(remote, runs) for runs in groups], [len(r) for r in groups], client,
                       progress, "simulating", guard, worker_timeout)  # fmt: skip
    return _assemble([r for c in results for r in c.records], results, _labels(job, {
        "seed": seeds is not None, "inputs": inputs is not None, "point": points is not None,
        "aircraft": aircraft is not None}))  # fmt: skip


def _check_point(name: str, point: Any) -> Any:
    """``point`` if a TrimPoint, an (x, u) pair or a flight Condition, else a `ParameterTypeError` naming ``name``."""
    if isinstance(point, (TrimPoint, Condition)) or (isinstance(point, tuple) and len(point) == 2):
        return point
    raise ParameterTypeError(
        name, point, f"{name} = {point!r} must be a TrimPoint, an (x, u) pair or a flight Condition"
    )


def _dry_plan(job: _Job) -> None:
    """Check the simulation options in this process before sending the job out (no compiled code is built)."""
    model = job.model(0)
    for pt in job.points:
        if isinstance(pt, Condition):
            try:
                pt = _trim_point(pt, model)
            except (TrimError, ValueError):
                continue
        Plan.build(model, pt, job.t_final, list(job.inputs), [None] * len(job.inputs),
                   dataclasses.replace(job.options, compiled=False))
        return


def _labels(job: _Job, axes: dict[str, bool]) -> list[dict[str, Any]]:
    """The coordinates of every run of ``job`` along the axes the batch was given."""
    rows = []
    for k in range(job.size):
        a, p, i, seed = job.run(k)
        row: dict[str, Any] = {}
        if axes["aircraft"]:
            row.update(aircraft=a, aircraft_name=job.aircraft[a].name)
        if axes["point"]:
            pt = job.points[p]
            row.update(point=p, condition=str(pt.condition if isinstance(pt, TrimPoint) else
                                              pt if isinstance(pt, Condition) else "(x, u)"))  # fmt: skip
        if axes["inputs"]:
            row["inputs"] = i
        if axes["seed"]:
            row["seed"] = seed
        rows.append(row)
    return rows


def _assemble(records: list[_Record], chunks: list[_Chunk], labels: list[dict[str, Any]]) -> BatchResult:
    """The records on one time axis (the union of the runs' output times), with their labels and outcomes.

    The signal arrays are taken out of the records (their ``values`` are left empty) run by run
    as they are copied, a chunk's block of memory freed with its last run (`_kept`), so the peak
    holds the kept arrays about once.
    """
    units: dict[str, str] = {}
    groups: dict[str, tuple[str, ...]] = {}
    for c in chunks:
        units.update(c.units)
        groups.update(c.groups)
    tol = 1e-9 * max([1.0, *(float(r.t[-1]) for r in records if r.t.size)])
    t = _union([r.t for r in records], tol)
    present = np.zeros((len(records), t.size), bool)
    where = [np.searchsorted(t, rec.t - tol) for rec in records]
    for k, index in enumerate(where):
        present[k, index] = True
    data = {name: np.empty((len(records), t.size)) for name in units}  # pages taken as rows are written
    for k, rec in enumerate(records):
        for name, column in data.items():
            column[k] = np.nan
            values = rec.values.pop(name, None)
            if values is not None:
                column[k, where[k]] = values
    rows = [{**label, "status": rec.status, "reason": rec.reason, "t_end": float(rec.t[-1]) if rec.t.size else math.nan,
             **rec.metrics} for label, rec in zip(labels, records)]  # fmt: skip
    runs = pd.DataFrame(rows, index=pd.RangeIndex(len(records), name="run"))
    return BatchResult(t, data, present, units, groups, runs)


def _union(times: list[np.ndarray], tol: float) -> np.ndarray:
    """Sorted union of ``times``, values closer than ``tol`` merged into the first."""
    every = np.unique(np.concatenate(times)) if times else np.zeros(0)
    return every[np.r_[True, np.diff(every) > tol]] if every.size else every


# -- approach batches ------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class _ApproachJob:
    """The arguments of `beaver_cas.autopilot.ils_approach` but the seed, and the signals to keep (picklable)."""

    options: dict[str, Any]
    signals: tuple[str, ...] | None


def _approach_chunk(job: _ApproachJob, seeds: Sequence[int]) -> _Chunk:
    """``ils_approach(seed=seed, **job.options)`` for every seed, each up to the end of its approach."""
    records: list[_Record] = []
    units: dict[str, str] = {}
    groups: dict[str, tuple[str, ...]] = {}
    for seed in seeds:
        try:
            res = ils_approach(seed=seed, **job.options)
        except TrimError as exc:
            empty = {"completed": False, **{f"t_{flag}": math.nan for flag in _APPROACH_FLAGS},
                     "t_60": math.nan, "yf_60": math.nan, "d_gs_60": math.nan}  # fmt: skip
            records.append(_Record(np.zeros(0), {}, _REFUSED, _one_line(exc), empty))
            continue
        default = (*BeaverModel.state_names, *res.y, *_APPROACH_FLAGS)
        units, groups = _names(res.run, job.signals if job.signals is not None else default)
        n = res.t.size
        (values,) = _kept([{name: np.asarray(res.run[name][:n]) for name in units}])
        metrics = res.metrics()
        if metrics["completed"]:
            status, reason = _OK, ""
        elif res.run.stopped:
            status, reason = _STOPPED, res.run.stopped
        else:
            status, reason = _STOPPED, (f"t_final = {res.t[-1]:.6g} s came before the end of the approach "
                                         f"({res.y['hf'][-1]:.1f} m above the threshold)")  # fmt: skip
        records.append(_Record(res.t, values, status, reason, metrics))
    return _Chunk(records, units, groups)


def approach_batch(
    seeds: Sequence[int],
    *,
    intercept_heading_deg: float = 30.0,
    turbulence: Dryden | None = None,
    ils_noise: bool | str = False,
    ils: ILS | None = None,
    point: TrimPoint | None = None,
    t_final: float | None = None,
    signals: Sequence[str] | None = None,
    client: Client | None = None,
    chunk: int = RUNS_PER_TASK,
    progress: Progress_ = None,
    max_memory: float | None = None,
    worker_timeout: float | None = WORKER_TIMEOUT,
) -> BatchResult:
    """A Monte Carlo of automatic ILS approaches: one `beaver_cas.autopilot.ils_approach` per seed.

    Run k is exactly ``ils_approach(intercept_heading_deg, turbulence, ils_noise, seeds[k], ils,
    point, t_final)`` up to the end of its approach (15 m above the threshold), bit for bit,
    whatever the chunking or the worker.

    Parameters
    ----------
    seeds : list of int >= 0
        One approach per seed (the seed of the turbulence and the ILS noise).
    intercept_heading_deg, turbulence, ils_noise, ils, point, t_final
        As for `beaver_cas.autopilot.ils_approach`, the same for every run.
    signals : list of str, optional
        The signals to keep (any signal of the approach's `SimResult`); by default the states,
        the ILS signals and the mode flags ``gs_coupled``, ``loc_coupled``. Memory: runs × about
        18 000 output times (0.01 s over about 180 s) × signals × 8 bytes, times `MEMORY_OVERHEAD`
        at the peak.
    client, chunk, progress, max_memory, worker_timeout
        As for `simulate_batch`.

    Returns
    -------
    BatchResult
        One row per seed. The run table holds, besides ``seed``, ``status`` (``'stopped'`` also for
        an approach that did not come down to the threshold), ``reason`` and ``t_end``, the
        columns of `beaver_cas.approach.ApproachResult.metrics`: ``completed``, ``t_gs_coupled``, ``t_loc_coupled`` [s] and
        the deviations at `beaver_cas.approach.GATE_HEIGHT` ``t_60`` [s], ``yf_60``, ``d_gs_60`` [m].
    """
    client = _check_client(client)
    chunk = _check_chunk(chunk)
    progress = _check_progress(progress)
    worker_timeout = _check_worker_timeout(worker_timeout)
    seed_list = _seed_list(seeds, "seeds")
    require_finite("intercept_heading_deg", intercept_heading_deg)
    if t_final is not None:
        t_final = require_finite("t_final", t_final, positive=True)
    for name, value, kind, what in (("turbulence", turbulence, Dryden, "a Dryden"), ("ils", ils, ILS, "an ILS"),
                                    ("point", point, TrimPoint, "a TrimPoint")):  # fmt: skip
        if value is not None and not isinstance(value, kind):
            raise ParameterTypeError(name, value, f"{name} = {value!r} must be {what} or None")
    ils_noise_model(ils_noise)
    names = _signal_names(signals)
    guard = _MemoryGuard(len(seed_list), max_memory, seeds, "keep fewer signals (signals=[...])")
    times = _APPROACH_TIMES if t_final is None else min(_APPROACH_TIMES, math.floor(t_final / _APPROACH_DT) + 1)
    guard.expect(times, len(names) if names is not None else len(BeaverModel.state_names) + len(_APPROACH_FLAGS))
    job = _ApproachJob({"intercept_heading_deg": intercept_heading_deg, "turbulence": turbulence,
                        "ils_noise": ils_noise, "ils": ils, "point": point, "t_final": t_final}, names)  # fmt: skip
    parts = [seed_list[s : s + chunk] for s in range(0, len(seed_list), chunk)]
    results = _execute(_approach_chunk, [(job, part) for part in parts], [len(p) for p in parts], client, progress,
                       "approaches", guard, worker_timeout)  # fmt: skip
    return _assemble([r for c in results for r in c.records], results, [{"seed": s} for s in seed_list])


# -- results ----------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True, eq=False)
class BatchRun(TimeResponse):
    """One run of a batch: its times, kept signals, status and labels (a `beaver_cas.timeresponse.TimeResponse`).

    Attributes
    ----------
    t : numpy.ndarray
        Output times of this run (N,) [s].
    stopped : str or None
        Why the run ended early or has no data; None for a complete run.
    status : str
        ``'ok'``, ``'stopped'`` or ``'trim refused'``.
    labels : dict
        Its seed, input set, point and aircraft (the batch's coordinates).
    """

    t: np.ndarray
    stopped: str | None
    status: str
    labels: dict[str, Any]
    _values: dict[str, np.ndarray] = dataclasses.field(repr=False)
    _groups: dict[str, tuple[str, ...]] = dataclasses.field(repr=False)
    _units: dict[str, str] = dataclasses.field(repr=False)

    @property
    def _what(self) -> str:  # type: ignore[override]
        return f"a kept signal of this batch; kept: {', '.join(self._values)}"

    def units(self) -> dict[str, str]:
        """Unit of every kept signal ('' where none is declared)."""
        return {n: self._units.get(n, "") for n in self._values}

    def _signal(self, name: str) -> np.ndarray | None:
        return self._values.get(name)

    def _group(self, key: str) -> dict[str, np.ndarray]:
        return {n: self._values[n] for n in self._groups.get(key, ()) if n in self._values}

    def _columns(self, names: tuple[str, ...]) -> np.ndarray:
        return np.column_stack([self[n] for n in names]) if self.t.size else np.zeros((0, len(names)))

    @property
    def x(self) -> np.ndarray:
        """Aircraft states (N, 12), SI units and radians."""
        return self._columns(X.names)

    @property
    def u(self) -> np.ndarray:
        """Inputs the model saw (N, 12)."""
        return self._columns(U.names)

    @property
    def y(self) -> dict[str, np.ndarray]:
        """Kept model outputs by name."""
        return self._group("y")

    @property
    def nav(self) -> dict[str, np.ndarray]:
        """Kept nav signals by name."""
        return self._group("nav")

    @property
    def signals(self) -> dict[str, np.ndarray]:
        """Kept block outputs and exogenous input signals by name."""
        return self._group("signals")

    @property
    def states(self) -> dict[str, np.ndarray]:
        """Kept environment and block states by name."""
        return self._group("states")


class BatchResult:
    """The runs of a batch on one time axis: every kept signal as an array (run, time), and a run table.

    Stopped runs hold NaN after their last output time and ``'trim refused'`` runs hold NaN
    throughout; statistics at a time are over the runs that have a sample there. ``len(batch)``,
    ``batch[k]`` (a `BatchRun`) and iteration give the runs in order.

    Attributes
    ----------
    t : numpy.ndarray
        Output times (T,) [s]: the union of the runs' output times.
    runs : pandas.DataFrame
        One row per run (index ``run``): its coordinates (``seed``, ``inputs`` (index of the input
        set), ``point`` and ``condition``, ``aircraft`` and ``aircraft_name``, for the axes the
        batch had), ``status``, ``reason`` ('' when ok), ``t_end`` [s] (NaN without data) and, for
        an approach batch, the columns of `beaver_cas.approach.ApproachResult.metrics`.
    units : dict[str, str]
        Unit of every kept signal.
    """

    def __init__(self, t: np.ndarray, data: dict[str, np.ndarray], present: np.ndarray, units: dict[str, str],
                 groups: dict[str, tuple[str, ...]], runs: pd.DataFrame) -> None:  # fmt: skip
        self.t, self.runs, self.units = t, runs, units
        self._data, self._present, self._groups = data, present, groups

    @property
    def coords(self) -> tuple[str, ...]:
        """The run table's coordinate columns (seed, inputs, point, condition, aircraft, aircraft_name)."""
        return tuple(c for c in self.runs.columns if c in _COORDINATES)

    def __len__(self) -> int:
        return len(self.runs)

    def __iter__(self) -> Iterator[BatchRun]:
        return (self[k] for k in range(len(self)))

    def __getitem__(self, k: int) -> BatchRun:
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not -len(self) <= k < len(self):
            raise IndexError(f"run {k!r} is not in this batch of {len(self)} runs (valid: 0 .. {len(self) - 1})")
        k = int(k) % len(self)
        row = self.runs.iloc[k]
        mask = self._present[k]
        labels = {c: row[c] for c in self.coords}
        return BatchRun(self.t[mask], row["reason"] or None, row["status"], labels,
                        {n: v[k, mask] for n, v in self._data.items()}, self._groups, self.units)  # fmt: skip

    def values(self, signal: str) -> np.ndarray:
        """The kept signal ``signal`` of every run, (runs, T), NaN where a run has no sample."""
        if signal not in self._data:
            raise ParameterError(
                "signal",
                signal,
                f"signal = {signal!r} is not a kept signal of this batch; kept: {', '.join(self._data)}",
            )
        return self._data[signal]

    def summary(self) -> pd.DataFrame:
        """Run counts per status and cause (the reason with its numbers replaced by '#'), failures included."""
        cause = self.runs["reason"].map(lambda r: _NUMBER.sub("#", r))
        table = self.runs.assign(cause=cause).groupby(["status", "cause"], sort=False).size()
        return table.rename("runs").reset_index()

    # -- conversions --------------------------------------------------------------------------------
    def to_dataset(self) -> xr.Dataset:
        """An `xarray.Dataset`: dims (run, time), every kept signal with its unit in ``attrs['units']``,
        the run table's columns as coordinates along ``run``."""
        import xarray as xr

        variables = {n: (("run", "time"), v, {"units": self.units.get(n, "")}) for n, v in self._data.items()}
        coords: dict[str, Any] = {"run": self.runs.index.to_numpy(), "time": ("time", self.t, {"units": "s"})}
        for col in self.runs.columns:
            values = self.runs[col].to_numpy()
            coords[col] = ("run", values, {"units": "s"} if col == "t_end" else {})
        return xr.Dataset(variables, coords=coords)

    def to_parquet(self, path: str | Path) -> None:
        """Write one long table (a row per run and output time; columns ``run``, ``t`` and every kept
        signal) with the run table, units and groups in the file's metadata; `BatchResult.load` reads it.

        The file is written atomically: row group by row group (whole runs, about 64 MB each) into
        a temporary file in the same folder, flushed to disk and renamed over ``path``, so a crash
        or an error leaves the old file as it was (an interrupted write removes its temporary file).

        Raises
        ------
        OSError
            The folder is missing or not writable; the message names ``path``.
        """
        import pyarrow as pa
        import pyarrow.parquet as pq

        runs = self.runs.reset_index()
        rows = [list(row) for row in zip(*(runs[c].tolist() for c in runs.columns))]  # Python floats: exact in JSON
        meta = {"version": _PARQUET_VERSION, "runs": {"columns": list(runs.columns), "data": rows},
                "dtypes": {c: str(d) for c, d in self.runs.dtypes.items()}, "units": self.units,
                "groups": self._groups}  # fmt: skip
        fields = [("run", pa.int64()), ("t", pa.float64()), *((n, pa.float64()) for n in self._data)]
        schema = pa.schema(fields, metadata={_PARQUET_KEY: json.dumps(meta).encode()})
        per_run = max(1, self.t.size * 8 * len(fields))
        block = max(1, _ROW_GROUP_BYTES // per_run)
        with _replacing(_check_path(path), "batch file") as sink, pq.ParquetWriter(sink, schema) as writer:
            for first in range(0, len(self), block):
                run, index = np.nonzero(self._present[first : first + block])
                columns = {"run": (run + first).astype(np.int64), "t": self.t[index]}
                columns.update({n: v[first : first + block][run, index] for n, v in self._data.items()})
                writer.write_table(pa.table(columns, schema=schema))

    @classmethod
    def load(cls, path: str | Path) -> BatchResult:
        """Read a file written by `to_parquet`.

        Raises
        ------
        BatchFileError
            Naming the file and what is wrong: it is missing or not a regular file, not Parquet,
            not a beaver_cas batch or of another layout version, or its metadata disagree with its
            data (a run table with fewer or more runs than the data hold, units naming a column it
            lacks, a run marked ok or stopped without samples, an end time other than its last sample).
        """
        import pyarrow as pa
        import pyarrow.parquet as pq

        shown = os.fspath(_check_path(path))
        try:
            mode = os.stat(shown).st_mode
        except OSError as exc:
            raise BatchFileError(f"batch file {shown!r} cannot be read: {exc.strerror}") from exc
        if not stat.S_ISREG(mode):
            raise BatchFileError(f"batch file {shown!r} is not a regular file")
        try:
            with pq.ParquetFile(shown) as file:
                raw = (file.schema_arrow.metadata or {}).get(_PARQUET_KEY)
                if raw is None:
                    raise BatchFileError(
                        f"path = {shown!r} is not a beaver_cas batch (no {_PARQUET_KEY.decode()} metadata)"
                    )
                meta = _batch_metadata(shown, raw)
                return _batch_of_file(shown, file, meta, _run_table(shown, meta))
        except (pa.ArrowException, OSError) as exc:
            raise BatchFileError(f"batch file {shown!r} is not a readable Parquet file: {_one_line(exc)}") from exc

    # -- statistics ---------------------------------------------------------------------------------
    def quantiles(self, q: float | Sequence[float], signals: str | Sequence[str] | None = None) -> xr.Dataset:
        """Quantiles over the runs at every time: dims (quantile, time), one variable per signal,
        and ``count``, the runs with a sample at each time (all kept signals by default)."""
        import xarray as xr

        qs = np.atleast_1d(np.asarray(q, dtype=object))
        if qs.ndim != 1 or not all(
            isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) for v in qs
        ):
            raise ParameterTypeError("q", q, f"q = {q!r} must be numbers in [0, 1]")
        qs = qs.astype(float)
        if not np.all((qs >= 0.0) & (qs <= 1.0)):
            raise ParameterError("q", q, f"q = {q!r} must be numbers in [0, 1]")
        if signals is None:
            names = list(self._data)
        else:
            names = [signals] if isinstance(signals, str) else _sequence("signals", signals)
        variables = {}
        for name in names:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns: no run has a sample there
                values = np.nanquantile(self.values(name), qs, axis=0)
            variables[name] = (("quantile", "time"), values, {"units": self.units.get(name, "")})
        variables["count"] = (("time",), self._present.sum(axis=0), {})
        return xr.Dataset(variables, coords={"quantile": qs, "time": ("time", self.t, {"units": "s"})})

    def envelope(self, signal: str, band: tuple[float, float] = (0.05, 0.95)) -> Envelope:
        """The median of ``signal`` over the runs and the band between the quantiles ``band`` (5–95 %)."""
        lo, hi = band
        if not 0.0 <= lo < 0.5 < hi <= 1.0:
            raise ParameterError("band", band, f"band = {band!r} must be (lo, hi) with 0 <= lo < 0.5 < hi <= 1")
        qs = self.quantiles([lo, 0.5, hi], signal)
        v = qs[signal].to_numpy()
        return Envelope(signal, self.units.get(signal, ""), band, self.t, v[1], v[0], v[2], qs["count"].to_numpy())

    def at(self, **level: float) -> pd.DataFrame:
        """Every run where a signal first reaches a level, e.g. ``batch.at(H=60.0)``.

        The crossing is interpolated linearly between the two samples around it; the row holds its
        time ``t`` [s] and every kept signal there, ``crossed`` False (and NaN) for a run that
        never reaches the level, with the run table's columns.
        """
        if len(level) != 1:
            raise ParameterTypeError("level", level, f"at() takes one signal=level, got {len(level)}: {level!r}")
        ((name, value),) = level.items()
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
            raise ParameterTypeError(name, value, f"at({name}={value!r}): the level must be a number")
        if not math.isfinite(value):
            raise ParameterError(name, value, f"at({name}={value!r}): the level must be finite")
        series = self.values(name)
        rows = []
        for k in range(len(self)):
            mask = self._present[k]
            s, t = series[k, mask] - value, self.t[mask]
            row: dict[str, Any] = dict.fromkeys(["t", *self._data], math.nan)
            hit = np.flatnonzero((s[:-1] == 0.0) | (s[:-1] * s[1:] < 0.0) | ((s[1:] == 0.0) & (s[:-1] != 0.0)))
            if hit.size:
                j = int(hit[0])
                f = 0.0 if s[j] == 0.0 else s[j] / (s[j] - s[j + 1])
                row["t"] = t[j] + f * (t[j + 1] - t[j])
                for n, v in self._data.items():
                    row[n] = v[k, mask][j] + f * (v[k, mask][j + 1] - v[k, mask][j])
            elif s.size == 1 and s[0] == 0.0:
                row.update(t=t[0], **{n: v[k, mask][0] for n, v in self._data.items()})
            rows.append({"crossed": bool(np.isfinite(row["t"])), **row})
        return pd.concat([self.runs, pd.DataFrame(rows, index=self.runs.index)], axis=1)


@dataclasses.dataclass(frozen=True)
class Envelope:
    """Median and band of a signal over the runs of a batch.

    Attributes
    ----------
    signal, unit : str
        The signal and its unit.
    band : (float, float)
        The quantiles of ``lo`` and ``hi``.
    t, median, lo, hi : numpy.ndarray
        Times [s] and the median and band bounds at each (the signal's unit).
    count : numpy.ndarray
        Runs with a sample at each time.
    """

    signal: str
    unit: str
    band: tuple[float, float]
    t: np.ndarray
    median: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    count: np.ndarray

    def plot(self, path: str | Path | None = None, ax: Any = None) -> matplotlib.figure.Figure:
        """Plot the median and the band (on ``ax`` if given); save a PNG when ``path`` is given."""
        import matplotlib

        if path is not None and ax is None:
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 3.5)) if ax is None else (ax.figure, ax)
        lo, hi = (f"{100 * b:g}" for b in self.band)
        ax.fill_between(self.t, self.lo, self.hi, alpha=0.3, label=f"{lo}–{hi} %")
        ax.plot(self.t, self.median, lw=1.4, label="median")
        ax.set_xlabel("t [s]")
        ax.set_ylabel(f"{self.signal} [{self.unit}]" if self.unit else self.signal)
        ax.set_title(f"{self.signal}: median and {lo}–{hi} % of {int(self.count.max(initial=0))} runs", fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        if path is not None:
            fig.savefig(str(path), dpi=110)
        return fig


# -- batch files -----------------------------------------------------------------------------------
def _check_path(path: Any) -> str | os.PathLike[str]:
    if isinstance(path, (str, os.PathLike)) and os.fspath(path):
        return path
    raise ParameterTypeError("path", path, f"path = {path!r} must be a file name (a non-empty str or os.PathLike)")


@contextlib.contextmanager
def _replacing(path: str | Path, what: str) -> Iterator[BinaryIO]:
    """A new file in ``path``'s folder, open for writing, that replaces ``path`` when the block ends.

    As `beaver_cas._build.write_atomically`, for content written piece by piece: the file is
    flushed to disk and renamed over the target (a symlink is written through; an existing file
    keeps its permission bits), so readers see the old file or the new one, never a part. On any
    error, or an interrupt, the temporary file is removed and the target is left as it was.
    """
    target = Path(os.path.realpath(path))
    try:
        keep: int | None = stat.S_IMODE(target.stat().st_mode)
    except FileNotFoundError:
        keep = None
    except OSError as exc:
        raise OSError(exc.errno, f"cannot write the {what}: {exc.strerror}", str(path)) from exc
    tmp = target.with_name(f".{target.name}.{secrets.token_hex(6)}.tmp")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    except OSError as exc:
        raise OSError(exc.errno, f"cannot write the {what}: {exc.strerror}", str(path)) from exc
    try:
        with os.fdopen(fd, "wb") as sink:
            yield sink
            sink.flush()
            os.fsync(sink.fileno())
        if keep is not None:
            os.chmod(tmp, keep)
        os.replace(tmp, target)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise OSError(exc.errno, f"cannot write the {what}: {exc.strerror or _one_line(exc)}", str(path)) from exc
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _batch_metadata(shown: str, raw: bytes) -> dict[str, Any]:
    """The batch metadata of the file ``shown``, checked for the keys and types `BatchResult.load` reads."""

    def bad(what: str) -> BatchFileError:
        return BatchFileError(f"batch file {shown!r}: {what}")

    try:
        meta = json.loads(raw)
    except (ValueError, RecursionError) as exc:  # JSONDecodeError and UnicodeDecodeError are ValueErrors
        raise bad(f"its {_PARQUET_KEY.decode()} metadata is not JSON ({_one_line(exc)})") from exc
    if not isinstance(meta, dict):
        raise bad(f"its {_PARQUET_KEY.decode()} metadata is not a JSON object")
    if meta.get("version") != _PARQUET_VERSION:
        raise bad(f"batch layout version {meta.get('version')!r}; this beaver_cas reads version {_PARQUET_VERSION}")
    spec = meta.get("runs")
    if not (isinstance(spec, dict) and isinstance(spec.get("columns"), list) and isinstance(spec.get("data"), list)):
        raise bad("its metadata has no run table ('runs' with 'columns' and 'data')")
    columns = spec["columns"]
    missing = [c for c in ("run", "status", "reason", "t_end") if c not in columns]
    if missing or not all(isinstance(c, str) for c in columns) or len(set(columns)) != len(columns):
        raise bad(
            f"its run table's columns {columns!r} are not unique names with 'run', 'status', 'reason' and 't_end'"
        )
    rows = spec["data"]
    if not rows:
        raise bad("its run table has no runs")
    for k, row in enumerate(rows):
        if not isinstance(row, list) or len(row) != len(columns):
            raise bad(f"row {k} of its run table is not a list of {len(columns)} values (one per column)")
    for key, kind in (("units", str), ("groups", list)):
        value = meta.get(key)
        if not isinstance(value, dict) or not all(isinstance(v, kind) for v in value.values()):
            raise bad(f"its metadata's {key!r} is not a mapping of name -> {kind.__name__}")
    if not all(isinstance(n, str) for names in meta["groups"].values() for n in names):
        raise bad("its metadata's 'groups' hold a name that is not a string")
    dtypes = meta.get("dtypes", {})
    if not isinstance(dtypes, dict) or not all(isinstance(d, str) for d in dtypes.values()):
        raise bad("its metadata's 'dtypes' is not a mapping of column -> dtype name")
    return meta


def _run_table(shown: str, meta: dict[str, Any]) -> pd.DataFrame:
    """The run table of checked batch metadata, indexed by run 0 .. n-1, with its stored dtypes."""

    def bad(what: str) -> BatchFileError:
        return BatchFileError(f"batch file {shown!r}: {what}")

    spec = meta["runs"]
    runs = pd.DataFrame(spec["data"], columns=spec["columns"])
    if runs["run"].tolist() != list(range(len(runs))):
        raise bad(f"its run table's runs are not numbered 0 .. {len(runs) - 1} in order")
    runs = runs.set_index("run")
    runs["reason"] = runs["reason"].fillna("")
    unknown = sorted({s for s in runs["status"] if s not in STATUSES}, key=str)
    if unknown:
        raise bad(f"its run table has the status {unknown[0]!r}; valid: {', '.join(STATUSES)}")
    if not all(isinstance(r, str) for r in runs["reason"]):
        raise bad("its run table has a reason that is not a string")
    try:
        runs = runs.astype({c: d for c, d in meta.get("dtypes", {}).items() if c in runs.columns})
        runs["t_end"] = runs["t_end"].astype(float)
    except (TypeError, ValueError) as exc:
        raise bad(f"its run table does not have the dtypes it declares ({_one_line(exc)})") from exc
    return runs


def _batch_of_file(shown: str, file: Any, meta: dict[str, Any], runs: pd.DataFrame) -> BatchResult:
    """The `BatchResult` of an open batch file, its data checked against its run table and units.

    The index columns ``run`` and ``t`` are read and checked first; the signals are then read row
    group by row group into their arrays (the peak holds them about once).
    """
    import pyarrow as pa

    def bad(what: str) -> BatchFileError:
        return BatchFileError(f"batch file {shown!r}: {what}")

    schema = file.schema_arrow
    names = schema.names
    units = meta["units"]
    for name in ("run", "t"):
        if name not in names:
            raise bad(f"its data have no {name!r} column")
    missing = [n for n in units if n in ("run", "t") or n not in names]
    if missing:
        raise bad(f"its units name {missing[0]!r}, which is not a signal column of its data")
    extra = [n for n in names if n not in ("run", "t") and n not in units]
    if extra:
        raise bad(f"its data column {extra[0]!r} has no unit in its metadata")
    for name in names:
        kind = pa.types.is_integer if name == "run" else pa.types.is_floating
        if not kind(schema.field(name).type):
            raise bad(
                f"its column {name!r} holds {schema.field(name).type}, not {'integers' if name == 'run' else 'floats'}"
            )
    index = file.read(columns=["run", "t"])
    if index.column("run").null_count or index.column("t").null_count:
        raise bad("its 'run' or 't' column has nulls")
    n = len(runs)
    run = index.column("run").to_numpy().astype(np.int64)
    times = index.column("t").to_numpy()
    del index
    if run.size and (run.min() < 0 or run.max() >= n):
        raise bad(
            f"its data hold run {int(run.max() if run.max() >= n else run.min())} but its run table has {n} "
            f"runs (0 .. {n - 1})"
        )
    if not np.all(np.isfinite(times)):
        raise bad("its times 't' are not all finite")
    t = np.unique(times)
    where = np.searchsorted(t, times)
    if np.unique(run * t.size + where).size != run.size:
        raise bad("its data hold a run's sample at one time twice")
    last = np.full(n, np.nan)
    np.fmax.at(last, run, times)
    _check_ends(bad, runs, np.bincount(run, minlength=n).tolist(), last.tolist())
    present = np.zeros((n, t.size), bool)
    present[run, where] = True
    data = {name: np.full((n, t.size), np.nan) for name in units}
    start = 0
    for group in range(file.num_row_groups if units else 0):
        part = file.read_row_group(group, columns=list(units))
        rows = slice(start, start + part.num_rows)
        for name in units:
            data[name][run[rows], where[rows]] = part.column(name).to_numpy()
        start = rows.stop
    groups = {k: tuple(v) for k, v in meta["groups"].items()}
    return BatchResult(t, data, present, units, groups, runs)


def _check_ends(bad: Callable[[str], BatchFileError], runs: pd.DataFrame, counts: list[int], last: list[float]) -> None:
    """Every run has samples unless its trim was refused, and its ``t_end`` is its last sample's time (NaN without)."""
    for k, (status, t_end) in enumerate(zip(runs["status"].tolist(), runs["t_end"].tolist())):
        if (counts[k] == 0) != (status == _REFUSED):
            raise bad(f"run {k} is {status!r} in its run table but has {counts[k]} samples in its data")
        if counts[k] and not math.isclose(t_end, last[k], rel_tol=1e-8, abs_tol=1e-8):
            raise bad(
                f"run {k} ends at t_end = {t_end!r} s in its run table but its last sample is at t = {last[k]!r} s"
            )
        if not counts[k] and not math.isnan(t_end):
            raise bad(f"run {k} has no samples but t_end = {t_end!r} s in its run table (NaN without data)")


# -- trim sweeps -----------------------------------------------------------------------------------
def _trim_chunk(model: BeaverModel | Aircraft, conditions: list[Any]) -> pd.DataFrame:
    """`beaver_cas.trim.trim_many` of ``conditions`` with ``model``, or on a worker with the model of that
    aircraft (`_model_of`)."""
    return trim_many(conditions, model if isinstance(model, BeaverModel) else _model_of(model), progress=False)


def trim_sweep(conditions: Iterable[Any], model: BeaverModel | None = None, progress: Progress_ = None, *,
               client: Client | None = None, chunk: int = CONDITIONS_PER_TASK,
               worker_timeout: float | None = WORKER_TIMEOUT) -> pd.DataFrame:
    """Trim many flight conditions, in this process or on a Dask cluster; failures are rows, not exceptions.

    The conditions are solved in chunks of ``chunk`` (`beaver_cas.trim.trim_many` each: the conditions
    of each kind by Newton's method in one mapped call, each that Newton does not settle as by
    `beaver_cas.trim.trim`, warm-started from the nearest preceding condition of its kind, then once
    more from the default guess); the chunks run here (``client=None``) or on the workers of
    ``client``, and the frames are concatenated in the order of ``conditions`` (index 0 .. n-1). An
    element that is not a flight condition, or whose settings are outside the aircraft's limits, is
    a failed row too. ``progress`` and ``worker_timeout`` as for `simulate_batch`.

    Returns
    -------
    pandas.DataFrame
        One row per condition: ``condition`` (the object), ``kind``, ``success``, ``message``,
        ``outside_validity`` (V outside the aircraft's validity range of airspeed,
        `Aircraft.V_min`–`Aircraft.V_max`), ``residual``, ``iterations``, ``solve_time`` [s], the
        12 states, ``de da dr df n pz``, the flight-path angle ``gamma`` [rad] and the turn rate
        ``turn_rate`` (ψ̇) [rad/s]. A failed row keeps the kind, V, H, γ (NaN if p_z was given
        instead) and ψ̇ that were asked for (NaN for an element that is not a condition); its
        other numbers are NaN.
    """
    client = _check_client(client)
    chunk = _check_chunk(chunk)
    progress = _check_progress(progress)
    worker_timeout = _check_worker_timeout(worker_timeout)
    if isinstance(conditions, (str, bytes, Mapping, Condition)) or not isinstance(conditions, Iterable):
        raise ParameterTypeError(
            "conditions", conditions, f"conditions = {conditions!r} must be a list of flight conditions"
        )
    items = list(conditions)
    if not items:
        raise ParameterError("conditions", conditions, "conditions is empty: give at least one flight condition")
    model = resolve_model(model)
    parts = [items[s : s + chunk] for s in range(0, len(items), chunk)]
    sent = model if client is None else model.aircraft
    frames = _execute(
        _trim_chunk,
        [(sent, p) for p in parts],
        [len(p) for p in parts],
        client,
        progress,
        "trimming",
        _unchecked,
        worker_timeout,
    )
    return pd.concat(frames, ignore_index=True)


def _unchecked(result: Any) -> None:
    """A trim sweep's frames need no memory check (a row per condition)."""
