"""``beaver-cas linearize``: the exact linear model at a trim, its sizes and its modes."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from ... import cli
from ...variables import N_X
from ..conditions import condition_text, trim_options
from ..errors import Command
from ..options import InputFile, LibraryOption, OutputPath, aircraft_option, model_of, names, operating_point

_FDC = "fdc"
"""The ``--outputs`` value of FDC's outports (`beaver_cas.linearize.FDC_OUTPUTS`)."""


def _states_help() -> dict[str, Any]:
    """The help of ``--states``, naming the subsystems `beaver_cas.linearize.SUBSYSTEMS`."""
    from ...linearize import SUBSYSTEMS

    return {"help": f"Comma-separated states, or {', '.join(SUBSYSTEMS)}. Default: all {N_X}."}


@click.command(name="linearize", cls=Command)
@click.option(
    "--trim",
    "trim_file",
    type=InputFile(),
    default=None,
    help="Operating point: a trim file from `beaver-cas trim --out`. Otherwise the trim options below "
    "define a condition that is trimmed first.",
)
@click.option("--states", cls=LibraryOption, library=_states_help, default=None)
@click.option("--inputs", default=None, help="Comma-separated inputs. Default: all (or the subsystem's).")
@click.option("--outputs", default=None, help=f"Comma-separated outputs (states or model outputs), or {_FDC}.")
@click.option("--out", type=OutputPath(), default=None, help="Save the model (.npz).")
@click.option("--plot", type=OutputPath(plot=True), default=None, help="Save a pole plot (PNG).")
@trim_options
@aircraft_option
def linearize_command(
    aircraft_path: Path | None,
    trim_file: Path | None,
    states: str | None,
    inputs: str | None,
    outputs: str | None,
    out: Path | None,
    plot: Path | None,
    **options: object,
) -> None:
    """Linearise at a trim (exact Jacobians) and print the sizes and the modes."""
    from rich.console import Console

    from ...linearize import SUBSYSTEMS

    m = model_of(aircraft_path)
    console = Console()
    point = operating_point(m, trim_file, options)
    presets = (_FDC, *SUBSYSTEMS)
    sys = cli.linearize_model(point, names(states, presets), names(inputs, presets), names(outputs, presets), model=m)
    console.print(f"Operating point: {condition_text(point.condition)}")
    console.print(f"A {sys.A.shape}, B {sys.B.shape}, C {sys.C.shape}, D {sys.D.shape}")
    console.print(f"states:  {', '.join(sys.state_labels)}")
    console.print(f"inputs:  {', '.join(sys.input_labels)}")
    console.print(f"outputs: {', '.join(sys.output_labels)}")
    found = cli.modes(sys)
    console.print(str(found), soft_wrap=True, markup=False, highlight=False)
    if out is not None:
        cli.save_linear(sys, out, point)
        console.print(f"wrote {out}")
    if plot is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        found.plot()  # on a new figure, the current one
        plt.savefig(plot, dpi=120)
        console.print(f"wrote {plot}")
