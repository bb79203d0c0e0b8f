"""Command-line interface: ``beaver-cas`` (also ``python -m beaver_cas``)."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import warnings
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import click
import numpy as np
from click.core import ParameterSource
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from ._checks import Interval, require_finite, require_range
from ._files import not_regular
from .aircraft import Aircraft
from .autopilot import ApproachResult, ils_approach
from .batch import CHUNK, GATE_HEIGHT, approach_metrics, simulate_batch
from .codegen import DEFAULT_PREFIX, EXAMPLE_CONDITION, FUNCTIONS, export
from .conditions import CONDITION_TYPES, Condition, WingsLevel, field_range
from .errors import (
    AircraftDataError,
    AircraftMismatchError,
    BatchFileError,
    BeaverError,
    LinearModelFileError,
    ModelInputError,
    ParameterError,
    ParameterTypeError,
    TrimError,
    TrimFileError,
)
from .linearize import linearize as linearize_model
from .linearize import save_linear
from .model import BeaverModel
from .modes import modes
from .nav import ILS
from .optimize import BANK_MAX, METHODS, TURN_MAX, heading_change
from .signals import Signal, doublet, parse
from .simulate import SimResult, simulate
from .trim import NEWTON, TrimPoint, trim
from .variables import DISPLAY_DEGREES, DISPLAY_DEGREES_PER_S, N_X, SignalInfo
from .wind import BoundaryLayerWind, ConstantWind, Dryden, Gust, Wind

TOUR_CONDITION = WingsLevel(V=45.0, H=609.6)
"""The tour's flight condition: FDC's cruise case cr4520 (45 m/s, 2000 ft, wings level, γ = 0,
flaps up, 1800 RPM)."""
TOUR_DOUBLET = doublet(math.radians(2.0), 1.0, 2.0)
"""The tour's input: an elevator doublet of ±2° over 2 s starting at t = 1 s."""
CALM_LIMITS = (10.0, 5.0)
"""Largest |yf| (off the centreline) and |d_gs| (off the glide path) [m] 60 m above the threshold, calm air."""
DISTURBED_LIMITS = (20.0, 10.0)
"""Largest |yf| and |d_gs| [m] 60 m above the threshold with turbulence or ILS noise."""


class _InputFile(click.Path):
    """A file that a command reads: it must exist and be a regular file (not a FIFO, a device or a folder).

    Checked before any computation, so that a FIFO never blocks and a device such as ``/dev/zero`` is
    never read; the library's readers refuse them too (`beaver_cas._files.read_regular_file`).
    """

    def __init__(self) -> None:
        super().__init__(exists=True, dir_okay=False, path_type=Path)

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Path:
        path = Path(super().convert(value, param, ctx))
        try:
            kind = not_regular(os.stat(path).st_mode)
        except OSError as exc:  # removed since click looked
            self.fail(f"{str(path)!r}: {exc.strerror or exc}", param, ctx)
        if kind is not None:
            self.fail(f"{str(path)!r} is {kind}, not a regular file", param, ctx)
        return path


_aircraft_option = click.option(
    "--aircraft",
    "aircraft_path",
    type=_InputFile(),
    default=None,
    help="Aircraft data file (TOML, layout of the bundled beaver.toml); the Beaver by default.",
)


class _OutputPath(click.Path):
    """A file (or, with ``folder=True``, a folder) that a command writes, checked before any computation.

    The folder it goes in (for a folder to create: its nearest existing parent) must exist and be
    writable; with ``plot=True`` the suffix must be a file type matplotlib writes.
    """

    def __init__(self, *, folder: bool = False, plot: bool = False) -> None:
        super().__init__(file_okay=not folder, dir_okay=folder, writable=True, path_type=Path)
        self.folder = folder
        self.plot = plot

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Path:
        if isinstance(value, str) and not value.strip():
            self.fail(f"{value!r} is empty: give a {'folder' if self.folder else 'file'} name", param, ctx)
        if not self.folder and isinstance(value, str) and value.endswith(("/", os.sep)):
            self.fail(f"{value!r} names a folder: give a file name", param, ctx)
        path = Path(super().convert(value, param, ctx))
        base = path if self.folder else path.parent
        while self.folder and not base.exists():
            base = base.parent
        if not base.is_dir():
            problem = "is a file, not a folder" if base.exists() else "does not exist"
            self.fail(f"{str(path)!r}: {str(base)!r} {problem}", param, ctx)
        if not os.access(base, os.W_OK | os.X_OK):
            self.fail(f"{str(path)!r}: the folder {str(base)!r} is not writable", param, ctx)
        if self.plot:
            from matplotlib.backend_bases import FigureCanvasBase

            kinds = FigureCanvasBase.get_supported_filetypes()
            if path.suffix.lower().lstrip(".") not in kinds:
                self.fail(f"{str(path)!r}: the suffix {path.suffix!r} is not a plot file type; valid: "
                          f"{', '.join('.' + k for k in sorted(kinds))}", param, ctx)  # fmt: skip
        return path


def _one_line(exc: BaseException) -> str:
    """The message of ``exc`` on one line (its type name if it has none)."""
    return " ".join(str(exc).split()) or type(exc).__name__


def _shown(value: object) -> str:
    """An option value as the user typed it: several values of a repeated option separated by spaces."""
    if value is None:
        return ""
    return " ".join(map(str, value)) if isinstance(value, tuple) else str(value)


def _param(ctx: click.Context, name: str) -> click.Parameter:
    return next(p for p in ctx.command.params if p.name == name)


def _bad(name: str, message: str) -> click.BadParameter:
    """A usage error (exit 2) naming the option whose Python name is ``name`` and the value it was given."""
    ctx = click.get_current_context()
    shown = _shown(ctx.params.get(name))
    return click.BadParameter(message if shown in message else f"{shown}: {message}", ctx, _param(ctx, name))


@contextmanager
def _user_value(name: str) -> Iterator[None]:
    """Report a ``ValueError``, ``TypeError`` or ``OSError`` as a bad value of option ``name``.

    ``name`` is the option's Python name (e.g. ``'trim_file'``); the error exits 2 with one line naming
    the option, e.g. for a file that cannot be read.
    """
    try:
        yield
    except (ValueError, TypeError, OSError) as exc:
        raise _bad(name, _one_line(exc)) from exc


