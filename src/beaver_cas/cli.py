"""Command-line interface: ``beaver-cas`` (also ``python -m beaver_cas``)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import click
import numpy as np
from rich.console import Console
from rich.table import Table

from .aircraft import Aircraft
from .errors import BeaverError
from .model import BeaverModel
from .variables import SignalInfo

TOUR_POINT = {
    "x": [45.0, 0.1260276588804993, -0.013705601170722184, 0.0, 0.0, 0.0, 0.0, 0.1260276588804993,
          0.0, 0.0, 0.0, 609.6],
    "u": [-0.028995590989088917, 0.009286358589673308, -0.044154413973689466, 0.0, 1800.0,
          22.65749135954998, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
}  # fmt: skip
"""The tour's flight condition: FDC's stored trim of cr4520.lin (45 m/s, 609.6 m = 2000 ft,
wings level, γ = 0, flaps up, 1800 RPM), as published with FDC 1.3."""

_aircraft_option = click.option(
    "--aircraft",
    "aircraft_path",
    type=click.Path(exists=True, dir_okay=False, path_type=Path),
    default=None,
    help="Aircraft data file (TOML, layout of the bundled beaver.toml); the Beaver by default.",
)


def _model(aircraft_path: Path | None) -> BeaverModel:
    return BeaverModel(Aircraft.from_toml(aircraft_path) if aircraft_path else None)


def _signal_table(title: str, infos: tuple[SignalInfo, ...], values: np.ndarray | None = None) -> Table:
    table = Table(title=title, title_justify="left")
    for col in ("name", "unit", "description") + (("value",) if values is not None else ()):
        table.add_column(col, justify="right" if col == "value" else "left", no_wrap=col != "description")
    for i, info in enumerate(infos):
        row = [info.name, info.unit, info.description]
        if values is not None:
            row.append(f"{values[i]:.6g}")
        table.add_row(*row)
    return table


def _data_tables(ac: Aircraft) -> list[Table]:
    general = Table(title=f"Aircraft: {ac.name}  (fingerprint {ac.fingerprint[:12]})", title_justify="left")
    general.add_column("quantity")
    general.add_column("value", justify="right")
    general.add_column("unit")
    for name, unit in (("cbar", "m"), ("b", "m"), ("S", "m^2"), ("m", "kg"), ("Ix", "kg m^2"), ("Iy", "kg m^2"),
                       ("Iz", "kg m^2"), ("Jxy", "kg m^2"), ("Jxz", "kg m^2"), ("Jyz", "kg m^2"),
                       ("V_min", "m/s"), ("V_max", "m/s")):  # fmt: skip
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


class _Group(click.Group):
    """Command group that reports beaver_cas errors as one clean line instead of a traceback."""

    def invoke(self, ctx: click.Context) -> object:
        try:
            return super().invoke(ctx)
        except BeaverError as exc:
            raise click.ClickException(f"{type(exc).__name__}: {exc}") from exc


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="beaver_cas")
def main() -> None:
    """beaver_cas: the DHC-2 Beaver model, trim, linearisation and simulation on one CasADi graph."""


@main.command()
@_aircraft_option
@click.option("--json", "as_json", is_flag=True, help="Print machine-readable JSON instead of tables.")
def model(aircraft_path: Path | None, as_json: bool) -> None:
    """Print the aircraft data and the tables of states, inputs and outputs."""
    m = _model(aircraft_path)
    if as_json:
        signals = {
            kind: [vars(s) for s in infos]
            for kind, infos in (("states", m.states), ("inputs", m.inputs), ("outputs", m.output_signals))
        }
        data = m.aircraft.to_dict()
        data["fingerprint"] = m.aircraft.fingerprint
        click.echo(json.dumps({"aircraft": data, **signals}, indent=2))
        return
    console = Console()
    for table in _data_tables(m.aircraft):
        console.print(table)
    console.print(_signal_table("States x", m.states))
    console.print(_signal_table("Inputs u", m.inputs))
    console.print(_signal_table("Outputs y", m.output_signals))


@main.command()
@_aircraft_option
def tour(aircraft_path: Path | None) -> None:
    """The main job: the model's data and signals, evaluated at FDC's cruise trim (45 m/s, 2000 ft)."""
    m = _model(aircraft_path)
    console = Console()
    for table in _data_tables(m.aircraft):
        console.print(table)
    x, u = np.array(TOUR_POINT["x"]), np.array(TOUR_POINT["u"])
    result = m.evaluate(x, u)
    console.print(_signal_table("State at FDC's cruise trim cr4520 (45 m/s, 609.6 m)", m.states, x))
    console.print(_signal_table("Inputs", m.inputs, u))
    xdot_info = tuple(SignalInfo(f"{s.name}_dot", f"{s.unit}/s", f"rate of {s.description}") for s in m.states)
    console.print(_signal_table("State derivative xdot (FDC's trim is converged to ~1e-6)", xdot_info, result["xdot"]))
    y = np.array([result[name] for name in m.output_names])
    console.print(_signal_table("Outputs", m.output_signals, y))
