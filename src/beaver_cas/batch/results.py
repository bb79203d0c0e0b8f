"""The results of a batch: its runs on one time axis (`BatchResult`), one run (`BatchRun`), envelopes.

Stopped runs hold NaN after their last output time and ``'trim refused'`` runs hold NaN
throughout: every run is a row of the run table, failures included. Statistics (quantiles,
envelopes, level crossings) at a time are over the runs that have a sample there.
"""

from __future__ import annotations

import dataclasses
import math
import re
import warnings
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
import pandas as pd

from ..errors import BatchFileError, ParameterError, ParameterTypeError, one_line
from ..timeresponse import TimeResponse
from ..variables import U, X
from . import files, store
from .records import _Chunk, _Record

if TYPE_CHECKING:
    import matplotlib.figure
    import xarray as xr
    from distributed import Client

_COORDINATES = ("aircraft", "aircraft_name", "point", "condition", "inputs", "seed")
"""Columns of a run table that label a run (the others are its outcome)."""
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
"""A number inside a reason (replaced by '#' to count runs that failed the same way together)."""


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

    _what: ClassVar[str] = "a kept signal of this batch"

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

    Parameters
    ----------
    t, runs, units : as the attributes.
    data : dict[str, numpy.ndarray]
        Every kept signal, (runs, T), NaN where a run has no sample.
    present : numpy.ndarray
        Whether run k has a sample at time j, bool (runs, T).
    groups : dict[str, tuple[str, ...]]
        The names of the signals by group (``'x'``, ``'u'``, ``'y'``, ``'nav'``, ``'signals'``,
        ``'states'``), for a `BatchRun`'s ``y``, ``nav``, ``signals`` and ``states``.
    """

    def __init__(
        self,
        t: np.ndarray,
        data: dict[str, np.ndarray],
        present: np.ndarray,
        units: dict[str, str],
        groups: dict[str, tuple[str, ...]],
        runs: pd.DataFrame,
    ) -> None:
        self.t, self.runs, self.units = t, runs, units
        self._data, self._present, self._groups = data, present, groups
        self._stored: store.Stored | None = None
        self._client: Client | None = None

    @classmethod
    def open(cls, path: str | Path, client: Client | None = None) -> BatchResult:
        """The batch in the store ``path`` (written with ``store=`` by a batch function), opened lazily.

        Its signals are dask arrays read chunk by chunk from the store (`values` returns them, `to_dataset`
        the dask-backed `xarray.Dataset`); `quantiles`, `envelope` and `at` are computed chunk by chunk,
        on ``client``'s cluster when one is given, without loading every run; ``batch[k]`` reads one run.

        Raises
        ------
        BatchFileError
            The store is missing, not a batch store, of another layout version, or some runs were never
            written (the batch did not finish: run it again with the same store).
        """
        import dask.array as da

        st = store.read(path)
        ds = st.dataset
        data = {name: ds[name].data for name in st.units}
        samples = ds["samples"].data
        present = da.arange(ds.sizes["time"], chunks=_time_chunk(ds))[None, :] < samples[:, None]
        out = cls(ds["time"].to_numpy(), data, present, st.units, st.groups, st.runs)
        out._stored, out._client = st, client
        return out

    @property
    def store(self) -> str | None:
        """The store this batch was opened from (`open`), None for a batch held in memory."""
        return None if self._stored is None else self._stored.path

    def _compute(self, *arrays: Any) -> tuple[Any, ...]:
        """``arrays`` as numpy arrays: computed chunk by chunk (on the cluster of ``client`` when given) for a
        batch opened from a store; a chunk that cannot be read is a `BatchFileError` naming the store."""
        if self._stored is None:
            return arrays
        import dask

        try:
            return tuple(dask.compute(*arrays, scheduler=self._client if self._client is not None else "threads"))
        except Exception as exc:  # zarr and its codecs raise many kinds for a damaged chunk
            raise BatchFileError(f"batch store {self._stored.path}: a chunk cannot be read: {one_line(exc)}") from exc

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
        mask, *values = self._compute(self._present[k], *(v[k] for v in self._data.values()))
        labels = {c: row[c] for c in self.coords}
        return BatchRun(
            self.t[mask],
            row["reason"] or None,
            row["status"],
            labels,
            {n: v[mask] for n, v in zip(self._data, values)},
            self._groups,
            self.units,
        )

    def values(self, signal: str) -> np.ndarray:
        """The kept signal ``signal`` of every run, (runs, T), NaN where a run has no sample (a dask array, read
        chunk by chunk, for a batch opened from a store)."""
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

        if self._stored is not None:
            ds = self._stored.dataset.drop_vars("samples")
            return ds.assign_coords({col: ("run", self.runs[col].to_numpy()) for col in self.runs.columns})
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
        if self._stored is None:
            files.write(path, (self.t, self._data, self._present, self.units, self._groups, self.runs))
            return
        block = _Block(self, self._stored)
        data = {n: _Rows(block, i) for i, n in enumerate(self._data)}
        files.write(path, (self.t, data, _Rows(block, None), self.units, self._groups, self.runs))  # type: ignore[arg-type]

    @classmethod
    def load(cls, path: str | Path) -> BatchResult:
        """Read the batch file ``path``, written by `to_parquet`.

        Raises
        ------
        BatchFileError
            Naming the file and what is wrong: it is missing or not a regular file, not Parquet,
            not a beaver_cas batch or of another layout version, or its metadata disagree with its
            data (a run table with fewer or more runs than the data hold, units naming a column it
            lacks, a run marked ok or stopped without samples, an end time other than its last sample).
        """
        return cls(*files.read(path))

    # -- statistics ---------------------------------------------------------------------------------
    def quantiles(self, q: float | Sequence[float], signals: str | Sequence[str] | None = None) -> xr.Dataset:
        """Quantiles ``q`` (each in [0, 1]) over the runs at every time: dims (quantile, time), one variable
        per signal of ``signals`` (a name or names; all kept signals by default), and ``count``, the runs
        with a sample at each time."""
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
        variables: dict[str, tuple[tuple[str, ...], Any, dict[str, str]]] = {}
        parts: list[Any] = [self.values(name) for name in names]
        if self._stored is not None:  # per chunk of times, every run of it at once
            parts = [
                v.rechunk({0: -1}).map_blocks(_nanquantile, qs, chunks=((qs.size,), v.chunks[1]), dtype=float)
                for v in parts
            ]
        else:
            parts = [_nanquantile(v, qs) for v in parts]
        *values, count = self._compute(*parts, self._present.sum(axis=0))
        for name, value in zip(names, values):
            variables[name] = (("quantile", "time"), value, {"units": self.units.get(name, "")})
        variables["count"] = (("time",), count, {})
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
        """Every run where a signal first reaches a level, e.g. ``batch.at(H=60.0)``: ``**level`` is one
        keyword, the signal's name, with the level in the signal's unit (another number of keywords is
        a `ParameterTypeError`).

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
        self.values(name)
        if self._stored is None:
            rows = _crossings(self.t, self._data, self._present, name, value)
        else:  # chunk by chunk of runs, each where its chunk is
            import dask

            step = self._stored.chunk
            blocks = [
                dask.delayed(_crossings)(
                    self.t,
                    {n: v[a : a + step] for n, v in self._data.items()},
                    self._present[a : a + step],
                    name,
                    value,
                )
                for a in range(0, len(self), step)
            ]
            rows = [row for block in self._compute(*blocks) for row in block]
        return pd.concat([self.runs, pd.DataFrame(rows, index=self.runs.index)], axis=1)