def _model(aircraft_path: Path | None) -> BeaverModel:
    with _user_value("aircraft_path"):
        return BeaverModel(Aircraft.from_toml(aircraft_path) if aircraft_path else None)


def _signal_table(title: str, infos: tuple[SignalInfo, ...], values: np.ndarray | None = None) -> Table:
    table = Table(title=title, title_justify="left")
    for col in ("name", "unit", "description") + (("value",) if values is not None else ()):
        table.add_column(col, justify="right" if col == "value" else "left", no_wrap=col != "description")
    for i, info in enumerate(infos):
        row = [info.name, info.unit, info.description]
        if values is not None:
            row.append(f"{values[i] + 0.0:.6g}")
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


_FIELD_OPTIONS = {
    "inputs": "input_specs", "turn": "turn_deg", "bank_max": "bank_max_deg", "seeds": "runs", "signals": "signal_list"
}
"""Option (Python name) of each library argument whose name differs (flight-condition fields: `ConditionOption`)."""
_USER_ERRORS = (
    TrimFileError, AircraftDataError, LinearModelFileError, BatchFileError, ModelInputError, AircraftMismatchError
)
"""The library's errors, besides `ParameterError`, that are a user's mistake (exit 2)."""
_NEEDS = (("seed", ("turbulence", "ils_noise")),)
"""(option, the options of which at least one must be given, or it would be ignored); those of the
flight-condition fields are `ConditionOption.needs`."""
_DEGREES = {"rad": "deg", "rad/s": "deg/s"}
"""Units of the fields whose options take degrees, and the unit on the command line."""
_LIMITED = ("df", "n", "pz")
"""The common condition fields that the aircraft's limits bound too (`Limits.input_bounds`, `_check_settings`)."""
_COMMON_DEFAULTS = {"V": 45.0, "H": 0.0}
"""Command-line defaults of the common condition fields that have none in `Condition` [m/s, m]."""


class ConditionOption(click.Option):
    """A trim option generated from a field of a flight condition (see `condition_options`).

    ``kind`` is the condition class whose own field it is (None for a common field of `Condition`),
    ``field`` the field's name, ``needs`` the Python names of the options of which one must be given
    for it to act. An option whose name ends in ``-deg`` takes degrees.
    """

    def __init__(self, param_decls: list[str], *, kind: type[Condition] | None, field: str,
                 needs: tuple[str, ...] = (), **attrs: Any) -> None:  # fmt: skip
        super().__init__(param_decls, **attrs)
        self.kind = kind
        self.field = field
        self.needs = needs

    def field_value(self, value: Any) -> Any:
        """The field's value (radians for an option in degrees) of the option's value ``value``."""
        return math.radians(value) if self.opts[0].endswith("-deg") else value


def _condition_option(kind: type[Condition] | None, field: dataclasses.Field[Any], where: str,
                      names: Mapping[str, str]) -> ConditionOption:  # fmt: skip
    """The option of ``field`` (named ``where`` in errors) of condition class ``kind`` (None: a common field).

    ``names`` are the options (Python names) of the fields of ``kind`` that declare one.
    """
    option, unit = field.metadata["option"], field.metadata.get("unit")
    if (unit in _DEGREES) != option.endswith("-deg"):
        raise ParameterTypeError(where, option, f"{where}: its option --{option} must end in -deg exactly when the "
                                 "field is in rad or rad/s (the option takes degrees), but the field is in "
                                 f"{unit or 'no unit'}")
    missing = [n for n in field.metadata["needs"] if n not in names]
    if missing:
        raise ParameterTypeError(where, missing, f"{where} needs {', '.join(missing)}, which declare no option: "
                                 f"valid: {', '.join(names)}")
    attrs: dict[str, Any] = {"default": None}
    if "choices" in field.metadata:
        attrs.update(type=click.Choice(field.metadata["choices"]), help=f"{field.metadata['help']}. "
                     f"Default: {field.default}.")  # fmt: skip
    else:
        attrs.update(type=float, help=f"{field.metadata['help']} [{_DEGREES.get(unit, unit)}]{_range_text(field)}.")
    if kind is None:
        default = _COMMON_DEFAULTS.get(field.name, field.default)
        if default is not None:
            attrs.update(default=math.degrees(default) if unit in _DEGREES else default, show_default=True)
    return ConditionOption([f"--{option}", option.replace("-", "_")], kind=kind, field=field.name,
                           needs=tuple(names[n] for n in field.metadata["needs"]), **attrs)  # fmt: skip


def _range_text(field: dataclasses.Field[Any]) -> str:
    """The valid range of a condition field as its option's help states it (in degrees for an angle), or ''."""
    interval = field_range(field)
    if interval is None:
        return ""
    scale = math.degrees(1.0) if field.metadata["unit"] in _DEGREES else 1.0
    shown = Interval(interval.lo * scale, interval.hi * scale, "", interval.open_lo, interval.open_hi)
    return f", within {shown}{' and the aircraft limits' if field.name in _LIMITED else ''}"


def _condition_text(condition: Condition) -> str:
    """A flight condition as the command line echoes it: like ``str(condition)``, angles in degrees."""
    parts = []
    for field in dataclasses.fields(condition):
        value = getattr(condition, field.name)
        if value is None:
            continue
        unit = field.metadata.get("unit")
        if isinstance(value, float) and unit in _DEGREES:
            parts.append(f"{field.name}={math.degrees(value):.6g} {_DEGREES[unit]}")
        else:
            parts.append(f"{field.name}={value:.6g}" if isinstance(value, float) else f"{field.name}={value!r}")
    return f"{type(condition).__name__}({', '.join(parts)})"


