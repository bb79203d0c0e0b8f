"""What the commands print: rich tables of the aircraft, the signals, a trim and a run (imported when needed)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import click
import numpy as np
from rich.console import Console
from rich.table import Table

from ..aircraft import Aircraft
from ..model import BeaverModel
from ..trim import NEWTON
from ..variables import DISPLAY_DEGREES, DISPLAY_DEGREES_PER_S, SignalInfo
from .conditions import condition_text

if TYPE_CHECKING:
    from ..simulate import SimResult
    from ..trimpoint import TrimPoint


def signal_table(title: str, infos: tuple[SignalInfo, ...], values: np.ndarray | None = None) -> Table:
    """The table of signals ``infos`` (name, unit, description), with ``values`` if given (SI units, radians)."""
    table = Table(title=title, title_justify="left")
    for col in ("name", "unit", "description") + (("value",) if values is not None else ()):
        table.add_column(col, justify="right" if col == "value" else "left", no_wrap=col != "description")
    for i, info in enumerate(infos):
        row = [info.name, info.unit, info.description]
        if values is not None:
            row.append(f"{values[i] + 0.0:.6g}")
        table.add_row(*row)
    return table


def data_tables(ac: Aircraft) -> list[Table]:
    """The tables of the aircraft's data: geometry, mass, inertia, limits, then the coefficients."""
    general = Table(title=f"Aircraft: {ac.name}  (fingerprint {ac.fingerprint[:12]})", title_justify="left")
    general.add_column("quantity")
    general.add_column("value", justify="right")
    general.add_column("unit")
    for name, unit in (
        ("cbar", "m"),
        ("b", "m"),
        ("S", "m^2"),
        ("m", "kg"),
        ("Ix", "kg m^2"),
        ("Iy", "kg m^2"),
        ("Iz", "kg m^2"),
        ("Jxy", "kg m^2"),
        ("Jxz", "kg m^2"),
        ("Jyz", "kg m^2"),
        ("V_min", "m/s"),
        ("V_max", "m/s"),
    ):
        general.add_row(name, f"{getattr(ac, name):.6g}", unit)
    for name, (lo, hi) in ac.limits.input_bounds().items():
        unit = "deg" if name in ("de", "da", "dr", "df") else ("RPM" if name == "n" else '"Hg')
        scale = math.degrees(1.0) if unit == "deg" else 1.0
        general.add_row(f"{name} limits", f"{lo * scale:.6g} .. {hi * scale:.6g}", unit)
    coeffs = Table(title="Aerodynamic and engine coefficients (dimensionless)", title_justify="left")
    for _ in range(3):
        coeffs.add_column("name", no_wrap=True)
        coeffs.add_column("value", justify="right", no_wrap=True)
    items = [*ac.aero.items(), *ac.prop.items(), *ac.power.items()]
    for k in range(0, len(items), 3):
        chunk = items[k : k + 3]
        coeffs.add_row(*[s for name, v in chunk for s in (name, f"{v:.6g}")])
    return [general, coeffs]


def _display(name: str) -> tuple[float, str]:
    """Scale and unit to show a signal in: degrees for angles and angular rates, else SI."""
    if name in DISPLAY_DEGREES:
        return math.degrees(1.0), "deg"
    if name in DISPLAY_DEGREES_PER_S:
        return math.degrees(1.0), "deg/s"
    return 1.0, BeaverModel.signal(name).unit


def print_trim(console: Console, point: TrimPoint, model: BeaverModel) -> None:
    """The trimmed state and inputs, angles in degrees."""
    console.print(f"Trim: {condition_text(point.condition)}")
    table = Table()
    for col in ("name", "value", "unit"):
        table.add_column(col, justify="right" if col == "value" else "left", no_wrap=True)
    gamma = float(model.outputs(point.x, point.u)[model.output_names.index("gamma")])
    for name, value in [*point.values().items(), ("gamma", gamma)]:
        scale, unit = _display(name)
        table.add_row(name, f"{value * scale + 0.0:.8g}", unit)
    console.print(table)
    solver = "Newton on the graph" if point.status == NEWTON else f"IPOPT, {point.iterations} iterations"
    console.print(f"max |xdot_1..6| = {point.residual:.1e}, {solver}, {point.solve_time * 1e3:.2f} ms, {point.status}")
    if point.active_bounds:
        console.print(f"on bounds: {', '.join(point.active_bounds)}")


def print_run(console: Console, result: SimResult) -> None:
    """The span of a run, the initial, final, smallest and largest value of each state, and the limits that acted."""
    table = Table(title=f"t = {result.t[0]:g} .. {result.t[-1]:g} s, {result.t.size} points", title_justify="left")
    for col in ("state", "initial", "final", "min", "max", "unit"):
        table.add_column(col, justify="left" if col in ("state", "unit") else "right", no_wrap=True)
    for i, name in enumerate(BeaverModel.state_names):
        values = result.x[:, i]
        scale, unit = _display(name)
        extremes = (values[0], values[-1], values.min(), values.max())
        table.add_row(name, *(f"{v * scale + 0.0:.6g}" for v in extremes), unit)
    console.print(table)
    limited = {name: seconds for name, seconds in result.saturation.items() if seconds > 0.0}
    if limited:
        console.print("limits active: " + ", ".join(f"{name} {seconds:.3g} s" for name, seconds in limited.items()))


def refuse_stopped(result: SimResult, written: list[Path]) -> None:
    """Exit 1 with the reason if the run stopped early (diverged or left the model's range)."""
    if result.stopped:
        files = ", ".join(map(str, written))
        kept = f"; {files} {'holds' if len(written) == 1 else 'hold'} the run up to there" if written else ""
        raise click.ClickException(f"the run stopped early: {result.stopped}{kept}")