def _nanquantile(values: np.ndarray, qs: np.ndarray) -> np.ndarray:
    """Quantiles ``qs`` of ``values`` (runs, T) over the runs, NaN (no sample) ignored: (quantiles, T)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns: no run has a sample there
        return np.nanquantile(values, qs, axis=0).reshape(qs.size, values.shape[1])


def _crossings(
    t: np.ndarray, data: Mapping[str, np.ndarray], present: np.ndarray, name: str, value: float
) -> list[dict[str, Any]]:
    """Per run of ``data`` (signal -> (runs, T)), where ``name`` first reaches ``value`` (`BatchResult.at`)."""
    data = {n: np.asarray(v) for n, v in data.items()}
    present = np.asarray(present)
    rows = []
    for k in range(present.shape[0]):
        mask = present[k]
        s, tk = data[name][k, mask] - value, t[mask]
        row: dict[str, Any] = dict.fromkeys(["t", *data], math.nan)
        hit = np.flatnonzero((s[:-1] == 0.0) | (s[:-1] * s[1:] < 0.0) | ((s[1:] == 0.0) & (s[:-1] != 0.0)))
        if hit.size:
            j = int(hit[0])
            f = 0.0 if s[j] == 0.0 else s[j] / (s[j] - s[j + 1])
            row["t"] = tk[j] + f * (tk[j + 1] - tk[j])
            for n, v in data.items():
                row[n] = v[k, mask][j] + f * (v[k, mask][j + 1] - v[k, mask][j])
        elif s.size == 1 and s[0] == 0.0:
            row.update(t=tk[0], **{n: v[k, mask][0] for n, v in data.items()})
        rows.append({"crossed": bool(np.isfinite(row["t"])), **row})
    return rows


class _Rows:
    """One signal (or the presence) of a stored batch, giving numpy rows when sliced (for the batch file's
    writer); the rows of every signal are read together, once per slice (`_Block`)."""

    def __init__(self, block: _Block, index: int | None) -> None:
        self.block, self.index = block, index

    def __getitem__(self, rows: slice) -> np.ndarray:
        values, present = self.block.read(rows)
        return present if self.index is None else values[:, self.index, :]


class _Block:
    """The last slice of runs read from a store's ``values`` and ``samples`` (every signal at once)."""

    def __init__(self, batch: BatchResult, stored: store.Stored) -> None:
        self.batch, self.stored = batch, stored
        self._rows: tuple[int, int] | None = None
        self._read: tuple[np.ndarray, np.ndarray] = (np.zeros((0, 0, 0)), np.zeros((0, 0), bool))

    def read(self, rows: slice) -> tuple[np.ndarray, np.ndarray]:
        key = (rows.start or 0, rows.stop)
        if key != self._rows:
            values, samples = store.read_runs(self.stored.path, rows)
            present = np.arange(self.batch.t.size)[None, :] < samples[:, None]
            self._rows, self._read = key, (values, present)
        return self._read