def condition_options() -> list[ConditionOption]:
    """The trim options, from the fields' declarations: the common ones, then those of each class in `CONDITION_TYPES`.

    A class gets an option for each of its own fields that declares one (``option`` in the field's
    metadata); its `Condition.from_options` builds the condition. Raises `ParameterTypeError` (a
    ``TypeError`` naming the field, e.g. ``'WingLow.bank'``) for a declaration
    the command line cannot take: an option two fields declare, a ``-deg`` option of a field not in
    rad or rad/s (or an angle's option without it), or ``needs`` naming a field without an option.
    """
    options: list[ConditionOption] = []
    owners: dict[str, str] = {}
    for kind in (None, *CONDITION_TYPES.values()):
        fields = dataclasses.fields(Condition) if kind is None else kind.own_fields()
        declared = [f for f in fields if f.metadata.get("option") is not None]
        names = {f.name: f.metadata["option"].replace("-", "_") for f in declared}
        for field in declared:
            where = f"{(kind or Condition).__name__}.{field.name}"
            option = _condition_option(kind, field, where, names)
            if option.opts[0] in owners:
                raise ParameterTypeError(where, option.opts[0], f"{where}: the option {option.opts[0]} is already "
                                         f"that of {owners[option.opts[0]]}")
            owners[option.opts[0]] = where
            options.append(option)
    return options


def _given(ctx: click.Context, name: str) -> bool:
    """Whether the user gave option ``name`` (its Python name), rather than it taking its default."""
    return ctx.get_parameter_source(name) not in (None, ParameterSource.DEFAULT, ParameterSource.DEFAULT_MAP)


def _refuse_ignored_options(ctx: click.Context) -> None:
    """A usage error for options that the chosen mode would ignore (given explicitly, not defaults)."""
    conditions = [p for p in ctx.command.params if isinstance(p, ConditionOption)]
    if _given(ctx, "trim_file"):
        ignored = [p.opts[0] for p in conditions if _given(ctx, p.name)]  # type: ignore[arg-type]
        if ignored:
            raise click.UsageError(f"--trim takes the flight condition from the file, so {', '.join(ignored)} would "
                                   "be ignored: drop them, or drop --trim to trim a new condition", ctx)
    for name, needed in (*_NEEDS, *((p.name, p.needs) for p in conditions if p.needs)):
        present = [n for n in needed if any(p.name == n for p in ctx.command.params)]
        if _given(ctx, name) and present and not any(_given(ctx, n) for n in present):
            option = _param(ctx, name).opts[0]
            other = " or ".join(_param(ctx, n).opts[0] for n in present)
            raise click.UsageError(f"{option} only acts together with {other}: give {other} too, or drop {option}", ctx)


def _option_of(ctx: click.Context, parameter: str) -> str | None:
    """The option (Python name) of the command that gave the library's argument ``parameter``, if any.

    ``parameter`` is a `ParameterError`'s: a flight-condition field (``'WingsLevel.V'``) is the option
    generated from it (`ConditionOption`); another argument (``'t_final'``, ``"inputs['de']"``) is the
    option of the same name or of `_FIELD_OPTIONS`.
    """
    owner, _, field = parameter.split("[", 1)[0].rpartition(".")
    names = {p.name for p in ctx.command.params}
    fields = [p.name for p in ctx.command.params if _is_option_of(p, owner, field)]
    return next((n for n in (*fields, field, _FIELD_OPTIONS.get(field)) if n in names), None)


def _is_option_of(param: click.Parameter, owner: str, field: str) -> bool:
    """Whether ``param`` is the option of the field ``field`` of the condition class named ``owner``."""
    if not isinstance(param, ConditionOption) or param.field != field or owner not in CONDITION_TYPES:
        return False
    return param.kind is None or param.kind.__name__ == owner


def _in_option_unit(ctx: click.Context, name: str, exc: Exception, parameter: str) -> str:
    """The message of ``exc`` (about ``parameter``, given by option ``name``), in degrees for a range of a field
    whose option is in degrees."""
    param = _param(ctx, name)
    message = _one_line(exc)
    if not isinstance(param, ConditionOption) or not param.opts[0].endswith("-deg"):
        return message
    field = _condition_field(param)
    interval = field_range(field)
    typed = ctx.params.get(name)
    if interval is None or not isinstance(typed, float) or not math.isfinite(typed):
        return message
    if interval.contains(math.radians(typed)):
        return message
    unit = _DEGREES[field.metadata["unit"]]
    shown = Interval(math.degrees(interval.lo), math.degrees(interval.hi), unit, interval.open_lo, interval.open_hi)
    return f"{parameter} = {typed!r} {unit} is outside the valid range {shown}"


def _condition_field(param: ConditionOption) -> dataclasses.Field[Any]:
    """The dataclass field of a condition option."""
    return next(f for f in dataclasses.fields(param.kind or Condition) if f.name == param.field)


def _usage_error(ctx: click.Context, exc: Exception, parameter: str) -> click.UsageError:
    """A usage error of the option that gave ``parameter`` (see `_option_of`), else of the command."""
    name = _option_of(ctx, parameter)
    if name is None:
        return click.UsageError(_one_line(exc), ctx)
    return _bad(name, _in_option_unit(ctx, name, exc, parameter))


def _show_warning(message: Warning | str, category: type[Warning], filename: str, lineno: int,
                  file: object = None, line: str | None = None) -> None:  # fmt: skip
    """Print a warning as one line on stderr (no source line)."""
    click.echo(f"Warning: {category.__name__}: {message}", err=True)


class _Command(click.Command):
    """A command that reports a user's mistake as one line and an exit status, never as a traceback.

    Before it runs, options that the chosen mode would ignore are refused. The library's refusals of a
    value, `ParameterError` and `ParameterTypeError`, are usage errors (exit 2) naming the option that
    gave the parameter (`_option_of`), in degrees for an option in degrees; so are a bad file and a
    point outside the model's domain (`_USER_ERRORS`). Any other beaver_cas error (a condition that
    cannot be trimmed, an optimisation that fails) and a failed write exit 1. Any other exception, a
    plain ``ValueError`` or ``TypeError`` included, is a bug and keeps its traceback. Warnings print as
    one line.
    """

    def invoke(self, ctx: click.Context) -> Any:
        _refuse_ignored_options(ctx)
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            try:
                return super().invoke(ctx)
            except (ParameterError, ParameterTypeError) as exc:
                raise _usage_error(ctx, exc, exc.parameter) from exc
            except _USER_ERRORS as exc:
                raise click.UsageError(_one_line(exc), ctx) from exc
            except TrimError as exc:
                message = _one_line(exc).replace(str(exc.condition), _condition_text(exc.condition))
                raise click.ClickException(f"TrimError: {message}") from exc
            except BeaverError as exc:
                raise click.ClickException(f"{type(exc).__name__}: {_one_line(exc)}") from exc
            except OSError as exc:
                raise click.ClickException(_one_line(exc)) from exc


