"""``beaver-cas trim``: trim a flight condition given by the trim options."""

from __future__ import annotations

from pathlib import Path

import click

from ..conditions import trim_options
from ..errors import Command
from ..options import OutputPath, aircraft_option, model_of, operating_point


@click.command(name="trim", cls=Command)
@trim_options
@aircraft_option
@click.option("--out", type=OutputPath(), default=None, help="Write the trim as JSON.")
def trim_command(aircraft_path: Path | None, out: Path | None, **options: object) -> None:
    """Trim a flight condition and print the result (angles in degrees).

    Newton's method on the exact model graph solves the trim; IPOPT on the same graph is the fallback
    when Newton does not converge within the bounds.
    """
    from rich.console import Console

    from ..report import print_trim

    m = model_of(aircraft_path)
    point = operating_point(m, None, options)
    print_trim(Console(), point, m)
    if out is not None:
        point.save(out)
        click.echo(f"wrote {out}")