def _time_chunk(ds: xr.Dataset) -> int:
    """The chunk length along time of a stored batch's signals (`beaver_cas.batch.store.TIME_CHUNK` or less)."""
    return int(min(store.TIME_CHUNK, max(ds.sizes["time"], 1)))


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


def _assemble(
    records: list[_Record],
    chunks: list[_Chunk],
    labels: list[dict[str, Any]],
    place: tuple[np.ndarray, dict[str, int]] | None = None,
) -> BatchResult:
    """The records on one time axis (the union of the runs' output times), with their labels and outcomes.

    The signal arrays are taken out of the records (their ``values`` are left empty) run by run
    as they are copied, a chunk's block of memory freed with its last run (`memory._kept`), so the peak
    holds the kept arrays about once. ``place``: the block (runs, columns, rows) into which the integration
    wrote every run's signals at the output times, and the row of each name there (`runs._InPlace`): those
    signals are views of it (NaN after a run's last sample), not copies.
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
    rows = {} if place is None else {name: row for name, row in place[1].items() if name in units}
    if place is not None:
        for k, index in enumerate(where):
            if index.size and index[-1] != index.size - 1:
                raise RuntimeError(f"run {k}'s output times are not the first of the batch's: it cannot be in place")
            place[0][k, index.size :] = np.nan
    copied = [name for name in units if name not in rows]
    # one block (numpy asks the kernel for huge pages for it, so its first writes do not fault page by page)
    block = np.empty((len(copied), len(records), t.size))
    data = {name: block[i] for i, name in enumerate(copied)}
    for k, rec in enumerate(records):
        index = where[k]
        prefix = index.size == 0 or (index[0] == 0 and index[-1] == index.size - 1)  # the first times: a slice
        for name, column in data.items():
            values = rec.values.pop(name, None)
            if values is None:
                column[k] = np.nan
            elif prefix:
                column[k, : index.size] = values
                column[k, index.size :] = np.nan
            else:
                column[k] = np.nan
                column[k, index] = values
        rec.values.clear()
    if place is not None:
        data.update({name: place[0][:, : t.size, row] for name, row in rows.items()})
        data = {name: data[name] for name in units}
    table = [
        {
            **label,
            "status": rec.status,
            "reason": rec.reason,
            "t_end": rec.end if rec.end is not None else float(rec.t[-1]) if rec.t.size else math.nan,
            **rec.metrics,
        }
        for label, rec in zip(labels, records)
    ]
    runs = pd.DataFrame(table, index=pd.RangeIndex(len(records), name="run"))
    return BatchResult(t, data, present, units, groups, runs)


def _union(times: list[np.ndarray], tol: float) -> np.ndarray:
    """Sorted union of ``times``, values closer than ``tol`` merged into the first."""
    every = np.unique(np.concatenate(times)) if times else np.zeros(0)
    return every[np.r_[True, np.diff(every) > tol]] if every.size else every