class _Group(click.Group):
    """Command group whose commands are `_Command`: user mistakes as one clean line."""

    command_class = _Command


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


def _display(name: str) -> tuple[float, str]:
    """Scale and unit to show a signal in: degrees for angles and angular rates, else SI."""
    if name in DISPLAY_DEGREES:
        return math.degrees(1.0), "deg"
    if name in DISPLAY_DEGREES_PER_S:
        return math.degrees(1.0), "deg/s"
    return 1.0, BeaverModel.signal(name).unit


def _print_trim(console: Console, point: TrimPoint, model: BeaverModel) -> None:
    """The trimmed state and inputs, angles in degrees."""
    console.print(f"Trim: {_condition_text(point.condition)}")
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


def _trim_options(func):  # type: ignore[no-untyped-def]
    """The options that define a flight condition to trim (`condition_options`, degrees where the name says so).

    They are added to the parameters ``func`` collects, as click's own option decorators do.
    """
    for option in reversed(condition_options()):
        func.__dict__.setdefault("__click_params__", []).append(option)
    return func


def condition_from_options(options: Mapping[str, Any], params: Iterable[click.Parameter]) -> Condition:
    """The flight condition that the values ``options`` of the trim options ``params`` describe.

    Parameters
    ----------
    options : option values by Python name; None for an option not given.
    params : the command's parameters; its `ConditionOption`s say which field each value is.

    The kind is the class whose own options are given (WingsLevel when none), built by its
    `Condition.from_options`; options of two kinds are a usage error.
    """
    common: dict[str, Any] = {}
    own: dict[type[Condition], dict[str, Any]] = {}
    shown: dict[type[Condition], list[str]] = {}
    for p in params:
        if not isinstance(p, ConditionOption) or options.get(p.name) is None:  # type: ignore[arg-type]
            continue
        value = p.field_value(options[p.name])  # type: ignore[index]
        if p.kind is None:
            common[p.field] = value
        else:
            own.setdefault(p.kind, {})[p.field] = value
            shown.setdefault(p.kind, []).append(p.opts[0])
    if len(own) > 1:
        kinds = " and ".join(f"{kind.__name__} ({', '.join(opts)})" for kind, opts in shown.items())
        raise click.UsageError(f"choose one kind of flight condition, not {kinds}")
    if not own:
        return WingsLevel(**common)
    ((kind, fields),) = own.items()
    return kind.from_options(common, fields)


@main.command(name="trim")
@_trim_options
@_aircraft_option
@click.option("--out", type=_OutputPath(), default=None, help="Write the trim as JSON.")
def trim_command(aircraft_path: Path | None, out: Path | None, **options: object) -> None:
    """Trim a flight condition and print the result (angles in degrees).

    Newton's method on the exact model graph solves the trim; IPOPT on the same graph is the fallback
    when Newton does not converge within the bounds.
    """
    m = _model(aircraft_path)
    point = _point(m, None, options)
    _print_trim(Console(), point, m)
    if out is not None:
        point.save(out)
        click.echo(f"wrote {out}")


def _names(text: str | None) -> list[str] | str | None:
    if text is None:
        return None
    parts = [t.strip() for t in text.split(",") if t.strip()]
    return parts[0] if len(parts) == 1 and parts[0] in ("fdc", *_SUBSYSTEM_NAMES) else parts


_SUBSYSTEM_NAMES = ("symmetric", "symmetric+H", "asymmetric", "asymmetric+psi")


@main.command(name="linearize")
@click.option("--trim", "trim_file", type=_InputFile(), default=None,
              help="Operating point: a trim file from `beaver-cas trim --out`. Otherwise the trim options below "
                   "define a condition that is trimmed first.")
@click.option("--states", default=None, help="Comma-separated states, or symmetric, symmetric+H, asymmetric, "
              f"asymmetric+psi. Default: all {N_X}.")
@click.option("--inputs", default=None, help="Comma-separated inputs. Default: all (or the subsystem's).")
@click.option("--outputs", default=None, help="Comma-separated outputs (states or model outputs), or fdc.")
@click.option("--out", type=_OutputPath(), default=None, help="Save the model (.npz).")
@click.option("--plot", type=_OutputPath(plot=True), default=None, help="Save a pole plot (PNG).")
@_trim_options
@_aircraft_option
def linearize_command(
    aircraft_path: Path | None, trim_file: Path | None, states: str | None, inputs: str | None,
    outputs: str | None, out: Path | None, plot: Path | None, **options: object,
) -> None:  # fmt: skip
    """Linearise at a trim (exact Jacobians) and print the sizes and the modes."""
    m = _model(aircraft_path)
    console = Console()
    point = _point(m, trim_file, options)
    sys = linearize_model(point, _names(states), _names(inputs), _names(outputs), model=m)  # type: ignore[arg-type]
    console.print(f"Operating point: {_condition_text(point.condition)}")
    console.print(f"A {sys.A.shape}, B {sys.B.shape}, C {sys.C.shape}, D {sys.D.shape}")
    console.print(f"states:  {', '.join(sys.state_labels)}")
    console.print(f"inputs:  {', '.join(sys.input_labels)}")
    console.print(f"outputs: {', '.join(sys.output_labels)}")
    found = modes(sys)
    console.print(str(found), soft_wrap=True, markup=False, highlight=False)
    if out is not None:
        save_linear(sys, out, point)
        console.print(f"wrote {out}")
    if plot is not None:
        import matplotlib

        matplotlib.use("Agg")
        found.plot().figure.savefig(plot, dpi=120)
        console.print(f"wrote {plot}")


def _inputs(input_specs: tuple[str, ...]) -> dict[str, Signal]:
    """The input signals of the ``--input`` option values by name; two values for one input add up."""
    signals: dict[str, Signal] = {}
    with _user_value("input_specs"):
        for spec in input_specs:
            name, sig = parse(spec)
            signals[name] = signals[name] + sig if name in signals else sig
    return signals


