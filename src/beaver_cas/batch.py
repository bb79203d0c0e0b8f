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
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import re
import threading
import uuid
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd
from rich.progress import Progress

from ._checks import require_finite, require_seed
from .aircraft import Aircraft
from .autopilot import ApproachResult, ils_approach
from .conditions import Condition
from .errors import TrimError
from .model import BeaverModel, default_model
from .nav import ILS, ils_noise_model
from .simulate import SimResult, _plan, _run
from .trim import TrimPoint
from .trim import trim as _trim_point
from .trim import trim_sweep as _trim_sweep
from .trimpoint import resolve_model
from .variables import U, X
from .wind import Dryden

if TYPE_CHECKING:
    import matplotlib.figure
    import xarray as xr
    from distributed import Client

CHUNK = 16
"""Runs per chunk by default (one task on a cluster; side by side through CasADi's threaded map)."""
TRIM_CHUNK = 500
"""Conditions per chunk of `trim_sweep` by default."""
STATUSES = ("ok", "stopped", "trim refused")
"""Status of a run: complete, stopped early (left the model's domain or the integrator failed; an
approach also when it ended before coming down to the threshold), or its operating point could not
be trimmed (no data)."""
_OK, _STOPPED, _REFUSED = STATUSES
GATE_HEIGHT = 60.0
"""Height above the runway threshold [m] at which an approach's deviations are taken."""
_COORDINATES = ("aircraft", "aircraft_name", "point", "condition", "inputs", "seed")
"""Columns of a run table that label a run (the others are its outcome)."""
_APPROACH_FLAGS = ("gs_coupled", "loc_coupled")
"""Labels of the approach autopilot's latched mode flags (0 armed, 1 coupled)."""
_PARQUET_KEY = b"beaver_cas.batch"
"""Key of the batch's metadata (runs, units, groups) in a Parquet file's schema metadata."""
_PARQUET_VERSION = 1
"""Layout version of `BatchResult.to_parquet`."""
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
"""A number inside a reason (replaced by '#' to count runs that failed the same way together)."""


