"""``beaver-cas approach``: the automatic ILS approach, its mode changes and its deviations at the gate."""

from __future__ import annotations

import math
from pathlib import Path

import click

from ... import cli
from ..._checks import require_finite
from ..errors import Command, user_value
from ..options import OutputPath, dryden, turbulence_option


@click.command(name="approach", cls=Command)
@click.option(
    "--intercept-deg",
    type=float,
    default=30.0,
    show_default=True,
    help="Intercept heading, right of the runway heading [deg].",
)
@turbulence_option
@click.option("--ils-noise", is_flag=True, help="ILS noise on the localiser and glideslope (NASA CR-2022).")
@click.option(
    "--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Seed of the turbulence and ILS noise."
)
@click.option(
    "--plot",
    type=OutputPath(plot=True),
    default=None,
    help="Save the ground track, vertical profile and deviations (PNG).",
)
@click.option(
    "--csv",
    "csv_path",
    type=OutputPath(),
    default=None,
    help="Save the time histories of the approach (CSV, columns with units).",
)
def approach_command(
    intercept_deg: float, turbulence: float | None, ils_noise: bool, seed: int, plot: Path | None, csv_path: Path | None
) -> None:
    """The automatic ILS approach: LOC and GS armed, captured and tracked down to 15 m above the threshold.

    The Beaver starts trimmed at 45 m/s, 8 km before the threshold, 400 m above it and 800 m left of
    the centreline. Prints the mode changes and the deviations 60 m above the threshold against the
    limits (10 m off the centreline, 5 m off the glide path; 20 m and 10 m with turbulence or ILS
    noise). Exits 1, after writing the requested files, if the approach did not come down to the threshold.
    """
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    from ...approach import CALM_LIMITS, DISTURBED_LIMITS, GATE_HEIGHT

    with user_value("intercept_deg"):
        require_finite("intercept_deg", intercept_deg)
    turb = dryden(turbulence)
    res = cli.ils_approach(intercept_heading_deg=intercept_deg, turbulence=turb, ils_noise=ils_noise, seed=seed)
    metrics = cli.approach_metrics(res)
    limits = DISTURBED_LIMITS if turb is not None or ils_noise else CALM_LIMITS
    console = Console()
    events = Table(title="Mode changes", title_justify="left")
    events.add_column(escape("t [s]"), justify="right")
    events.add_column("event")
    for t, name in res.events:
        events.add_row(f"{t:.2f}", name)
    events.add_row(f"{res.t[-1]:.2f}", escape(f"end: {res.stopped or 'the end of the run'}"))
    console.print(events)
    if math.isnan(metrics["t_60"]):
        console.print(f"did not come down to {GATE_HEIGHT:g} m above the threshold")
    else:
        gate = Table(
            title=f"At {GATE_HEIGHT:g} m above the threshold (t = {metrics['t_60']:.2f} s)", title_justify="left"
        )
        for col in ("deviation", "value [m]", "limit [m]", "verdict"):
            gate.add_column(escape(col), justify="left" if col in ("deviation", "verdict") else "right")
        for label, key, limit in (
            ("yf, right of the centreline", "yf_60", limits[0]),
            ("d_gs, above the glide path", "d_gs_60", limits[1]),
        ):
            value = metrics[key]
            gate.add_row(label, f"{value:+.2f}", f"±{limit:g}", "within" if abs(value) <= limit else "OUTSIDE")
        console.print(gate)
    written: list[Path] = []
    if plot is not None:
        res.plot(str(plot))
        written.append(plot)
    if csv_path is not None:
        res.run.to_frame().iloc[: res.t.size].to_csv(csv_path)
        written.append(csv_path)
    for path in written:
        console.print(f"wrote {path}")
    if not metrics["completed"]:
        files = ", ".join(map(str, written))
        kept = f"; {files} {'holds' if len(written) == 1 else 'hold'} the run up to there" if written else ""
        raise click.ClickException(
            f"the approach did not come down to the threshold: {res.run.stopped or 'the run ended first'}{kept}"
        )
