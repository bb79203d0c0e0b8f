"""Command-line interface: ``beaver-cas`` (also ``python -m beaver_cas``).

The package is split by job: `errors` (the one error path: a user's mistake is one line and exit 2,
a failure one line and exit 1), `conditions` (the trim options generated from the conditions'
declarations), `options` (click types, and option values as the library's arguments), `report`
(the tables the commands print) and `commands` (one module per command).

Each command imports what it needs when it runs, so that ``beaver-cas --help`` loads neither
python-control nor pandas, matplotlib, Dask or xarray. The library functions the commands call
(`LIBRARY`) are attributes of this package, imported on first use and looked up here whenever a
command runs (so a test can replace one, e.g. ``monkeypatch.setattr(cli, "trim", ...)``).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

import click

from .commands import COMMANDS, TOUR_CONDITION, TOUR_DOUBLET
from .conditions import ConditionOption, condition_from_options, condition_options
from .errors import Group

LIBRARY: dict[str, tuple[str, str]] = {
    "approach_metrics": ("approach", "approach_metrics"),
    "export": ("codegen", "export"),
    "heading_change": ("optimize", "heading_change"),
    "ils_approach": ("approach", "ils_approach"),
    "linearize_model": ("linearize", "linearize"),
    "modes": ("modes", "modes"),
    "save_linear": ("linearize", "save_linear"),
    "simulate": ("simulate", "simulate"),
    "simulate_batch": ("batch", "simulate_batch"),
    "trim": ("trim", "trim"),
}
"""The library functions the commands call: name here → (module of beaver_cas, name there)."""

__all__ = [
    "LIBRARY",
    "TOUR_CONDITION",
    "TOUR_DOUBLET",
    "ConditionOption",
    "approach_metrics",
    "condition_from_options",
    "condition_options",
    "export",
    "heading_change",
    "ils_approach",
    "linearize_model",
    "main",
    "modes",
    "save_linear",
    "simulate",
    "simulate_batch",
    "trim",
]


@click.group(cls=Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="beaver_cas")
def main() -> None:
    """beaver_cas: the DHC-2 Beaver model, trim, linearisation and simulation on one CasADi graph."""


for _command in COMMANDS:
    main.add_command(_command)


def __getattr__(name: str) -> Any:
    """A function of `LIBRARY`, imported from its module on first use."""
    if name not in LIBRARY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    module, attribute = LIBRARY[name]
    value = getattr(importlib.import_module(f"..{module}", __name__), attribute)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    """The package's names, the functions of `LIBRARY` included."""
    return sorted({*globals(), *LIBRARY})


if TYPE_CHECKING:
    from ..approach import approach_metrics, ils_approach
    from ..batch import simulate_batch
    from ..codegen import export
    from ..linearize import linearize as linearize_model
    from ..linearize import save_linear
    from ..modes import modes
    from ..optimize import heading_change
    from ..simulate import simulate
    from ..trim import trim
