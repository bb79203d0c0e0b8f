"""The batch functions: simulation batches, approach batches and trim sweeps, their jobs and chunks.

A simulation batch is the product of its axes: every aircraft variant × every operating point ×
every input set × every seed, the seed varying fastest. Run k is exactly
``simulate(point, t_final, inputs, seed=seed, model=BeaverModel(aircraft), ...)``: its grid is
that of its own input set, so its numbers do not depend on the other runs of the batch, on the
chunking or on the process that computed them (bit for bit on one platform).

Runs are computed in chunks of runs of one configuration (one aircraft, point and input set),
which go side by side through the simulator's compiled horizon (CasADi ``map`` on two threads).
A worker builds each model and compiled loop once and keeps it (the compiled library is cached
on disk by the hash of its source, `beaver_cas.codegen.cache_dir`).

An approach batch (`approach_batch`) is a Monte Carlo of `beaver_cas.approach.ils_approach`
over seeds, one approach after the other in each chunk, with the outcome of every approach (mode
capture times, deviations 60 m above the threshold) as columns of the run table.

A trim sweep (`trim_sweep`) solves flight conditions in chunks (`beaver_cas.trim.trim_many` each).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
import os
import threading
import warnings
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from .._checks import require_finite, require_int, require_seed
from ..aircraft import Aircraft
from ..approach import ILS_FLAGS, approach_plan, ils_approaches
from ..conditions import Condition
from ..engine import Plan, RunOptions
from ..errors import ParameterError, ParameterTypeError, SimulationStoppedWarning, TrimError, one_line
from ..model import BeaverModel, default_model, resolve_model
from ..nav import ILS, ils_noise_model
from ..results import SimResult, loop_groups, loop_units, signal_rows
from ..trim import TrimPoint, trim_many
from ..trim import trim as _trim_point
from ..wind import Dryden
from .dispatch import (
    WORKER_TIMEOUT,
    Progress_,
    _check_client,
    _check_progress,
    _check_worker_timeout,
    _chunks,
    _execute,
)
from .memory import _kept, _MemoryGuard
from .records import _FAILED, _OK, _REFUSED, _STOPPED, _Chunk, _Record
from .reduce import Reductions, apply, reads
from .reduce import check as check_reductions
from .results import BatchResult, _assemble, _sequence
from .store import StoreSpec, digest, prepare, write_chunk, write_rows
from .store import read as read_store

if TYPE_CHECKING:
    from distributed import Client

RUNS_PER_TASK = 16
"""Runs per chunk by default (one task on a cluster; side by side through CasADi's threaded map)."""
CONDITIONS_PER_TASK = 500
"""Conditions per chunk of `trim_sweep` by default."""
_APPROACH_FLAGS = tuple(ILS_FLAGS)
"""Labels of the approach autopilot's latched mode flags (0 armed, 1 coupled)."""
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
    reduce: Reductions | None = None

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


def _simulate_chunk(job: _Job, runs: Sequence[int], store: bool = False, into: np.ndarray | None = None) -> _Chunk:
    """Compute ``runs`` (all of one aircraft, point and input set) of ``job``; ``store``: for a batch store (the
    store's signals, those a run lacks left out); ``into``: the runs' rows of the batch's block of signals
    (`_InPlace`), written by the integration itself.

    Kept signals are copied into one block of memory of their own (`memory._kept`) so that the runs themselves
    can be freed, unless they go into a store or every signal is kept in this process (the runs' own arrays
    are then about the kept ones, freed as the batch is assembled)."""
    a, p, i, _ = job.run(runs[0])
    model = job.model(a)
    point = job.points[p]
    if isinstance(point, Condition):
        try:
            point = _trim_point(point, model)
        except (TrimError, ValueError) as exc:
            refused = _Record(np.zeros(0), {}, _REFUSED, one_line(exc), dict.fromkeys(job.reduce or (), math.nan))
            return _Chunk([refused] * len(runs), {}, {})
    seeds = [job.run(k)[3] for k in runs]
    plan = Plan.build(model, point, job.t_final, [job.inputs[i]] * len(runs), seeds, job.options)
    results = plan.run(range(len(runs)), signals=_reads_signals(job), into=into)
    loop = plan.sim.loop
    if not store:
        units, groups = _names(results[0], job.signals)
        names = job.signals if job.signals is not None else tuple(units)
    else:  # into a store: its signals, those a run of another input set lacks left NaN
        have = loop_units(loop)
        names = tuple(n for n in (job.signals if job.signals is not None else have) if n in have)
        units, groups = {n: have[n] for n in names}, loop_groups(loop)
    values = [{name: res[name] for name in names} for res in results]
    kept = values if store or (job.local is not None and job.signals is None) else _kept(values)
    records = []
    for res, keep in zip(results, kept):
        status, reason = _STOPPED if res.stopped else _OK, res.stopped or ""
        metrics: dict[str, Any] = {}
        if job.reduce is not None:
            metrics, failed = apply(job.reduce, res)
            status, reason = (_FAILED, failed) if failed is not None else (status, reason)
        end = float(res.t[-1]) if not names and res.t.size else None
        records.append(_Record(res.t if names else np.zeros(0), keep, status, reason, metrics, end))
    return _Chunk(records, units, groups)


def _reads_signals(job: _Job) -> bool:
    """Whether the runs of ``job`` are read beyond their states (kept signals or reductions): their signals are then
    computed with the integration (`beaver_cas.engine.Plan.run`)."""
    states = set(BeaverModel.state_names)
    if job.signals is None or not set(job.signals) <= states:
        return True
    if job.reduce is None:
        return False
    read = reads(job.reduce)
    return read is None or not read <= states


def _names(res: SimResult, signals: tuple[str, ...] | None) -> tuple[dict[str, str], dict[str, tuple[str, ...]]]:
    """Units and groups of the signals kept from the runs like ``res`` (`_kept_layout` of its loop; states only: the
    states' group alone); nothing is evaluated."""
    model = default_model()
    states = tuple(model.state_names)
    if signals is not None and set(signals) <= set(states):
        return {n: model.signal(n).unit for n in signals}, {"x": states}
    return _kept_layout(res._derived.loop, signals)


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
    store: str | os.PathLike[str] | None = None,
    reduce: Mapping[str, Any] | None = None,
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
        one by default. Keeping only states skips the outputs (else computed with the
        integration, in the same compiled calls). Memory: runs × output times × signals × 8
        bytes, times `MEMORY_OVERHEAD` at the peak.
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
    store : str or os.PathLike, optional
        A folder (a zarr store, `beaver_cas.batch.store`) into which every chunk of runs is written
        where it is computed (on the worker: on a cluster, a folder every worker reaches under the same
        path, a shared disk); this process receives only the run table, and the
        result is opened lazily from the store (`BatchResult.open`). An existing store of the same
        batch is completed (only the chunks it lacks are computed); one of another batch is refused
        naming what differs. No memory limit applies to a batch with a store.
    reduce : dict, optional
        Per-run reductions computed where the run is (`beaver_cas.batch.reduce`: ``At``, ``Max``, ``Min``,
        ``Peak``, ``RMS``, ``When``, or any callable of the `SimResult`), one column of the run table
        each; no trajectory is kept unless ``signals`` is given. A reduction that raises for a run makes
        it a ``'failed'`` row with the reason; the batch goes on.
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
    chunk = require_int("chunk", chunk, 1)
    progress = _check_progress(progress)
    worker_timeout = _check_worker_timeout(worker_timeout)
    signals = _signal_names(signals)
    reductions = check_reductions(reduce)
    if reductions is not None and signals is None:
        signals = ()  # a table, not trajectories
    t_final = require_finite("t_final", t_final, positive=True)
    options = RunOptions.of(
        dt=dt,
        max_step=max_step,
        wind=wind,
        turbulence=turbulence,
        xfix=xfix,
        controllers=controllers,
        nav=nav,
        ils_noise=ils_noise,
        limits=limits,
        method=method,
        rtol=rtol,
        atol=atol,
        compiled=compiled,
    )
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
    job = _Job(
        t_final,
        options,
        tuple(variants),
        tuple(point_list),
        tuple(input_list),
        tuple(seed_list),
        signals,
        local,
        reductions,
    )
    given = {"seed": seeds, "inputs": inputs, "point": points, "aircraft": aircraft}
    axes = {axis: value is not None for axis, value in given.items()}
    remote = job if client is None else job.remote()
    if store is not None:
        spec, todo = _simulation_store(job, store, chunk, _labels(job, axes))
        _execute(
            _simulate_store_chunk,
            [(remote, spec, k) for k in todo],
            [len(spec.ranges()[k]) for k in todo],
            client,
            progress,
            "simulating",
            _unchecked,
            worker_timeout,
        )
        return BatchResult.open(spec.path, client)
    guard = _MemoryGuard(
        job.size,
        max_memory,
        seeds,
        "write the runs to a store (store='runs.zarr'), keep fewer signals (signals=[...]), use a larger dt",
    )
    m = local[0]
    guard.expect(
        math.floor(t_final / options.dt + 1e-9) + 1 if signals != () else 0,
        len(signals) if signals is not None else len(m.state_names) + len(m.input_names) + len(m.output_names),
    )
    if client is not None:
        _dry_plan(job)
    place = _InPlace.of(job) if client is None else None
    groups = _chunks(range(job.size), chunk, key=lambda k: job.run(k)[:3])  # runs of one configuration
    results = _execute(
        _simulate_chunk,
        [(remote, runs, False, None if place is None else place.block[runs[0] : runs[-1] + 1]) for runs in groups],
        [len(r) for r in groups],
        client,
        progress,
        "simulating",
        guard,
        worker_timeout,
    )
    records = [r for c in results for r in c.records]
    return _assemble(records, results, _labels(job, axes), None if place is None else (place.block, place.rows))


@dataclasses.dataclass(frozen=True)
class _InPlace:
    """The block into which the integration of an in-process batch writes every run's signals (runs × the
    plan's `signal_width` × the stacked signal groups; huge pages), and the row of each signal name in it: the
    batch is then assembled without copying them (`results._assemble`)."""

    block: np.ndarray
    rows: dict[str, int]

    @classmethod
    def of(cls, job: _Job) -> _InPlace | None:
        """For a batch of every signal on one input grid whose every grid point is an output time (else None: the
        runs are copied as they are assembled)."""
        if job.signals is not None or len(job.inputs) != 1 or job.options.method != "rk4":
            return None
        plan = _dry_plan(job, job.options)
        if plan is None or not plan.out.all():
            return None
        shape = (job.size, plan.signal_width(), sum(plan.sim.signal_sizes()))
        return cls(np.empty(shape), signal_rows(plan.sim.loop))


def _check_point(name: str, point: Any) -> Any:
    """``point`` if a TrimPoint, an (x, u) pair or a flight Condition, else a `ParameterTypeError` naming ``name``."""
    if isinstance(point, (TrimPoint, Condition)) or (isinstance(point, tuple) and len(point) == 2):
        return point
    raise ParameterTypeError(
        name, point, f"{name} = {point!r} must be a TrimPoint, an (x, u) pair or a flight Condition"
    )


def _dry_plan(job: _Job, options: RunOptions | None = None) -> Plan | None:
    """Check the simulation options in this process before sending the job out (no compiled code is built, unless
    ``options`` are given: those of the plan instead of the job's without compiled code): the plan of every input
    set at the first point that trims (None if none does)."""
    model = job.model(0)
    for pt in job.points:
        if isinstance(pt, Condition):
            try:
                pt = _trim_point(pt, model)
            except (TrimError, ValueError):
                continue
        return Plan.build(
            model,
            pt,
            job.t_final,
            list(job.inputs),
            [None] * len(job.inputs),
            dataclasses.replace(job.options, compiled=False) if options is None else options,
        )
    return None


def _kept_layout(loop: Any, signals: tuple[str, ...] | None) -> tuple[dict[str, str], dict[str, tuple[str, ...]]]:
    """Units and groups of the kept signals of runs of ``loop`` (every signal when ``signals`` is None)."""
    units, groups = loop_units(loop), loop_groups(loop)
    if signals is None:
        return units, groups
    unknown = [n for n in signals if n not in units]
    if unknown:
        raise ParameterError(
            "signals",
            list(signals),
            f"signals: {', '.join(map(repr, unknown))} {'is' if len(unknown) == 1 else 'are'} not a signal of "
            f"these runs; valid: {', '.join(units)}",
        )
    return {n: units[n] for n in signals}, groups


def _definition(**parts: Any) -> dict[str, str]:
    """A batch's definition for its store: a digest per part, and the code version (`code_version`)."""
    return {**{name: digest(value) for name, value in parts.items()}, "code": code_version()}


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """The versions of beaver_cas and CasADi and a digest of the package's Python sources (an edited install, even
    of the same version, makes other runs)."""
    from importlib.metadata import version

    h = hashlib.sha256()
    root = Path(__file__).resolve().parents[1]
    for file in sorted(root.rglob("*.py")):
        h.update(file.relative_to(root).as_posix().encode() + b"\0" + file.read_bytes())
    return f"beaver_cas {version('beaver_cas')} ({h.hexdigest()[:12]}) casadi {version('casadi')}"


def _simulation_store(job: _Job, store: Any, chunk: int, labels: list[dict[str, Any]]) -> tuple[StoreSpec, list[int]]:
    """The store of a simulation batch (made, or checked against the batch) and the chunks still to compute."""
    plan = _dry_plan(job)
    if plan is None:
        model = job.model(0)
        units = {n: model.signal(n).unit for n in (job.signals or model.state_names)}
        groups = {"x": tuple(model.state_names)}
        time = np.zeros(0)
    else:
        units, groups = _kept_layout(plan.sim.loop, job.signals)
        time = plan.T[plan.out]
    definition = _definition(
        point=[(pt.x, pt.u) if isinstance(pt, TrimPoint) else pt for pt in job.points],
        inputs=job.inputs,
        aircraft=[a.to_dict() for a in job.aircraft],
        seeds=job.seeds,
        options=(job.t_final, dataclasses.replace(job.options, compiled=None)),
        signals=job.signals,
        reduce=job.reduce,
    )
    spec, done = prepare(store, "simulate", definition, chunk, time, units, groups, labels)
    return spec, [k for k in range(len(spec.ranges())) if k not in done]


def _simulate_store_chunk(job: _Job, spec: StoreSpec, index: int) -> list[dict[str, Any]]:
    """Compute the runs of chunk ``index`` of the store (one configuration after the other), write them into the
    store and return their run-table rows (all the process that asked receives)."""
    records: list[_Record] = []
    names = spec.signals
    for runs in _chunks(spec.ranges()[index], spec.chunk, key=lambda k: job.run(k)[:3]):
        part = _simulate_chunk(dataclasses.replace(job, signals=names), runs, store=True)
        records += part.records
    return write_chunk(spec, index, records)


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
            condition = pt.condition if isinstance(pt, TrimPoint) else pt if isinstance(pt, Condition) else "(x, u)"
            row.update(point=p, condition=str(condition))
        if axes["inputs"]:
            row["inputs"] = i
        if axes["seed"]:
            row["seed"] = seed
        rows.append(row)
    return rows


# -- approach batches ------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class _ApproachJob:
    """The arguments of `beaver_cas.approach.ils_approach` but the seed, and the signals to keep (picklable)."""

    options: dict[str, Any]
    signals: tuple[str, ...] | None
    reduce: Reductions | None = None


def _approach_chunk(job: _ApproachJob, seeds: Sequence[int]) -> _Chunk:
    """``ils_approach(seed=seed, **job.options)`` for every seed, each up to the end of its approach."""
    records: list[_Record] = []
    units: dict[str, str] = {}
    groups: dict[str, tuple[str, ...]] = {}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SimulationStoppedWarning)  # a stopped run is a row with its reason
            approaches = ils_approaches(seeds=list(seeds), **job.options, own=False)  # copied out below
    except TrimError as exc:
        empty = {
            "completed": False,
            **{f"t_{flag}": math.nan for flag in _APPROACH_FLAGS},
            "t_60": math.nan,
            "yf_60": math.nan,
            "d_gs_60": math.nan,
            **dict.fromkeys(job.reduce or (), math.nan),
        }
        refused = _Record(np.zeros(0), {}, _REFUSED, one_line(exc), empty)
        return _Chunk([refused] * len(seeds), units, groups)
    for res in approaches:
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
            status = _STOPPED
            reason = (
                f"t_final = {res.t[-1]:.6g} s came before the end of the approach "
                f"({res.y['hf'][-1]:.1f} m above the threshold)"
            )
        if job.reduce is not None:
            reduced, failed = apply(job.reduce, res)
            metrics.update(reduced)
            status, reason = (_FAILED, failed) if failed is not None else (status, reason)
        end = float(res.t[-1]) if not units and res.t.size else None
        records.append(_Record(res.t if units else np.zeros(0), values, status, reason, metrics, end))
    return _Chunk(records, units, groups)


