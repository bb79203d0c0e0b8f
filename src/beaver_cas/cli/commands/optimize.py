"""``beaver-cas optimize``: the minimum-time heading change from a trim (IPOPT on the model graph)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import click
import numpy as np

from ... import cli
from ..._checks import require_finite, require_range
from ..conditions import condition_text, trim_options
from ..errors import Command, user_value
from ..options import InputFile, LibraryOption, OutputPath, aircraft_option, model_of, operating_point


def _turn_help() -> dict[str, Any]:
    """The help of ``--turn-deg``, with the largest turn `beaver_cas.optimize.TURN_MAX`."""
    from ...optimize import TURN_MAX

    return {"help": f"Heading change [deg], + right; 0 < |turn| <= {math.degrees(TURN_MAX):g}."}


def _bank_help() -> dict[str, Any]:
    """The help of ``--bank-max-deg``, with the bound `beaver_cas.optimize.BANK_MAX`."""
    from ...optimize import BANK_MAX

    return {"help": f"Largest |phi| on the way [deg]; 0 < bank < {math.degrees(BANK_MAX):g}."}


def _methods() -> dict[str, Any]:
    """The choices of ``--method``: the transcriptions `beaver_cas.optimize.TRANSCRIPTIONS`."""
    from ...optimize import TRANSCRIPTIONS

    return {"type": click.Choice(TRANSCRIPTIONS)}


@click.command(name="optimize", cls=Command)
@click.option(
    "--trim",
    "trim_file",
    type=InputFile(),
    default=None,
    help="Start (a file from `beaver-cas trim --out`); otherwise the trim options define one.",
)
@click.option("--turn-deg", cls=LibraryOption, library=_turn_help, type=float, default=90.0, show_default=True)
@click.option("--bank-max-deg", cls=LibraryOption, library=_bank_help, type=float, default=45.0, show_default=True)
@click.option(
    "--dh-max",
    "dH_max",
    type=float,
    default=10.0,
    show_default=True,
    help="Largest altitude excursion [m]; the end is at the start's altitude.",
)
@click.option("--nz-max", type=float, default=2.0, show_default=True, help="Largest load factor n_z [g].")
@click.option("--n-intervals", type=int, default=30, show_default=True, help="Grid intervals.")
@click.option(
    "--method",
    cls=LibraryOption,
    library=_methods,
    default="collocation",
    show_default=True,
    help="Transcription: direct collocation or multiple shooting (RK4).",
)
@click.option("--plot", type=OutputPath(plot=True), default=None, help="Save the trajectory's panels (PNG).")
@click.option(
    "--csv",
    "csv_path",
    type=OutputPath(),
    default=None,
    help="Save the trajectory on its grid (CSV, columns with units).",
)
@trim_options
@aircraft_option
def optimize_command(
    aircraft_path: Path | None,
    trim_file: Path | None,
    turn_deg: float,
    bank_max_deg: float,
    dH_max: float,
    nz_max: float,
    n_intervals: int,
    method: str,
    plot: Path | None,
    csv_path: Path | None,
    **options: object,
) -> None:
    """Minimum-time heading change at constant altitude from a trim (IPOPT on the model graph).

    Exits 1 with IPOPT's status and the violated constraints when no optimum is found.
    """
    from rich.console import Console
    from rich.table import Table

    from ...optimize import BANK_MAX, TURN_MAX

    with user_value("turn_deg"):
        require_range("|turn|", abs(require_finite("turn", turn_deg)), 0.0, math.degrees(TURN_MAX), "deg", open_lo=True)
    with user_value("bank_max_deg"):
        require_range("bank_max", bank_max_deg, 0.0, math.degrees(BANK_MAX), "deg", open_lo=True, open_hi=True)
    m = model_of(aircraft_path)
    point = operating_point(m, trim_file, options)
    traj = cli.heading_change(
        point,
        math.radians(turn_deg),
        math.radians(bank_max_deg),
        dH_max=dH_max,
        nz_max=nz_max,
        n_intervals=n_intervals,
        method=method,
        model=m,
    )
    console = Console()
    console.print(f"Start: {condition_text(point.condition)}")
    table = Table(
        title=f"Minimum-time heading change of {turn_deg:g} deg ({method}, {n_intervals} intervals)",
        title_justify="left",
    )
    for col in ("quantity", "value", "unit"):
        table.add_column(col, justify="right" if col == "value" else "left")
    H = traj["H"]
    for name, value, unit in (
        ("t_final", f"{traj.t_final:.6g}", "s"),
        ("cost", f"{traj.cost:.6g}", ""),
        ("iterations", str(traj.iterations), ""),
        ("solve_time", f"{traj.solve_time:.3g}", "s"),
        ("status", traj.status, ""),
        ("max |phi|", f"{math.degrees(np.abs(traj['phi']).max()):.4g}", "deg"),
        ("max nz", f"{traj['nz'].max():.4g}", "g"),
        ("max |H - H0|", f"{np.abs(H - H[0]).max():.4g}", "m"),
    ):
        table.add_row(name, value, unit)
    console.print(table)
    if plot is not None:
        traj.plot(str(plot), signals=("nz",))
        console.print(f"wrote {plot}")
    if csv_path is not None:
        traj.to_frame().to_csv(csv_path)
        console.print(f"wrote {csv_path}")
