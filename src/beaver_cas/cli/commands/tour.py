"""``beaver-cas tour``: FDC's tour, the main job from the data to a simulated doublet and its plot."""

from __future__ import annotations

import math
from pathlib import Path

import click
import numpy as np

from ... import cli
from ...conditions import WingsLevel
from ...signals import doublet
from ...variables import N_X
from ..errors import Command
from ..options import OutputPath, aircraft_option, model_of

TOUR_CONDITION = WingsLevel(V=45.0, H=609.6)
"""The tour's flight condition: FDC's cruise case cr4520 (45 m/s, 2000 ft, wings level, γ = 0,
flaps up, 1800 RPM)."""
TOUR_DOUBLET = doublet(math.radians(2.0), 1.0, 2.0)
"""The tour's input: an elevator doublet of ±2° over 2 s starting at t = 1 s."""


@click.command(cls=Command)
@aircraft_option
@click.option(
    "--plot",
    type=OutputPath(plot=True),
    default=Path("beaver_tour.png"),
    show_default=True,
    help="Where to save the plot of the doublet response.",
)
def tour(aircraft_path: Path | None, plot: Path) -> None:
    """The main job, FDC's tour: data, trim at 45 m/s / 2000 ft, modes, an elevator doublet, its plot."""
    from rich.console import Console

    from ..report import data_tables, print_run, print_trim, refuse_stopped, signal_table

    m = model_of(aircraft_path)
    console = Console()
    for table in data_tables(m.aircraft):
        console.print(table)
    console.print(signal_table("States x", m.states))
    console.print(signal_table("Inputs u", m.inputs))
    point = cli.trim(TOUR_CONDITION, m)
    print_trim(console, point, m)
    at_trim = m.evaluate(point.x, point.u)
    y = np.array([at_trim[name] for name in m.output_names])
    console.print(signal_table("Outputs at the trim (SI units, radians)", m.output_signals, y))
    console.print(f"Modes of the exact linear model (all {N_X} states):")
    console.print(str(cli.modes(cli.linearize_model(point, model=m))), soft_wrap=True, markup=False, highlight=False)
    console.print("Elevator doublet, 2 deg for 1 s each way from t = 1 s, 60 s (RK4 as generated C):")
    run = cli.simulate(point, 60.0, {"de": TOUR_DOUBLET}, model=m)
    print_run(console, run)
    run.plot(str(plot))
    console.print(f"wrote {plot}")
    refuse_stopped(run, [plot])