# -- the job sent to every process -----------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class _Job:
    """Everything a process needs to compute any run of a batch (picklable)."""

    t_final: float
    options: dict[str, Any]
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
    plan = _plan(model, point, job.t_final, [job.inputs[i]] * len(runs), seeds, **job.options)
    results = _run(plan, list(range(len(runs))), model)
    units, groups = _names(results[0], job.signals)
    names = job.signals if job.signals is not None else tuple(units)
    records = []
    for res in results:
        values = {name: np.asarray(res[name], dtype=float) for name in names}
        records.append(_Record(res.t, values, _STOPPED if res.stopped else _OK, res.stopped or ""))
    return _Chunk(records, units, groups)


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
        raise ValueError(f"signals: {', '.join(map(repr, unknown))} {'is' if len(unknown) == 1 else 'are'} not a "
                         f"signal of these runs; valid: {', '.join(units)}")  # fmt: skip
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
             progress: Progress_, what: str) -> list[Any]:  # fmt: skip
    """``task(*a)`` for every ``a`` of ``args``, in order: here, or as tasks of ``client``'s cluster.

    ``progress``: a bar (True; None: when there is more than one task), nothing (False), or a
    callable given (runs done, runs in all) after each task.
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
                advance(n)
            return results
        from distributed import as_completed

        token = uuid.uuid4().hex[:12]
        futures = [client.submit(task, *a, key=f"beaver-{what}-{token}-{k}", pure=False) for k, a in enumerate(args)]
        size_of = {f.key: n for f, n in zip(futures, sizes)}
        try:
            for future in as_completed(futures):
                advance(size_of[future.key])
            return client.gather(futures)
        finally:
            client.cancel(futures)


def _check_client(client: Any) -> Client | None:
    if client is None:
        return None
    from distributed import Client

    if not isinstance(client, Client):
        raise TypeError(f"client = {client!r} must be a dask.distributed.Client or None (run in this process)")
    return client


def _check_chunk(chunk: Any) -> int:
    if isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise ValueError(f"chunk = {chunk!r} must be an int >= 1")
    return int(chunk)


def _sequence(name: str, value: Any) -> list[Any]:
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Sequence) or len(value) == 0:
        raise TypeError(f"{name} = {value!r} must be a non-empty list (one run per element)")
    return list(value)


def _signal_names(signals: Sequence[str] | None) -> tuple[str, ...] | None:
    """The ``signals`` argument as a tuple of names (None: keep every signal); a TypeError for a non-name."""
    if signals is None:
        return None
    names = tuple(_sequence("signals", signals))
    bad = [s for s in names if not isinstance(s, str)]
    if bad:
        raise TypeError(f"signals = {list(names)!r}: {bad[0]!r} is not a signal name")
    return names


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
    chunk: int = CHUNK,
    progress: Progress_ = None,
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
    seeds : list of int >= 0, optional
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
        the integration). Memory: runs × output times × signals × 8 bytes.
    client : dask.distributed.Client, optional
        Run the chunks as tasks on this cluster; in this process when None.
    chunk : int
        Runs per chunk (one task); runs of one configuration only.
    progress : bool or callable, optional
        A progress bar (default: when there is more than one chunk), or a callable given
        (runs done, runs in all) after each chunk.
    controllers, dt, wind, turbulence, xfix, rtol, atol, model, nav, compiled, limits, method, max_step, ils_noise
        As for `simulate`, the same for every run.

    Returns
    -------
    BatchResult
        One row per run, failed runs included, labelled by their seed, input set, point and aircraft.
    """
    client = _check_client(client)
    chunk = _check_chunk(chunk)
    signals = _signal_names(signals)
    if points is not None and point is not None:
        raise ValueError("point and points are both given: give point for one operating point or points for several")
    point_list = _sequence("points", points) if points is not None else [point]
    for k, pt in enumerate(point_list):
        if not isinstance(pt, (TrimPoint, Condition, tuple)):
            raise TypeError(f"points[{k}] = {pt!r} must be a TrimPoint, an (x, u) pair or a flight Condition")
    if aircraft is not None:
        if model is not None:
            raise ValueError("model and aircraft are both given: give model for one aircraft or aircraft for variants")
        variants = _sequence("aircraft", aircraft)
        for k, ac in enumerate(variants):
            if not isinstance(ac, Aircraft):
                raise TypeError(f"aircraft[{k}] = {ac!r} must be an Aircraft")
        local = tuple(_model_of(ac) for ac in variants)
    else:
        local = (resolve_model(model),)
        variants = [local[0].aircraft]
    seed_list = [None] if seeds is None else [require_seed(s) for s in _sequence("seeds", seeds)]
    if seeds is not None and None in seed_list:
        raise ValueError(f"seeds = {list(seeds or [])!r}: every seed must be an int >= 0 (a run without a seed "
                         "is not reproducible)")  # fmt: skip
    input_list = [None] if inputs is None else _sequence("inputs", inputs)
    for k, item in enumerate(input_list):
        if item is not None and not isinstance(item, Mapping):
            raise TypeError(f"inputs[{k}] = {item!r} must be a mapping of signal name -> Signal or number, or None")
    options = {"dt": dt, "max_step": max_step, "wind": wind, "turbulence": turbulence, "xfix": xfix,
               "controllers": controllers, "nav": nav, "ils_noise": ils_noise, "limits": limits, "method": method,
               "rtol": rtol, "atol": atol, "compiled": compiled}  # fmt: skip
    job = _Job(float(t_final), options, tuple(variants), tuple(point_list), tuple(input_list), tuple(seed_list),
               signals, local)  # fmt: skip
    if client is not None:
        _dry_plan(job)
    groups = _chunks(job, chunk)
    remote = job if client is None else job.remote()
    results = _execute(_simulate_chunk, [(remote, runs) for runs in groups], [len(r) for r in groups], client,
                       progress, "simulating")  # fmt: skip
    return _assemble([r for c in results for r in c.records], results, _labels(job, {
        "seed": seeds is not None, "inputs": inputs is not None, "point": points is not None,
        "aircraft": aircraft is not None}))  # fmt: skip


