"""``beaver-cas model``: the aircraft data and the tables of states, inputs and outputs."""

from __future__ import annotations

import json
from pathlib import Path

import click

from ..errors import Command
from ..options import aircraft_option, model_of


@click.command(cls=Command)
@aircraft_option
@click.option("--json", "as_json", is_flag=True, help="Print machine-readable JSON instead of tables.")
def model(aircraft_path: Path | None, as_json: bool) -> None:
    """Print the aircraft data and the tables of states, inputs and outputs."""
    m = model_of(aircraft_path)
    if as_json:
        signals = {
            kind: [vars(s) for s in infos]
            for kind, infos in (("states", m.states), ("inputs", m.inputs), ("outputs", m.output_signals))
        }
        data = m.aircraft.to_dict()
        data["fingerprint"] = m.aircraft.fingerprint
        click.echo(json.dumps({"aircraft": data, **signals}, indent=2))
        return
    from rich.console import Console

    from ..report import data_tables, signal_table

    console = Console()
    for table in data_tables(m.aircraft):
        console.print(table)
    console.print(signal_table("States x", m.states))
    console.print(signal_table("Inputs u", m.inputs))
    console.print(signal_table("Outputs y", m.output_signals))
