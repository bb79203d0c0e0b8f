"""``beaver-cas codegen``: the model as dependency-free C99 with an example and a README."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from ... import cli
from ..errors import Command
from ..options import LibraryOption, OutputPath, aircraft_option, model_of


def _functions() -> dict[str, Any]:
    """The default and help of ``--functions``: every function of `beaver_cas.codegen.FUNCTIONS`."""
    from ...codegen import FUNCTIONS

    return {"default": ",".join(FUNCTIONS), "help": f"Comma-separated functions to export ({', '.join(FUNCTIONS)})."}


def _prefix() -> dict[str, Any]:
    """The default of ``--prefix``: `beaver_cas.codegen.DEFAULT_PREFIX`."""
    from ...codegen import DEFAULT_PREFIX

    return {"default": DEFAULT_PREFIX}


@click.command(name="codegen", cls=Command)
@click.option("--out", type=OutputPath(folder=True), required=True, help="Folder to write.")
@click.option("--functions", cls=LibraryOption, library=_functions, show_default=True)
@click.option(
    "--prefix",
    cls=LibraryOption,
    library=_prefix,
    show_default=True,
    help="Start of every generated C symbol (letters, digits, _; '' for the bare names).",
)
@aircraft_option
def codegen_command(out: Path, functions: str, prefix: str, aircraft_path: Path | None) -> None:
    """Export the model as dependency-free C99 (CasADi CodeGenerator) with an example and README.

    With ``step``, the example main.c starts from the trim of 45 m/s, 609.6 m (2000 ft), wings level.
    """
    from ...codegen import EXAMPLE_CONDITION

    m = model_of(aircraft_path)
    names = [f.strip() for f in functions.split(",") if f.strip()]
    point = cli.trim(EXAMPLE_CONDITION, m) if "step" in names else None
    paths = cli.export(out, m, names, prefix=prefix, point=point)
    for role, path in paths.items():
        click.echo(f"wrote {path} ({role})")
    if "example" in paths:
        click.echo(f"build: cd {out} && gcc -O2 *.c -lm -o beaver && ./beaver")
    else:
        click.echo(f"build: cd {out} && gcc -O2 -shared -fPIC beaver.c -lm -o libbeaver.so")