def _dry_plan(job: _Job) -> None:
    """Check the simulation options in this process before sending the job out (no compiled code is built)."""
    model = job.model(0)
    for pt in job.points:
        if isinstance(pt, Condition):
            try:
                pt = _trim_point(pt, model)
            except (TrimError, ValueError):
                continue
        _plan(model, pt, job.t_final, list(job.inputs), [None] * len(job.inputs), **{**job.options, "compiled": False})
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
    """The records on one time axis (the union of the runs' output times), with their labels and outcomes."""
    units: dict[str, str] = {}
    groups: dict[str, tuple[str, ...]] = {}
    for c in chunks:
        units.update(c.units)
        groups.update(c.groups)
    tol = 1e-9 * max([1.0, *(float(r.t[-1]) for r in records if r.t.size)])
    t = _union([r.t for r in records], tol)
    present = np.zeros((len(records), t.size), bool)
    data = {name: np.full((len(records), t.size), np.nan) for name in units}
    for k, rec in enumerate(records):
        index = np.searchsorted(t, rec.t - tol)
        present[k, index] = True
        for name, values in rec.values.items():
            data[name][k, index] = values
    rows = [{**label, "status": rec.status, "reason": rec.reason, "t_end": float(rec.t[-1]) if rec.t.size else math.nan,
             **rec.metrics} for label, rec in zip(labels, records)]  # fmt: skip
    runs = pd.DataFrame(rows, index=pd.RangeIndex(len(records), name="run"))
    return BatchResult(t, data, present, units, groups, runs)


def _union(times: list[np.ndarray], tol: float) -> np.ndarray:
    """Sorted union of ``times``, values closer than ``tol`` merged into the first."""
    every = np.unique(np.concatenate(times)) if times else np.zeros(0)
    return every[np.r_[True, np.diff(every) > tol]] if every.size else every


