"""The trim options, generated from the declarations of the flight conditions' fields, and the condition they give.

A condition class declares, in its fields' metadata, the option of each field (``option``, with
``help`` and ``needs``); `condition_options` turns the declarations of every class in
`beaver_cas.conditions.CONDITION_TYPES` into click options, so that a new condition gets its options
without touching the command line.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterable, Mapping
from typing import Any, TypeVar

import click

from .._checks import Interval
from ..conditions import CONDITION_TYPES, Condition, WingsLevel, field_range
from ..errors import ParameterTypeError

DEGREES = {"rad": "deg", "rad/s": "deg/s"}
"""Units of the fields whose options take degrees, and the unit on the command line."""
LIMITED = ("df", "n", "pz")
"""The common condition fields that the aircraft's limits bound too (`Limits.input_bounds`)."""
_COMMON_DEFAULTS = {"V": 45.0, "H": 0.0}
"""Command-line defaults of the common condition fields that have none in `Condition` [m/s, m]."""

F = TypeVar("F", bound=Callable[..., Any])


class ConditionOption(click.Option):
    """A trim option generated from a field of a flight condition (see `condition_options`).

    ``kind`` is the condition class whose own field it is (None for a common field of `Condition`),
    ``field`` the field's name, ``needs`` the Python names of the options of which one must be given
    for it to act. An option whose name ends in ``-deg`` takes degrees. ``param_decls`` (the option's
    names, e.g. ``['--V']``) and ``**attrs`` go to ``click.Option``, which refuses an unknown keyword.
    """

    def __init__(
        self,
        param_decls: list[str],
        *,
        kind: type[Condition] | None,
        field: str,
        needs: tuple[str, ...] = (),
        **attrs: Any,
    ) -> None:
        super().__init__(param_decls, **attrs)
        self.kind = kind
        self.field = field
        self.needs = needs

    @property
    def in_degrees(self) -> bool:
        """Whether the option takes degrees (the field is in rad or rad/s)."""
        return self.opts[0].endswith("-deg")

    @property
    def declaration(self) -> dataclasses.Field[Any]:
        """The dataclass field of the option."""
        return next(f for f in dataclasses.fields(self.kind or Condition) if f.name == self.field)

    def field_value(self, value: Any) -> Any:
        """The field's value (radians for an option in degrees) of the option's value ``value``."""
        return math.radians(value) if self.in_degrees else value

    def gives(self, owner: str, field: str) -> bool:
        """Whether this is the option of the field ``field`` of the condition class named ``owner``."""
        if self.field != field or owner not in CONDITION_TYPES:
            return False
        return self.kind is None or self.kind.__name__ == owner

    def in_unit(self, message: str, typed: Any, parameter: str) -> str:
        """``message``, a refusal of ``parameter`` given as ``typed``, in degrees for an option in degrees."""
        if not self.in_degrees:
            return message
        field = self.declaration
        interval = field_range(field)
        if interval is None or not isinstance(typed, float) or not math.isfinite(typed):
            return message
        if interval.contains(math.radians(typed)):
            return message
        unit = DEGREES[field.metadata["unit"]]
        shown = Interval(math.degrees(interval.lo), math.degrees(interval.hi), unit, interval.open_lo, interval.open_hi)
        return f"{parameter} = {typed!r} {unit} is outside the valid range {shown}"


def _condition_option(
    kind: type[Condition] | None, field: dataclasses.Field[Any], where: str, names: Mapping[str, str]
) -> ConditionOption:
    """The option of ``field`` (named ``where`` in errors) of condition class ``kind`` (None: a common field).

    ``names`` are the options (Python names) of the fields of ``kind`` that declare one.
    """
    option: str = field.metadata["option"]
    unit: str = field.metadata.get("unit", "")
    if (unit in DEGREES) != option.endswith("-deg"):
        raise ParameterTypeError(
            where,
            option,
            f"{where}: its option --{option} must end in -deg exactly when the "
            "field is in rad or rad/s (the option takes degrees), but the field is in "
            f"{unit or 'no unit'}",
        )
    missing = [n for n in field.metadata["needs"] if n not in names]
    if missing:
        raise ParameterTypeError(
            where, missing, f"{where} needs {', '.join(missing)}, which declare no option: valid: {', '.join(names)}"
        )
    attrs: dict[str, Any] = {"default": None}
    if "choices" in field.metadata:
        attrs.update(
            type=click.Choice(field.metadata["choices"]), help=f"{field.metadata['help']}. Default: {field.default}."
        )
    else:
        attrs.update(type=float, help=f"{field.metadata['help']} [{DEGREES.get(unit, unit)}]{_range_text(field)}.")
    if kind is None:
        default = _COMMON_DEFAULTS.get(field.name, field.default)
        if default is not None and default is not dataclasses.MISSING:
            attrs.update(default=math.degrees(default) if unit in DEGREES else default, show_default=True)
    return ConditionOption(
        [f"--{option}", option.replace("-", "_")],
        kind=kind,
        field=field.name,
        needs=tuple(names[n] for n in field.metadata["needs"]),
        **attrs,
    )


def _range_text(field: dataclasses.Field[Any]) -> str:
    """The valid range of a condition field as its option's help states it (in degrees for an angle), or ''."""
    interval = field_range(field)
    if interval is None:
        return ""
    scale = math.degrees(1.0) if field.metadata["unit"] in DEGREES else 1.0
    shown = Interval(interval.lo * scale, interval.hi * scale, "", interval.open_lo, interval.open_hi)
    return f", within {shown}{' and the aircraft limits' if field.name in LIMITED else ''}"


def condition_text(condition: Condition) -> str:
    """A flight condition as the command line echoes it: like ``str(condition)``, angles in degrees."""
    parts = []
    for field in dataclasses.fields(condition):
        value = getattr(condition, field.name)
        if value is None:
            continue
        unit = field.metadata.get("unit")
        if isinstance(value, float) and unit in DEGREES:
            parts.append(f"{field.name}={math.degrees(value):.6g} {DEGREES[unit]}")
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
                raise ParameterTypeError(
                    where,
                    option.opts[0],
                    f"{where}: the option {option.opts[0]} is already that of {owners[option.opts[0]]}",
                )
            owners[option.opts[0]] = where
            options.append(option)
    return options


def trim_options(func: F) -> F:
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
        if not isinstance(p, ConditionOption) or options.get(p.name) is None:
            continue
        value = p.field_value(options[p.name])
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