def _wind(option: str, text: str, kind: type[Wind]) -> Wind:
    """The wind of a ``SPEED@FROM_DEG`` value (m/s, from degrees) of the option whose Python name is ``option``."""
    try:
        speed, direction = (float(v) for v in text.split("@"))
    except ValueError as exc:
        raise ParameterError(option, text, f"{text!r}: expected SPEED@FROM_DEG, e.g. 10@270") from exc
    return kind(speed, direction)  # type: ignore[call-arg]


def _gust(text: str) -> Gust:
    """The gust of an ``AMP@START[:LENGTH[:AXIS]]`` value of ``--gust``."""
    match = re.fullmatch(r"\s*([-+0-9.eE]+)\s*@\s*([-+0-9.eE]+)\s*(?::\s*([-+0-9.eE]+)\s*)?(?::\s*(\w+)\s*)?", text)
    if match is None:
        raise ParameterError("gust_specs", text, f"{text!r}: expected AMP@START[:LENGTH[:AXIS]], e.g. 3@5 or 3@5:120:w")
    amplitude, start, length, axis = match.groups()
    return Gust(float(amplitude), float(length) if length else 120.0, float(start), axis or "w")


def _print_run(console: Console, result: SimResult) -> None:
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


def _refuse_stopped(result: SimResult, written: list[Path]) -> None:
    """Exit 1 with the reason if the run stopped early (diverged or left the model's range)."""
    if result.stopped:
        files = ", ".join(map(str, written))
        kept = f"; {files} {'holds' if len(written) == 1 else 'hold'} the run up to there" if written else ""
        raise click.ClickException(f"the run stopped early: {result.stopped}{kept}")


def _check_grid(t_final: float, dt: float) -> None:
    """Refuse, before any computation, a --t-final or --dt that is not a positive number, or a --dt > --t-final."""
    with _user_value("t_final"):
        require_finite("t_final", t_final, positive=True)
    with _user_value("dt"):
        require_finite("dt", dt, positive=True)
    if dt > t_final:
        raise _bad("dt", f"{dt!r} s is longer than --t-final {t_final!r} s")


@main.command(name="simulate")
@click.option("--trim", "trim_file", type=_InputFile(), default=None,
              help="Initial trim (a file from `beaver-cas trim --out`); otherwise the trim options define one.")
@click.option("--t-final", type=float, default=60.0, show_default=True, help="End time [s].")
@click.option("--dt", type=float, default=0.01, show_default=True, help="Output spacing [s].")
@click.option("--input", "input_specs", multiple=True, metavar="NAME=KIND:AMP[deg]:START[:DURATION]",
              help="Input deviation, e.g. de=doublet:2deg:1:2 (kinds: step, pulse, doublet, ramp, sine, 3211). "
                   "Repeatable.")
@click.option("--wind", "wind_spec", default=None, metavar="SPEED@FROM_DEG", help="Constant wind, e.g. 10@270.")
@click.option("--shear", "shear_spec", default=None, metavar="SPEED@FROM_DEG",
              help="Boundary-layer wind with this speed at 9.14 m (30 ft).")
@click.option("--turbulence", type=float, default=None, help="Dryden turbulence with this sigma [m/s] (L = 150 m).")
@click.option("--gust", "gust_specs", multiple=True, metavar="AMP@START[:LENGTH[:AXIS]]",
              help="MIL-F-8785C (1 - cos) gust: amplitude [m/s] from START [s] over LENGTH [m] (default 120) along "
                   "AXIS (u, v, w, north, east, down; default w), e.g. 3@5. Repeatable.")
@click.option("--ils-noise", is_flag=True, help="Fly with the default ILS (bc.ILS()) and ILS noise (the NASA model); "
              "its signals become columns of --csv.")
@click.option("--no-limits", is_flag=True, help="Do not hold the controls within the aircraft's limits.")
@click.option("--method", type=click.Choice(["rk4", "cvodes"]), default="rk4", show_default=True,
              help="Fixed-step RK4 as compiled C (fast) or CVODES (the accurate reference).")
@click.option("--seed", type=int, default=None, help="Seed of the turbulence and ILS noise.")
@click.option("--xfix", default=None, help="States to hold: symmetric, asymmetric, V or comma-separated names.")
@click.option("--plot", type=_OutputPath(plot=True), default=None, help="Save the plot (PNG).")
@click.option("--csv", "csv_path", type=_OutputPath(), default=None,
              help="Save the time histories (CSV, columns with units).")
@_trim_options
@_aircraft_option
def simulate_command(
    aircraft_path: Path | None, trim_file: Path | None, t_final: float, dt: float, input_specs: tuple[str, ...],
    wind_spec: str | None, shear_spec: str | None, turbulence: float | None, gust_specs: tuple[str, ...],
    ils_noise: bool, no_limits: bool, method: str, seed: int | None, xfix: str | None,
    plot: Path | None, csv_path: Path | None, **options: object,
) -> None:  # fmt: skip
    """Simulate the nonlinear model from a trim and summarise the run.

    Exits 1, after writing the requested files, if the run stops early (diverged or left the model's range).
    """
    _check_grid(t_final, dt)
    signals = _inputs(input_specs)
    winds: list[Wind] = []
    for option, spec, kind in (("wind_spec", wind_spec, ConstantWind), ("shear_spec", shear_spec, BoundaryLayerWind)):
        if spec is not None:
            with _user_value(option):
                winds.append(_wind(option, spec, kind))
    with _user_value("gust_specs"):
        winds += [_gust(spec) for spec in gust_specs]
    with _user_value("turbulence"):
        turb = Dryden(sigma=turbulence) if turbulence is not None else None
    m = _model(aircraft_path)
    console = Console()
    point = _point(m, trim_file, options)
    held = _names(xfix) if xfix not in ("symmetric", "asymmetric", "V") else xfix
    result = simulate(point, t_final, signals, dt=dt, wind=winds or None, turbulence=turb, xfix=held, seed=seed,
                      model=m, nav=ILS() if ils_noise else None, ils_noise=ils_noise, limits=not no_limits,
                      method=method)  # fmt: skip
    console.print(f"Initial trim: {_condition_text(point.condition)}")
    _print_run(console, result)
    written: list[Path] = []
    if plot is not None:
        result.plot(str(plot))
        written.append(plot)
    if csv_path is not None:
        result.to_frame().to_csv(csv_path)
        written.append(csv_path)
    for path in written:
        console.print(f"wrote {path}")
    _refuse_stopped(result, written)


