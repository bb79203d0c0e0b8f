"""``beaver-cas simulate``: one run of the nonlinear model from a trim, summarised, plotted or saved."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from ... import cli
from ...model import XFIX_PRESETS
from ...nav import ILS
from ...wind import BoundaryLayerWind, ConstantWind, Wind
from ..conditions import condition_text, trim_options
from ..errors import Command
from ..options import (
    InputFile,
    LibraryOption,
    OutputPath,
    aircraft_option,
    check_grid,
    dryden,
    gusts,
    input_signals,
    model_of,
    names,
    operating_point,
    turbulence_option,
    wind,
    wind_option,
)


def _methods() -> dict[str, Any]:
    """The choices of ``--method``: the integrations `beaver_cas.engine.INTEGRATORS`."""
    from ...engine import INTEGRATORS

    return {"type": click.Choice(INTEGRATORS)}


@click.command(name="simulate", cls=Command)
@click.option(
    "--trim",
    "trim_file",
    type=InputFile(),
    default=None,
    help="Initial trim (a file from `beaver-cas trim --out`); otherwise the trim options define one.",
)
@click.option("--t-final", type=float, default=60.0, show_default=True, help="End time [s].")
@click.option("--dt", type=float, default=0.01, show_default=True, help="Output spacing [s].")
@click.option(
    "--input",
    "input_specs",
    multiple=True,
    metavar="NAME=KIND:AMP[deg]:START[:DURATION]",
    help="Input deviation, e.g. de=doublet:2deg:1:2 (kinds: step, pulse, doublet, ramp, sine, 3211). Repeatable.",
)
@wind_option
@click.option(
    "--shear",
    "shear_spec",
    default=None,
    metavar="SPEED@FROM_DEG",
    help="Boundary-layer wind with this speed at 9.14 m (30 ft).",
)
@turbulence_option
@click.option(
    "--gust",
    "gust_specs",
    multiple=True,
    metavar="AMP@START[:LENGTH[:AXIS]]",
    help="MIL-F-8785C (1 - cos) gust: amplitude [m/s] from START [s] over LENGTH [m] (default 120) along "
    "AXIS (u, v, w, north, east, down; default w), e.g. 3@5. Repeatable.",
)
@click.option(
    "--ils-noise",
    is_flag=True,
    help="Fly with the default ILS (bc.ILS()) and ILS noise (the NASA model); its signals become columns of --csv.",
)
@click.option("--no-limits", is_flag=True, help="Do not hold the controls within the aircraft's limits.")
@click.option(
    "--method",
    cls=LibraryOption,
    library=_methods,
    default="rk4",
    show_default=True,
    help="Fixed-step RK4 as compiled C (fast) or CVODES (the accurate reference).",
)
@click.option("--seed", type=int, default=None, help="Seed of the turbulence and ILS noise.")
@click.option("--xfix", default=None, help=f"States to hold: {', '.join(XFIX_PRESETS)} or comma-separated names.")
@click.option("--plot", type=OutputPath(plot=True), default=None, help="Save the plot (PNG).")
@click.option(
    "--csv", "csv_path", type=OutputPath(), default=None, help="Save the time histories (CSV, columns with units)."
)
@trim_options
@aircraft_option
def simulate_command(
    aircraft_path: Path | None,
    trim_file: Path | None,
    t_final: float,
    dt: float,
    input_specs: tuple[str, ...],
    wind_spec: str | None,
    shear_spec: str | None,
    turbulence: float | None,
    gust_specs: tuple[str, ...],
    ils_noise: bool,
    no_limits: bool,
    method: str,
    seed: int | None,
    xfix: str | None,
    plot: Path | None,
    csv_path: Path | None,
    **options: object,
) -> None:
    """Simulate the nonlinear model from a trim and summarise the run.

    Exits 1, after writing the requested files, if the run stops early (diverged or left the model's range).
    """
    from rich.console import Console

    from ..report import print_run, refuse_stopped

    check_grid(t_final, dt)
    signals = input_signals(input_specs)
    winds: list[Wind] = []
    for option, spec, kind in (("wind_spec", wind_spec, ConstantWind), ("shear_spec", shear_spec, BoundaryLayerWind)):
        if spec is not None:
            winds.append(wind(option, spec, kind))
    winds += gusts(gust_specs)
    turb = dryden(turbulence)
    m = model_of(aircraft_path)
    console = Console()
    point = operating_point(m, trim_file, options)
    held = xfix if xfix in XFIX_PRESETS else names(xfix)
    result = cli.simulate(
        point,
        t_final,
        signals,
        dt=dt,
        wind=winds or None,
        turbulence=turb,
        xfix=held,
        seed=seed,
        model=m,
        nav=ILS() if ils_noise else None,
        ils_noise=ils_noise,
        limits=not no_limits,
        method=method,
    )
    console.print(f"Initial trim: {condition_text(point.condition)}")
    print_run(console, result)
    written: list[Path] = []
    if plot is not None:
        result.plot(str(plot))
        written.append(plot)
    if csv_path is not None:
        result.to_frame().to_csv(csv_path)
        written.append(csv_path)
    for path in written:
        console.print(f"wrote {path}")
    refuse_stopped(result, written)
