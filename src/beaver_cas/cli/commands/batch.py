"""``beaver-cas batch``: Monte Carlo, many seeded runs from one trim, here or on a Dask cluster, into a store.

The runs go into a batch store (`beaver_cas.batch.store`, ``runs.zarr`` by default), written where
they are computed; the same command again completes a store that was interrupted. ``--out`` alone
keeps the batch in memory and writes Parquet (refused beyond the memory limit, with the estimate).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from ... import cli
from ...wind import ConstantWind
from ..conditions import condition_text, trim_options
from ..errors import Command
from ..options import (
    InputFile,
    LibraryOption,
    OutputPath,
    aircraft_option,
    check_grid,
    dask_client,
    dryden,
    input_signals,
    load_blocks,
    model_of,
    names,
    operating_point,
    turbulence_option,
    wind,
    wind_option,
)


def _chunk() -> dict[str, Any]:
    """The default of ``--chunk``: `beaver_cas.batch.RUNS_PER_TASK` runs per task."""
    from ...batch import RUNS_PER_TASK

    return {"default": RUNS_PER_TASK}


@click.command(name="batch", cls=Command)
@click.option(
    "--trim",
    "trim_file",
    type=InputFile(),
    default=None,
    help="Initial trim (a file from `beaver-cas trim --out`); otherwise the trim options define one.",
)
@click.option("--t-final", type=float, default=60.0, show_default=True, help="End time of every run [s].")
@click.option("--dt", type=float, default=0.1, show_default=True, help="Output spacing [s].")
@turbulence_option
@wind_option
@click.option(
    "--input",
    "input_specs",
    multiple=True,
    metavar="NAME=KIND:AMP[deg]:START[:DURATION]",
    help="Input deviation of every run, e.g. de=doublet:2deg:1:2. Repeatable.",
)
@click.option(
    "--runs",
    type=click.IntRange(min=1),
    default=100,
    show_default=True,
    help="Number of runs, seeded --first-seed, --first-seed + 1, ...",
)
@click.option("--first-seed", type=click.IntRange(min=0), default=1, show_default=True, help="Seed of the first run.")
@click.option(
    "--signals",
    "signal_list",
    default=None,
    help="Comma-separated signals to keep (default: every state, input and output).",
)
@click.option("--scheduler", default=None, metavar="ADDRESS", help="Run on this Dask scheduler, e.g. tcp://host:8786.")
@click.option(
    "--workers",
    type=click.IntRange(min=1),
    default=None,
    help="Run on a local Dask cluster of this many worker processes.",
)
@click.option(
    "--chunk", cls=LibraryOption, library=_chunk, type=click.IntRange(min=1), show_default=True, help="Runs per task."
)
@click.option(
    "--out", type=OutputPath(), default=None, help="Also save the runs as Parquet (alone: in memory, no store)."
)
@click.option(
    "--store",
    type=click.Path(path_type=Path),
    default=None,
    help="Batch store (a zarr folder) the runs are written into, and resumed from; default runs.zarr without --out.",
)
@click.option(
    "--controllers",
    default=None,
    metavar="FILE.py[:NAME]",
    help="Blocks of every run: NAME (default 'controllers', a list or a function returning one) of the script FILE.",
)
@click.option(
    "--reduce",
    "reduce_specs",
    multiple=True,
    metavar="COLUMN=KIND:SIGNAL[:ARGS]",
    help="A per-run number instead of trajectories: max, min, peak, rms (e.g. a_max=max:alpha), at:SIGNAL:LEVEL[:OF] "
    "(t60=at:H:60), when:SIGNAL:<=|>=:VALUE. Repeatable.",
)
@trim_options
@aircraft_option
def batch_command(
    aircraft_path: Path | None,
    trim_file: Path | None,
    t_final: float,
    dt: float,
    turbulence: float | None,
    wind_spec: str | None,
    input_specs: tuple[str, ...],
    runs: int,
    first_seed: int,
    signal_list: str | None,
    scheduler: str | None,
    workers: int | None,
    chunk: int,
    out: Path | None,
    store: Path | None,
    controllers: str | None,
    reduce_specs: tuple[str, ...],
    **options: object,
) -> None:
    """Monte Carlo: many seeded runs from one trim, here or on a Dask cluster, into a batch store.

    Runs that stop early are rows of the run table with their reason; the summary counts them. The
    store is resumed when the same batch is run again.
    """
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    if scheduler is not None and workers is not None:
        raise click.UsageError("--scheduler and --workers both given: use a running cluster or start a local one")
    check_grid(t_final, dt)
    signals = input_signals(input_specs)
    winds = wind("wind_spec", wind_spec, ConstantWind) if wind_spec is not None else None
    turb = dryden(turbulence)
    keep = names(signal_list)
    reductions = _reductions(reduce_specs)
    blocks = load_blocks(controllers) if controllers else None
    m = model_of(aircraft_path)
    point = operating_point(m, trim_file, options)
    if store is None and out is None:
        store = Path("runs.zarr")
    console = Console()
    console.print(_estimate(runs, t_final, dt, keep, m, store, reductions is not None))
    with dask_client(scheduler, workers) as client:
        result = cli.simulate_batch(
            point,
            t_final,
            seeds=list(range(first_seed, first_seed + runs)),
            inputs=[signals],
            dt=dt,
            wind=winds,
            turbulence=turb,
            model=m,
            signals=keep,
            client=client,
            chunk=chunk,
            progress=True,
            store=store,
            controllers=blocks,
            reduce=reductions,
        )
        if out is not None:
            result.to_parquet(out)
    console.print(f"Initial trim: {condition_text(point.condition)}")
    table = Table()
    for col in ("status", "cause", "runs"):
        table.add_column(col, justify="right" if col == "runs" else "left")
    for row in result.summary().itertuples(index=False):
        table.add_row(row.status, escape(row.cause), str(row.runs))
    console.print(table)
    if reductions is not None:
        console.print(result.runs[list(reductions)].describe().T.to_string())
    for path in (store, out):
        if path is not None:
            click.echo(f"wrote {path} ({len(result)} runs)")


_REDUCTIONS = ("max", "min", "peak", "rms", "at", "when")
"""The kinds of ``--reduce``."""


def _reductions(specs: tuple[str, ...]) -> dict[str, Any] | None:
    """The ``--reduce`` options as reductions by column (`beaver_cas.batch.reduce`), None when none is given."""
    from ...batch import reduce as r

    if not specs:
        return None
    out: dict[str, Any] = {}
    for spec in specs:
        column, _, rest = spec.partition("=")
        kind, *args = rest.split(":")
        try:
            if not column or kind not in _REDUCTIONS or not args:
                expected = "expected COLUMN=KIND:SIGNAL[:ARGS] with KIND one of " + ", ".join(_REDUCTIONS)
                raise click.BadParameter(f"{spec}: {expected}", param_hint="'--reduce'")
            if kind in ("max", "min", "peak", "rms") and len(args) == 1:
                out[column] = {"max": r.Max, "min": r.Min, "peak": r.Peak, "rms": r.RMS}[kind](args[0])
            elif kind == "at" and len(args) in (2, 3):
                out[column] = r.At(args[0], float(args[1]), *args[2:])
            elif kind == "when" and len(args) == 3:
                out[column] = r.When(args[0], args[1], float(args[2]))
            else:
                raise click.BadParameter(f"{spec}: wrong number of arguments for {kind!r}", param_hint="'--reduce'")
        except ValueError as exc:  # a number that is not one (float('x'))
            raise click.BadParameter(f"{spec}: {exc}", param_hint="'--reduce'") from exc
    return out


def _estimate(runs: int, t_final: float, dt: float, keep: Any, model: Any, store: Path | None, reduced: bool) -> str:
    """One line: the size of the batch's kept trajectories and where they go."""
    from ...batch.memory import _size

    times = int(t_final / dt + 1e-9) + 1
    every = len(model.state_names) + len(model.input_names) + len(model.output_names)
    count = len(keep) if keep is not None else 0 if reduced else every
    size = runs * times * 8.0 * count
    where = f"into the store {store}" if store is not None else "in memory"
    return f"{runs} runs × {times} output times × {count} signals: about {_size(size)} of trajectories, {where}"