def _approach_store(job: _ApproachJob, store: Any, chunk: int, seeds: list[int]) -> tuple[StoreSpec, list[int]]:
    """The store of an approach batch (made, or checked against the batch) and the chunks still to compute."""
    plan, _ = approach_plan(seeds[:1], **job.options)
    loop = plan.sim.loop
    default = (*BeaverModel.state_names, *loop.nav_names, *_APPROACH_FLAGS)
    units, groups = _kept_layout(loop, job.signals if job.signals is not None else default)
    point = job.options["point"]
    options = {**job.options, "point": None if point is None else (point.x, point.u)}
    definition = _definition(options=options, seeds=seeds, signals=job.signals, reduce=job.reduce)
    labels = [{"seed": s} for s in seeds]
    spec, done = prepare(store, "approach", definition, chunk, plan.T[plan.out], units, groups, labels)
    return spec, [k for k in range(len(spec.ranges())) if k not in done]


def _approach_store_chunk(job: _ApproachJob, spec: StoreSpec, index: int, seeds: list[int]) -> list[dict[str, Any]]:
    """The approaches of chunk ``index`` of the store, written into it; their run-table rows."""
    part = _approach_chunk(dataclasses.replace(job, signals=spec.signals), seeds)
    return write_chunk(spec, index, part.records)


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
    store: str | os.PathLike[str] | None = None,
    reduce: Mapping[str, Any] | None = None,
) -> BatchResult:
    """A Monte Carlo of automatic ILS approaches: one `beaver_cas.approach.ils_approach` per seed.

    Run k is exactly ``ils_approach(intercept_heading_deg, turbulence, ils_noise, seeds[k], ils,
    point, t_final)`` up to the end of its approach (15 m above the threshold), bit for bit,
    whatever the chunking or the worker.

    Parameters
    ----------
    seeds : list of int >= 0
        One approach per seed (the seed of the turbulence and the ILS noise).
    intercept_heading_deg, turbulence, ils_noise, ils, point, t_final
        As for `beaver_cas.approach.ils_approach`, the same for every run.
    signals : list of str, optional
        The signals to keep (any signal of the approach's `SimResult`); by default the states,
        the ILS signals and the mode flags ``gs_coupled``, ``loc_coupled``. Memory: runs × about
        18 000 output times (0.01 s over about 180 s) × signals × 8 bytes, times `MEMORY_OVERHEAD`
        at the peak.
    client, chunk, progress, max_memory, worker_timeout, store, reduce
        As for `simulate_batch` (a reduction is given the `beaver_cas.approach.ApproachResult`).

    Returns
    -------
    BatchResult
        One row per seed. The run table holds, besides ``seed``, ``status`` (``'stopped'`` also for
        an approach that did not come down to the threshold), ``reason`` and ``t_end``, the
        columns of `beaver_cas.approach.ApproachResult.metrics`: ``completed``, ``t_gs_coupled``,
        ``t_loc_coupled`` [s] and the deviations at `beaver_cas.approach.GATE_HEIGHT` ``t_60`` [s],
        ``yf_60``, ``d_gs_60`` [m].
    """
    client = _check_client(client)
    chunk = require_int("chunk", chunk, 1)
    progress = _check_progress(progress)
    worker_timeout = _check_worker_timeout(worker_timeout)
    seed_list = _seed_list(seeds, "seeds")
    require_finite("intercept_heading_deg", intercept_heading_deg)
    if t_final is not None:
        t_final = require_finite("t_final", t_final, positive=True)
    for name, value, kind, what in (
        ("turbulence", turbulence, Dryden, "a Dryden"),
        ("ils", ils, ILS, "an ILS"),
        ("point", point, TrimPoint, "a TrimPoint"),
    ):
        if value is not None and not isinstance(value, kind):
            raise ParameterTypeError(name, value, f"{name} = {value!r} must be {what} or None")
    ils_noise_model(ils_noise)
    names = _signal_names(signals)
    reductions = check_reductions(reduce)
    if reductions is not None and names is None:
        names = ()  # a table, not trajectories
    job = _ApproachJob(
        {
            "intercept_heading_deg": intercept_heading_deg,
            "turbulence": turbulence,
            "ils_noise": ils_noise,
            "ils": ils,
            "point": point,
            "t_final": t_final,
        },
        names,
        reductions,
    )
    if store is not None:
        spec, todo = _approach_store(job, store, chunk, seed_list)
        _execute(
            _approach_store_chunk,
            [(job, spec, k, [seed_list[r] for r in spec.ranges()[k]]) for k in todo],
            [len(spec.ranges()[k]) for k in todo],
            client,
            progress,
            "approaches",
            _unchecked,
            worker_timeout,
        )
        return BatchResult.open(spec.path, client)
    guard = _MemoryGuard(
        len(seed_list),
        max_memory,
        seeds,
        "write the runs to a store (store='runs.zarr'), keep fewer signals (signals=[...])",
    )
    times = _APPROACH_TIMES if t_final is None else min(_APPROACH_TIMES, math.floor(t_final / _APPROACH_DT) + 1)
    guard.expect(
        times if names != () else 0,
        len(names) if names is not None else len(BeaverModel.state_names) + len(_APPROACH_FLAGS),
    )
    parts = _chunks(seed_list, chunk)
    results = _execute(
        _approach_chunk,
        [(job, part) for part in parts],
        [len(p) for p in parts],
        client,
        progress,
        "approaches",
        guard,
        worker_timeout,
    )
    return _assemble([r for c in results for r in c.records], results, [{"seed": s} for s in seed_list])