# -- approach batches ------------------------------------------------------------------------------
def approach_metrics(result: ApproachResult) -> dict[str, Any]:
    """The outcome of an ILS approach, as the columns it adds to a run table.

    ``completed``: the run came down to the end of the approach (15 m above the threshold);
    ``t_gs_coupled``, ``t_loc_coupled``: when each mode coupled [s] (NaN if it never did); ``t_60``,
    ``yf_60``, ``d_gs_60``: where the height above the threshold first comes down to `GATE_HEIGHT`,
    the time [s], the distance right of the centreline [m] and the distance above the glide path
    [m] (NaN if the run never came down to it).
    """
    events = {name.lower().replace(" ", "_"): t for t, name in result.events}
    row: dict[str, Any] = {"completed": result.completed}
    row.update({f"t_{flag}": events.get(flag, math.nan) for flag in _APPROACH_FLAGS})
    try:
        gate = result.at(GATE_HEIGHT)
    except ValueError:  # never came down to the gate
        gate = {}
    row.update(t_60=gate.get("t", math.nan), yf_60=gate.get("yf", math.nan), d_gs_60=gate.get("d_gs", math.nan))
    return row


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
        values = {name: np.asarray(res.run[name][:n], dtype=float) for name in units}
        metrics = approach_metrics(res)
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
    chunk: int = CHUNK,
    progress: Progress_ = None,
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
        18 000 output times (0.01 s over about 180 s) × signals × 8 bytes.
    client, chunk, progress
        As for `simulate_batch`.

    Returns
    -------
    BatchResult
        One row per seed. The run table holds, besides ``seed``, ``status`` (``'stopped'`` also for
        an approach that did not come down to the threshold), ``reason`` and ``t_end``, the
        columns of `approach_metrics`: ``completed``, ``t_gs_coupled``, ``t_loc_coupled`` [s] and
        the deviations at `GATE_HEIGHT` ``t_60`` [s], ``yf_60``, ``d_gs_60`` [m].
    """
    client = _check_client(client)
    chunk = _check_chunk(chunk)
    seed_list = [require_seed(s, "seeds") for s in _sequence("seeds", seeds)]
    if None in seed_list:
        raise ValueError(f"seeds = {list(seeds)!r}: every seed must be an int >= 0 (a run without a seed is not "
                         "reproducible)")  # fmt: skip
    require_finite("intercept_heading_deg", intercept_heading_deg)
    if t_final is not None:
        require_finite("t_final", t_final, positive=True)
    for name, value, kind, what in (("turbulence", turbulence, Dryden, "a Dryden"), ("ils", ils, ILS, "an ILS"),
                                    ("point", point, TrimPoint, "a TrimPoint")):  # fmt: skip
        if value is not None and not isinstance(value, kind):
            raise TypeError(f"{name} = {value!r} must be {what} or None")
    ils_noise_model(ils_noise)
    job = _ApproachJob({"intercept_heading_deg": intercept_heading_deg, "turbulence": turbulence,
                        "ils_noise": ils_noise, "ils": ils, "point": point, "t_final": t_final},
                       _signal_names(signals))  # fmt: skip
    parts = [seed_list[s : s + chunk] for s in range(0, len(seed_list), chunk)]
    results = _execute(_approach_chunk, [(job, part) for part in parts], [len(p) for p in parts], client, progress,
                       "approaches")  # fmt: skip
    return _assemble([r for c in results for r in c.records], results, [{"seed": s} for s in seed_list])


# -- results ----------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True, eq=False)
class BatchRun:
    """One run of a batch: its times, kept signals, status and labels.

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

    def __getitem__(self, name: str) -> np.ndarray:
        """A kept signal by name, (N,)."""
        if name not in self._values:
            raise KeyError(f"{name!r} is not a kept signal of this batch; kept: {', '.join(self._values)}")
        return self._values[name]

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

    def to_frame(self, units: bool = True) -> pd.DataFrame:
        """The kept signals as a DataFrame indexed by time; columns ``'V [m/s]'`` (or ``'V'``)."""
        data = {(f"{n} [{self._units[n]}]" if units and self._units.get(n) else n): v for n, v in self._values.items()}
        return pd.DataFrame(data, index=pd.Index(self.t, name="t [s]" if units else "t"))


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
        an approach batch, the columns of `approach_metrics`.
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
            raise ValueError(f"signal = {signal!r} is not a kept signal of this batch; kept: {', '.join(self._data)}")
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
        signal) with the run table, units and groups in the file's metadata; `BatchResult.load` reads it."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        run, index = np.nonzero(self._present)
        columns = {"run": run.astype(np.int64), "t": self.t[index]}
        columns.update({n: v[run, index] for n, v in self._data.items()})
        runs = self.runs.reset_index()
        rows = [list(row) for row in zip(*(runs[c].tolist() for c in runs.columns))]  # Python floats: exact in JSON
        meta = {"version": _PARQUET_VERSION, "runs": {"columns": list(runs.columns), "data": rows},
                "dtypes": {c: str(d) for c, d in self.runs.dtypes.items()}, "units": self.units,
                "groups": self._groups}  # fmt: skip
        table = pa.table(columns).replace_schema_metadata({_PARQUET_KEY: json.dumps(meta).encode()})
        pq.write_table(table, str(path))

    @classmethod
    def load(cls, path: str | Path) -> BatchResult:
        """Read a file written by `to_parquet`; a ValueError for a Parquet file that is not a batch."""
        import pyarrow.parquet as pq

        table = pq.read_table(str(path))
        raw = (table.schema.metadata or {}).get(_PARQUET_KEY)
        if raw is None:
            raise ValueError(f"path = {str(path)!r} is not a beaver_cas batch (no {_PARQUET_KEY.decode()} metadata)")
        meta = json.loads(raw)
        if meta.get("version") != _PARQUET_VERSION:
            raise ValueError(f"path = {str(path)!r}: batch layout version {meta.get('version')!r}; this beaver_cas "
                             f"reads version {_PARQUET_VERSION}")  # fmt: skip
        spec = meta["runs"]
        runs = pd.DataFrame(spec["data"], columns=spec["columns"]).set_index("run")
        runs["reason"] = runs["reason"].fillna("")
        runs = runs.astype({c: d for c, d in meta.get("dtypes", {}).items() if c in runs.columns})
        frame = {name: table.column(name).to_numpy() for name in table.column_names}
        t = np.unique(frame["t"])
        index = np.searchsorted(t, frame["t"])
        present = np.zeros((len(runs), t.size), bool)
        present[frame["run"], index] = True
        data = {}
        for name in meta["units"]:
            data[name] = np.full((len(runs), t.size), np.nan)
            data[name][frame["run"], index] = frame[name]
        groups = {k: tuple(v) for k, v in meta["groups"].items()}
        return cls(t, data, present, meta["units"], groups, runs)

    # -- statistics ---------------------------------------------------------------------------------
    def quantiles(self, q: float | Sequence[float], signals: str | Sequence[str] | None = None) -> xr.Dataset:
        """Quantiles over the runs at every time: dims (quantile, time), one variable per signal,
        and ``count``, the runs with a sample at each time (all kept signals by default)."""
        import xarray as xr

        qs = np.atleast_1d(np.asarray(q, dtype=float))
        if qs.ndim != 1 or not np.all((qs >= 0.0) & (qs <= 1.0)):
            raise ValueError(f"q = {q!r} must be numbers in [0, 1]")
        names = list(self._data) if signals is None else [signals] if isinstance(signals, str) else list(signals)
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
            raise ValueError(f"band = {band!r} must be (lo, hi) with 0 <= lo < 0.5 < hi <= 1")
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
            raise TypeError(f"at() takes one signal=level, got {len(level)}: {level!r}")
        ((name, value),) = level.items()
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
            raise TypeError(f"at({name}={value!r}): the level must be a number")
        if not math.isfinite(value):
            raise ValueError(f"at({name}={value!r}): the level must be finite")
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

        fig, ax = (plt.subplots(figsize=(7, 3.5)) if ax is None else (ax.figure, ax))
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