@main.command(name="batch")
@click.option("--trim", "trim_file", type=_InputFile(), default=None,
              help="Initial trim (a file from `beaver-cas trim --out`); otherwise the trim options define one.")
@click.option("--t-final", type=float, default=60.0, show_default=True, help="End time of every run [s].")
@click.option("--dt", type=float, default=0.1, show_default=True, help="Output spacing [s].")
@click.option("--turbulence", type=float, default=None, help="Dryden turbulence with this sigma [m/s] (L = 150 m).")
@click.option("--wind", "wind_spec", default=None, metavar="SPEED@FROM_DEG", help="Constant wind, e.g. 10@270.")
@click.option("--input", "input_specs", multiple=True, metavar="NAME=KIND:AMP[deg]:START[:DURATION]",
              help="Input deviation of every run, e.g. de=doublet:2deg:1:2. Repeatable.")
@click.option("--runs", type=click.IntRange(min=1), default=100, show_default=True,
              help="Number of runs, seeded --first-seed, --first-seed + 1, ...")
@click.option("--first-seed", type=click.IntRange(min=0), default=1, show_default=True, help="Seed of the first run.")
@click.option("--signals", "signal_list", default=None,
              help="Comma-separated signals to keep (default: every state, input and output).")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Run on this Dask scheduler, e.g. tcp://host:8786.")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Run on a local Dask cluster of this many worker processes.")
@click.option("--chunk", type=click.IntRange(min=1), default=CHUNK, show_default=True, help="Runs per task.")
@click.option("--out", type=_OutputPath(), required=True, help="Save the runs (Parquet, one long table).")
@_trim_options
@_aircraft_option
def batch_command(
    aircraft_path: Path | None, trim_file: Path | None, t_final: float, dt: float, turbulence: float | None,
    wind_spec: str | None, input_specs: tuple[str, ...], runs: int, first_seed: int, signal_list: str | None,
    scheduler: str | None, workers: int | None, chunk: int, out: Path, **options: object,
) -> None:  # fmt: skip
    """Monte Carlo: many seeded runs from one trim, here or on a Dask cluster, saved as Parquet.

    Runs that stop early are rows of the file with their reason; the summary counts them.
    """
    if scheduler is not None and workers is not None:
        raise click.UsageError("--scheduler and --workers both given: use a running cluster or start a local one")
    _check_grid(t_final, dt)
    signals = _inputs(input_specs)
    winds = None
    if wind_spec is not None:
        with _user_value("wind_spec"):
            winds = _wind("wind_spec", wind_spec, ConstantWind)
    with _user_value("turbulence"):
        turb = Dryden(sigma=turbulence) if turbulence is not None else None
    keep = _names(signal_list) if signal_list is not None else None
    m = _model(aircraft_path)
    point = _point(m, trim_file, options)
    console = Console()
    with _cluster(scheduler, workers) as client:
        result = simulate_batch(point, t_final, seeds=list(range(first_seed, first_seed + runs)), inputs=[signals],
                                dt=dt, wind=winds, turbulence=turb, model=m, signals=keep, client=client, chunk=chunk,
                                progress=True)  # fmt: skip
    result.to_parquet(out)
    console.print(f"Initial trim: {_condition_text(point.condition)}")
    table = Table()
    for col in ("status", "cause", "runs"):
        table.add_column(col, justify="right" if col == "runs" else "left")
    for row in result.summary().itertuples(index=False):
        table.add_row(row.status, row.cause, str(row.runs))
    console.print(table)
    click.echo(f"wrote {out} ({len(result)} runs)")


@contextmanager
def _cluster(scheduler: str | None, workers: int | None) -> Iterator[Any]:
    """A Dask client of the scheduler at ``scheduler``, of a local cluster of ``workers`` processes, or None."""
    if scheduler is None and workers is None:
        yield None
        return
    from distributed import Client, LocalCluster

    if scheduler is not None:
        with _user_value("scheduler"), Client(scheduler, timeout="10s") as client:
            yield client
        return
    with (LocalCluster(n_workers=workers, processes=True, threads_per_worker=1, dashboard_address=None) as cluster,
          Client(cluster) as client):  # fmt: skip
        yield client


def _point(m: BeaverModel, trim_file: Path | None, options: dict) -> TrimPoint:
    """The operating point: a trim file, or the trim of the condition the options describe."""
    if trim_file is not None:
        with _user_value("trim_file"):
            return TrimPoint.load(trim_file, m)
    params = click.get_current_context().command.params
    condition = condition_from_options(options, params)
    _check_settings(condition, m, params)
    return trim(condition, m)


def _check_settings(condition: Condition, m: BeaverModel, params: Iterable[click.Parameter]) -> None:
    """Refuse, in the option's unit, a flap, engine-speed or manifold-pressure setting beyond the aircraft's limits.

    `trim` refuses them too (in SI units); this names the option and speaks its unit before any solve.
    """
    bounds = m.aircraft.limits.input_bounds()
    for p in params:
        if not isinstance(p, ConditionOption) or p.kind is not None or p.field not in _LIMITED:
            continue
        value = getattr(condition, p.field)
        lo, hi = bounds[p.field]
        if value is None or lo <= value <= hi:
            continue
        unit = _condition_field(p).metadata["unit"]
        scale, shown = (math.degrees(1.0), _DEGREES[unit]) if p.opts[0].endswith("-deg") else (1.0, unit)
        where = f"{type(condition).__name__}.{p.field} = {click.get_current_context().params[p.name]!r} {shown}"
        raise _bad(p.name, f"{where} is outside the aircraft's limits [{lo * scale:g}, {hi * scale:g}] {shown}")


@main.command(name="codegen")
@click.option("--out", type=_OutputPath(folder=True), required=True, help="Folder to write.")
@click.option("--functions", default=",".join(FUNCTIONS), show_default=True,
              help=f"Comma-separated functions to export ({', '.join(FUNCTIONS)}).")
@click.option("--prefix", default=DEFAULT_PREFIX, show_default=True,
              help="Start of every generated C symbol (letters, digits, _; '' for the bare names).")
