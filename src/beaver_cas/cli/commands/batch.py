"""``beaver-cas batch``: Monte Carlo, many seeded runs from one trim, here or on a Dask cluster, saved as Parquet."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import click

from ... import cli
from ...wind import ConstantWind
from ..conditions import condition_text, trim_options
from ..errors import Command, user_value
from ..options import (
    InputFile,
    LibraryOption,
    OutputPath,
    aircraft_option,
    check_grid,
    dryden,
    input_signals,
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
@click.option("--out", type=OutputPath(), required=True, help="Save the runs (Parquet, one long table).")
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
    out: Path,
    **options: object,
) -> None:
    """Monte Carlo: many seeded runs from one trim, here or on a Dask cluster, saved as Parquet.

    Runs that stop early are rows of the file with their reason; the summary counts them.
    """
    from rich.console import Console
    from rich.table import Table

    if scheduler is not None and workers is not None:
        raise click.UsageError("--scheduler and --workers both given: use a running cluster or start a local one")
    check_grid(t_final, dt)
    signals = input_signals(input_specs)
    winds = wind("wind_spec", wind_spec, ConstantWind) if wind_spec is not None else None
    turb = dryden(turbulence)
    keep = names(signal_list)
    m = model_of(aircraft_path)
    point = operating_point(m, trim_file, options)
    console = Console()
    with _cluster(scheduler, workers) as client:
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
        )
    result.to_parquet(out)
    console.print(f"Initial trim: {condition_text(point.condition)}")
    table = Table()
    for col in ("status", "cause", "runs"):
        table.add_column(col, justify="right" if col == "runs" else "left")
    for row in result.summary().itertuples(index=False):
        table.add_row(row.status, row.cause, str(row.runs))
    console.print(table)
    click.echo(f"wrote {out} ({len(result)} runs)")


@contextmanager
def _cluster(scheduler: str | None, workers: int | None) -> Iterator[Any]:
    """A Dask client of the scheduler at ``scheduler``, of a local cluster of ``workers`` processes, or None."""
    if scheduler is None and workers is None:
        yield None
        return
    from distributed import Client, LocalCluster

    if scheduler is not None:
        with user_value("scheduler"), Client(scheduler, timeout="10s") as client:
            yield client
        return
    with (
        LocalCluster(n_workers=workers, processes=True, threads_per_worker=1, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        yield client