# -- trim sweeps -----------------------------------------------------------------------------------
def _trim_chunk(model: BeaverModel | Aircraft, conditions: list[Any]) -> pd.DataFrame:
    """`trim_sweep` of ``conditions`` with ``model``, or on a worker with the model of that aircraft (`_model_of`)."""
    return _trim_sweep(conditions, model if isinstance(model, BeaverModel) else _model_of(model), progress=False)


def trim_sweep(conditions: Sequence[Any], model: BeaverModel | None = None, client: Client | None = None,
               chunk: int = TRIM_CHUNK, progress: Progress_ = None) -> pd.DataFrame:  # fmt: skip
    """`beaver_cas.trim.trim_sweep` over chunks of ``conditions``, here or on a Dask cluster.

    Each chunk is a sweep of its own (warm starts within a chunk); the frames are concatenated in
    the order of ``conditions`` (index 0 .. n-1). ``progress`` as for `simulate_batch`.
    """
    client = _check_client(client)
    chunk = _check_chunk(chunk)
    items = list(conditions)
    if not items:
        raise ValueError("conditions is empty: give at least one flight condition")
    model = resolve_model(model)
    parts = [items[s : s + chunk] for s in range(0, len(items), chunk)]
    sent = model if client is None else model.aircraft
    frames = _execute(_trim_chunk, [(sent, p) for p in parts], [len(p) for p in parts], client, progress, "trimming")
    return pd.concat(frames, ignore_index=True)