# -- trim sweeps -----------------------------------------------------------------------------------
def _trim_chunk(model: BeaverModel | Aircraft, conditions: list[Any]) -> pd.DataFrame:
    """`beaver_cas.trim.trim_many` of ``conditions`` with ``model``, or on a worker with the model of that
    aircraft (`_model_of`)."""
    return trim_many(conditions, model if isinstance(model, BeaverModel) else _model_of(model), progress=False)


def _trim_store_chunk(model: BeaverModel | Aircraft, conditions: list[Any], spec: StoreSpec, index: int) -> None:
    """`_trim_chunk` of chunk ``index`` of a sweep, its rows written into the store (the condition by its repr)."""
    frame = _trim_chunk(model, conditions)
    write_rows(spec, index, frame.drop(columns=["condition"]).to_dict("records"))


def trim_sweep(
    conditions: Iterable[Any],
    model: BeaverModel | None = None,
    progress: Progress_ = None,
    *,
    client: Client | None = None,
    chunk: int = CONDITIONS_PER_TASK,
    worker_timeout: float | None = WORKER_TIMEOUT,
    store: str | os.PathLike[str] | None = None,
) -> pd.DataFrame:
    """Trim many flight conditions, in this process or on a Dask cluster; failures are rows, not exceptions.

    The conditions are solved in chunks of ``chunk`` (`beaver_cas.trim.trim_many` each: the conditions
    of each kind by Newton's method in one mapped call, each that Newton does not settle as by
    `beaver_cas.trim.trim`, warm-started from the nearest preceding condition of its kind, then once
    more from the default guess); the chunks run here (``client=None``) or on the workers of
    ``client``, and the frames are concatenated in the order of ``conditions`` (index 0 .. n-1). An
    element that is not a flight condition, or whose settings are outside the aircraft's limits, is
    a failed row too. ``progress`` and ``worker_timeout`` as for `simulate_batch`; ``model`` (the bundled
    Beaver by default) is the model trimmed, sent to the workers as its aircraft data. With ``store`` (a
    folder, `beaver_cas.batch.store`) every chunk writes its rows there where it is solved (the condition
    by its repr), this process receives them, and the same sweep again with that store solves only the
    chunks it lacks (a store of another sweep is refused naming what differs).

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
    chunk = require_int("chunk", chunk, 1)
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
    parts = _chunks(items, chunk)
    sent = model if client is None else model.aircraft
    if store is not None:
        definition = _definition(conditions=[repr(c) for c in items], aircraft=model.aircraft.to_dict())
        spec, done = prepare(store, "trim", definition, chunk, np.zeros(0), {}, {}, [{}] * len(items))
        todo = [k for k in range(len(parts)) if k not in done]
        _execute(
            _trim_store_chunk,
            [(sent, parts[k], spec, k) for k in todo],
            [len(parts[k]) for k in todo],
            client,
            progress,
            "trimming",
            _unchecked,
            worker_timeout,
        )
        table = read_store(spec.path).runs.reset_index(drop=True)
        table.insert(0, "condition", items)
        return table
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