@_aircraft_option
def codegen_command(out: Path, functions: str, prefix: str, aircraft_path: Path | None) -> None:
    """Export the model as dependency-free C99 (CasADi CodeGenerator) with an example and README.

    With ``step``, the example main.c starts from the trim of 45 m/s, 609.6 m (2000 ft), wings level.
    """
    m = _model(aircraft_path)
    names = [f.strip() for f in functions.split(",") if f.strip()]
    point = trim(EXAMPLE_CONDITION, m) if "step" in names else None
    paths = export(out, m, names, prefix=prefix, point=point)
    for role, path in paths.items():
        click.echo(f"wrote {path} ({role})")
    if "example" in paths:
        click.echo(f"build: cd {out} && gcc -O2 *.c -lm -o beaver && ./beaver")
    else:
        click.echo(f"build: cd {out} && gcc -O2 -shared -fPIC beaver.c -lm -o libbeaver.so")


def _approach_plot(res: ApproachResult, ils: ILS, limits: tuple[float, float], t_gate: float, path: Path) -> None:
    """Ground track, vertical profile with the glide path, and the deviations, against the distance along the runway."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    xf, yf, hf, d_gs = (res.y[n] for n in ("xf", "yf", "hf", "d_gs"))
    fig, (track, profile, deviation) = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    track.plot(xf, yf, lw=1.3, label="aircraft")
    track.axhline(0.0, color="k", lw=0.8, ls="--", label="runway centreline")
    for t, name in res.events:
        at = (np.interp(t, res.t, xf), np.interp(t, res.t, yf))
        track.plot(*at, "o", ms=5, label=f"{name} at {t:.0f} s")
    track.set_ylabel("yf, right of the centreline [m]")
    track.set_title("Ground track", fontsize=10)
    gs_line = np.array([xf.min(), ils.gs_distance])
    profile.plot(xf, hf, lw=1.3, label="aircraft")
    profile.plot(gs_line, (ils.gs_distance - gs_line) * math.tan(abs(ils.gamma_gs)), "k--", lw=0.8,
                 label=f"glide path ({math.degrees(abs(ils.gamma_gs)):.3g}°, from the GS antenna)")  # fmt: skip
    profile.axhline(GATE_HEIGHT, color="tab:red", lw=0.8, ls=":", label=f"{GATE_HEIGHT:g} m gate")
    profile.set_ylabel("hf, above the threshold [m]")
    profile.set_title("Vertical profile", fontsize=10)
    deviation.plot(xf, yf, lw=1.3, label="yf, right of the centreline")
    deviation.plot(xf, d_gs, lw=1.3, label="d_gs, above the glide path")
    for limit, color in zip(limits, ("tab:blue", "tab:orange")):
        deviation.axhspan(-limit, limit, color=color, alpha=0.08)
    if math.isfinite(t_gate):
        deviation.axvline(np.interp(t_gate, res.t, xf), color="tab:red", lw=0.8, ls=":",
                          label=f"{GATE_HEIGHT:g} m gate")  # fmt: skip
    deviation.set_ylim(-3 * max(limits), 3 * max(limits))
    deviation.set_ylabel("deviation [m]")
    deviation.set_xlabel("xf, along the runway from the threshold [m]")
    deviation.set_title(f"Deviations (bands: the limits ±{limits[0]:g} m, ±{limits[1]:g} m at the gate)", fontsize=10)
    for ax in (track, profile, deviation):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(str(path), dpi=110)
    plt.close(fig)


@main.command(name="approach")
@click.option("--intercept-deg", type=float, default=30.0, show_default=True,
              help="Intercept heading, right of the runway heading [deg].")
@click.option("--turbulence", type=float, default=None, help="Dryden turbulence with this sigma [m/s] (L = 150 m).")
@click.option("--ils-noise", is_flag=True, help="ILS noise on the localiser and glideslope (NASA CR-2022).")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="Seed of the turbulence and ILS noise.")
@click.option("--plot", type=_OutputPath(plot=True), default=None,
              help="Save the ground track, vertical profile and deviations (PNG).")
@click.option("--csv", "csv_path", type=_OutputPath(), default=None,
              help="Save the time histories of the approach (CSV, columns with units).")
def approach_command(intercept_deg: float, turbulence: float | None, ils_noise: bool, seed: int, plot: Path | None,
                     csv_path: Path | None) -> None:  # fmt: skip
    """The automatic ILS approach: LOC and GS armed, captured and tracked down to 15 m above the threshold.

    The Beaver starts trimmed at 45 m/s, 8 km before the threshold, 400 m above it and 800 m left of
    the centreline. Prints the mode changes and the deviations 60 m above the threshold against the
    limits (10 m off the centreline, 5 m off the glide path; 20 m and 10 m with turbulence or ILS
    noise). Exits 1, after writing the requested files, if the approach did not come down to the threshold.
    """
    with _user_value("intercept_deg"):
        require_finite("intercept_deg", intercept_deg)
    with _user_value("turbulence"):
        turb = Dryden(sigma=turbulence) if turbulence is not None else None
    res = ils_approach(intercept_heading_deg=intercept_deg, turbulence=turb, ils_noise=ils_noise, seed=seed)
    metrics = approach_metrics(res)
    limits = DISTURBED_LIMITS if turb is not None or ils_noise else CALM_LIMITS
    console = Console()
    events = Table(title="Mode changes", title_justify="left")
    events.add_column(escape("t [s]"), justify="right")
    events.add_column("event")
    for t, name in res.events:
        events.add_row(f"{t:.2f}", name)
    events.add_row(f"{res.t[-1]:.2f}", f"end: {res.stopped or 'the end of the run'}")
    console.print(events)
    if math.isnan(metrics["t_60"]):
        console.print(f"did not come down to {GATE_HEIGHT:g} m above the threshold")
    else:
        gate = Table(title=f"At {GATE_HEIGHT:g} m above the threshold (t = {metrics['t_60']:.2f} s)",
                     title_justify="left")  # fmt: skip
        for col in ("deviation", "value [m]", "limit [m]", "verdict"):
            gate.add_column(escape(col), justify="left" if col in ("deviation", "verdict") else "right")
        for label, key, limit in (("yf, right of the centreline", "yf_60", limits[0]),
                                  ("d_gs, above the glide path", "d_gs_60", limits[1])):  # fmt: skip
            value = metrics[key]
            gate.add_row(label, f"{value:+.2f}", f"±{limit:g}", "within" if abs(value) <= limit else "OUTSIDE")
        console.print(gate)
    written: list[Path] = []
    if plot is not None:
        _approach_plot(res, ILS(), limits, metrics["t_60"], plot)
        written.append(plot)
    if csv_path is not None:
        res.run.to_frame().iloc[: res.t.size].to_csv(csv_path)
        written.append(csv_path)
    for path in written:
        console.print(f"wrote {path}")
    if not metrics["completed"]:
        files = ", ".join(map(str, written))
        kept = f"; {files} {'holds' if len(written) == 1 else 'hold'} the run up to there" if written else ""
        raise click.ClickException(f"the approach did not come down to the threshold: "
                                   f"{res.run.stopped or 'the run ended first'}{kept}")  # fmt: skip


@main.command(name="optimize")
@click.option("--trim", "trim_file", type=_InputFile(), default=None,
              help="Start (a file from `beaver-cas trim --out`); otherwise the trim options define one.")
@click.option("--turn-deg", type=float, default=90.0, show_default=True,
              help=f"Heading change [deg], + right; 0 < |turn| <= {math.degrees(TURN_MAX):g}.")
@click.option("--bank-max-deg", type=float, default=45.0, show_default=True,
              help=f"Largest |phi| on the way [deg]; 0 < bank < {math.degrees(BANK_MAX):g}.")
@click.option("--dh-max", "dH_max", type=float, default=10.0, show_default=True,
              help="Largest altitude excursion [m]; the end is at the start's altitude.")
@click.option("--nz-max", type=float, default=2.0, show_default=True, help="Largest load factor n_z [g].")
@click.option("--n-intervals", type=int, default=30, show_default=True, help="Grid intervals.")
@click.option("--method", type=click.Choice(METHODS), default="collocation", show_default=True,
              help="Transcription: direct collocation or multiple shooting (RK4).")
@click.option("--plot", type=_OutputPath(plot=True), default=None, help="Save the trajectory's panels (PNG).")
@click.option("--csv", "csv_path", type=_OutputPath(), default=None,
              help="Save the trajectory on its grid (CSV, columns with units).")
@_trim_options
@_aircraft_option
def optimize_command(
    aircraft_path: Path | None, trim_file: Path | None, turn_deg: float, bank_max_deg: float, dH_max: float,
    nz_max: float, n_intervals: int, method: str, plot: Path | None, csv_path: Path | None, **options: object,
) -> None:  # fmt: skip
    """Minimum-time heading change at constant altitude from a trim (IPOPT on the model graph).

    Exits 1 with IPOPT's status and the violated constraints when no optimum is found.
    """
    with _user_value("turn_deg"):
        require_range("|turn|", abs(require_finite("turn", turn_deg)), 0.0, math.degrees(TURN_MAX), "deg", open_lo=True)
    with _user_value("bank_max_deg"):
        require_range("bank_max", bank_max_deg, 0.0, math.degrees(BANK_MAX), "deg", open_lo=True, open_hi=True)
    m = _model(aircraft_path)
    point = _point(m, trim_file, options)
    traj = heading_change(point, math.radians(turn_deg), math.radians(bank_max_deg), dH_max=dH_max, nz_max=nz_max,
                          n_intervals=n_intervals, method=method, model=m)  # fmt: skip
    console = Console()
    console.print(f"Start: {_condition_text(point.condition)}")
    table = Table(title=f"Minimum-time heading change of {turn_deg:g} deg ({method}, {n_intervals} intervals)",
                  title_justify="left")  # fmt: skip
    for col in ("quantity", "value", "unit"):
        table.add_column(col, justify="right" if col == "value" else "left")
    H = traj["H"]
    for name, value, unit in (("t_final", f"{traj.t_final:.6g}", "s"), ("cost", f"{traj.cost:.6g}", ""),
                              ("iterations", str(traj.iterations), ""), ("solve_time", f"{traj.solve_time:.3g}", "s"),
                              ("status", traj.status, ""),
                              ("max |phi|", f"{math.degrees(np.abs(traj['phi']).max()):.4g}", "deg"),
                              ("max nz", f"{traj['nz'].max():.4g}", "g"),
                              ("max |H - H0|", f"{np.abs(H - H[0]).max():.4g}", "m")):  # fmt: skip
        table.add_row(name, value, unit)
    console.print(table)
    if plot is not None:
        traj.plot(str(plot), signals=("nz",))
        console.print(f"wrote {plot}")
    if csv_path is not None:
        traj.to_frame().to_csv(csv_path)
        console.print(f"wrote {csv_path}")


@main.command()
@_aircraft_option
@click.option("--plot", type=_OutputPath(plot=True), default=Path("beaver_tour.png"),
              show_default=True, help="Where to save the plot of the doublet response.")
def tour(aircraft_path: Path | None, plot: Path) -> None:
    """The main job, FDC's tour: data, trim at 45 m/s / 2000 ft, modes, an elevator doublet, its plot."""
    m = _model(aircraft_path)
    console = Console()
    for table in _data_tables(m.aircraft):
        console.print(table)
    console.print(_signal_table("States x", m.states))
    console.print(_signal_table("Inputs u", m.inputs))
    point = trim(TOUR_CONDITION, m)
    _print_trim(console, point, m)
    at_trim = m.evaluate(point.x, point.u)
    y = np.array([at_trim[name] for name in m.output_names])
    console.print(_signal_table("Outputs at the trim (SI units, radians)", m.output_signals, y))
    console.print(f"Modes of the exact linear model (all {N_X} states):")
    console.print(str(modes(linearize_model(point, model=m))), soft_wrap=True, markup=False, highlight=False)
    console.print("Elevator doublet, 2 deg for 1 s each way from t = 1 s, 60 s (CVODES):")
    run = simulate(point, 60.0, {"de": TOUR_DOUBLET}, model=m)
    _print_run(console, run)
    run.plot(str(plot))
    console.print(f"wrote {plot}")
    _refuse_stopped(run, [plot])
